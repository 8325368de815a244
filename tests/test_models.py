import control as ct
import numpy as np
import pytest

from balloonlqr.model import design_models as models, paper
from balloonlqr.model.params import BalloonParams


@pytest.mark.parametrize("loop, n_motor, n_free, inputs", [
    ("mimo", 7, 5, ["du_W", "du_D"]),
    ("siso", 4, 3, ["du_D"]),
    ("elevation", 4, 3, ["du_E"]),
])
def test_shapes_and_names(nominal, loop, n_motor, n_free, inputs):
    full = models.design_model(loop, nominal, motor=True)
    free = models.design_model(loop, nominal, motor=False)
    assert isinstance(full, ct.StateSpace) and isinstance(free, ct.StateSpace)
    assert full.nstates == n_motor and free.nstates == n_free
    assert full.input_labels == inputs
    # Without the motor, the current-rate states become the controls.
    assert free.input_labels == full.state_labels[n_free:]
    assert free.state_labels == full.state_labels[:n_free]
    np.testing.assert_array_equal(free.A, full.A[:n_free, :n_free])
    np.testing.assert_array_equal(free.B, full.A[:n_free, n_free:])
    np.testing.assert_array_equal(full.C, np.eye(n_motor))


def test_eq40_entries(nominal):
    p = nominal
    A = models.mimo_azimuth_design(p).A
    B = models.mimo_azimuth_design(p).B
    g = p.g
    assert A[0, 1] == -1 and A[2, 3] == 1 and A[3, 4] == -1
    assert A[1, 1] == pytest.approx(-g * p.mu_W / p.I_W) and A[1, 4] == pytest.approx(g * p.mu_W / p.I_W)
    assert A[1, 5] == pytest.approx(g * p.K_W / p.I_W)
    assert A[4, 1] == pytest.approx(g * p.mu_W / p.I_G)
    assert A[4, 4] == pytest.approx(-g * (p.mu_W + p.mu_D) / p.I_G)
    assert A[4, 5] == pytest.approx(-g * p.K_W / p.I_G) and A[4, 6] == pytest.approx(-g * p.K_D / p.I_G)
    assert A[5, 1] == pytest.approx(-p.Kb_W / p.L_W) and A[5, 5] == pytest.approx(-p.R_W / p.L_W)
    assert A[6, 4] == pytest.approx(p.Kb_D / p.L_D) and A[6, 6] == pytest.approx(-p.R_D / p.L_D)
    assert B[5, 0] == pytest.approx(1 / p.L_W) and B[6, 1] == pytest.approx(1 / p.L_D)
    assert np.count_nonzero(B) == 2


def test_eq38_eq39_entries(nominal):
    p = nominal
    E = models.elevation_design(p).A
    assert E[2, 2] == pytest.approx(-p.g * p.mu_E / p.I_E) and E[2, 3] == pytest.approx(p.g * p.K_E / p.I_E)
    assert E[3, 2] == pytest.approx(-p.Kb_E / p.L_E)
    S = models.decoupler_only_design(p).A
    assert S[2, 3] == pytest.approx(-p.g * p.K_D / p.I_G) and S[3, 2] == pytest.approx(p.Kb_D / p.L_D)


def test_table2_open_loop_eigenvalues(nominal):
    """Table 2's open-loop eigenvalues are those of the motor-free models."""
    for loop in ("mimo", "siso"):
        lam = np.sort(np.linalg.eigvals(models.design_model(loop, nominal, motor=False).A).real)
        printed = np.sort(paper.table2_eigenvalues(loop, "open").real)
        np.testing.assert_allclose(lam, printed, atol=5e-5)
    # closed form of the decoupler-only mode: -g mu_D / I_G
    lam = np.linalg.eigvals(models.decoupler_only_design(nominal, motor=False).A)
    assert lam.real.min() == pytest.approx(-nominal.g * nominal.mu_D / nominal.I_G, rel=1e-12)
    # and g = 32.2 gives the printed -0.00008014 to its last digit
    p32 = BalloonParams(g=32.2)
    assert round(-p32.g * p32.mu_D / p32.I_G, 8) == -0.00008014


@pytest.mark.parametrize("loop", models.LOOPS)
@pytest.mark.parametrize("motor", [True, False])
def test_all_design_models_controllable(nominal, loop, motor):
    r = models.pbh_test(models.design_model(loop, nominal, motor=motor))
    assert r.controllable
    assert r.min_sigma > 1e-4  # far above the rank tolerance
    assert r.sigma_min.shape == r.eigenvalues.shape


def test_ctrb_rank_is_unreliable_here(nominal):
    """The reason for the PBH test: rank(ctrb) calls the 7-state MIMO model uncontrollable."""
    sys7 = models.mimo_azimuth_design(nominal)
    assert models.ctrb_rank(sys7) < 7
    assert models.pbh_test(sys7).controllable


def test_pbh_detects_uncontrollable_mode():
    A = np.diag([-1.0, -2.0, 0.0])
    B = np.array([[1.0], [1.0], [0.0]])
    r = models.pbh_test(A, B)
    assert not r.controllable
    assert r.worst_eigenvalue == pytest.approx(0.0)
    assert r.min_sigma < 1e-12
    # double integrator: [0·I - A, B] = [[0, -1, 0], [0, 0, 1]] has singular values 1, 1
    r = models.pbh_test(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]))
    assert r.controllable and r.min_sigma == pytest.approx(1.0, rel=1e-12)


def test_bad_arguments():
    with pytest.raises(ValueError, match=r"loop must be one of \('mimo', 'siso', 'elevation'\), got 'pitch'"):
        models.design_model("pitch")
    with pytest.raises(TypeError, match="params must be a BalloonParams"):
        models.mimo_azimuth_design({"g": 32.2})
    with pytest.raises(TypeError, match="motor must be True or False"):
        models.elevation_design(motor="no")
    with pytest.raises(ValueError, match=r"A must be square, got shape \(2, 3\)"):
        models.pbh_test(np.zeros((2, 3)), np.zeros((2, 1)))
    with pytest.raises(ValueError, match=r"B must have 2 rows to match A, got shape \(3, 1\)"):
        models.pbh_test(np.zeros((2, 2)), np.zeros((3, 1)))
