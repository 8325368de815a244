"""LQR synthesis of Sec. III.B: continuous gains, and discrete gains two ways.

Convention: the control law is ``v = -K x`` (Eq. (43) with ``G = K``).  The
paper's Table 2 prints the gains with the opposite sign; see
:mod:`balloonlqr.model.paper`.

Continuous gains come from :func:`control.lqr`; discrete gains from
:func:`control.dlqr`, either on the zero-order-hold plant with the same
weights (:func:`dlqr_zoh`) or, as MATLAB's ``lqrd`` does, with the cost
integral discretised as well (:func:`lqrd`).  The solver method is always
named, so that results do not depend on whether slycot is installed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
import scipy.linalg as sla

from ..model.design_models import design_model, pbh_test

__all__ = [
    "padded_lqr",
    "METHOD",
    "as_weight",
    "R_COND_MAX",
    "check_problem",
    "check_detectable",
    "lqr",
    "dlqr",
    "zoh",
    "dlqr_zoh",
    "vanloan_weights",
    "lqrd",
    "care_residual",
    "dare_residual",
    "LQRDesign",
    "design",
    "design_loops",
    "sort_eigenvalues",
]

#: Riccati solver used by python-control, named explicitly.
METHOD = "scipy"

_SYM_RTOL = 1e-10

#: Largest condition number accepted for R.  The Riccati solvers invert R;
#: with ``cond(R) = 1e12`` about four of the sixteen significant digits are
#: left for the gain, and by ``1e14`` SciPy's solvers already fail
#: ("symplectic pencil"), at ``1e16`` R is numerically singular.
R_COND_MAX = 1e12

#: Relative tolerance of the detectability test of ``(A, Q)``.
_DETECT_RTOL = 1e-10


def _matrix(name, M):
    try:
        M = np.asarray(M, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real matrix, got {M!r}") from None
    if M.ndim == 0:
        M = M.reshape(1, 1)
    if M.ndim != 2:
        raise ValueError(f"{name} must be a 2-D matrix, got an array of shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ValueError(f"{name} must be finite, got {M.tolist()}")
    return M


def as_weight(name: str, W, size: int | None = None) -> np.ndarray:
    """A weighting matrix from a matrix, a diagonal given as a 1-D sequence, or a scalar.

    Parameters
    ----------
    name : str
        Name used in error messages (``"Q"``, ``"R"``).
    W : array_like
        Square matrix, 1-D diagonal, or scalar.
    size : int, optional
        Required dimension.

    Raises
    ------
    ValueError
        If ``W`` is not numeric and finite, not square, or of the wrong size.
    """
    arr = np.asarray(W, dtype=object)
    if arr.ndim == 1:
        W = np.diag(_matrix(name, [list(arr)])[0])
    W = _matrix(name, W)
    if W.shape[0] != W.shape[1]:
        raise ValueError(f"{name} must be square, got shape {W.shape}")
    if size is not None and W.shape[0] != size:
        raise ValueError(
            f"{name} must be {size}x{size} to match the system, got shape {W.shape}"
        )
    return W


def _check_symmetric(name, M, definite):
    scale = max(1.0, float(np.max(np.abs(M))))
    asym = float(np.max(np.abs(M - M.T)))
    if asym > _SYM_RTOL * scale:
        raise ValueError(f"{name} must be symmetric, but max |{name} - {name}ᵀ| = {asym:.3g}")
    Ms = 0.5 * (M + M.T)
    lam_min = float(np.min(np.linalg.eigvalsh(Ms)))
    if definite and lam_min <= 0.0:
        raise ValueError(
            f"{name} must be positive definite, but its smallest eigenvalue is {lam_min:.6g}"
        )
    if not definite and lam_min < -_SYM_RTOL * scale:
        raise ValueError(
            f"{name} must be positive semidefinite, but its smallest eigenvalue is {lam_min:.6g}"
        )
    return Ms


def check_problem(A, B, Q, R, N=None, *, require_controllable: bool = True):
    """Validate an LQR problem and return ``(A, B, Q, R, N)`` as float arrays.

    Checks that A is square, B has as many rows as A, Q (n×n) is symmetric
    positive semidefinite, R (m×m) symmetric positive definite, N is n×m, and
    (A, B) is controllable by the PBH test.  R's condition number must not
    exceed :data:`R_COND_MAX`.  ``Q`` and ``R`` are returned exactly symmetric.

    Raises
    ------
    ValueError
        Naming the offending matrix and what is wrong with it.
    """
    A = _matrix("A", A)
    B = _matrix("B", B)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    if B.shape[0] != n:
        raise ValueError(f"B must have {n} rows to match A ({n}x{n}), got shape {B.shape}")
    m = B.shape[1]
    Q = _check_symmetric("Q", as_weight("Q", Q, n), definite=False)
    R = _check_symmetric("R", as_weight("R", R, m), definite=True)
    lam_R = np.linalg.eigvalsh(R)
    if lam_R[-1] / lam_R[0] > R_COND_MAX:
        raise ValueError(
            f"R is too ill-conditioned: its condition number {lam_R[-1] / lam_R[0]:.3g} exceeds "
            f"{R_COND_MAX:.0e}, beyond which the Riccati solution cannot be computed reliably"
        )
    if N is None:
        N = np.zeros((n, m))
    else:
        N = _matrix("N", N)
        if N.shape != (n, m):
            raise ValueError(f"N must be {n}x{m} to match A and B, got shape {N.shape}")
    if require_controllable:
        pbh = pbh_test(A, B)
        if not pbh.controllable:
            raise ValueError(
                "(A, B) is not controllable: the PBH test gives "
                f"min σ([λI - A, B]) = {pbh.min_sigma:.3g} at λ = {pbh.worst_eigenvalue:.6g}"
            )
    return A, B, Q, R, N


def check_detectable(A, Q, *, discrete: bool = False) -> None:
    """Refuse a state weight that leaves an unstable or marginal mode of A unweighted.

    The LQR problem has a stabilising solution only if ``(A, Q)`` is
    detectable: every mode of A with ``Re λ >= 0`` (continuous time) or
    ``|λ| >= 1`` (discrete time) must be seen by ``Q``.  By the PBH test,
    ``[λI - A; Q^½]`` must have full column rank at each such λ, judged by
    its smallest singular value against ``1e-10 · max(1, ||[A; Q^½]||₂)``.
    Without the check the Riccati solver fails with a message about a
    symplectic pencil or a Hamiltonian.

    Parameters
    ----------
    A : array_like (n, n)
        State matrix.
    Q : array_like (n, n)
        Symmetric positive semidefinite state weight.
    discrete : bool
        Judge the modes for a discrete-time system.

    Raises
    ------
    ValueError
        Naming the unweighted mode.
    """
    A = _matrix("A", A)
    Q = _matrix("Q", Q)
    n = A.shape[0]
    w, V = np.linalg.eigh(0.5 * (Q + Q.T))
    Qh = (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T
    tol = _DETECT_RTOL * max(1.0, float(np.linalg.norm(np.vstack([A, Qh]), 2)))
    for lam in np.linalg.eigvals(A):
        marginal = abs(lam) >= 1.0 - 1e-12 if discrete else lam.real >= -1e-12 * max(1.0, abs(lam))
        if not marginal:
            continue
        sig = np.linalg.svd(np.vstack([lam * np.eye(n) - A, Qh]), compute_uv=False)[-1]
        if sig <= tol:
            kind = "|λ| >= 1" if discrete else "Re λ >= 0"
            raise ValueError(
                f"Q leaves the mode of A at λ = {complex(lam).real:.6g}"
                + (f"{complex(lam).imag:+.6g}j" if abs(complex(lam).imag) > 0 else "")
                + f" unweighted ((A, Q) is not detectable): every mode with {kind} must be "
                "weighted, or the LQR problem has no stabilising solution"
            )


def _check_dt(dt):
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.floating)) or not (
        math.isfinite(dt) and dt > 0
    ):
        raise ValueError(f"sample interval dt must be a finite number > 0, got {dt!r}")
    return float(dt)


def _ab(sys_or_A, B):
    if isinstance(sys_or_A, ct.StateSpace):
        if B is not None:
            raise ValueError("pass either a StateSpace or (A, B), not both")
        return sys_or_A.A, sys_or_A.B
    if B is None:
        raise ValueError("B is required when A is given as a matrix")
    return sys_or_A, B


def lqr(sys, Q, R, N=None, *, B=None):
    """Continuous-time LQR gain, Eqs. (41)-(43).

    Minimises ``J = ∫ (xᵀQx + vᵀRv + 2xᵀNv) dt`` subject to ``ẋ = Ax + Bv``
    (Eqs. (41)-(42)); the optimal control is ``v = -Kx`` with
    ``K = R⁻¹(BᵀS + Nᵀ)`` (Eq. (43)) and S the stabilising solution of the
    algebraic Riccati equation.

    Parameters
    ----------
    sys : control.StateSpace or array_like
        The design model, or its A matrix (then pass ``B=``).
    Q, R : array_like
        Weights: matrices, or diagonals given as 1-D sequences.
    N : array_like, optional
        Cross weight.

    Returns
    -------
    K : ndarray
        Gain, ``v = -K x``.
    S : ndarray
        Riccati solution.
    E : ndarray
        Closed-loop eigenvalues of ``A - BK``.
    """
    A, B = _ab(sys, B)
    A, B, Q, R, N = check_problem(A, B, Q, R, N)
    check_detectable(A - B @ np.linalg.solve(R, N.T), Q - N @ np.linalg.solve(R, N.T))
    K, S, E = ct.lqr(A, B, Q, R, N, method=METHOD)
    return np.asarray(K), np.asarray(S), np.asarray(E)


def padded_lqr(sys, Q_diag, R):
    """LQR on a model with more states than weights: the extra states get zero weight.

    The 7-state design of Sec. III.B keeps the motor-current states of
    Eq. (40) in the model but, like the 5-state design of Table 2, weights only
    the first five (Q of Table 2 padded with zeros); likewise for Eqs. (38)-(39).

    Parameters
    ----------
    sys : control.StateSpace
        The model with the motor states last.
    Q_diag : sequence of float
        Weights on the leading states (fewer than ``sys.nstates``, or all).
    R : array_like
        Control weight.

    Returns
    -------
    K, S, E : ndarray
        As :func:`lqr`.
    """
    n = sys.nstates
    q = as_weight("Q", Q_diag)
    if q.shape[0] > n:
        raise ValueError(f"Q must have at most {n} diagonal entries for this model, got {q.shape[0]}")
    Q = np.zeros((n, n))
    Q[: q.shape[0], : q.shape[0]] = q
    return lqr(sys, Q, R)


def dlqr(Ad, Bd, Q, R, N=None):
    """Discrete-time LQR gain for ``x[k+1] = Ad x[k] + Bd v[k]``.

    Minimises ``Σ (xᵀQx + vᵀRv + 2xᵀNv)``; ``v[k] = -K x[k]``.  The weights
    are symmetrised before they reach :func:`control.dlqr`, whose symmetry
    check is absolute and rejects round-off asymmetry.

    Returns
    -------
    K, S, E : ndarray
        Gain, Riccati solution, and closed-loop eigenvalues (z-plane).
    """
    Ad, Bd, Q, R, N = check_problem(Ad, Bd, Q, R, N)
    check_detectable(Ad - Bd @ np.linalg.solve(R, N.T), Q - N @ np.linalg.solve(R, N.T), discrete=True)
    K, S, E = ct.dlqr(Ad, Bd, Q, R, N, method=METHOD)
    return np.asarray(K), np.asarray(S), np.asarray(E)


def zoh(A, B, dt):
    """Zero-order-hold discretisation: ``Φ = e^{AΔt}``, ``Γ = ∫₀^Δt e^{As} ds B``.

    Computed from one matrix exponential of ``[[A, B], [0, 0]] Δt``.
    """
    dt = _check_dt(dt)
    A = _matrix("A", A)
    B = _matrix("B", B)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = sla.expm(M * dt)
    return E[:n, :n], E[:n, n:]


def dlqr_zoh(sys, Q, R, dt, *, B=None):
    """Discrete gain (a): ``dlqr`` on the ZOH plant with the continuous Q and R.

    This is the "discrete form of Eq. (42)" with the same weights that the
    paper's Sec. III.B describes for its simulation gains.

    Returns
    -------
    K, S, E : ndarray
        Gain (``v[k] = -K x[k]``), Riccati solution, z-plane eigenvalues.
    """
    A, B = _ab(sys, B)
    A, B, Q, R, _ = check_problem(A, B, Q, R)
    Phi, Gam = zoh(A, B, dt)
    return dlqr(Phi, Gam, Q, R)


def vanloan_weights(A, B, Q, R, N, dt):
    """Discrete equivalent of the continuous cost over one ZOH interval (Van Loan, 1978).

    With the input held constant over ``[0, Δt)`` and ``z = [x; v]``,
    ``ż = Ā z`` for ``Ā = [[A, B], [0, 0]]``, and the cost of one interval is
    ``z₀ᵀ W z₀`` with ``W = ∫₀^Δt e^{Āᵀt} Q̄ e^{Āt} dt`` and
    ``Q̄ = [[Q, N], [Nᵀ, R]]``.  Van Loan's method reads W off one matrix
    exponential: ``expm([[-Āᵀ, Q̄], [0, Ā]] Δt) = [[·, F₁₂], [0, F₂₂]]`` gives
    ``W = F₂₂ᵀ F₁₂``, and ``F₂₂ = e^{ĀΔt}`` holds the ZOH plant.

    Returns
    -------
    Phi, Gamma : ndarray
        ZOH plant.
    Qd, Rd, Nd : ndarray
        Blocks of W, exactly symmetrised: the discrete cost is
        ``Σ (xᵀQd x + vᵀRd v + 2xᵀNd v)``.
    """
    dt = _check_dt(dt)
    n, m = B.shape
    nz = n + m
    Abar = np.zeros((nz, nz))
    Abar[:n, :n] = A
    Abar[:n, n:] = B
    Qbar = np.block([[Q, N], [N.T, R]])
    C = np.zeros((2 * nz, 2 * nz))
    C[:nz, :nz] = -Abar.T
    C[:nz, nz:] = Qbar
    C[nz:, nz:] = Abar
    F = sla.expm(C * dt)
    F12 = F[:nz, nz:]
    F22 = F[nz:, nz:]
    W = F22.T @ F12
    W = 0.5 * (W + W.T)
    return F22[:n, :n], F22[:n, n:], W[:n, :n], W[n:, n:], W[:n, n:]


def lqrd(sys, Q, R, dt, N=None, *, B=None):
    """Discrete gain (b): MATLAB-``lqrd``-style design.

    Discretises the plant by ZOH and the continuous cost of Eq. (41) by
    :func:`vanloan_weights`, then solves the discrete LQR problem with the
    resulting ``Qd``, ``Rd`` and cross term ``Nd``.  The gain minimises the
    continuous cost exactly over sampled-and-held controls.

    Parameters
    ----------
    sys : control.StateSpace or array_like
        Continuous design model, or its A matrix (then pass ``B=``).
    Q, R : array_like
        Continuous weights.
    dt : float
        Sample interval, s (> 0).
    N : array_like, optional
        Continuous cross weight.

    Returns
    -------
    K, S, E : ndarray
        Gain (``v[k] = -K x[k]``), Riccati solution, z-plane eigenvalues.
    """
    A, B = _ab(sys, B)
    A, B, Q, R, N = check_problem(A, B, Q, R, N)
    Phi, Gam, Qd, Rd, Nd = vanloan_weights(A, B, Q, R, N, dt)
    return dlqr(Phi, Gam, Qd, Rd, Nd)


def care_residual(A, B, Q, R, S, N=None) -> float:
    """Relative residual of the continuous Riccati equation.

    ``AᵀS + SA - (SB + N)R⁻¹(BᵀS + Nᵀ) + Q``, in max-abs norm, divided by
    ``max(1, ||Q||, ||AᵀS||)``.
    """
    A, B, Q, R, N = check_problem(A, B, Q, R, N, require_controllable=False)
    SBN = S @ B + N
    res = A.T @ S + S @ A - SBN @ np.linalg.solve(R, SBN.T) + Q
    scale = max(1.0, np.max(np.abs(Q)), np.max(np.abs(A.T @ S)))
    return float(np.max(np.abs(res)) / scale)


def dare_residual(Ad, Bd, Q, R, S, N=None) -> float:
    """Relative residual of the discrete Riccati equation.

    ``AᵀSA - S - (AᵀSB + N)(R + BᵀSB)⁻¹(BᵀSA + Nᵀ) + Q``, in max-abs norm,
    divided by ``max(1, ||S||)``.
    """
    Ad, Bd, Q, R, N = check_problem(Ad, Bd, Q, R, N, require_controllable=False)
    G = Ad.T @ S @ Bd + N
    res = Ad.T @ S @ Ad - S - G @ np.linalg.solve(R + Bd.T @ S @ Bd, G.T) + Q
    return float(np.max(np.abs(res)) / max(1.0, np.max(np.abs(S))))


@dataclass(frozen=True)
class LQRDesign:
    """Everything Table 2 reports for one loop, plus the discrete variants.

    Attributes
    ----------
    model : control.StateSpace
        Continuous design model.
    Q, R : ndarray
        Weights.
    dt : float
        Sample interval of the discrete gains, s.
    K_continuous, K_discrete_zoh, K_discrete_lqrd : ndarray
        Gains, ``v = -K x``.
    open_loop_eigenvalues, closed_loop_eigenvalues : ndarray
        s-plane eigenvalues of A and of ``A - B K_continuous``.
    discrete_closed_loop_zoh, discrete_closed_loop_lqrd : ndarray
        z-plane eigenvalues of the sampled closed loops.
    S_continuous : ndarray
        Continuous Riccati solution.
    care_residual, dare_residual_zoh, dare_residual_lqrd : float
        Relative Riccati residuals.
    """

    model: ct.StateSpace
    Q: np.ndarray
    R: np.ndarray
    dt: float
    K_continuous: np.ndarray
    K_discrete_zoh: np.ndarray
    K_discrete_lqrd: np.ndarray
    open_loop_eigenvalues: np.ndarray
    closed_loop_eigenvalues: np.ndarray
    discrete_closed_loop_zoh: np.ndarray
    discrete_closed_loop_lqrd: np.ndarray
    S_continuous: np.ndarray
    care_residual: float
    dare_residual_zoh: float
    dare_residual_lqrd: float

    def to_dict(self) -> dict:
        """The Table 2 quantities, in the layout of the results JSON."""
        return {
            "states": list(self.model.state_labels),
            "controls": list(self.model.input_labels),
            "Q": self.Q,
            "R": self.R,
            "dt": self.dt,
            "K_continuous": self.K_continuous,
            "K_discrete_zoh": self.K_discrete_zoh,
            "K_discrete_lqrd": self.K_discrete_lqrd,
            "open_loop_eigenvalues": self.open_loop_eigenvalues,
            "closed_loop_eigenvalues": self.closed_loop_eigenvalues,
            "discrete_closed_loop_eigenvalues_zoh": self.discrete_closed_loop_zoh,
            "discrete_closed_loop_eigenvalues_lqrd": self.discrete_closed_loop_lqrd,
            "care_residual": self.care_residual,
            "dare_residual_zoh": self.dare_residual_zoh,
            "dare_residual_lqrd": self.dare_residual_lqrd,
        }


def sort_eigenvalues(E):
    """Eigenvalues in a fixed order: by real part descending, then imaginary part."""
    E = np.asarray(E, dtype=complex)
    E = np.where(np.abs(E.imag) < 1e-14 * np.maximum(1.0, np.abs(E)), E.real + 0j, E)
    return E[np.lexsort((-E.imag, -np.round(E.real, 12)))]


def design(model: ct.StateSpace, Q, R, dt: float) -> LQRDesign:
    """Continuous and discrete LQR designs of one loop, as reported in Table 2.

    Parameters
    ----------
    model : control.StateSpace
        Continuous design model (Eqs. (38)-(40)).
    Q, R : array_like
        Weights of Eq. (41): matrices, or diagonals as 1-D sequences.
    dt : float
        Sample interval for the discrete gains, s.

    Returns
    -------
    LQRDesign
    """
    if not isinstance(model, ct.StateSpace):
        raise TypeError(f"model must be a control.StateSpace, got {type(model).__name__}")
    dt = _check_dt(dt)
    A, B, Q, R, _ = check_problem(model.A, model.B, Q, R)
    K, S, E = lqr(A, Q, R, B=B)
    Phi, Gam = zoh(A, B, dt)
    Kz, Sz, Ez = dlqr(Phi, Gam, Q, R)
    Kl, Sl, El = lqrd(A, Q, R, dt, B=B)
    _, _, Qd, Rd, Nd = vanloan_weights(A, B, Q, R, np.zeros_like(B), dt)
    return LQRDesign(
        model=model,
        Q=Q,
        R=R,
        dt=dt,
        K_continuous=K,
        K_discrete_zoh=Kz,
        K_discrete_lqrd=Kl,
        open_loop_eigenvalues=sort_eigenvalues(np.linalg.eigvals(A)),
        closed_loop_eigenvalues=sort_eigenvalues(E),
        discrete_closed_loop_zoh=sort_eigenvalues(Ez),
        discrete_closed_loop_lqrd=sort_eigenvalues(El),
        S_continuous=S,
        care_residual=care_residual(A, B, Q, R, S),
        dare_residual_zoh=dare_residual(Phi, Gam, Q, R, Sz),
        dare_residual_lqrd=dare_residual(Phi, Gam, Qd, Rd, Sl, Nd),
    )


def design_loops(params, weights, dt: float, *, motor: bool = False) -> dict[str, LQRDesign]:
    """:func:`design` for several loops of :func:`balloonlqr.model.design_models.design_model`.

    Parameters
    ----------
    params : BalloonParams
        Plant parameters.
    weights : mapping
        ``{loop: (Q, R)}`` for loops among ``"mimo"``, ``"siso"``, ``"elevation"``.
    dt : float
        Sample interval, s.
    motor : bool
        Design on the models with (True) or without (False, Table 2) the
        motor electrical dynamics.

    Returns
    -------
    dict of LQRDesign, by loop
    """
    return {
        loop: design(design_model(loop, params, motor=motor), Q, R, dt)
        for loop, (Q, R) in weights.items()
    }
