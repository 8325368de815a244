"""Model checks of Sec. II: derivation, linearisation, rigid limit, conservation laws."""

import numpy as np
import pytest

from balloonlqr.model import consistency, dynamics, design_models as models, paper_variables
from balloonlqr.chapters import dynamics as chapter
from balloonlqr.chapters.base import ParameterError
from balloonlqr.model.params import BalloonParams, assumed_parameter_derivation

P = BalloonParams()
RNG = np.random.default_rng(7)


def random_state(scale=0.3):
    x = RNG.normal(size=12) * scale
    x[10:] *= 3
    return x


def test_relative_form_equals_eqs_6_to_10():
    """Eqs. (12), (13), (15), (17), (19) as derived agree with Eqs. (6)-(10) in any state."""
    for _ in range(20):
        x = random_state()
        T_D, T_W = RNG.normal(size=2)
        qdd = dynamics.absolute_accelerations(P, x[:5], x[5:10], T_D, T_W)
        q, qd = x[:5], x[5:10]
        rel = paper_variables.relative_accelerations(P, q[1] - q[0], qd[2] - qd[1], q[4] - q[2], qd[2], qd[3], T_D, T_W)
        expected = (qdd[1] - qdd[0], qdd[2] - qdd[1], qdd[4] - qdd[2], qdd[2], qdd[3])
        np.testing.assert_allclose(rel, expected, rtol=1e-12, atol=1e-15)


def _coefficient(f, which, h=1e-3):
    """d f / d (argument `which`) of a relative acceleration, by central difference (f is linear there)."""
    args = dict(sigma=0.0, deltad=0.0, beta=0.0, psid=0.0, thetad=0.0, T_D=0.0, T_W=0.0)
    up, dn = dict(args), dict(args)
    up[which], dn[which] = h, -h
    return (np.array(f(**up)) - np.array(f(**dn))) / (2 * h)


def test_errata_eq13_no_kD_on_TD():
    """Printed Eq. (13): '-k_D (1/I_G + 1/I_D) T_D'.  Derived: -(1/I_G + 1/I_D) T_D (times g)."""
    c = _coefficient(lambda **a: paper_variables.relative_accelerations(P, **a), "T_D")[1]
    derived = -P.g * (1 / P.I_G_body + 1 / P.I_D)
    assert c == pytest.approx(derived, rel=1e-9)
    printed_with_kD = derived * P.K_D  # reading k_D as the decoupler motor constant
    assert abs(c - printed_with_kD) > 0.5 * abs(c)


def test_errata_eq24_mu_D_on_deltadot():
    """Printed Eq. (24): '-(1/I_D + 1/I_G) δ̇'.  The Jacobian of Eq. (13) has -μ_D (1/I_D + 1/I_G) δ̇."""
    A_rel, _ = paper_variables.paper_linear_model(P)
    T = paper_variables.paper_coordinates()
    A_abs, _ = dynamics.azimuth_linear(P)
    jac = T @ A_abs @ np.linalg.inv(T)
    derived = -P.g * P.mu_D * (1 / P.I_D + 1 / P.I_G_body)
    assert jac[3, 3] == pytest.approx(derived, rel=1e-9)
    assert A_rel[3, 3] == pytest.approx(derived, rel=1e-9)
    printed = -P.g * (1 / P.I_D + 1 / P.I_G_body)
    assert abs(jac[3, 3] - printed) > 0.9 * abs(printed)


def test_errata_eq28_is_psi_double_dot():
    """Printed Eq. (28) reads 'ψ̇ = ...'; the right-hand side is the gondola's acceleration ψ̈."""
    x = random_state()
    xd = dynamics.azimuth_rhs(P, x, [0.3, -0.2])
    T_W, T_D = P.K_W * x[10], P.K_D * x[11]
    rel = paper_variables.relative_accelerations(P, x[1] - x[0], x[7] - x[6], x[4] - x[2], x[7], x[8], T_D, T_W)
    assert rel[3] == pytest.approx(xd[7], rel=1e-12)   # ψ̈ = q̈_G
    # and not ψ̇: the rate is the integral of ψ̈ (Eq. (27)) and cannot respond at once to a motor torque,
    # but this right-hand side does, by -g/I_G per unit T_D, as the gondola's acceleration of Eq. (8)
    c = _coefficient(lambda **a: paper_variables.relative_accelerations(P, **a), "T_D")[3]
    assert c == pytest.approx(-P.g / P.I_G_body, rel=1e-9)


def test_eq26_deinterleaved_matches_derivation():
    """Eq. (26) (β̈), whose lines the print interleaves with Eq. (28), agrees term by term once read apart."""
    A_rel, _ = paper_variables.paper_linear_model(P)
    T = paper_variables.paper_coordinates()
    A_abs, _ = dynamics.azimuth_linear(P)
    np.testing.assert_allclose(A_rel[5], (T @ A_abs @ np.linalg.inv(T))[5], rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize("relative_emf", [True, False])
def test_jacobian_equals_linear_model(relative_emf):
    """The Jacobian of the nonlinear model at rest equals the linear Eqs. (22)-(31)."""
    A, B = dynamics.azimuth_linear(P, relative_emf=relative_emf)
    x0 = np.zeros(12)
    x0[8] = 6.0   # a spinning flywheel is still a point where the model is linear
    u0 = np.array([1.0, 0.5])
    h = 1e-6
    J = np.empty((12, 12))
    for j in range(12):
        e = np.zeros(12)
        e[j] = h
        J[:, j] = (dynamics.azimuth_rhs(P, x0 + e, u0, relative_emf=relative_emf)
                   - dynamics.azimuth_rhs(P, x0 - e, u0, relative_emf=relative_emf)) / (2 * h)
    np.testing.assert_allclose(J, A, rtol=1e-7, atol=1e-9 * np.abs(A).max())
    Ju = np.column_stack([(dynamics.azimuth_rhs(P, x0, u0 + h * e) - dynamics.azimuth_rhs(P, x0, u0 - h * e)) / (2 * h)
                          for e in np.eye(2)])
    np.testing.assert_allclose(Ju, B, rtol=1e-7)
    # and in the paper's variables it is Eqs. (22)-(29) as written out
    A_rel, B_rel = paper_variables.paper_linear_model(P, relative_emf=relative_emf)
    T = paper_variables.paper_coordinates()
    np.testing.assert_allclose(T @ A @ np.linalg.inv(T), A_rel, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(T @ B, B_rel)


def test_rigid_limit_is_the_design_model_eq40():
    """k_BD, k_GBH -> ∞ and I_B -> ∞: voltage-to-rate responses equal those of Eq. (40)."""
    p = P.replace(k_BD=1e10, k_GBH=1e10, I_B=1e16)
    A, B = dynamics.azimuth_linear(p, relative_emf=False)
    C = np.zeros((2, 12))
    C[0, 8], C[1, 7] = 1, 1                          # θ̇, ψ̇
    m40 = models.mimo_azimuth_design(p, motor=True)   # u̇ -> θ̈, ψ̈ is u -> θ̇, ψ̇
    C40 = np.zeros((2, 7))
    C40[0, 1], C40[1, 4] = 1, 1
    for w in (1e-3, 1e-2, 1e-1, 1.0):
        G = C @ np.linalg.solve(1j * w * np.eye(12) - A, B)
        G40 = C40 @ np.linalg.solve(1j * w * np.eye(7) - m40.A, m40.B)
        np.testing.assert_allclose(G, G40, rtol=1e-8, atol=1e-10 * np.abs(G40).max())


def test_conservation_without_torque_or_friction():
    p = P.replace(mu_D=0.0, mu_W=0.0, mu_E=0.0)
    y0 = np.array([0.0, 0.2, -0.1, 0.3, 0.25, 0.001, -0.05, 0.02, 6.28, -0.03])
    _, x = dynamics.free_motion(p, y0, 1000.0, 2001, rtol=1e-13)
    H = dynamics.angular_momentum(p, x)
    E = dynamics.kinetic_and_spring_energy(p, x)
    assert np.max(np.abs(H - H[0])) / abs(H[0]) < 1e-9
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-9


def test_friction_dissipates_energy_and_keeps_momentum():
    y0 = np.array([0.0, 0.2, -0.1, 0.3, 0.25, 0.001, -0.05, 0.02, 6.28, -0.03])
    _, x = dynamics.free_motion(P, y0, 300.0, 2001, rtol=1e-13)
    E = dynamics.kinetic_and_spring_energy(P, x)
    assert np.all(np.diff(E) <= 1e-12 * E[0])
    assert E[-1] < E[0] * (1 - 1e-3)
    H = dynamics.angular_momentum(P, x)
    assert np.max(np.abs(H - H[0])) / abs(H[0]) < 1e-9   # friction is internal


def test_one_state_and_a_batch_give_the_same_derivatives():
    """azimuth_rhs and absolute_accelerations evaluate one state with floats and a batch with numpy:
    the same equations, to round-off (on x86-64 both paths use the C library's sin)."""
    rng = np.random.default_rng(5)
    x, u = rng.normal(size=(50, 12)) * 2.0, rng.normal(size=(50, 2)) * 10.0
    for relative_emf in (True, False):
        batch = dynamics.azimuth_rhs(P, x, u, relative_emf=relative_emf)
        one = np.array([dynamics.azimuth_rhs(P, xi, ui, relative_emf=relative_emf) for xi, ui in zip(x, u)])
        np.testing.assert_allclose(one, batch, rtol=1e-14, atol=1e-14 * np.abs(batch).max())
    acc = dynamics.absolute_accelerations(P, x[:, :5], x[:, 5:10], u[:, 1], u[:, 0])
    one = np.array([dynamics.absolute_accelerations(P, xi[:5], xi[5:10], ui[1], ui[0]) for xi, ui in zip(x, u)])
    np.testing.assert_allclose(one, acc, rtol=1e-14, atol=1e-14 * np.abs(acc).max())


def test_equilibrium_holds(nominal):
    x0, u0 = dynamics.azimuth_equilibrium(nominal, 60.0)
    xd = dynamics.azimuth_rhs(nominal, x0, u0)
    assert xd[3] == pytest.approx(2 * np.pi)        # only the flywheel angle moves
    np.testing.assert_allclose(np.delete(xd, 3), 0.0, atol=1e-12)
    assert x0[8] == pytest.approx(2 * np.pi)
    assert u0[0] == pytest.approx(nominal.R_W * nominal.mu_W * 2 * np.pi / nominal.K_W + nominal.Kb_W * 2 * np.pi)


def test_assumed_parameters_validated():
    with pytest.raises(ValueError, match=r"BalloonParams\.k_BD .*must be finite and > 0, got 0.0"):
        BalloonParams(k_BD=0.0)
    with pytest.raises(ValueError, match=r"BalloonParams\.I_BH .*must be less than I_G = 20090.28, got 30000.0"):
        BalloonParams(I_BH=30000.0)


def test_torsional_modes(nominal):
    modes = dynamics.torsional_modes(nominal)
    assert len(modes) == 2
    # gondola-hopper: ω² = g k_GBH (1/I_BH + 1/I_Gbody); decoupler-balloon ≈ g k_BD (1/I_D + 1/I_B)
    w_gbh = np.sqrt(nominal.g * nominal.k_GBH * (1 / nominal.I_BH + 1 / nominal.I_G_body))
    w_bd = np.sqrt(nominal.g * nominal.k_BD * (1 / nominal.I_D + 1 / nominal.I_B))
    assert modes[0]["wn"] == pytest.approx(w_gbh, rel=1e-6)
    assert modes[1]["wn"] == pytest.approx(w_bd, rel=1e-3)


def test_consistency_checks_of_the_model():
    """The chapter's checks (model.consistency) meet the bounds the chapter prints."""
    for rel in (True, False):
        assert consistency.jacobian_error(P, relative_emf=rel) < 1e-8
        assert consistency.coordinate_error(P, relative_emf=rel) < 1e-14
    errs = {s: max(consistency.rigid_limit_errors(P, s, (1e-3, 0.1, 1.0))) for s in (1.0, 1e2)}
    assert errs[1e2] * 1e2 == pytest.approx(errs[1.0], rel=0.2)     # the error falls as 1/scale
    assert consistency.energy_monotone([3.0, 2.0, 2.0]) and not consistency.energy_monotone([1.0, 1.5])


@pytest.mark.parametrize("values, message", [
    ({"conservation_duration_s": -1000}, "conservation_duration_s = -1000: must be > 0 (the length of the frictionless "
                                      "run, s)"),
    ({"friction_duration_s": 0.0}, "friction_duration_s = 0.0: must be > 0 (the length of the run with friction, s)"),
    ({"I_B": 1e6, "plant": {"I_B": 5e7}}, "plant['I_B'] = 50000000.0 conflicts with the notebook parameter "
                                          "I_B = 1000000.0"),
    ({"k_BD": -1.0}, "k_BD = -1.0: BalloonParams.k_BD"),
])
def test_dynamics_parameters_refused(values, message):
    with pytest.raises(ParameterError) as info:
        chapter.Params.from_values(values)
    assert message in str(info.value)


def test_dynamics_defaults_are_table1_and_the_estimates():
    P = chapter.Params()
    derived = {r["name"]: r["value"] for r in assumed_parameter_derivation()}
    for name in chapter.ASSUMED_FIELDS:
        assert getattr(P, name) == getattr(BalloonParams(), name) == pytest.approx(derived[name])
