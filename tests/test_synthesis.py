import control as ct
import numpy as np
import pytest
import scipy.integrate as si
import scipy.linalg as sla

from balloonlqr.chapters import lqr_synthesis
from balloonlqr.chapters.base import ParameterError
from balloonlqr.studies import claims
from balloonlqr.model import design_models as models, paper
from balloonlqr.design import synthesis
from balloonlqr.model.params import BalloonParams


# --- Table 2 -------------------------------------------------------------------------

@pytest.mark.parametrize("loop", ["mimo", "siso"])
def test_table2_continuous_gains_within_half_percent(table2_designs, loop):
    K = table2_designs[loop].K_continuous
    np.testing.assert_allclose(K, paper.table2_K(loop, "continuous"), rtol=0.005, atol=0)


@pytest.mark.parametrize("loop", ["mimo", "siso"])
def test_table2_discrete_gains_within_rounding(table2_designs, loop):
    K = table2_designs[loop].K_discrete_zoh
    printed = paper.table2_K(loop, "discrete")
    tol = 0.005 + 0.002 * np.abs(printed)
    assert np.all(np.abs(K - printed) <= tol), np.abs(K - printed) / tol


@pytest.mark.parametrize("loop", ["mimo", "siso"])
def test_table2_closed_loop_eigenvalues(table2_designs, loop):
    rows = claims.compare_eigenvalues(loop, "closed", table2_designs[loop].closed_loop_eigenvalues)
    assert max(r["abs_error"] for r in rows) <= 2e-4


def test_siso_row_and_integral_gain_closed_form(table2_designs):
    K = table2_designs["siso"].K_continuous
    assert K.shape == (1, 3)
    # return-difference identity at s -> 0: |K1| = sqrt(Q11 / R)
    assert abs(K[0, 0]) == pytest.approx(np.sqrt(2.0), rel=1e-9)
    np.testing.assert_allclose(K, [[1.4142, 32.2130, -359.6423]], rtol=0.005)


def test_elevation_integral_gain_closed_form(nominal):
    d = synthesis.design(models.elevation_design(nominal, motor=False), [1, 10, 0], [10], 0.1)
    assert abs(d.K_continuous[0, 0]) == pytest.approx(np.sqrt(1 / 10), rel=1e-9)
    assert np.all(d.closed_loop_eigenvalues.real < 0)


def test_reconstructed_plant_matches_every_printed_digit():
    """With g = 32.2 and K_D = 0.3105 the gains agree to the printed precision."""
    p = BalloonParams().replace(**paper.RECONSTRUCTED_PLANT)
    for loop, t in paper.TABLE2.items():
        d = synthesis.design(models.design_model(loop, p, motor=False), t["Q_diag"], t["R_diag"], t["dt"])
        np.testing.assert_allclose(d.K_continuous, paper.table2_K(loop), rtol=5e-5)
        np.testing.assert_array_equal(np.round(d.K_discrete_zoh, 2), paper.table2_K(loop, "discrete"))


def test_printed_sign_is_opposite_to_eq43(table2_designs):
    for loop in ("mimo", "siso"):
        m = table2_designs[loop].model
        G = paper.table2_gain(loop)
        assert np.linalg.eigvals(m.A - m.B @ G).real.max() > 0.1      # v = -G x: unstable
        assert np.linalg.eigvals(m.A + m.B @ G).real.max() < -0.04    # v = +G x: stable
        np.testing.assert_array_equal(paper.table2_K(loop), -G)


# --- Riccati residuals and agreement with python-control -------------------------------

@pytest.mark.parametrize("loop", ["mimo", "siso", "elevation"])
def test_riccati_residuals(nominal, loop):
    Q = {"mimo": [1, 0, 50, 1000, 0], "siso": [2, 20, 0], "elevation": [1, 10, 0]}[loop]
    R = {"mimo": [1, 10], "siso": [1], "elevation": [10]}[loop]
    d = synthesis.design(models.design_model(loop, nominal, motor=False), Q, R, 0.1)
    assert d.care_residual < 1e-10
    assert d.dare_residual_zoh < 1e-10
    assert d.dare_residual_lqrd < 1e-10
    A, B = d.model.A, d.model.B
    np.testing.assert_allclose(d.K_continuous, np.linalg.solve(d.R, B.T @ d.S_continuous), rtol=1e-10)
    # same spectrum: compare characteristic polynomials (robust to the order of conjugates)
    np.testing.assert_allclose(np.poly(np.linalg.eigvals(A - B @ d.K_continuous)).real,
                               np.poly(d.closed_loop_eigenvalues).real, rtol=1e-9, atol=1e-14)


def test_dlqr_zoh_matches_python_control_c2d(nominal):
    m = models.mimo_azimuth_design(nominal, motor=False)
    sysd = ct.c2d(m, 0.1, method="zoh")
    Q, R = np.diag([1, 0, 50, 1000, 0.0]), np.diag([1, 10.0])
    K_ref, _, _ = ct.dlqr(sysd.A, sysd.B, Q, R, method="scipy")
    K, _, _ = synthesis.dlqr_zoh(m, Q, R, 0.1)
    np.testing.assert_allclose(K, K_ref, rtol=1e-9)


# --- lqrd -----------------------------------------------------------------------------

def _fast_plant():
    """A plant for which sampling matters: double integrator with a 1 rad/s lag, Δt = 0.5 s."""
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    B = np.array([[0.0], [0.0], [1.0]])
    Q = np.diag([4.0, 1.0, 0.5])
    R = np.array([[0.3]])
    N = np.array([[0.1], [0.0], [0.05]])
    return A, B, Q, R, N, 0.5


def test_vanloan_weights_against_quadrature():
    A, B, Q, R, N, dt = _fast_plant()
    Phi, Gam, Qd, Rd, Nd = synthesis.vanloan_weights(A, B, Q, R, N, dt)
    n, m = B.shape
    Abar = np.zeros((n + m, n + m))
    Abar[:n, :n], Abar[:n, n:] = A, B
    Qbar = np.block([[Q, N], [N.T, R]])
    W, err = si.quad_vec(lambda t: sla.expm(Abar.T * t) @ Qbar @ sla.expm(Abar * t), 0.0, dt,
                         epsabs=1e-13, epsrel=1e-12)
    np.testing.assert_allclose(Qd, W[:n, :n], rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(Rd, W[n:, n:], rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(Nd, W[:n, n:], rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(Phi, sla.expm(A * dt), rtol=1e-12)
    np.testing.assert_array_equal(Qd, Qd.T)


def _sampled_cost(A, B, Q, R, N, dt, K, x0, periods=400):
    """Continuous cost of the sampled-and-held loop u = -K x[k], by quadrature of each interval."""
    n = A.shape[0]
    Qbar = np.block([[Q, N], [N.T, R]])
    x, J = x0.copy(), 0.0
    for _ in range(periods):
        u = -K @ x
        def rhs(t, z):
            xs = z[:n]
            zz = np.concatenate([xs, u])
            return np.concatenate([A @ xs + B @ u, [zz @ Qbar @ zz]])
        sol = si.solve_ivp(rhs, (0.0, dt), np.concatenate([x, [0.0]]), method="DOP853",
                           rtol=1e-11, atol=1e-13)
        x, J = sol.y[:n, -1], J + sol.y[n, -1]
    return J


def test_lqrd_minimises_the_continuous_cost():
    """lqrd's S is the exact continuous cost of its own sampled loop, and its K is optimal."""
    A, B, Q, R, N, dt = _fast_plant()
    K, S, E = synthesis.lqrd(A, Q, R, dt, N, B=B)
    assert np.all(np.abs(E) < 1)
    x0 = np.array([1.0, -0.5, 0.3])
    J = _sampled_cost(A, B, Q, R, N, dt, K, x0)
    assert J == pytest.approx(x0 @ S @ x0, rel=1e-7)
    # The ZOH design with the same weights is a different gain here, and costs more.
    Kz, _, _ = synthesis.dlqr_zoh(A, Q, R, dt, B=B)
    assert np.max(np.abs(Kz - K)) > 1e-2
    assert _sampled_cost(A, B, Q, R, N, dt, Kz, x0) > J * (1 + 1e-6)
    # Small perturbations of K cost more too.
    for dK in (np.array([[0.02, 0, 0]]), np.array([[0, -0.02, 0]]), np.array([[0, 0, 0.02]])):
        assert _sampled_cost(A, B, Q, R, N, dt, K + dK, x0) > J


def test_lqrd_tends_to_lqr_as_dt_shrinks(nominal):
    m = models.elevation_design(nominal, motor=False)
    K, _, _ = synthesis.lqr(m, [1, 10, 0], [10])
    Kd, _, _ = synthesis.lqrd(m, [1, 10, 0], [10], 1e-3)
    np.testing.assert_allclose(Kd, K, rtol=2e-3)


# --- bad inputs -----------------------------------------------------------------------

@pytest.fixture
def sys3(nominal):
    return models.decoupler_only_design(nominal, motor=False)


@pytest.mark.parametrize("Q, R, message", [
    ([[1, 2, 0], [0, 1, 0], [0, 0, 1]], [1], r"Q must be symmetric, but max \|Q - Qᵀ\| = 2"),
    ([1, -1, 0], [1], r"Q must be positive semidefinite, but its smallest eigenvalue is -1"),
    ([1, 1], [1], r"Q must be 3x3 to match the system, got shape \(2, 2\)"),
    ([1, 1, 1], [0], r"R must be positive definite, but its smallest eigenvalue is 0"),
    ([1, 1, 1], [-2], r"R must be positive definite, but its smallest eigenvalue is -2"),
    ([1, 1, 1], [1, 1], r"R must be 1x1 to match the system, got shape \(2, 2\)"),
    ([1, 1, 1], [[1, 2]], r"R must be square, got shape \(1, 2\)"),
    ("[1, 3, 0]", [1], r"Q must be a real matrix, got '\[1, 3, 0\]'"),
    ([1, np.nan, 0], [1], r"Q must be finite"),
])
def test_bad_weights(sys3, Q, R, message):
    with pytest.raises(ValueError, match=message):
        synthesis.lqr(sys3, Q, R)
    with pytest.raises(ValueError, match=message):
        synthesis.design(sys3, Q, R, 0.1)


def test_uncontrollable_rejected():
    A = np.diag([-1.0, 0.0])
    B = np.array([[1.0], [0.0]])
    with pytest.raises(ValueError, match=r"\(A, B\) is not controllable: the PBH test gives min σ"):
        synthesis.lqr(A, np.eye(2), [1], B=B)


@pytest.mark.parametrize("dt", [0, -0.1, np.inf, np.nan, "0.1", True])
def test_bad_sample_interval(sys3, dt):
    with pytest.raises(ValueError, match="sample interval dt must be a finite number > 0"):
        synthesis.lqrd(sys3, [2, 20, 0], [1], dt)
    with pytest.raises(ValueError, match="sample interval dt must be a finite number > 0"):
        synthesis.dlqr_zoh(sys3, [2, 20, 0], [1], dt)


def test_shape_errors():
    with pytest.raises(ValueError, match=r"A must be square, got shape \(2, 3\)"):
        synthesis.lqr(np.zeros((2, 3)), np.eye(2), [1], B=np.ones((2, 1)))
    with pytest.raises(ValueError, match=r"B must have 2 rows to match A \(2x2\), got shape \(3, 1\)"):
        synthesis.lqr(np.zeros((2, 2)), np.eye(2), [1], B=np.ones((3, 1)))
    with pytest.raises(ValueError, match=r"N must be 2x1 to match A and B, got shape \(1, 2\)"):
        synthesis.lqr(np.array([[0, 1], [0, 0.0]]), np.eye(2), [1], np.ones((1, 2)), B=np.array([[0], [1.0]]))
    with pytest.raises(TypeError, match="model must be a control.StateSpace"):
        synthesis.design(np.eye(2), np.eye(2), [1], 0.1)


def test_dlqr_accepts_roundoff_asymmetry():
    """python-control's dlqr rejects 1e-14 asymmetry; ours symmetrises first."""
    A = np.array([[1.0, 0.1], [0.0, 1.0]])
    B = np.array([[0.005], [0.1]])
    Q = np.array([[1.0, 1e-14], [0.0, 1.0]])
    with pytest.raises(ct.ControlArgument, match="Q must be a symmetric matrix"):
        ct.dlqr(A, B, Q, np.eye(1), method="scipy")
    K, _, _ = synthesis.dlqr(A, B, Q, np.eye(1))
    assert np.all(np.isfinite(K))


def test_unweighted_integrator_and_ill_conditioned_R_are_named():
    m = models.design_model("mimo", BalloonParams(), motor=False)
    with pytest.raises(ValueError, match=r"Q leaves the mode of A at λ = 0 unweighted \(\(A, Q\) is not detectable\)"):
        synthesis.lqr(m, [0, 0, 0, 0, 0], [1, 10])
    with pytest.raises(ValueError, match="R is too ill-conditioned: its condition number 1e\\+300 exceeds 1e\\+12"):
        synthesis.lqr(m, [1, 0, 50, 1000, 0], [1, 1e300])


# --- the checks of a loop's weights and sample interval (the chapters' validators) ---------

@pytest.mark.parametrize("values, message", [
    ({"siso_R_diag": [0]}, "siso_R_diag = [0]: control weights must be > 0 (R must be positive definite)"),
    ({"mimo_R_diag": [0, 1]}, "mimo_R_diag = [0, 1]: control weights must be > 0"),
    ({"elevation_R_diag": [0]}, "elevation_R_diag = [0]: control weights must be > 0"),
    ({"mimo_R_diag": [1]}, "mimo_R_diag = [1]: must have 2 entries, one per control of the MIMO loop "
                           "[di_W, di_D], got 1"),
    ({"dt": 1.0e6}, "dt = 1000000.0: the MIMO design model sampled every 1e+06 s (zero-order hold) is not "
                    "controllable"),
    ({"dt": -1}, "dt = -1: must be > 0 (the sample interval of the discrete gains, s)"),
    ({"mimo_Q_diag": [0, 0, 0, 0, 0]}, "mimo_Q_diag = [0, 0, 0, 0, 0]: on [E_thetadot, thetaddot, E_psi, E_psidot, "
                                       "psiddot]: Q leaves the mode of A at λ = 0 unweighted ((A, Q) is not "
                                       "detectable)"),
    ({"mimo_R_diag": [1, 1e300]}, "mimo_R_diag = [1, 1e+300]: the ratio of the largest to the smallest control "
                                  "weight, 1e+300, exceeds 1e+12"),
    ({"siso_Q_diag": [2, -20, 0]}, "siso_Q_diag = [2, -20, 0]: state weights must be >= 0"),
    ({"plant": {"bogus": 1}}, "plant = {'bogus': 1}: unknown Table 1 field(s) 'bogus'"),
])
def test_lqr_synthesis_parameters_refused(values, message):
    with pytest.raises(ParameterError) as info:
        lqr_synthesis.Params.from_values(values)
    assert message in str(info.value)


def test_lqr_synthesis_defaults_are_table2():
    P = lqr_synthesis.Params.from_values({})
    for loop, t in paper.TABLE2.items():
        assert P.weights[loop] == (t["Q_diag"], t["R_diag"])
    assert P.dt == paper.TABLE2["mimo"]["dt"]
    assert P.record()["mimo_R_diag"] == [1, 10]


def test_check_weights_returns_the_model_and_names_its_parameters(nominal):
    model = synthesis.check_weights("elevation", [1, 10, 0], [10], nominal)
    assert model.state_labels == ["E_phi", "E_phidot", "phiddot"]
    with pytest.raises(ValueError, match=r"^example_R = \[1\]: must have 2 entries"):
        synthesis.check_weights("mimo", [1, 0, 50, 1000, 0], [1], nominal, r_name="example_R")
    with pytest.raises(ValueError, match=r"^siso_Q_diag = \[1, 2\]: must have 3 entries, one per state of the "
                                         r"decoupler-only loop"):
        synthesis.check_loop_weights(nominal, {"siso": ([1, 2], [1])})
