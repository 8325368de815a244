"""Disturbances that behave like flight data (issue 19, B): the torsion as a mode of the plant, the balloon's
rate bounded, and the friction feed-forward on what its encoder measures."""

import dataclasses
import math

import numpy as np
import pytest

from balloonlqr.model.dynamics import QD, VD, VG
from balloonlqr.model.params import BalloonParams
from balloonlqr.model.torsion import isolated_period
from balloonlqr.sim import stickslip as ss
from balloonlqr.studies import pointing as pt
from balloonlqr.studies.pointing import disturbances as di
from balloonlqr.studies.pointing.setup import bearing_angle, wind_torque_rms

P = BalloonParams()


def _weights():
    from balloonlqr.chapters.pointing_accuracy import Params
    return Params().weights


@pytest.fixture(scope="module")
def gains():
    return pt.loop_gains(P, _weights(), 0.1)


@pytest.mark.parametrize("k_BD", [P.k_BD, 5.34])
def test_the_released_twist_swings_with_the_plant_period_to_1_percent(gains, k_BD):
    """The undriven train (no source but the released twist, ideal loop) has the period 2π √(I/k) of
    isolated_period, I = I_B I_D / (I_B + I_D), k = g k_BD: Table 1's suspension and an EBEX-soft one."""
    p = dataclasses.replace(P, k_BD=k_BD)
    g = pt.loop_gains(p, _weights(), 0.1)
    cfg = pt.PointingConfig(torsion_model="mode", torsion_amplitude_deg=1.0)
    r = pt.run(pt.setup("mimo", p, g["mimo"], sources=["flight_train_torsion"], config=cfg, duration_s=60.0))
    I = p.I_B * p.I_D / (p.I_B + p.I_D)
    expected = 2 * math.pi * math.sqrt(I / (p.g * p.k_BD))
    assert isolated_period(p) == pytest.approx(expected, rel=1e-12)
    assert di.mode_period(r.t, di.twist(r)) == pytest.approx(expected, rel=0.01)
    # a mode, not a motion: no prescribed twist enters the disturbances, the twist is the initial state's
    s = pt.setup("mimo", p, g["mimo"], sources=["flight_train_torsion"], config=cfg, duration_s=1.0)
    assert not s.model.disturbances.d[:, 0].any()
    assert s.model.plant.x0[QD] == pytest.approx(math.radians(1.0))


def test_the_released_twist_decays_with_the_bearing_friction(gains):
    """With stiction the friction removes about 4 T_C / k_BD of amplitude a cycle: 20° is gone within a minute."""
    cfg = pt.PointingConfig(torsion_model="mode")
    r = pt.run(pt.setup("mimo", P, gains["mimo"], sources=["flight_train_torsion", "stiction"], config=cfg,
                        duration_s=120.0))
    t, a = di.twist_amplitude(r)
    assert a[0] > 15.0
    assert a[t >= 60.0].max() < 0.5


def test_the_gauss_markov_balloon_rate_holds_its_sigma_over_10_hours(gains):
    """Issue 19, B: over 10 h and 5 seeds the damped balloon's rate has the stated σ within 20 %; the
    undamped random walk does not (it grows without bound)."""
    cfg = pt.PointingConfig()
    seeds = pt.spawned_seeds(2026, 5)
    out = di.balloon_rates(P, gains["mimo"], config=cfg, seeds=seeds, duration_s=36000.0, dt=0.1)
    gm, rw = out["gauss_markov"], out["random_walk"]
    assert gm["pooled_std_deg_s"] == pytest.approx(cfg.balloon_rate_sigma_deg_s, rel=0.2)
    assert rw["pooled_std_deg_s"] > 3 * cfg.balloon_rate_sigma_deg_s
    assert len(gm["std_deg_s"]) == 5


def test_the_wind_torque_gives_the_stated_rate_sigma():
    """The stationary variance of the damped rate, (σ_T g / I_B)² τ_B² τ_w / (τ_B + τ_w), is the stated σ²."""
    cfg = pt.PointingConfig()
    s_T = wind_torque_rms(cfg, P)
    tb, tw = cfg.balloon_rate_correlation_s, cfg.wind_correlation_s
    var = (s_T * P.g / P.I_B) ** 2 * tb * tb * tw / (tb + tw)
    assert math.degrees(math.sqrt(var)) == pytest.approx(cfg.balloon_rate_sigma_deg_s, rel=1e-12)


def _first_command(s):
    out, code = ss.simulate(s.model._replace(plant=s.model.plant._replace(nsamples=1),
                                             sensors=s.model.sensors._replace(noise=s.model.sensors.noise[:1]),
                                             disturbances=s.model.disturbances._replace(
                                                 d=s.model.disturbances.d[:s.model.plant.n_sub])))
    assert code == 0
    return out.u_unlimited[0].copy()


@pytest.mark.parametrize("loop", ["mimo", "decoupler_only"])
def test_the_friction_feedforward_reads_only_what_is_measured(gains, loop):
    """Issue 19, B: a change of the true state that no sensor sees leaves the command as it is.

    The decoupler body's rate is seen by no sensor (the encoder reads the bearing's angle, not its rate);
    flipping the true bearing rate's sign that way would flip a feed-forward of the true rate."""
    s = pt.setup(loop, P, gains[loop], sources=list(pt.SOURCES), friction_feedforward=1.0, duration_s=1.0)
    x0 = s.model.plant.x0
    Sv = s.model.friction.Sv[0]
    moved = x0.copy()
    moved[VD] = 2 * x0[VG] - x0[VD]                                       # the bearing's true rate reversed ...
    assert np.sign(Sv @ moved) == -np.sign(Sv @ x0) != 0
    lsb = s.model.controller.ff_lsb
    angle = bearing_angle(loop) @ x0
    inside = (angle / lsb + 0.5) % 1.0                                # ... and its angle moved within its count
    moved[QD] -= (0.5 - inside) * lsb * 0.5 if inside < 0.5 else -(inside - 0.5) * lsb * 0.5
    assert np.round((bearing_angle(loop) @ moved) / lsb) == np.round(angle / lsb)
    assert not s.model.sensors.C[:, [QD, VD]].any()                  # no other sensor sees q_D or its rate
    u_true = _first_command(s)
    u_moved = _first_command(dataclasses.replace(s, model=s.model._replace(plant=s.model.plant._replace(x0=moved))))
    assert (u_true == u_moved).all()
    assert s.model.controller.ff_volts.any()
    assert lsb == pytest.approx(2 * math.pi / 2**16)


def test_the_feedforward_estimate_error_scales_the_fed_forward_torque(gains):
    """friction_feedforward is the estimate of T_C over the true one: ×0.5 feeds forward half the volts."""
    one, half = (pt.setup("mimo", P, gains["mimo"], sources=["stiction"], friction_feedforward=f, duration_s=1.0)
                 for f in (1.0, 0.5))
    assert half.model.controller.ff_volts == pytest.approx(0.5 * one.model.controller.ff_volts, rel=1e-15)
    assert one.model.controller.ff_volts[1] == pytest.approx(-P.R_D * pt.PointingConfig().coulomb_D / P.K_D)
