import dataclasses
import math

import pytest

from balloonlqr.model.params import BalloonParams, parameter_table


def test_table1_values(nominal):
    assert nominal.I_G == 20090.28 and nominal.I_W == 260.42 and nominal.I_E == 2798.61
    assert (nominal.K_D, nominal.K_W, nominal.K_E) == (0.31, 0.996, 112.65)
    assert (nominal.Kb_D, nominal.Kb_W, nominal.Kb_E) == (0.42, 1.36, 0.42)
    assert (nominal.L_D, nominal.L_W, nominal.L_E) == (0.0026, 0.005, 0.0026)
    assert (nominal.R_D, nominal.R_W, nominal.R_E) == (1.23, 1.55, 1.23)
    assert nominal.mu_D == nominal.mu_W == nominal.mu_E == 0.05
    assert nominal.g == 32.174


def test_every_field_documented():
    for f in dataclasses.fields(BalloonParams):
        for key in ("symbol", "unit", "description", "source"):
            assert f.metadata[key], (f.name, key)
    assert len(parameter_table()) == len(dataclasses.fields(BalloonParams))


def test_frozen(nominal):
    with pytest.raises(dataclasses.FrozenInstanceError):
        nominal.I_G = 1.0


def test_paper_cases(nominal):
    P = nominal.varied(friction=+1.0, motor_constant=-0.5)
    assert P.mu_D == pytest.approx(0.10) and P.mu_W == pytest.approx(0.10) and P.mu_E == pytest.approx(0.10)
    assert P.K_D == pytest.approx(0.155) and P.K_W == pytest.approx(0.498) and P.K_E == pytest.approx(56.325)
    assert P.Kb_D == nominal.Kb_D  # back-emf constants are not varied by default
    M = nominal.varied(friction=-1.0, motor_constant=+0.5)
    assert M.mu_D == 0.0 and M.mu_W == 0.0 and M.K_W == pytest.approx(1.494)
    S = nominal.varied(motor_constant=-0.2, motors="D")
    assert S.K_D == pytest.approx(0.248) and S.K_W == nominal.K_W and S.K_E == nominal.K_E
    B = nominal.varied(motor_constant=-0.5, back_emf=-0.5)
    assert B.Kb_W == pytest.approx(0.68)
    assert nominal.I_G == 20090.28  # the original is unchanged


@pytest.mark.parametrize("name", ["I_G", "I_W", "I_E", "L_D", "L_W", "L_E", "R_D", "R_W", "R_E",
                                  "K_D", "K_W", "K_E", "Kb_D", "g"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.inf, math.nan])
def test_positive_fields_rejected(name, bad):
    with pytest.raises(ValueError, match=rf"BalloonParams\.{name} .*must be finite and > 0, got {bad!r}"):
        BalloonParams(**{name: bad})


@pytest.mark.parametrize("name", ["mu_D", "mu_W", "mu_E"])
def test_friction_may_be_zero_not_negative(name):
    assert getattr(BalloonParams(**{name: 0.0}), name) == 0.0
    with pytest.raises(ValueError, match=rf"BalloonParams\.{name} .*must be finite and >= 0, got -0.01"):
        BalloonParams(**{name: -0.01})
    with pytest.raises(ValueError, match=rf"{name} .*got nan"):
        BalloonParams(**{name: math.nan})


def test_non_numbers_rejected():
    with pytest.raises(ValueError, match=r"BalloonParams\.K_D must be a real number, got '0.3'"):
        BalloonParams(K_D="0.3")
    with pytest.raises(ValueError, match=r"BalloonParams\.g must be a real number, got True"):
        BalloonParams(g=True)


def test_replace_unknown_name(nominal):
    with pytest.raises(ValueError, match=r"unknown balloon parameter\(s\) 'I_Q'"):
        nominal.replace(I_Q=1.0)
    with pytest.raises(ValueError, match="must be a mapping"):
        BalloonParams.from_overrides([1, 2])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"friction": -1.5}, "variation friction must be >= -1, got -1.5"),
        ({"motor_constant": -1.0}, "variation motor_constant must be > -1, got -1.0"),
        ({"back_emf": math.nan}, "variation back_emf must be a finite number, got nan"),
        ({"motors": ["D", "X"]}, r"motors must be drawn from \('E', 'D', 'W'\), got \['X'\]"),
    ],
)
def test_varied_rejects(nominal, kwargs, message):
    with pytest.raises(ValueError, match=message):
        nominal.varied(**kwargs)
