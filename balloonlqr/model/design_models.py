"""Design state spaces of Sec. III.A: Eqs. (38), (39) and (40).

The paper differentiates the plant equations once so that every state and
control is zero in steady state (Sec. III.A).  Its state vectors hold
tracking errors and derivatives of the physical variables, and its controls
are the *rates* of the motor voltages, ``v = u̇``.

Each builder returns a :class:`control.StateSpace` in one of two forms:

``motor=True``
    As printed, with the motor electrical dynamics of Eqs. (30)-(31) kept:
    the last state of each motor is ``d/dt(i)`` and the control is ``u̇``.
``motor=False``
    With the motor electrical dynamics removed, as Sec. III.B describes.  The
    ``d/dt(i)`` states become the controls, so the control is the motor
    current rate.  These are the models whose LQR gains and eigenvalues are
    printed in Table 2.

The output matrix is the identity (all states are measured, Sec. I) and the
feedthrough is zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import BalloonParams
from .. import lazy

ct = lazy.module("control")  # executed at first use (balloonlqr.lazy)

__all__ = [
    "LOOPS",
    "LOOP_NAMES",
    "EQUATIONS",
    "INTEGRATOR_STATES",
    "elevation_design",
    "decoupler_only_design",
    "mimo_azimuth_design",
    "design_model",
    "design_matrices",
    "PBHResult",
    "pbh_test",
    "LABELS_TEX",
    "tex_labels",
    "ctrb_matrix",
    "ctrb_rank",
    "modes",
]

#: Loop names accepted by :func:`design_model`.  ``"siso"`` is the decoupler-only azimuth loop
#: (the elevation loop has one input too); the key stays ``"siso"`` because the chapters'
#: parameter names (``siso_Q_diag``) and results keys use it.
LOOPS = ("mimo", "siso", "elevation")

#: The loops as the text and the messages name them.
LOOP_NAMES = {"mimo": "MIMO", "siso": "decoupler-only", "elevation": "elevation"}

#: The equation of the paper that prints each loop's design model.
EQUATIONS = {"mimo": "40", "siso": "39", "elevation": "38"}

#: The states of each loop that integrate a tracking error (Eqs. (32)-(34)).
INTEGRATOR_STATES = {"mimo": ("E_thetadot", "E_psi"), "siso": ("E_psi",), "elevation": ("E_phi",)}


def _params(params: BalloonParams | None) -> BalloonParams:
    if params is None:
        return BalloonParams()
    if not isinstance(params, BalloonParams):
        raise TypeError(f"params must be a BalloonParams, got {type(params).__name__}")
    return params


def _reduce(A, B, states, inputs, n_motor, motor):
    """(A, B) and the state and input names as printed, or with the ``n_motor`` motor states removed.

    Removing the motor dynamics keeps the mechanical rows of (A, B) and turns
    the columns of A that multiply the current-rate states into the columns
    of the new input matrix: the current rates become the controls.
    """
    if not isinstance(motor, bool):
        raise TypeError(f"motor must be True or False, got {motor!r}")
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if not motor:
        n = A.shape[0] - n_motor
        inputs = list(states[n:])
        A, B, states = A[:n, :n], A[:n, n:], list(states[:n])
    return A, B, list(states), list(inputs)


def _build(A, B, states, inputs, n_motor, motor, name):
    """The model of :func:`_reduce` as a :class:`control.StateSpace` (C = I, D = 0)."""
    A, B, states, inputs = _reduce(A, B, states, inputs, n_motor, motor)
    return ct.ss(A, B, np.eye(A.shape[0]), np.zeros((A.shape[0], B.shape[1])), states=states, inputs=inputs,
                 outputs=states, name=name + ("" if motor else "_nomotor"))


def _one_motor_axis(g, mu, K, I, Kb, L, R, *, sign: int):
    """A and B of a one-motor axis, Eqs. (38)-(39): states ``[E, Ė, q̈, d/dt(i)]``, control ``u̇``.

    The tracking error obeys ``Ë = -q̈`` (Eqs. (33)-(34)); the body ``I q̈ = g(-μ q̇ + sign·K i)``
    (Eqs. (21), (28), (30)) and the winding ``L di/dt = -sign·Kb q̇ - R i + u`` (Eq. (31)),
    differentiated once.  ``sign`` is +1 when the motor drives the body (elevation) and -1 when
    the body takes the motor's reaction against a still balloon (the decoupler, ``ω_D = -ψ̇``).
    """
    A = [
        [0, 1, 0, 0],
        [0, 0, -1, 0],
        [0, 0, -g * mu / I, sign * g * K / I],
        [0, 0, -sign * Kb / L, -R / L],
    ]
    B = [[0], [0], [0], [1 / L]]
    return A, B


def elevation_design(params: BalloonParams | None = None, *, motor: bool = True) -> ct.StateSpace:
    """Elevation-axis design model, Eq. (38).

    Built from Eqs. (21), (30), (31), (34) and (37), differentiated once.
    States ``[E_φ, Ė_φ, φ̈, d/dt(i_E)]`` and control ``u̇_E`` when
    ``motor=True``; states ``[E_φ, Ė_φ, φ̈]`` and control ``d/dt(i_E)`` when
    ``motor=False``.

    Parameters
    ----------
    params : BalloonParams, optional
        Plant parameters (default: Table 1).
    motor : bool
        Keep the motor electrical dynamics (default True).

    Returns
    -------
    control.StateSpace

    Examples
    --------
    Without the motor states the payload's open-loop pole is the bearing's ``-gμ_E/I_E``:

    >>> p = BalloonParams()
    >>> m = elevation_design(p, motor=False)
    >>> m.state_labels, m.input_labels
    (['E_phi', 'E_phidot', 'phiddot'], ['di_E'])
    >>> bool(np.isclose(m.A[2, 2], -p.g * p.mu_E / p.I_E))
    True
    """
    return _build(*_elevation(_params(params)), motor, "elevation")


def _elevation(p: BalloonParams):
    A, B = _one_motor_axis(p.g, p.mu_E, p.K_E, p.I_E, p.Kb_E, p.L_E, p.R_E, sign=+1)
    return A, B, ["E_phi", "E_phidot", "phiddot", "di_E"], ["du_E"], 1


def decoupler_only_design(params: BalloonParams | None = None, *, motor: bool = True) -> ct.StateSpace:
    """Decoupler-only (backup) azimuth design model, Eq. (39).

    Built from Eqs. (28), (30), (31), (33) and (36), differentiated once, in
    the rigid-suspension limit of Sec. II.B with the flywheel absent.  The
    decoupler motor speed is ``ω_D = -ψ̇`` (Sec. II.B).  States
    ``[E_ψ, Ė_ψ, ψ̈, d/dt(i_D)]`` and control ``u̇_D`` when ``motor=True``;
    states ``[E_ψ, Ė_ψ, ψ̈]`` and control ``d/dt(i_D)`` when ``motor=False``.

    Parameters
    ----------
    params : BalloonParams, optional
        Plant parameters (default: Table 1).
    motor : bool
        Keep the motor electrical dynamics (default True).

    Returns
    -------
    control.StateSpace

    Examples
    --------
    The open-loop eigenvalues are 0, 0 and ``-gμ_D/I_G``; with ``g = 32.2`` the last is
    Table 2's printed -0.00008014:

    >>> m = decoupler_only_design(BalloonParams().replace(g=32.2), motor=False)
    >>> round(float(np.linalg.eigvals(m.A).real.min()), 8)
    -8.014e-05
    """
    return _build(*_decoupler_only(_params(params)), motor, "decoupler_only")


def _decoupler_only(p: BalloonParams):
    A, B = _one_motor_axis(p.g, p.mu_D, p.K_D, p.I_G, p.Kb_D, p.L_D, p.R_D, sign=-1)
    return A, B, ["E_psi", "E_psidot", "psiddot", "di_D"], ["du_D"], 1


def mimo_azimuth_design(params: BalloonParams | None = None, *, motor: bool = True) -> ct.StateSpace:
    """MIMO azimuth design model (decoupler and flywheel), Eq. (40).

    Built from Eqs. (28), (29), (30), (31), (32), (33), (35) and (36),
    differentiated once, in the rigid-suspension limit of Sec. II.B.  The
    flywheel motor speed is taken as ``ω_W = θ̇`` and the decoupler's as
    ``ω_D = -ψ̇`` (Sec. II.B).

    The state order is that of Eq. (40), read as the paper's README decodes
    it: ``[E_θ̇, θ̈, E_ψ, Ė_ψ, ψ̈, d/dt(i_W), d/dt(i_D)]`` with controls
    ``[u̇_W, u̇_D]`` when ``motor=True``; ``[E_θ̇, θ̈, E_ψ, Ė_ψ, ψ̈]`` with
    controls ``[d/dt(i_W), d/dt(i_D)]`` when ``motor=False``.  (The printed
    state vector reads "E_θ, θ̇" and the printed Bᵀ "1/L_Z"; both are OCR or
    typesetting slips, see the errata.)

    Parameters
    ----------
    params : BalloonParams, optional
        Plant parameters (default: Table 1).
    motor : bool
        Keep the motor electrical dynamics (default True).

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> p = BalloonParams()
    >>> m = mimo_azimuth_design(p)
    >>> m.nstates, m.ninputs, bool(m.B[6, 1] == 1 / p.L_D)
    (7, 2, True)
    >>> mimo_azimuth_design(p, motor=False).input_labels
    ['di_W', 'di_D']
    """
    return _build(*_mimo_azimuth(_params(params)), motor, "mimo_azimuth")


def _mimo_azimuth(p: BalloonParams):
    g = p.g
    A = [
        [0, -1, 0, 0, 0, 0, 0],
        [0, -g * p.mu_W / p.I_W, 0, 0, g * p.mu_W / p.I_W, g * p.K_W / p.I_W, 0],
        [0, 0, 0, 1, 0, 0, 0],
        [0, 0, 0, 0, -1, 0, 0],
        [0, g * p.mu_W / p.I_G, 0, 0, -g * (p.mu_W + p.mu_D) / p.I_G,
         -g * p.K_W / p.I_G, -g * p.K_D / p.I_G],
        [0, -p.Kb_W / p.L_W, 0, 0, 0, -p.R_W / p.L_W, 0],
        [0, 0, 0, 0, p.Kb_D / p.L_D, 0, -p.R_D / p.L_D],
    ]
    B = np.zeros((7, 2))
    B[5, 0] = 1 / p.L_W
    B[6, 1] = 1 / p.L_D
    states = ["E_thetadot", "thetaddot", "E_psi", "E_psidot", "psiddot", "di_W", "di_D"]
    return A, B, states, ["du_W", "du_D"], 2


_BUILDERS = {
    "mimo": mimo_azimuth_design,
    "siso": decoupler_only_design,
    "elevation": elevation_design,
}
_MATRICES = {"mimo": _mimo_azimuth, "siso": _decoupler_only, "elevation": _elevation}


def design_model(loop: str, params: BalloonParams | None = None, *, motor: bool = True) -> ct.StateSpace:
    """Design model of one loop by name: Eq. (40) ``"mimo"``, Eq. (39) ``"siso"``, Eq. (38) ``"elevation"``.

    Raises
    ------
    ValueError
        If ``loop`` is not one of :data:`LOOPS`.

    Examples
    --------
    >>> [design_model(loop, motor=False).nstates for loop in LOOPS]
    [5, 3, 3]
    >>> design_model("pitch")
    Traceback (most recent call last):
    ...
    ValueError: loop must be one of ('mimo', 'siso', 'elevation'), got 'pitch'
    """
    try:
        builder = _BUILDERS[loop]
    except (KeyError, TypeError):
        raise ValueError(f"loop must be one of {LOOPS}, got {loop!r}") from None
    return builder(params, motor=motor)


def design_matrices(loop: str, params: BalloonParams | None = None, *, motor: bool = True):
    """The ``(A, B)`` arrays of :func:`design_model`, without building a :class:`control.StateSpace`.

    For the batched tests that build thousands of perturbed models (the Monte Carlo samples of
    the Eq. (46) test): the arrays are the same, at a hundredth of the cost.

    Examples
    --------
    >>> A, B = design_matrices("mimo", motor=False)
    >>> m = design_model("mimo", motor=False)
    >>> bool(np.array_equal(A, m.A) and np.array_equal(B, m.B))
    True
    """
    try:
        matrices = _MATRICES[loop]
    except (KeyError, TypeError):
        raise ValueError(f"loop must be one of {LOOPS}, got {loop!r}") from None
    A, B, *_ = _reduce(*matrices(_params(params)), motor)
    return A, B


@dataclass(frozen=True)
class PBHResult:
    """Outcome of the Popov-Belevitch-Hautus controllability test.

    Attributes
    ----------
    eigenvalues : ndarray
        Eigenvalues λ of A.
    sigma_min : ndarray
        Smallest singular value of ``[λI - A, B]`` at each eigenvalue.
    min_sigma : float
        The smallest of ``sigma_min``.
    worst_eigenvalue : complex
        The eigenvalue at which ``min_sigma`` occurs.
    tol : float
        Threshold below which the pencil is judged rank deficient.
    controllable : bool
        ``min_sigma > tol``.
    """

    eigenvalues: np.ndarray
    sigma_min: np.ndarray
    min_sigma: float
    worst_eigenvalue: complex
    tol: float
    controllable: bool


def pbh_test(A, B=None, *, rtol: float = 1e-10) -> PBHResult:
    """Controllability of (A, B) by the PBH rank test.

    (A, B) is controllable if and only if ``[λI - A, B]`` has full row rank at
    every eigenvalue λ of A.  Rank is judged by the smallest singular value,
    against ``tol = rtol * max(1, ||[A, B]||₂)``.  Unlike the rank of the
    controllability matrix, this test is well conditioned when the modes span
    many time scales, as the motor (~500 rad/s) and gondola (~1e-4 rad/s)
    modes here do.

    Parameters
    ----------
    A : array_like or control.StateSpace
        State matrix, or a state-space system (then ``B`` is taken from it).
    B : array_like, optional
        Input matrix.
    rtol : float
        Relative rank tolerance.

    Returns
    -------
    PBHResult

    Examples
    --------
    A double integrator is controllable from its second state, not from its first:

    >>> pbh_test([[0, 1], [0, 0]], [[0], [1]]).controllable
    True
    >>> pbh_test([[0, 1], [0, 0]], [[1], [0]]).controllable
    False
    """
    if isinstance(A, ct.StateSpace):
        if B is not None:
            raise ValueError("pass either a StateSpace or (A, B), not both")
        A, B = A.A, A.B
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.asarray(B, dtype=float)
    if B.ndim == 1:
        B = B.reshape(-1, 1)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    if B.ndim != 2 or B.shape[0] != n:
        raise ValueError(f"B must have {n} rows to match A, got shape {B.shape}")
    lam = np.linalg.eigvals(A)
    sig = np.array(
        [np.linalg.svd(np.hstack([l * np.eye(n) - A, B]), compute_uv=False)[-1] for l in lam]
    )
    k = int(np.argmin(sig))
    tol = rtol * max(1.0, np.linalg.norm(np.hstack([A, B]), 2))
    return PBHResult(lam, sig, float(sig[k]), complex(lam[k]), float(tol), bool(sig[k] > tol))


#: LaTeX labels of the states and controls, for tables and axes.
LABELS_TEX = {
    "E_thetadot": r"$E_{\dot\theta}$",
    "thetaddot": r"$\ddot\theta$",
    "E_psi": r"$E_\psi$",
    "E_psidot": r"$\dot E_\psi$",
    "psiddot": r"$\ddot\psi$",
    "E_phi": r"$E_\phi$",
    "E_phidot": r"$\dot E_\phi$",
    "phiddot": r"$\ddot\phi$",
    "di_W": r"$\frac{d}{dt}i_W$",
    "di_D": r"$\frac{d}{dt}i_D$",
    "di_E": r"$\frac{d}{dt}i_E$",
    "du_W": r"$\dot u_W$",
    "du_D": r"$\dot u_D$",
    "du_E": r"$\dot u_E$",
}


def tex_labels(names) -> list[str]:
    r"""LaTeX labels for state or input names (see :data:`LABELS_TEX`); unknown names are kept.

    Examples
    --------
    >>> tex_labels(["E_psi", "x"])
    ['$E_\\psi$', 'x']
    """
    return [LABELS_TEX.get(n, n) for n in names]


def ctrb_matrix(sys: ct.StateSpace) -> np.ndarray:
    """The controllability matrix ``[B, AB, ..., A^{n-1}B]`` (for illustration only).

    Examples
    --------
    >>> import control as ct
    >>> ctrb_matrix(ct.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0)).tolist()
    [[0.0, 1.0], [1.0, 0.0]]
    """
    return np.asarray(ct.ctrb(sys.A, sys.B))


def ctrb_rank(sys: ct.StateSpace) -> int:
    """Numerical rank of the controllability matrix ``[B, AB, ..., A^{n-1}B]``.

    Shown only to illustrate why this package does not use it: with modes
    spanning six decades the matrix is so badly scaled that NumPy's default
    rank tolerance misjudges it.  Use :func:`pbh_test` instead.

    Examples
    --------
    >>> import control as ct
    >>> ctrb_rank(ct.ss([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], 0))
    2
    """
    return int(np.linalg.matrix_rank(ctrb_matrix(sys)))


def modes(eigenvalues) -> list[dict]:
    """Natural frequency ``ω_n = |λ|`` and damping ratio ``ζ = -Re λ / |λ|`` of each eigenvalue.

    Examples
    --------
    >>> m = modes([-1 + 1j])[0]
    >>> bool(np.isclose(m["wn"], np.sqrt(2)) and np.isclose(m["zeta"], 1 / np.sqrt(2)))
    True
    """
    out = []
    for lam in np.asarray(eigenvalues, dtype=complex):
        wn = abs(lam)
        out.append({"eigenvalue": complex(lam), "wn": float(wn),
                    "zeta": float(-lam.real / wn) if wn > 0 else float("nan")})
    return out
