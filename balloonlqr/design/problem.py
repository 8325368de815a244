"""The LQR problem checked before a Riccati solver sees it: matrices, weights, detectability.

The weights of Eq. (41) must be a symmetric positive semidefinite Q and a symmetric positive
definite R, of the sizes of the design model; (A, B) must be controllable and (A, Q)
detectable, or the Riccati equation has no stabilising solution.  Each check raises
:class:`ValueError` naming the offending matrix, so that a solver's message about a
"symplectic pencil" never reaches a user.  Here too: the discrete problem equivalent to the
continuous one over zero-order holds (Van Loan's weights), and the residuals of the Riccati
equations that measure a solution.  :mod:`balloonlqr.design.synthesis` calls these and
re-exports them.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla

from ..model.design_models import pbh_test
from ..model.params import check_positive

__all__ = ["R_COND_MAX", "as_matrix", "as_weight", "check_problem", "check_detectable", "check_dt",
           "as_interval", "vanloan_weights", "care_residual", "dare_residual"]

#: Largest condition number accepted for R.  The Riccati solvers invert R;
#: with ``cond(R) = 1e12`` about four of the sixteen significant digits are
#: left for the gain, and by ``1e14`` SciPy's solvers already fail
#: ("symplectic pencil"), at ``1e16`` R is numerically singular.
R_COND_MAX = 1e12

_SYM_RTOL = 1e-10

#: Relative tolerance of the detectability test of ``(A, Q)``.
_DETECT_RTOL = 1e-10


def as_matrix(name: str, M) -> np.ndarray:
    """``M`` as a finite real 2-D float array (a scalar becomes 1×1).

    Raises
    ------
    ValueError
        Naming ``name`` if ``M`` is not numeric, not 2-D or not finite.

    Examples
    --------
    >>> as_matrix("A", 2.0).tolist()
    [[2.0]]
    >>> as_matrix("A", [1, 2])
    Traceback (most recent call last):
    ...
    ValueError: A must be a 2-D matrix, got an array of shape (2,)
    """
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

    Examples
    --------
    >>> as_weight("R", [1, 10]).tolist()
    [[1.0, 0.0], [0.0, 10.0]]
    >>> as_weight("R", [1, 10], size=1)
    Traceback (most recent call last):
    ...
    ValueError: R must be 1x1 to match the system, got shape (2, 2)
    """
    arr = np.asarray(W, dtype=object)
    if arr.ndim == 1:
        W = np.diag(as_matrix(name, [list(arr)])[0])
    W = as_matrix(name, W)
    if W.shape[0] != W.shape[1]:
        raise ValueError(f"{name} must be square, got shape {W.shape}")
    if size is not None and W.shape[0] != size:
        raise ValueError(f"{name} must be {size}x{size} to match the system, got shape {W.shape}")
    return W


def _check_symmetric(name, M, definite):
    scale = max(1.0, float(np.max(np.abs(M))))
    asym = float(np.max(np.abs(M - M.T)))
    if asym > _SYM_RTOL * scale:
        raise ValueError(f"{name} must be symmetric, but max |{name} - {name}ᵀ| = {asym:.3g}")
    Ms = 0.5 * (M + M.T)
    lam_min = float(np.min(np.linalg.eigvalsh(Ms)))
    if definite and lam_min <= 0.0:
        raise ValueError(f"{name} must be positive definite, but its smallest eigenvalue is {lam_min:.6g}")
    if not definite and lam_min < -_SYM_RTOL * scale:
        raise ValueError(f"{name} must be positive semidefinite, but its smallest eigenvalue is {lam_min:.6g}")
    return Ms


def check_problem(A, B, Q, R, N=None, *, require_controllable: bool = True):
    """Validate the LQR problem of Eqs. (41)-(42) and return ``(A, B, Q, R, N)`` as float arrays.

    Checks that A is square, B has as many rows as A, Q (n×n) is symmetric
    positive semidefinite, R (m×m) symmetric positive definite, N is n×m, and
    (A, B) is controllable by the PBH test.  R's condition number must not
    exceed :data:`R_COND_MAX`.  ``Q`` and ``R`` are returned exactly symmetric.

    Raises
    ------
    ValueError
        Naming the offending matrix and what is wrong with it.

    Examples
    --------
    >>> A, B, Q, R, N = check_problem([[0, 1], [0, 0]], [[0], [1]], [1, 0], [2])
    >>> Q.tolist(), R.tolist(), N.shape
    ([[1.0, 0.0], [0.0, 0.0]], [[2.0]], (2, 1))
    >>> check_problem([[0]], [[1]], [1], [0])
    Traceback (most recent call last):
    ...
    ValueError: R must be positive definite, but its smallest eigenvalue is 0
    """
    A = as_matrix("A", A)
    B = as_matrix("B", B)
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
        N = as_matrix("N", N)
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

    Examples
    --------
    A double integrator must have its position weighted:

    >>> check_detectable([[0, 1], [0, 0]], [[1, 0], [0, 0]])
    >>> check_detectable([[0, 1], [0, 0]], [[0, 0], [0, 1]])
    Traceback (most recent call last):
    ...
    ValueError: Q leaves the mode of A at λ = 0 unweighted ((A, Q) is not detectable): every mode with Re λ >= 0 must be weighted, or the LQR problem has no stabilising solution
    """
    A = as_matrix("A", A)
    Q = as_matrix("Q", Q)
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


def check_dt(name: str, dt, what: str = "the sample interval, s") -> float:
    """A sample interval: a finite number > 0 (the validator of every ``dt`` parameter).

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    dt : float
        The interval, s.
    what : str
        What the interval is, for the message.

    Raises
    ------
    ValueError
        ``name = dt: must be > 0 (what)``.

    Examples
    --------
    >>> check_dt("dt", 0.1)
    0.1
    >>> check_dt("dt", -1, "the controller sample interval, s")
    Traceback (most recent call last):
    ...
    ValueError: dt = -1: must be > 0 (the controller sample interval, s)
    """
    return check_positive(name, dt, what)


def as_interval(dt) -> float:
    """The sample interval ``dt`` as a float: finite and > 0.

    Raises
    ------
    ValueError
        ``sample interval dt must be a finite number > 0, got ...``.

    Examples
    --------
    >>> as_interval(1)
    1.0
    """
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.floating)) or not (
        math.isfinite(dt) and dt > 0
    ):
        raise ValueError(f"sample interval dt must be a finite number > 0, got {dt!r}")
    return float(dt)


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

    Examples
    --------
    The integrator over one second with ``Q = R = 1``: ``x(t) = x₀ + v t`` gives the cost
    ``x₀² + x₀ v + (4/3) v²``, so ``Qd = 1``, ``Nd = 1/2``, ``Rd = 4/3``.

    >>> _, _, Qd, Rd, Nd = vanloan_weights(np.zeros((1, 1)), np.ones((1, 1)), np.eye(1), np.eye(1),
    ...                                    np.zeros((1, 1)), 1.0)
    >>> np.allclose([Qd[0, 0], Nd[0, 0], Rd[0, 0]], [1, 0.5, 4 / 3])
    True
    """
    dt = as_interval(dt)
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


def care_residual(A, B, Q, R, S, N=None) -> float:
    """Relative residual of the continuous Riccati equation.

    ``AᵀS + SA - (SB + N)R⁻¹(BᵀS + Nᵀ) + Q``, in max-abs norm, divided by
    ``max(1, ||Q||, ||AᵀS||)``.

    Examples
    --------
    The integrator ``ẋ = v`` with ``Q = R = 1`` has ``S = 1``:

    >>> care_residual([[0.0]], [[1.0]], [1], [1], np.array([[1.0]]))
    0.0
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

    Examples
    --------
    ``x[k+1] = x[k] + v[k]`` with ``Q = R = 1`` has S equal to the golden ratio:

    >>> dare_residual([[1.0]], [[1.0]], [1], [1], np.array([[(1 + 5 ** 0.5) / 2]])) < 1e-15
    True
    """
    Ad, Bd, Q, R, N = check_problem(Ad, Bd, Q, R, N, require_controllable=False)
    G = Ad.T @ S @ Bd + N
    res = Ad.T @ S @ Ad - S - G @ np.linalg.solve(R + Bd.T @ S @ Bd, G.T) + Q
    return float(np.max(np.abs(res)) / max(1.0, np.max(np.abs(S))))
