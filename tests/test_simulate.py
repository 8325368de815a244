"""The simulation core: accuracy against a tight reference, batching, conservation, errors, the metrics,
the compiled Monte Carlo path against the plain one, the overshoot budget, the chapter's parameters."""

import json
import math

import control as ct
import numpy as np
import pytest

from balloonlqr.book import report, results
from balloonlqr.chapters import time_responses as tr
from balloonlqr.chapters.base import ParameterError
from balloonlqr.design import study, synthesis
from balloonlqr.model import dynamics, design_models as models
from balloonlqr.model.params import BalloonParams, assumed_parameter_derivation
from balloonlqr.sim import closed_loop as cl, discretize as dz, engine, mcengine, metrics, reference
from balloonlqr.sim.engine import simulate
from balloonlqr.studies import budget as bg

P = BalloonParams()


@pytest.fixture(scope="module")
def gains():
    out = {}
    for loop in ("mimo", "siso", "elevation"):
        d = synthesis.design(models.design_model(loop, P, motor=False), *study.weights(loop), study.RUN["dt"])
        out[loop] = (d.K_continuous, d.K_discrete_zoh)
    return out


@pytest.fixture(scope="module")
def fig6(gains):
    lp = cl.azimuth_loop("mimo", P, gains["mimo"][1])
    return lp, simulate(lp, 300.0, 0.1)


def test_fig6_run_against_tight_reference(fig6):
    """The 300 s Fig. 6 run against solve_ivp (LSODA, rtol 1e-10) interval by interval."""
    lp, res = fig6
    ref = reference.simulate_reference(lp, P, 300.0, 0.1, method="LSODA", rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(ref.state("q_G") - res.state("q_G"))) < 1e-9   # the issue asks for 1e-6 rad
    np.testing.assert_allclose(ref.u, res.u, atol=1e-8)


def test_siso_run_against_reference(gains):
    lp = cl.azimuth_loop("siso", P, gains["siso"][1], flywheel_rpm=0.0)
    res = simulate(lp, 60.0, 0.1)
    ref = reference.simulate_reference(lp, P, 60.0, 0.1, method="LSODA")
    assert np.max(np.abs(ref.state("q_G") - res.state("q_G"))) < 1e-9


@pytest.mark.parametrize("entry", cl.COMMAND_ENTRIES)
@pytest.mark.parametrize("drive", cl.DRIVES)
@pytest.mark.parametrize("loop", ["mimo", "siso", "elevation"])
def test_reference_controller_equals_the_engines_matrix(gains, loop, entry, drive):
    """The control law written out from the gain (Figs. 3-5) is the engine's u = G s, at any state,
    for both command-entry structures and both drives."""
    K = gains[loop][1]
    kw = dict(command_deg=7.0, command_entry=entry, drive=drive)
    lp = cl.elevation_loop(P, K, **kw) if loop == "elevation" else cl.azimuth_loop(loop, P, K, **kw)
    assert (lp.command_entry, lp.drive) == (entry, drive)
    law, rates = reference.reference_controller(lp)
    n, ni = lp.A.shape[1], lp.Ce.shape[0]
    G = dz.controller_matrix(lp, n + ni + 1, slice(n, n + ni))[0]
    rng = np.random.default_rng(3)
    for _ in range(10):
        x, xi = lp.x0[0] + rng.normal(size=n), rng.normal(size=ni)
        np.testing.assert_allclose(law(x, xi), G @ np.concatenate([x, xi, [1.0]]), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(rates(x), lp.Ce @ x + lp.ce, rtol=1e-15, atol=1e-15)
    # at t = 0 (integrators at 0, the plant at rest): the error form kicks, the I-PD form does not
    kick = law(lp.x0[0], np.zeros(ni)) - lp.u0[0]
    if entry == "integral":
        np.testing.assert_array_equal(kick, 0.0)
    else:
        idx = 3 if loop == "mimo" else 1
        np.testing.assert_allclose(kick[list(lp.controlled)], -lp.K[0][:, idx] * lp.command, rtol=1e-14)
    with pytest.raises(ValueError, match="reference_controller takes a loop of one plant, got 2"):
        reference.reference_controller(cl.azimuth_loop("mimo", [P, P], gains["mimo"][1]))


def test_continuous_elevation_equals_linear_closed_loop(gains):
    """The elevation loop is linear: compare with python-control on the closed loop built by hand."""
    K = gains["elevation"][0]
    lp = cl.elevation_loop(P, K, command_deg=5.0)
    res = simulate(lp, 20.0, 0.05, sampling="continuous")
    A, B = dynamics.elevation_linear(P)
    # states [φ, φ̇, i, ξ]; u = -K1 ξ - K2 (E_φ) - K3 φ̇ with E_φ = c - φ, ξ̇ = c - φ
    c = np.radians(5.0)
    K1, K2, K3 = K[0]
    Acl = np.zeros((4, 4))
    Acl[:3, :3] = A
    Acl[:3, :3] += B @ np.array([[K2, -K3, 0.0]])
    Acl[:3, 3] = -B[:, 0] * K1
    Acl[3, 0] = -1.0
    Bcl = np.concatenate([-B[:, 0] * K2, [1.0]])[:, None]
    sys = ct.ss(Acl, Bcl, np.eye(4), 0)
    ref = ct.forced_response(sys, T=res.t, U=c * np.ones_like(res.t), X0=np.zeros(4))
    np.testing.assert_allclose(res.x[0, :, 0], ref.states[0], atol=1e-9)


def test_batch_equals_single_runs(gains):
    plist = [P.varied(friction=f, motor_constant=m) for f, m in ((1.0, -0.5), (-1.0, 0.5), (0.3, 0.1))]
    batch = simulate(cl.azimuth_loop("mimo", plist, gains["mimo"][1]), 60.0, 0.1)
    for j, p in enumerate(plist):
        one = simulate(cl.azimuth_loop("mimo", p, gains["mimo"][1]), 60.0, 0.1)
        np.testing.assert_allclose(batch.x[j], one.x[0], rtol=1e-12, atol=1e-12)


def test_no_startup_transient(gains):
    """With no step, the integrators' initialisation holds the 60 rpm steady state."""
    for sampling, K in (("sampled", gains["mimo"][1]), ("continuous", gains["mimo"][0])):
        lp = cl.azimuth_loop("mimo", P, K, command_deg=0.0)
        res = simulate(lp, 100.0, 0.1, sampling=sampling)
        np.testing.assert_allclose(res.x[0, :, 8], 2 * np.pi, atol=1e-12)
        np.testing.assert_allclose(res.state("q_G"), 0.0, atol=1e-12)


def test_closed_loop_conserves_angular_momentum(fig6):
    """Every torque is internal, so the total momentum stays at its initial value in the closed loop."""
    _, res = fig6
    H = dynamics.angular_momentum(P, res.x[0])
    assert np.max(np.abs(H - H[0])) / abs(H[0]) < 1e-9


def test_fig6_metrics(fig6):
    _, res = fig6
    m = metrics.step_metrics(res, 10.0)[0]
    assert abs(m["final_error_deg"]) < 1e-3
    assert abs(m["final_flywheel_rpm"] - 60.0) < 0.01
    assert 0 < m["overshoot_deg"] < 5 and 0 < m["settling_time_s"] < 300


def test_bad_arguments(gains):
    lp = cl.azimuth_loop("mimo", P, gains["mimo"][1])
    with pytest.raises(ValueError, match="t_final must be > 0, got 0.0"):
        simulate(lp, 0.0, 0.1)
    with pytest.raises(ValueError, match=r"sample interval dt must be > 0, got -0.1"):
        simulate(lp, 10.0, -0.1)
    with pytest.raises(ValueError, match=r"the sample interval dt = 0.3 must divide t_final = 1.0"):
        simulate(lp, 1.0, 0.3)
    with pytest.raises(ValueError, match="substeps must be an integer >= 1"):
        simulate(lp, 1.0, 0.1, substeps=0)
    with pytest.raises(ValueError, match="sampling = 'euler': must be 'sampled'"):
        simulate(lp, 1.0, 0.1, sampling="euler")
    with pytest.raises(ValueError, match=r"the MIMO gain K must be 2x5"):
        cl.azimuth_loop("mimo", P, np.zeros((1, 3)))
    with pytest.raises(ValueError, match=r"the MIMO gain K must be one 2x5 gain or one per plant \(2 x 2 x 5\), "
                                         r"got shape \(3, 2, 5\)"):
        cl.azimuth_loop("mimo", [P, P], np.zeros((3, 2, 5)))
    with pytest.raises(ValueError, match="command_deg = nan: must be a finite number"):
        cl.azimuth_loop("mimo", P, gains["mimo"][1], command_deg=np.nan)
    with pytest.raises(TypeError, match="params must be a BalloonParams"):
        cl.azimuth_loop("mimo", [1, 2], gains["mimo"][1])


def test_divergence_names_the_time(gains):
    lp = cl.azimuth_loop("mimo", P, -20 * gains["mimo"][1])      # positive feedback
    with pytest.raises(engine.SimulationError, match=r"the state of plant 0 (diverged|became non-finite) .*at t = \d"):
        simulate(lp, 3000.0, 0.1, divergence_limit=1e3)


def test_substeps_agree(gains):
    lp = cl.azimuth_loop("mimo", P, gains["mimo"][1])
    a = simulate(lp, 100.0, 0.1, substeps=1)
    b = simulate(lp, 100.0, 0.1, substeps=5)
    assert np.max(np.abs(a.state("q_G") - b.state("q_G"))) < 1e-10


@pytest.mark.parametrize("loop", ["mimo", "siso"])
def test_stiff_limit_approaches_design_model(gains, loop):
    """k_BD, k_GBH, I_B scaled up: the nonlinear continuous loop tends to the Eq. (40)/(39) response.

    Eq. (39) has no flywheel at all, so for the decoupler-only loop the failed wheel's bearing
    friction is removed too (μ_W = 0), which leaves it uncoupled.
    """
    K = gains[loop][0]
    base = P if loop == "mimo" else P.replace(mu_W=0.0)
    t = np.arange(0, 300.0 + 1e-9, 0.1)
    ref = bg.design_model_step(loop, base, K, 10.0, t)
    errs = []
    for scale in (1.0, 100.0, 1e6):
        q = bg.scaled_suspension(base, scale)
        res = simulate(cl.azimuth_loop(loop, q, K, flywheel_rpm=60.0 if loop == "mimo" else 0.0,
                                          relative_emf=False), 300.0, 0.1, sampling="continuous")
        errs.append(np.max(np.abs(res.state("q_G")[0] - ref)))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-7


def test_assumed_defaults_follow_their_derivation():
    for row in assumed_parameter_derivation():
        assert getattr(P, row["name"]) == pytest.approx(row["value"], rel=1e-12)


def test_a_run_that_never_settles_saves_null(tmp_path):
    """Settling time of a run too short to settle: None, written as JSON null, shown as "did not settle"."""
    d = synthesis.design(models.design_model("mimo", BalloonParams(), motor=False), *study.weights("mimo"), 0.1)
    res = simulate(cl.azimuth_loop("mimo", BalloonParams(), d.K_discrete_zoh), 5.0, 0.1)
    m = metrics.step_metrics(res, 10.0)[0]
    assert m["settling_time_s"] is None
    path = results.save("never", {"metrics": m}, tmp_path)
    assert json.loads(path.read_text())["metrics"]["settling_time_s"] is None
    assert '"settling_time_s": null' in path.read_text()
    assert report.settling(m["settling_time_s"]) == "did not settle"
    assert report.settling(12.34) == "12.3" and report.settling(12.34, unit=" s") == "12.3 s"
    with pytest.raises(ValueError, match="results must not contain NaN"):
        results.dumps({"settling_time_s": float("nan")})
    with pytest.raises(ValueError, match="command_deg = 0.0: must be a nonzero step"):
        metrics.step_metrics(res, 0.0)


# ---------------------------------------------------------------------------
# Where the command enters, the drive, the robust metrics and the overshoot budget


@pytest.mark.parametrize("drive", cl.DRIVES)
def test_integral_entry_does_not_kick_the_outputs(gains, drive):
    """With the I-PD form the amplifier outputs are continuous at t = 0 and move only as ψ and ξ do."""
    for loop, rpm in (("mimo", 60.0), ("siso", 0.0)):
        lp = cl.azimuth_loop(loop, P, gains[loop][1], flywheel_rpm=rpm, command_entry="integral", drive=drive)
        res = simulate(lp, 1.0, 0.1)
        np.testing.assert_array_equal(res.u[0, 0], lp.u0[0])
        step = np.abs(np.diff(res.u[0], axis=0)).max()
        err = simulate(cl.azimuth_loop(loop, P, gains[loop][1], flywheel_rpm=rpm, drive=drive), 1.0, 0.1)
        assert np.abs(err.u[0, 0] - lp.u0[0]).max() > 100 * step    # the error form jumps at once


@pytest.mark.parametrize("drive", cl.DRIVES)
@pytest.mark.parametrize("loop", ["mimo", "siso", "elevation"])
def test_ipd_design_model_step_is_the_initial_condition_response(gains, loop, drive):
    """The I-PD design-model step is python-control's initial response from E(0) = command."""
    K = gains[loop][0]
    t = np.arange(0, 50.0 + 1e-9, 0.5)
    m = models.design_model(loop, P, motor=drive == "voltage")
    Kf = np.hstack([K, np.zeros((K.shape[0], m.A.shape[0] - K.shape[1]))])
    iE = 2 if loop == "mimo" else 0
    x0 = np.zeros(m.A.shape[0])
    x0[iE] = np.radians(10.0)
    ic = ct.initial_response(ct.ss(m.A - m.B @ Kf, m.B, np.eye(m.A.shape[0]), 0), T=t, X0=x0)
    got = bg.design_model_step(loop, P, K, 10.0, t, command_entry="integral", drive=drive)
    np.testing.assert_allclose(got, np.radians(10.0) - ic.states[iE], atol=1e-12)
    # the error form differs by the kick of -K_Ė·ψ_C
    assert np.abs(bg.design_model_step(loop, P, K, 10.0, t, drive=drive) - got).max() > 1e-3


@pytest.mark.parametrize("entry, drive", [("integral", "voltage"), ("error", "current"), ("integral", "current")])
@pytest.mark.parametrize("loop", ["mimo", "siso"])
def test_stiff_limit_approaches_design_model_for_each_structure(gains, loop, entry, drive):
    """The engine's rigid limit is the design model with the same command entry and drive."""
    K = gains[loop][0]
    t = np.arange(0, 300.0 + 1e-9, 0.1)
    ref = bg.design_model_step(loop, P, K, 10.0, t, command_entry=entry, drive=drive)
    res = simulate(cl.azimuth_loop(loop, bg.rigid_plant(loop, P), K, flywheel_rpm=60.0 if loop == "mimo" else 0.0,
                                      relative_emf=False, command_entry=entry, drive=drive),
                      300.0, 0.1, sampling="continuous")
    assert np.max(np.abs(res.state("q_G")[0] - ref)) < 1e-7


@pytest.mark.parametrize("loop", ["mimo", "siso", "elevation"])
def test_current_drive_against_reference(gains, loop):
    """Ideal current amplifiers: the engine against solve_ivp on the mechanics with the commanded torques."""
    K = gains[loop][1]
    if loop == "elevation":
        lp = cl.elevation_loop(P, K, drive="current")
    else:
        lp = cl.azimuth_loop(loop, P, K, flywheel_rpm=60.0 if loop == "mimo" else 0.0, drive="current")
    res = simulate(lp, 60.0, 0.1)
    ref = reference.simulate_reference(lp, P, 60.0, 0.1, method="LSODA")
    angle = "phi" if loop == "elevation" else "q_G"
    assert np.max(np.abs(ref.state(angle) - res.state(angle))) < 1e-9
    np.testing.assert_allclose(ref.u, res.u, atol=1e-8)
    np.testing.assert_array_equal(ref.x[0][:, list(lp.currents)], ref.u[0])
    np.testing.assert_array_equal(res.x[0][:, list(lp.currents)], res.u[0])   # the currents are the commands
    if loop != "elevation":
        H = dynamics.angular_momentum(P, res.x[0])
        assert np.max(np.abs(H - H[0])) <= 1e-9 * max(abs(H[0]), 1.0)


def test_current_drive_holds_the_steady_state(gains):
    lp = cl.azimuth_loop("mimo", P, gains["mimo"][1], command_deg=0.0, drive="current")
    res = simulate(lp, 100.0, 0.1)
    np.testing.assert_allclose(res.x[0, :, 8], 2 * np.pi, atol=1e-12)
    np.testing.assert_allclose(res.u[0] - [P.mu_W * 2 * np.pi / P.K_W, 0.0], 0.0, atol=1e-12)


def test_back_emf_damping_dominates_the_wheel_friction():
    d = dynamics.back_emf_damping(P)
    assert d["W"] == pytest.approx(P.K_W * P.Kb_W / P.R_W) and d["W"] == pytest.approx(0.874, abs=5e-4)
    assert d["W"] / P.mu_W == pytest.approx(17.5, abs=0.05)


def test_structure_arguments_are_checked(gains):
    with pytest.raises(ValueError, match=r"command_entry = 'setpoint': must be 'error' \(the step enters"):
        cl.azimuth_loop("mimo", P, gains["mimo"][1], command_entry="setpoint")
    with pytest.raises(ValueError, match=r"drive = 'torque': must be 'voltage' \(the gains drive motor voltages\) or"):
        cl.elevation_loop(P, gains["elevation"][1], drive="torque")
    with pytest.raises(ValueError, match="command_entry = 1: must be 'error'"):
        bg.design_model_step("mimo", P, gains["mimo"][0], 10.0, [0, 1], command_entry=1)


def _fake_run(t, angle_deg):
    """A SimResult of the elevation loop whose angle is the given curve."""
    lp = cl.elevation_loop(P, np.ones((1, 3)))
    x = np.zeros((1, t.size, 3))
    x[0, :, 0] = np.radians(angle_deg)
    return engine.SimResult(t, x, np.zeros((1, t.size, 1)), lp, "sampled", t[1] - t[0])


def test_robust_metrics_on_a_known_curve():
    """IAE, ITAE, the bands and the undershoot of ψ = 10 (1 - e^{-t} cos t), against closed forms."""
    t = np.arange(0, 40.0 + 1e-9, 0.001)
    res = _fake_run(t, 10.0 * (1 - np.exp(-t) * np.cos(t)))
    m = metrics.step_metrics(res, 10.0)[0]
    e = 10.0 * np.exp(-t) * np.abs(np.cos(t))
    assert m["iae_deg_s"] == pytest.approx(np.trapezoid(e, t), rel=1e-12)
    fine = np.linspace(0, 40.0, 2_000_001)
    assert m["iae_deg_s"] == pytest.approx(np.trapezoid(10.0 * np.exp(-fine) * np.abs(np.cos(fine)), fine), rel=1e-6)
    assert m["itae_deg_s2"] == pytest.approx(np.trapezoid(t * e, t), rel=1e-12)
    # extremes of -e^{-t} cos t where cos t + sin t = 0: the peak at 3π/4, the swing back at 7π/4
    assert m["overshoot_deg"] == pytest.approx(10 * np.exp(-3 * np.pi / 4) / np.sqrt(2), rel=1e-6)
    assert m["undershoot_deg"] == pytest.approx(10 * np.exp(-7 * np.pi / 4) / np.sqrt(2), rel=1e-6)
    # the 2 % band (0.2 deg): last exit where 10 e^{-t}|cos t| = 0.2
    last = t[np.nonzero(e > 0.2)[0][-1] + 1]
    assert m["settling_time_s"] == pytest.approx(last)
    assert m["settling_time_5pct_s"] < m["settling_time_s"]
    assert 0 <= m["settling_time_2pct_spread_s"] < 0.2


def test_settling_spread_flags_a_grazing_excursion():
    """An excursion 1 % beyond the 2 % band: the 2 % time is late, a 2.1 % band drops it."""
    t = np.arange(0, 100.0 + 1e-9, 0.1)
    ang = 10.0 * (1 - np.exp(-t / 3))
    ang[t >= 60] = 10.0 - 0.202 * np.exp(-(t[t >= 60] - 60))          # dips to 0.202 deg below at 60 s
    m = metrics.step_metrics(_fake_run(t, ang), 10.0)[0]
    assert m["settling_time_s"] == pytest.approx(60.1)
    assert m["settling_time_2pct_spread_s"] > 40                     # 2.1 %: settled at about 12 s
    assert metrics.settling_time(t, ang - 10.0, 0.21) < 15
    assert metrics.settling_time(t, np.zeros_like(t), 0.1) == 0.0
    assert metrics.settling_time(t, np.ones_like(t), 0.1) is None


def _rigid_sampled_overshoot(params, Kd, command_deg, t_final, dt, command_entry, drive):
    """The sampled MIMO loop on the rigid plant, written out in physical coordinates.

    States ``[θ̇, ψ, ψ̇, i_W, i_D]``: Eq. (29) and the gondola equation of the design model
    (ω_W = θ̇, ω_D = -ψ̇), the windings of Eq. (31) or ideal current amplifiers; the
    controller of Fig. 4 with a zero-order hold.  Independent of the engine.
    """
    p, g = params, params.g
    c, Om = np.radians(command_deg), 2 * np.pi
    if drive == "voltage":
        A = np.array([[-g * p.mu_W / p.I_W, 0, g * p.mu_W / p.I_W, g * p.K_W / p.I_W, 0],
                      [0, 0, 1, 0, 0],
                      [g * p.mu_W / p.I_G, 0, -g * (p.mu_W + p.mu_D) / p.I_G, -g * p.K_W / p.I_G, -g * p.K_D / p.I_G],
                      [-p.Kb_W / p.L_W, 0, 0, -p.R_W / p.L_W, 0],
                      [0, 0, p.Kb_D / p.L_D, 0, -p.R_D / p.L_D]])
        B = np.zeros((5, 2))
        B[3, 0], B[4, 1] = 1 / p.L_W, 1 / p.L_D
        x = np.array([Om, 0, 0, p.mu_W * Om / p.K_W, 0])
        u0 = np.array([p.R_W * x[3] + p.Kb_W * Om, 0.0])
    else:
        A = np.array([[-g * p.mu_W / p.I_W, 0, g * p.mu_W / p.I_W],
                      [0, 0, 1],
                      [g * p.mu_W / p.I_G, 0, -g * (p.mu_W + p.mu_D) / p.I_G]])
        B = np.array([[g * p.K_W / p.I_W, 0], [0, 0], [-g * p.K_W / p.I_G, -g * p.K_D / p.I_G]])
        x = np.array([Om, 0, 0])
        u0 = np.array([p.mu_W * Om / p.K_W, 0.0])
    n = A.shape[0]
    Phi, Gam = synthesis.zoh(A, B, dt)
    xi = np.zeros(2)
    psi = [0.0]
    cp = c if command_entry == "error" else 0.0
    for _ in range(int(round(t_final / dt))):
        d = np.array([xi[0], x[0] - Om, xi[1], (cp - x[1]), x[2]])
        u = u0 - Kd @ d
        xi = xi + dt * np.array([Om - x[0], c - x[1]])
        x = Phi @ x + Gam @ u
        psi.append(x[1])
    return float(np.degrees(np.max(psi)) - command_deg)


@pytest.fixture(scope="module", name="budget")
def budget_rows(gains):
    return bg.overshoot_budget("mimo", P, gains["mimo"][0], gains["mimo"][1], command_deg=10.0, flywheel_rpm=60.0,
                               t_final=300.0, dt=0.1)


def test_overshoot_budget_against_independent_simulations(gains, budget):
    """Each level of the MIMO budget computed again without the engine (or with solve_ivp)."""
    assert [r["step"] for r in budget] == list(bg.BUDGET_STEPS)
    t = np.arange(0, 300.0 + 1e-9, 0.1)
    Kc, Kd = gains["mimo"]
    for row, (entry, drive) in zip(budget[:3], (("integral", "current"), ("error", "current"), ("error", "voltage"))):
        assert (row["command_entry"], row["drive"], row["sampling"], row["plant"]) == (entry, drive, "continuous", "rigid")
        ref = np.degrees(bg.design_model_step("mimo", P, Kc, 10.0, t, command_entry=entry, drive=drive)).max() - 10.0
        assert row["overshoot_deg"] == pytest.approx(ref, abs=1e-5)
    assert budget[3]["overshoot_deg"] == pytest.approx(
        _rigid_sampled_overshoot(P, Kd, 10.0, 300.0, 0.1, "error", "voltage"), abs=1e-5)
    lp = cl.azimuth_loop("mimo", P, Kd)
    ref = reference.simulate_reference(lp, P, 60.0, 0.1, method="LSODA")       # the peak comes before 60 s
    assert budget[4]["overshoot_deg"] == pytest.approx(metrics.step_metrics(ref, 10.0)[0]["overshoot_deg"], abs=1e-6)
    for a, b in zip(budget, budget[1:]):
        assert b["change_deg"] == pytest.approx(b["overshoot_deg"] - a["overshoot_deg"], abs=1e-15)


def test_overshoot_budget_numbers(budget):
    """The steps a review measured (+1.42, +0.47, +0.04, about 0 deg) and the design model's 0.2 deg."""
    o = [r["overshoot_deg"] for r in budget]
    assert o[0] == pytest.approx(0.1996, abs=1e-4) and o[-1] == pytest.approx(2.1248, abs=1e-4)
    steps = [r["change_deg"] for r in budget[1:]]
    np.testing.assert_allclose(steps, [1.42, 0.47, 0.04, 0.0], atol=0.015)
    assert steps[0] / (o[-1] - o[0]) == pytest.approx(0.74, abs=0.01)     # the command entry's share


def test_overshoot_budget_skips_the_factors_already_at_the_design_value(gains):
    rows = bg.overshoot_budget("mimo", P, gains["mimo"][0], gains["mimo"][1], command_deg=10.0, flywheel_rpm=60.0,
                               t_final=100.0, dt=0.1, command_entry="integral", drive="current", sampling="continuous")
    assert [r["change_deg"] for r in rows[:4]] == [0.0, 0.0, 0.0, 0.0]
    assert _rigid_sampled_overshoot(P, gains["mimo"][1], 10.0, 300.0, 0.1, "integral", "current") == pytest.approx(
        bg.overshoot_budget("mimo", P, *gains["mimo"], command_deg=10.0, flywheel_rpm=60.0, t_final=300.0, dt=0.1,
                            command_entry="integral", drive="current")[3]["overshoot_deg"], abs=1e-5)


# ---------------------------------------------------------------------------
# One discretisation, one set of metric definitions: the compiled path against the plain one


def test_sampled_exponentials_are_the_zoh_blocks(gains):
    """The sampled generator [[A, B], [0, 0]] is exponentiated by synthesis.zoh: [[Φ, Γ], [0, I]]."""
    lp = cl.azimuth_loop("mimo", [P, P.varied(friction=0.5)], gains["mimo"][1])
    E = dz.zoh_exponential(lp.A, lp.B, 0.05)
    for j in range(2):
        Phi, Gam = synthesis.zoh(lp.A[j], lp.B[j], 0.05)
        np.testing.assert_array_equal(E[j, :12, :12], Phi)
        np.testing.assert_array_equal(E[j, :12, 12:], Gam)
        np.testing.assert_array_equal(E[j, 12:], np.hstack([np.zeros((2, 12)), np.eye(2)]))


#: Round-off bound of the compiled path against the plain one: the kernel sums its matrix-vector products
#: in loop order, numpy by BLAS, so the trajectories agree to a few ulps over 3000-4000 steps.
COMPILED_RTOL, COMPILED_ATOL = 1e-12, 1e-12


@pytest.mark.parametrize("substeps", [1, 3])
@pytest.mark.parametrize("loop", ["mimo", "siso"])
def test_compiled_path_equals_the_plain_path(gains, loop, substeps):
    """mcengine.step_batch against simulate + metrics.step_metrics on the same plants.

    Both feed the same compiled accumulator (metrics.step_update) from the same step matrices
    (discretize.discretize): the figures agree within COMPILED_RTOL/ATOL, the settling times (on the
    sample grid) and the peaks exactly or within the same bound.
    """
    rng = np.random.default_rng(11)
    plants = [P.varied(friction=rng.uniform(-0.5, 1.5), motor_constant=rng.uniform(-0.3, 0.3)) for _ in range(5)]
    T = study.RUN["t_final" if loop == "mimo" else "siso_t_final"]
    lp = cl.azimuth_loop(loop, plants, gains[loop][1], flywheel_rpm=60.0 if loop == "mimo" else 0.0)
    ours = mcengine.step_batch(lp, T, 0.1, substeps=substeps)
    ref = metrics.step_metrics(simulate(lp, T, 0.1, substeps=substeps), 10.0)
    for key in ("overshoot_deg", "undershoot_deg", "iae_deg_s", "final_error_deg", "min_flywheel_rpm",
                "max_flywheel_rpm", "final_flywheel_rpm"):
        np.testing.assert_allclose(ours[key], [m[key] for m in ref], rtol=COMPILED_RTOL, atol=COMPILED_ATOL,
                                   err_msg=key)
    for key in ("settling_time_s", "settling_time_5pct_s", "settling_time_2pct_spread_s"):
        assert list(ours[key]) == [m[key] for m in ref], key
    for u in ("u_W", "u_D"):
        np.testing.assert_allclose(ours[f"max_abs_voltage_{u[-1]}"], [m["max_abs_drive"][u] for m in ref],
                                   rtol=COMPILED_RTOL, atol=COMPILED_ATOL)
    assert np.all(np.isnan(ours["diverged_at_s"]))


def test_the_streamed_figures_are_the_recorded_ones():
    """The accumulator fed sample by sample (the compiled path) is the accumulator over the array: bit-identical."""
    t = np.arange(0, 20.0 + 1e-9, 0.1)
    err = -10.0 * np.exp(-t / 2) * np.cos(t)
    bands = metrics.settling_bands(10.0)
    acc = metrics.new_figures(bands.size)
    for k in range(t.size):
        metrics.step_update(acc, k, k * 0.1, err[k], 1.0, bands)
    np.testing.assert_array_equal(acc, metrics.step_figures(t, err, 1.0, bands))


# ---------------------------------------------------------------------------
# The time-response chapter's parameters


def test_chapter_defaults_come_from_the_study():
    d = tr.Params()
    assert (d.command_deg, d.flywheel_rpm, d.dt, d.mimo_duration_s, d.siso_duration_s) == tuple(
        study.RUN[k] for k in ("command_deg", "flywheel_rpm", "dt", "t_final", "siso_t_final"))
    assert (d.P_friction, d.P_motor_constant) == (study.CASES["mimo"]["P"].friction,
                                                 study.CASES["mimo"]["P"].motor_constant)
    assert d.weights["mimo"] == study.weights("mimo") and d.sampling == "sampled"


@pytest.mark.parametrize("values, message", [
    ({"mode": "sampled"}, "unknown parameter 'mode' (renamed: it is now 'sampling')"),
    ({"sampling": "euler"}, "sampling = 'euler': must be one of"),
    ({"dt": 0.7}, "mimo_duration_s = 300.0: must be a whole number of sample intervals dt = 0.7 s"),
    ({"dt": 20.0}, "dt = 20.0: the sample interval must divide the elevation run's 30 s"),
    ({"P_motor_constant": -1.0}, "P_motor_constant = -1.0: variation motor_constant must be > -1"),
    ({"flywheel_rpm": math.inf}, "flywheel_rpm = inf: must be a finite number"),
    ({"siso_duration_s": 20.0}, "siso_duration_s = 20.0: the nominal decoupler-only step has not settled"),
])
def test_chapter_parameters_are_refused_by_the_domain_checks(values, message):
    with pytest.raises(ParameterError) as exc:
        tr.Params.from_values(values)
    assert message in str(exc.value)
