"""Chapter 04's parameters and computation (the notebook itself runs in the chapter tests)."""

import json
from pathlib import Path

import numpy as np
import pytest

from balloonlqr.chapters import singular_values as sv
from balloonlqr.chapters.base import ParameterError
from balloonlqr.design import loops, robustness as rb, study

NOTEBOOK = Path(__file__).resolve().parent.parent / "notebooks" / "04_singular_values.ipynb"


def test_parameters_cell_is_derived_from_params():
    cells = json.loads(NOTEBOOK.read_text())["cells"]
    (cell,) = [c for c in cells if "parameters" in c.get("metadata", {}).get("tags", [])]
    assert "".join(cell["source"]) == sv.Params.cell_source()


def test_defaults_are_the_study_values():
    P = sv.Params()
    assert (P.friction_variation, P.motor_constant_variation) == (study.CASES["mimo"]["P"].friction,
                                                                   study.CASES["mimo"]["P"].motor_constant)
    assert P.siso_motor_constant_variation == study.CASES["siso"]["P"].motor_constant
    for loop in ("mimo", "siso", "elevation"):
        assert P.weights[loop] == tuple(study.weights(loop))
    sv.Params.from_values({})


@pytest.mark.parametrize("name, value, message", [
    ("n_omega", 2, "n_omega = 2: too coarse a grid: at least 351 frequencies are needed from 0.0001 to 1000 "
                   "rad/s (50 per decade over 7 decades)"),
    ("omega_min", 0, "omega_min must be a finite frequency > 0 rad/s, got 0"),
    ("loop_model", "rigid", "loop_model = 'rigid': loop_model must be one of ('design', 'motor', "
                            "'design_gains_on_motor'), got 'rigid'"),
    ("friction_variation", -1.5, "friction_variation = -1.5: variation friction must be >= -1"),
    ("motor_constant_variation", -1.0, "motor_constant_variation = -1.0: variation motor_constant must be > -1"),
    ("map_friction", [-1.5, 4.0, 51], "map_friction = [-1.5, 4.0, 51]: start must be >= -1"),
    ("map_motor_constant", [-1, 2, 61], "map_motor_constant = [-1, 2, 61]: start must be > -1"),
    ("map_motor_constant", [0.0, 2.0], "map_motor_constant = [0.0, 2.0]: must be [start, stop, number"),
    ("eq46_map_stride", 0, "eq46_map_stride = 0: must be an integer >= 1"),
    ("mu_points_per_decade", 2, "mu_points_per_decade = 2: at least 5 frequencies per decade"),
    ("mu_complex_fraction", 2, "mu_complex_fraction = 2: must be in [0, 1] (0: purely real blocks"),
    ("mu_complex_fraction", -0.1, "mu_complex_fraction = -0.1: must be in [0, 1]"),
    ("mimo_R_diag", [1], "mimo_R_diag = [1]: must have 2 entries, one per control of the MIMO loop"),
    ("siso_Q_diag", [0, 0, 0], "siso_Q_diag = [0, 0, 0]: on [E_psi, E_psidot, psiddot]"),
    ("plant", {"bogus": 1}, "plant = {'bogus': 1}: unknown Table 1 field(s) 'bogus'"),
    ("n_omega", 4000.5, "n_omega = 4000.5: must be an integer"),
])
def test_bad_values_are_refused(name, value, message):
    with pytest.raises(ParameterError) as info:
        sv.Params.from_values({name: value})
    assert message in str(info.value)


@pytest.fixture(scope="module")
def coarse():
    """The chapter's parameters, plant and grid on four decades at the coarsest grid it accepts."""
    P = sv.Params.from_values({"omega_min": 1e-2, "omega_max": 1e2,
                               "n_omega": rb.min_grid_points(1e-2, 1e2)})
    return P, sv.plant_params(P), rb.frequency_grid(P.omega_min, P.omega_max, P.n_omega)


def _mimo_tests(P, p, omega, plant):
    return {m: loops.analyse(loops.build_loop("mimo", m, p, *P.weights["mimo"]), omega, plant)["test"]
            for m in loops.LOOP_MODELS}


def test_p_cases_give_each_loop_its_eq46_plant(coarse):
    P, p, omega = coarse
    assert omega.size == P.n_omega and omega[0] == P.omega_min
    cases = sv.p_cases(P, p)
    expected = {"mimo": p.varied(friction=P.friction_variation, motor_constant=P.motor_constant_variation),
                "siso": study.case_params(p, "siso", "P"), "elevation": None}
    assert list(cases) == list(expected)
    for loop, case in expected.items():
        results = loops.analyse_models(loop, p, *P.weights[loop], omega, cases[loop])
        assert list(results) == list(loops.LOOP_MODELS)
        direct = loops.analyse(loops.build_loop(loop, "motor", p, *P.weights[loop]), omega, case)
        assert results["motor"]["min_sv"] == direct["min_sv"]
        assert ("test" in results["motor"]) is (case is not None)
        if case is not None:
            assert results["motor"]["test"] == direct["test"]


def test_variation_cases_hold_the_p_case_and_the_m_case(coarse):
    P, p, omega = coarse
    tests = {name: _mimo_tests(P, p, omega, plant) for name, plant in sv.variation_cases(P, p).items()}
    assert list(tests) == ["P: both", "friction only", "motor constants only", "motor and back-emf constants",
                           "M: friction −100 %, motor +50 %"]
    assert tests["P: both"]["motor"] == _mimo_tests(P, p, omega, sv.p_cases(P, p)["mimo"])["motor"]
    # the motor-free loop fails the M case at the grid's low end (no friction: the slow pole at the origin)
    m_case = tests["M: friction −100 %, motor +50 %"]["design"]
    assert not m_case.passed and m_case.omega_at_min_gap == P.omega_min
    assert np.isfinite([t.min_gap_db for case in tests.values() for t in case.values()]).all()
