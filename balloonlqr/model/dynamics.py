"""Nonlinear dynamics of Sec. II.A and their linearisation, Sec. II.B.

Five rigid bodies turn about the azimuth axis: balloon B, decoupler body D,
gondola G, flywheel W and ballast hopper BH.  Cable suspensions join B to D
and G to BH (sine torsional springs, Eqs. (1)-(2)); bearings with viscous
friction join D to G and G to W (Eqs. (3)-(4)).  The decoupler motor acts
between D and G, the flywheel motor between G and W, and each is a DC motor
with the electrical dynamics of Eqs. (30)-(31).

The simulation state uses absolute coordinates, which make the momentum and
energy checks simple::

    x = [q_B, q_D, q_G, q_W, q_BH, q̇_B, q̇_D, q̇_G, q̇_W, q̇_BH, i_W, i_D]

with inputs ``u = [u_W, u_D]`` (motor voltages).  The paper's variables
``σ = q_D - q_B``, ``δ = q_G - q_D``, ``β = q_BH - q_G``, ``ψ = q_G``,
``θ = q_W`` are a linear change of coordinates; the equations in those variables are
:mod:`balloonlqr.model.paper_variables`'s.

Units are the paper's: an angular acceleration is ``g · torque / inertia``
with torques in lbf·ft and inertias in lbm·ft².

Table 1's gondola inertia ``I_G`` is taken to include the ballast hopper,
which the design models hold rigidly (β = 0); the gondola *body* of the
nonlinear model has ``I_G - I_BH`` (:attr:`BalloonParams.I_G_body`).  With
that reading the rigid limit of this model is exactly the design model.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from .params import BalloonParams, check_positive

__all__ = [
    "AZ_STATES",
    "AZ_INPUTS",
    "EL_STATES",
    "suspension_torques",
    "absolute_accelerations",
    "azimuth_rhs",
    "elevation_rhs",
    "azimuth_linear",
    "elevation_linear",
    "spring_residual_map",
    "twist_matrix",
    "angular_momentum",
    "kinetic_and_spring_energy",
    "azimuth_equilibrium",
    "torsional_modes",
    "back_emf_damping",
    "free_motion",
    "check_t_final",
]

#: The absolute azimuth state, in order: angles (rad), rates (rad/s), motor currents (A).
AZ_STATES = ("q_B", "q_D", "q_G", "q_W", "q_BH", "qd_B", "qd_D", "qd_G", "qd_W", "qd_BH", "i_W", "i_D")
AZ_INPUTS = ("u_W", "u_D")
EL_STATES = ("phi", "phid", "i_E")

# indices into the absolute azimuth state (AZ_STATES), its inputs (AZ_INPUTS) and the elevation state (EL_STATES)
QB, QD, QG, QW, QBH, VB, VD, VG, VW, VBH, IW, ID = range(len(AZ_STATES))
UW, UD = range(len(AZ_INPUTS))
PHI, PHID, IE = range(len(EL_STATES))


def suspension_torques(p: BalloonParams, q):
    """Cable-suspension torques, Eqs. (1)-(2): ``T_BD = k_BD sin(q_D - q_B)``, ``T_GBH = k_GBH sin(q_BH - q_G)``.

    Parameters
    ----------
    q : array_like, (..., 5) or (..., 12)
        Angles ``[q_B, q_D, q_G, q_W, q_BH]``, rad, or a whole state (:data:`AZ_STATES`).

    Returns
    -------
    T_BD, T_GBH : ndarray (...)
        lbf·ft.

    Examples
    --------
    A quarter turn of the upper suspension gives its full stiffness as torque:

    >>> p = BalloonParams()
    >>> T_BD, T_GBH = suspension_torques(p, [0, np.pi / 2, 0, 0, 0])
    >>> float(T_BD), float(T_GBH)
    (123.75, 0.0)
    """
    q = np.asarray(q, dtype=float)
    return _suspension(p, [q[..., i] for i in range(5)], np.sin)


def _suspension(p: BalloonParams, q, sin):
    """Eqs. (1)-(2) on the components ``q[i]`` (floats or arrays), with ``sin``."""
    return p.k_BD * sin(q[QD] - q[QB]), p.k_GBH * sin(q[QBH] - q[QG])


def absolute_accelerations(p: BalloonParams, q, qd, T_D, T_W):
    """Angular accelerations of B, D, G, W, BH from Eqs. (5)-(10).

    Parameters
    ----------
    q, qd : array_like, (..., 5)
        Angles and rates ``[q_B, q_D, q_G, q_W, q_BH]``, rad and rad/s (both
        indexed like the first five entries of :data:`AZ_STATES`).
    T_D, T_W : array_like
        Decoupler and flywheel motor torques, lbf·ft.

    Returns
    -------
    ndarray (..., 5), rad/s²

    Examples
    --------
    At rest, a flywheel torque of 1 lbf·ft accelerates the wheel by ``g/I_W`` (Eq. (9)) and
    the gondola body back by ``g/I_G'`` (Eq. (8)):

    >>> p = BalloonParams()
    >>> a = absolute_accelerations(p, np.zeros(5), np.zeros(5), 0.0, 1.0)
    >>> bool(np.isclose(a[3], p.g / p.I_W) and np.isclose(a[2], -p.g / p.I_G_body))
    True
    """
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    if q.ndim == 1 and qd.ndim == 1 and np.ndim(T_D) == 0 and np.ndim(T_W) == 0:
        # one state (what the integrators ask for): Python floats, several times faster than
        # numpy's 0-d arithmetic; the same operations in the same order (math.sin is the C
        # library's sin, as np.sin is for float64 on x86-64)
        return np.array(_accelerations(p, q.tolist(), qd.tolist(), float(T_D), float(T_W), math.sin))
    a = _accelerations(p, [q[..., i] for i in range(5)], [qd[..., i] for i in range(5)], T_D, T_W, np.sin)
    out = np.empty(np.broadcast(*a).shape + (5,))
    for i in range(5):
        out[..., i] = a[i]
    return out


def _accelerations(p: BalloonParams, q, qd, T_D, T_W, sin):
    """Eqs. (1)-(10) on the components ``q[i]``, ``qd[i]`` (floats or arrays), with ``sin``."""
    T_BD, T_GBH = _suspension(p, q, sin)                          # Eqs. (1)-(2)
    T_DG = p.mu_D * (qd[QG] - qd[QD])                             # Eq. (3)
    T_GW = p.mu_W * (qd[QW] - qd[QG])                             # Eq. (4)
    g = p.g
    return (g * T_BD / p.I_B,                                     # Eq. (6)
            g * (T_D - T_BD + T_DG) / p.I_D,                      # Eq. (7)
            g * (-T_D - T_W + T_GBH - T_DG + T_GW) / p.I_G_body,  # Eq. (8)
            g * (T_W - T_GW) / p.I_W,                             # Eq. (9)
            -g * T_GBH / p.I_BH)                                  # Eq. (10)


def azimuth_rhs(p: BalloonParams, x, u, *, relative_emf: bool = True):
    """State derivative of the nonlinear azimuth model: Eqs. (1)-(10), (30), (31).

    Parameters
    ----------
    p : BalloonParams
    x : array_like (..., 12)
        State, see :data:`AZ_STATES`.
    u : array_like (..., 2)
        Motor voltages ``[u_W, u_D]``, V.
    relative_emf : bool
        Back-emf from the flywheel's speed relative to the gondola (physical,
        default) or from its absolute speed (the paper's design assumption).

    Returns
    -------
    ndarray (..., 12)

    Examples
    --------
    At the equilibrium of :func:`azimuth_equilibrium` only the flywheel's angle moves:

    >>> p = BalloonParams()
    >>> x0, u0 = azimuth_equilibrium(p, 60.0)
    >>> xd = azimuth_rhs(p, x0, u0)
    >>> bool(np.isclose(xd[3], 2 * np.pi)), bool(np.allclose(np.delete(xd, 3), 0, atol=1e-12))
    (True, True)
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    if x.ndim == 1 and u.ndim == 1:                               # one state: floats, as above
        xs, (u_W, u_D) = x.tolist(), u.tolist()
        return np.array(_azimuth_derivative(p, xs, u_W, u_D, relative_emf, math.sin))
    d = _azimuth_derivative(p, [x[..., i] for i in range(12)], u[..., UW], u[..., UD], relative_emf, np.sin)
    xd = np.empty(np.broadcast(*d).shape + (12,))
    for i in range(12):
        xd[..., i] = d[i]
    return xd


def _azimuth_derivative(p: BalloonParams, x, u_W, u_D, relative_emf: bool, sin):
    """Eqs. (1)-(10), (30), (31) on the components ``x[i]`` (floats or arrays): the 12 derivatives."""
    T_W = p.K_W * x[IW]                                           # Eq. (30)
    T_D = p.K_D * x[ID]
    qdd = _accelerations(p, x[:5], x[5:10], T_D, T_W, sin)
    # motor speeds in Eq. (31): ω_D = q̇_D - q̇_G (= -ψ̇ with the balloon still) and ω_W = q̇_W - q̇_G
    # (relative) or q̇_W (the paper's design assumption, Sec. II.B)
    w_D = x[VD] - x[VG]
    w_W = x[VW] - x[VG] if relative_emf else x[VW]
    di_W = (-p.Kb_W * w_W - p.R_W * x[IW] + u_W) / p.L_W          # Eq. (31)
    di_D = (-p.Kb_D * w_D - p.R_D * x[ID] + u_D) / p.L_D
    return (*x[5:10], *qdd, di_W, di_D)


def elevation_rhs(p: BalloonParams, x, u):
    """Elevation axis, Eqs. (20), (21), (30), (31): ``x = [φ, φ̇, i_E]``, ``u = u_E``.

    Examples
    --------
    One ampere accelerates the payload by ``g K_E / I_E`` (Eqs. (21), (30)):

    >>> p = BalloonParams()
    >>> xd = elevation_rhs(p, [0.0, 0.0, 1.0], [0.0])
    >>> bool(np.isclose(xd[1], p.g * p.K_E / p.I_E))
    True
    """
    x = np.asarray(x, dtype=float)
    phid, i = x[..., 1], x[..., 2]
    phidd = p.g * (-p.mu_E * phid + p.K_E * i) / p.I_E
    di = (-p.Kb_E * phid - p.R_E * i + np.asarray(u, dtype=float)[..., 0]) / p.L_E
    return np.stack([phid, phidd, di], axis=-1)


def azimuth_linear(p: BalloonParams, *, relative_emf: bool = True):
    """Linearisation of :func:`azimuth_rhs` at rest, Eqs. (22)-(31), in absolute coordinates.

    ``sin`` is replaced by its argument; everything else is already linear.

    Returns
    -------
    A : ndarray (12, 12)
    B : ndarray (12, 2)

    Examples
    --------
    >>> p = BalloonParams()
    >>> A, B = azimuth_linear(p)
    >>> A.shape, bool(B[IW, 0] == 1 / p.L_W), bool(A[ID, ID] == -p.R_D / p.L_D)
    ((12, 12), True, True)
    """
    g, IG = p.g, p.I_G_body
    A = np.zeros((12, 12))
    A[0:5, 5:10] = np.eye(5)
    kb, kh, mD, mW = p.k_BD, p.k_GBH, p.mu_D, p.mu_W
    # balloon, Eq. (6)
    A[VB, [QB, QD]] = g * kb / p.I_B * np.array([-1, 1])
    # decoupler body, Eq. (7)
    A[VD, [QB, QD]] = g * kb / p.I_D * np.array([1, -1])
    A[VD, [VD, VG]] = g * mD / p.I_D * np.array([-1, 1])
    A[VD, ID] = g * p.K_D / p.I_D
    # gondola body, Eq. (8)
    A[VG, [QG, QBH]] = g * kh / IG * np.array([-1, 1])
    A[VG, [VD, VG, VW]] = g / IG * np.array([mD, -mD - mW, mW])
    A[VG, [IW, ID]] = -g / IG * np.array([p.K_W, p.K_D])
    # flywheel, Eq. (9)
    A[VW, [VG, VW]] = g * mW / p.I_W * np.array([1, -1])
    A[VW, IW] = g * p.K_W / p.I_W
    # ballast hopper, Eq. (10)
    A[VBH, [QG, QBH]] = g * kh / p.I_BH * np.array([1, -1])
    # motors, Eq. (31)
    A[IW, VW] = -p.Kb_W / p.L_W
    if relative_emf:
        A[IW, VG] = p.Kb_W / p.L_W
    A[IW, IW] = -p.R_W / p.L_W
    A[ID, [VD, VG]] = -p.Kb_D / p.L_D * np.array([1, -1])
    A[ID, ID] = -p.R_D / p.L_D
    B = np.zeros((12, 2))
    B[IW, 0] = 1 / p.L_W
    B[ID, 1] = 1 / p.L_D
    return A, B


def elevation_linear(p: BalloonParams):
    """Eqs. (20), (21), (30), (31) as ``ẋ = Ax + Bu`` with ``x = [φ, φ̇, i_E]``.

    Examples
    --------
    The elevation angle is a free integrator, one eigenvalue at 0:

    >>> A, B = elevation_linear(BalloonParams())
    >>> int(np.sum(np.abs(np.linalg.eigvals(A)) < 1e-12)), B.ravel().tolist()[:2]
    (1, [0.0, 0.0])
    """
    A = np.array([
        [0, 1, 0],
        [0, -p.g * p.mu_E / p.I_E, p.g * p.K_E / p.I_E],
        [0, -p.Kb_E / p.L_E, -p.R_E / p.L_E],
    ])
    B = np.array([[0.0], [0.0], [1 / p.L_E]])
    return A, B


def spring_residual_map(p: BalloonParams):
    """Where the springs' nonlinearity enters: ``ẋ = Ax + Bu + F r(x)``.

    ``r = [k_BD (sin σ - σ), k_GBH (sin β - β)]`` (lbf·ft), with the twists
    from :func:`twist_matrix`, and F (12×2) maps those torques to accelerations (Eqs. (6)-(10)).

    Examples
    --------
    >>> p = BalloonParams()
    >>> F = spring_residual_map(p)
    >>> F.shape, bool(F[VB, 0] == p.g / p.I_B)
    ((12, 2), True)
    """
    g, IG = p.g, p.I_G_body
    F = np.zeros((12, 2))
    F[VB, 0], F[VD, 0] = g / p.I_B, -g / p.I_D
    F[VG, 1], F[VBH, 1] = g / IG, -g / p.I_BH
    return F


def twist_matrix() -> np.ndarray:
    """S (2×12) with ``S x = [q_D - q_B, q_BH - q_G]``: the suspension twists σ and β (Eqs. (1)-(2)).

    Examples
    --------
    >>> x = np.zeros(12)
    >>> x[QD], x[QBH] = 0.2, 0.1
    >>> (twist_matrix() @ x).tolist()
    [0.2, 0.1]
    """
    S = np.zeros((2, 12))
    S[0, QD], S[0, QB], S[1, QBH], S[1, QG] = 1, -1, 1, -1
    return S


def angular_momentum(p: BalloonParams, x):
    """Total azimuth angular momentum ``Σ I_i q̇_i / g``, lbf·ft·s.  Internal torques conserve it.

    Examples
    --------
    >>> p = BalloonParams()
    >>> x = np.zeros(12)
    >>> x[VW] = 2 * np.pi
    >>> bool(np.isclose(angular_momentum(p, x), p.I_W * 2 * np.pi / p.g))
    True
    """
    x = np.asarray(x, dtype=float)
    I = np.array([p.I_B, p.I_D, p.I_G_body, p.I_W, p.I_BH])
    return x[..., 5:10] @ I / p.g


def kinetic_and_spring_energy(p: BalloonParams, x):
    """Mechanical energy ``Σ ½ I_i q̇_i²/g + k_BD (1 - cos σ) + k_GBH (1 - cos β)``, lbf·ft.

    The springs' potential is the integral of the torques of Eqs. (1)-(2).

    Examples
    --------
    >>> p = BalloonParams()
    >>> x = np.zeros(12)
    >>> x[QD] = np.pi / 2
    >>> bool(np.isclose(kinetic_and_spring_energy(p, x), p.k_BD))
    True
    """
    x = np.asarray(x, dtype=float)
    I = np.array([p.I_B, p.I_D, p.I_G_body, p.I_W, p.I_BH])
    kin = 0.5 * (x[..., 5:10] ** 2) @ I / p.g
    sig = x[..., QD] - x[..., QB]
    beta = x[..., QBH] - x[..., QG]
    return kin + p.k_BD * (1 - np.cos(sig)) + p.k_GBH * (1 - np.cos(beta))


def azimuth_equilibrium(p: BalloonParams, flywheel_rpm: float, *, relative_emf: bool = True):
    """Steady state with the flywheel spinning and everything else at rest.

    The flywheel motor supplies the friction torque ``μ_W θ̇`` of Eq. (4) through Eq. (30);
    by Eq. (31) its voltage also covers the back-emf.

    Returns
    -------
    x0 : ndarray (12,)
    u0 : ndarray (2,)
        Voltages ``[u_W, u_D]`` that hold it.

    Examples
    --------
    The flywheel voltage is ``R_W μ_W ω / K_W + K_bW ω`` (Eqs. (30)-(31) in steady state):

    >>> p = BalloonParams()
    >>> x0, u0 = azimuth_equilibrium(p, 60.0)
    >>> w = 2 * np.pi
    >>> bool(np.isclose(u0[0], p.R_W * p.mu_W * w / p.K_W + p.Kb_W * w)), float(u0[1])
    (True, 0.0)
    """
    omega = float(flywheel_rpm) * 2 * np.pi / 60
    x0 = np.zeros(12)
    x0[VW] = omega
    x0[IW] = p.mu_W * omega / p.K_W
    u0 = np.array([p.R_W * x0[IW] + p.Kb_W * omega, 0.0])
    return x0, u0


def back_emf_damping(p: BalloonParams) -> dict:
    """The viscous damping that a voltage drive adds to each motor, ``K K_b / R``, lbf·ft·s.

    With the winding's inductance neglected (L/R is a few ms), Eq. (31) gives
    ``i = (u - K_b ω)/R``, so the torque of Eq. (30) is ``K u/R - (K K_b/R) ω``:
    at a given voltage the motor brakes its own speed like a bearing friction
    of ``K K_b/R`` (in the paper's units, V·s/rad × lbf·ft/A / Ω).  An ideal
    current drive removes it.

    Returns
    -------
    dict
        ``{"W": ..., "D": ..., "E": ...}`` for the flywheel, decoupler and elevation motors.

    Examples
    --------
    >>> p = BalloonParams()
    >>> bool(np.isclose(back_emf_damping(p)["W"], p.K_W * p.Kb_W / p.R_W))
    True
    """
    return {m: getattr(p, f"K_{m}") * getattr(p, f"Kb_{m}") / getattr(p, f"R_{m}") for m in ("W", "D", "E")}


def torsional_modes(p: BalloonParams):
    """Open-loop modes of the linear azimuth model (motor circuits open): frequencies and damping.

    Returns a list of dicts ``{"eigenvalue", "wn", "zeta"}`` for the
    oscillatory modes, sorted by frequency (Eqs. (22)-(29) with the currents held at zero).

    Examples
    --------
    The gondola-hopper twist has ``ω² = g k_GBH (1/I_BH + 1/I_G')``:

    >>> p = BalloonParams()
    >>> m = torsional_modes(p)
    >>> bool(np.isclose(m[0]["wn"], np.sqrt(p.g * p.k_GBH * (1 / p.I_BH + 1 / p.I_G_body))))
    True
    """
    A, _ = azimuth_linear(p)
    lam = np.linalg.eigvals(A[:10, :10])
    osc = sorted((l for l in lam if l.imag > 1e-9), key=lambda l: abs(l))
    return [{"eigenvalue": complex(l), "wn": float(abs(l)), "zeta": float(-l.real / abs(l))} for l in osc]


def free_motion(p: BalloonParams, y0, t_final: float, n_out: int = 1001, *, rtol: float = 1e-12):
    """Mechanics only (motor torques zero), Eqs. (6)-(10), integrated with DOP853.

    For the conservation checks: with no friction, momentum and energy are
    constant; with friction, energy falls and momentum stays.

    Parameters
    ----------
    y0 : array_like (10,)
        ``[q_B, q_D, q_G, q_W, q_BH, q̇_B, q̇_D, q̇_G, q̇_W, q̇_BH]``.

    Returns
    -------
    t : ndarray (n_out,)
    x : ndarray (n_out, 12)
        States with zero motor currents appended.

    Examples
    --------
    Without friction the angular momentum stays:

    >>> p = BalloonParams().replace(mu_D=0.0, mu_W=0.0)
    >>> t, x = free_motion(p, [0, 0.2, -0.1, 0.3, 0.25, 0.001, -0.05, 0.02, 6.28, -0.03], 10.0, 11)
    >>> H = angular_momentum(p, x)
    >>> bool(np.max(np.abs(H / H[0] - 1)) < 1e-12)
    True
    """
    check_t_final("t_final", t_final)

    def f(t, y):
        # the one-state path of absolute_accelerations, called directly: the same operations, without
        # its checks, which cost two thirds of each of the integrator's ~10^5 calls
        y = y.tolist()
        return np.array(y[5:] + list(_accelerations(p, y[:5], y[5:], 0.0, 0.0, math.sin)))

    t_eval = np.linspace(0.0, t_final, n_out)
    sol = solve_ivp(f, (0.0, t_final), np.asarray(y0, dtype=float), method="DOP853", rtol=rtol,
                    atol=rtol * 1e-1, t_eval=t_eval)
    x = np.zeros((n_out, 12))
    x[:, :10] = sol.y.T
    return sol.t, x


def check_t_final(name: str, t_final, what: str = "the length of the run, s") -> float:
    """A run length: a finite number > 0 (the validator of the chapters' run-length parameters).

    Raises
    ------
    ValueError
        ``name = t_final: must be > 0 (what)``.

    Examples
    --------
    >>> check_t_final("friction_t_final", 300.0)
    300.0
    >>> check_t_final("conservation_t_final", -1000, "the length of the frictionless run, s")
    Traceback (most recent call last):
    ...
    ValueError: conservation_t_final = -1000: must be > 0 (the length of the frictionless run, s)
    """
    return check_positive(name, t_final, what)
