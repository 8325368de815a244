"""The simulation engine: accuracy against a tight reference, batching, conservation, errors."""

import control as ct
import numpy as np
import pytest

from balloonlqr import dynamics, models, simulate as sm, synthesis
from balloonlqr.params import BalloonParams

P = BalloonParams()


@pytest.fixture(scope="module")
def gains():
    out = {}
    for loop, Q, R in (("mimo", [1, 0, 50, 1000, 0], [1, 10]), ("siso", [2, 20, 0], [1]),
                       ("elevation", [1, 10, 0], [10])):
        d = synthesis.design(models.design_model(loop, P, motor=False), Q, R, 0.1)
        out[loop] = (d.K_continuous, d.K_discrete_zoh)
    return out


@pytest.fixture(scope="module")
def fig6(gains):
    lp = sm.azimuth_loop("mimo", P, gains["mimo"][1])
    return lp, sm.simulate(lp, 300.0, 0.1)


def test_fig6_run_against_tight_reference(fig6):
    """The 300 s Fig. 6 run against solve_ivp (LSODA, rtol 1e-10) interval by interval."""
    lp, res = fig6
    ref = sm.simulate_reference(lp, P, 300.0, 0.1, method="LSODA", rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(ref.state("q_G") - res.state("q_G"))) < 1e-9   # the issue asks for 1e-6 rad
    np.testing.assert_allclose(ref.u, res.u, atol=1e-8)


def test_siso_run_against_reference(gains):
    lp = sm.azimuth_loop("siso", P, gains["siso"][1], flywheel_rpm=0.0)
    res = sm.simulate(lp, 60.0, 0.1)
    ref = sm.simulate_reference(lp, P, 60.0, 0.1, method="LSODA")
    assert np.max(np.abs(ref.state("q_G") - res.state("q_G"))) < 1e-9


@pytest.mark.parametrize("loop", ["mimo", "siso", "elevation"])
def test_reference_controller_equals_the_engines_matrix(gains, loop):
    """The control law written out from the gain (Figs. 3-5) is the engine's u = G s, at any state."""
    K = gains[loop][1]
    lp = sm.elevation_loop(P, K) if loop == "elevation" else sm.azimuth_loop(loop, P, K, command_deg=7.0)
    law, rates = sm.reference_controller(lp)
    n, ni = lp.A.shape[1], lp.Ce.shape[0]
    G = sm._controller_matrix(lp, n + ni + 1, slice(n, n + ni))[0]
    rng = np.random.default_rng(3)
    for _ in range(10):
        x, xi = lp.x0[0] + rng.normal(size=n), rng.normal(size=ni)
        np.testing.assert_allclose(law(x, xi), G @ np.concatenate([x, xi, [1.0]]), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(rates(x), lp.Ce @ x + lp.ce, rtol=1e-15, atol=1e-15)
    with pytest.raises(ValueError, match="reference_controller takes a loop of one plant, got 2"):
        sm.reference_controller(sm.azimuth_loop("mimo", [P, P], gains["mimo"][1]))


def test_continuous_elevation_equals_linear_closed_loop(gains):
    """The elevation loop is linear: compare with python-control on the closed loop built by hand."""
    K = gains["elevation"][0]
    lp = sm.elevation_loop(P, K, command_deg=5.0)
    res = sm.simulate(lp, 20.0, 0.05, mode="continuous")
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
    batch = sm.simulate(sm.azimuth_loop("mimo", plist, gains["mimo"][1]), 60.0, 0.1)
    for j, p in enumerate(plist):
        one = sm.simulate(sm.azimuth_loop("mimo", p, gains["mimo"][1]), 60.0, 0.1)
        np.testing.assert_allclose(batch.x[j], one.x[0], rtol=1e-12, atol=1e-12)


def test_no_startup_transient(gains):
    """With no step, the integrators' initialisation holds the 60 rpm steady state."""
    for mode, K in (("sampled", gains["mimo"][1]), ("continuous", gains["mimo"][0])):
        lp = sm.azimuth_loop("mimo", P, K, command_deg=0.0)
        res = sm.simulate(lp, 100.0, 0.1, mode=mode)
        np.testing.assert_allclose(res.x[0, :, 8], 2 * np.pi, atol=1e-12)
        np.testing.assert_allclose(res.state("q_G"), 0.0, atol=1e-12)


def test_closed_loop_conserves_angular_momentum(fig6):
    """Every torque is internal, so the total momentum stays at its initial value in the closed loop."""
    _, res = fig6
    H = dynamics.angular_momentum(P, res.x[0])
    assert np.max(np.abs(H - H[0])) / abs(H[0]) < 1e-9


def test_fig6_metrics(fig6):
    _, res = fig6
    m = sm.step_metrics(res, 10.0)[0]
    assert abs(m["final_error_deg"]) < 1e-3
    assert abs(m["final_flywheel_rpm"] - 60.0) < 0.01
    assert 0 < m["overshoot_deg"] < 5 and 0 < m["settling_time_s"] < 300


def test_bad_arguments(gains):
    lp = sm.azimuth_loop("mimo", P, gains["mimo"][1])
    with pytest.raises(ValueError, match="t_final must be > 0, got 0.0"):
        sm.simulate(lp, 0.0, 0.1)
    with pytest.raises(ValueError, match=r"sample interval dt must be > 0, got -0.1"):
        sm.simulate(lp, 10.0, -0.1)
    with pytest.raises(ValueError, match=r"the sample interval dt = 0.3 must divide t_final = 1.0"):
        sm.simulate(lp, 1.0, 0.3)
    with pytest.raises(ValueError, match="substeps must be an integer >= 1"):
        sm.simulate(lp, 1.0, 0.1, substeps=0)
    with pytest.raises(ValueError, match="mode must be 'sampled' or 'continuous'"):
        sm.simulate(lp, 1.0, 0.1, mode="euler")
    with pytest.raises(ValueError, match=r"the MIMO gain K must be 2x5"):
        sm.azimuth_loop("mimo", P, np.zeros((1, 3)))
    with pytest.raises(ValueError, match=r"the MIMO gain K must be one 2x5 gain or one per plant \(2 x 2 x 5\), "
                                         r"got shape \(3, 2, 5\)"):
        sm.azimuth_loop("mimo", [P, P], np.zeros((3, 2, 5)))
    with pytest.raises(ValueError, match="command_deg must be a finite number"):
        sm.azimuth_loop("mimo", P, gains["mimo"][1], command_deg=np.nan)
    with pytest.raises(TypeError, match="params must be a BalloonParams"):
        sm.azimuth_loop("mimo", [1, 2], gains["mimo"][1])


def test_divergence_names_the_time(gains):
    lp = sm.azimuth_loop("mimo", P, -20 * gains["mimo"][1])      # positive feedback
    with pytest.raises(sm.SimulationError, match=r"the state of plant 0 (diverged|became non-finite) .*at t = \d"):
        sm.simulate(lp, 3000.0, 0.1, divergence_limit=1e3)


def test_substeps_agree(gains):
    lp = sm.azimuth_loop("mimo", P, gains["mimo"][1])
    a = sm.simulate(lp, 100.0, 0.1, substeps=1)
    b = sm.simulate(lp, 100.0, 0.1, substeps=5)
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
    ref = sm.design_model_step(loop, base, K, 10.0, t)
    errs = []
    for scale in (1.0, 100.0, 1e6):
        q = base.replace(k_BD=P.k_BD * scale, k_GBH=P.k_GBH * scale, I_B=P.I_B * scale)
        res = sm.simulate(sm.azimuth_loop(loop, q, K, flywheel_rpm=60.0 if loop == "mimo" else 0.0,
                                          relative_emf=False), 300.0, 0.1, mode="continuous")
        errs.append(np.max(np.abs(res.state("q_G")[0] - ref)))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-7


def test_assumed_defaults_follow_their_derivation():
    from balloonlqr.params import assumed_parameter_derivation
    for row in assumed_parameter_derivation():
        assert getattr(P, row["name"]) == pytest.approx(row["value"], rel=1e-12)


def test_a_run_that_never_settles_saves_null(tmp_path):
    """Settling time of a run too short to settle: None, written as JSON null, shown as "did not settle"."""
    import json

    from balloonlqr import report, results

    d = synthesis.design(models.design_model("mimo", BalloonParams(), motor=False), [1, 0, 50, 1000, 0], [1, 10], 0.1)
    res = sm.simulate(sm.azimuth_loop("mimo", BalloonParams(), d.K_discrete_zoh), 5.0, 0.1)
    m = sm.step_metrics(res, 10.0)[0]
    assert m["settling_time_s"] is None
    path = results.save("never", {"metrics": m}, tmp_path)
    assert json.loads(path.read_text())["metrics"]["settling_time_s"] is None
    assert '"settling_time_s": null' in path.read_text()
    assert report.settling(m["settling_time_s"]) == "did not settle"
    assert report.settling(12.34) == "12.3" and report.settling(12.34, unit=" s") == "12.3 s"
    with pytest.raises(ValueError, match="results must not contain NaN"):
        results.dumps({"settling_time_s": float("nan")})
    with pytest.raises(ValueError, match="command_deg must be nonzero"):
        sm.step_metrics(res, 0.0)
