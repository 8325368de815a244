"""Loop frequency responses ``L(jω) = K (jωI - A)⁻¹ B``, of one plant or of a batch, on a frequency grid.

The workhorse of the singular-value analysis (:mod:`balloonlqr.design.robustness`) and of the batched
Eq. (46) test (:mod:`balloonlqr.design.eq46`): each plant is balanced and reduced to Hessenberg form, then
the solves at every frequency (and of every plant of a batch) run as one vectorised elimination
(Laub, 1981).  The dense solves of the multiplicative error of Eqs. (47)-(51) share the pencil helpers.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["check_omega", "loop_response", "loop_responses"]


def check_omega(omega) -> np.ndarray:
    """Validate a frequency grid (rad/s): non-empty, 1-D, finite and > 0.

    ω = 0 is refused because the design loops contain integrators, so
    ``(jωI - A)`` is singular there and L is infinite.

    Examples
    --------
    >>> check_omega(2.0).tolist()
    [2.0]
    >>> check_omega([0.0, 1.0])
    Traceback (most recent call last):
    ...
    ValueError: omega must be > 0, got 0.0: at ω = 0 the loop's integrators make (jωI - A) singular and L infinite
    """
    try:
        w = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"omega must be an array of frequencies in rad/s, got {omega!r}") from None
    w = np.atleast_1d(w)
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"omega must be a non-empty 1-D array of frequencies, got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError("omega must hold finite frequencies")
    if np.any(w <= 0):
        bad = float(w[w <= 0][0])
        raise ValueError(
            f"omega must be > 0, got {bad!r}: at ω = 0 the loop's integrators make "
            "(jωI - A) singular and L infinite"
        )
    return w


def _pencil(A, w):
    """The stack ``jωI - A`` over the grid: A (n, n) and w (N,) give (N, n, n); a stack A (P, n, n) with
    w (P, N), each plant's own frequencies, gives (P, N, n, n)."""
    A = np.asarray(A, dtype=float)
    n = A.shape[-1]
    M = np.empty((*np.shape(w), n, n), dtype=complex)
    M[:] = -A[..., None, :, :]
    idx = np.arange(n)
    M[..., idx, idx] += 1j * np.asarray(w)[..., None]
    return M


def _solve(M, R):
    """``M⁻¹ R`` for a stack M and a matrix or stack R."""
    R = np.asarray(R)
    if R.ndim == 2:
        R = np.broadcast_to(R.astype(complex), (M.shape[0], *R.shape))
    try:
        return np.linalg.solve(M, R)
    except np.linalg.LinAlgError:
        raise ValueError("(jωI - A) is singular at a frequency of the grid: "
                         "A has an eigenvalue on the imaginary axis there") from None


def _resolvent_times(A, B, w):
    """``(jωI - A)⁻¹ B`` for every ω of the grid, shape (nω, n, m)."""
    return _solve(_pencil(A, w), np.asarray(B, dtype=float))


def _check_loop(A, B, K):
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    K = np.atleast_2d(np.asarray(K, dtype=float))
    n = A.shape[0]
    if A.ndim != 2 or A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    if B.ndim != 2 or B.shape[0] != n:
        raise ValueError(f"B must have {n} rows to match A, got shape {B.shape}")
    if K.shape != (B.shape[1], n):
        raise ValueError(f"K must be {B.shape[1]}x{n} to match A and B, got shape {K.shape}")
    return A, B, K


def _hessenberg_solve(H, Bh, w):
    """``(jωI - H_p)⁻¹ Bh_p`` for every plant p and each of its frequencies, with H_p upper Hessenberg (Laub, 1981).

    Gaussian elimination with partial pivoting between adjacent rows, which is
    all a Hessenberg matrix needs, then back substitution: O(n²) work per
    frequency instead of O(n³).  The plants and their frequencies are the
    last, contiguous axis, so every step is one vectorised operation over all
    of them; each (plant, frequency) pair goes through the same arithmetic as
    it would alone.  H (P, n, n), Bh (P, n, m), w (P, N); returns (P, N, n, m).
    """
    P, N = w.shape
    n, m = Bh.shape[1:]
    M = np.empty((n, n + m, P, N), dtype=complex)
    M[:, :n] = -np.moveaxis(H, 0, -1)[..., None]
    M[:, n:] = np.moveaxis(Bh, 0, -1)[..., None]
    idx = np.arange(n)
    M[idx, idx] += 1j * w
    M = M.reshape(n, n + m, P * N)
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(n - 1):
            top, bot = M[k, k:, :], M[k + 1, k:, :]
            swap = np.abs(bot[0]) > np.abs(top[0])
            new_top = np.where(swap, bot, top)
            new_bot = np.where(swap, top, bot)
            new_bot -= (new_bot[0] / new_top[0]) * new_top
            M[k, k:, :], M[k + 1, k:, :] = new_top, new_bot
        X = np.empty((n, m, P * N), dtype=complex)
        for k in range(n - 1, -1, -1):
            rhs = M[k, n:, :] - np.einsum("jw,jmw->mw", M[k, k + 1:n, :], X[k + 1:])
            X[k] = rhs / M[k, k, :]
    if not np.all(np.isfinite(X)):
        raise ValueError("(jωI - A) is singular at a frequency of the grid: "
                         "A has an eigenvalue on the imaginary axis there")
    return np.moveaxis(X.reshape(n, m, P, N), (2, 3), (0, 1))


def _hessenberg_forms(A, B, K):
    """Each plant balanced (a diagonal similarity ``s``, exact in floating point: the time scales differ by six
    decades, and the orthogonal reduction would lose relative accuracy) and reduced to Hessenberg form:
    ``(H, U^T B/s, (K s) U)``, stacked over plants.

    The LAPACK calls of :func:`scipy.linalg.matrix_balance` and :func:`scipy.linalg.hessenberg` (xGEBAL,
    xGEHRD, xORGHR), made directly: the same numbers, without the wrappers' checks, which cost more than
    the factorisations of these small matrices (thousands of plants in a Monte Carlo chunk).
    """
    n = A.shape[1]
    if n <= 2:                                          # already Hessenberg; the wrappers' shortcut
        return _hessenberg_forms_scipy(A, B, K)
    gebal, gehrd, orghr = sla.lapack.dgebal, sla.lapack.dgehrd, sla.lapack.dorghr
    lwork = int(sla.lapack.dgehrd_lwork(n, lo=0, hi=n - 1)[0])
    lwork_q = int(sla.lapack.dorghr_lwork(n, lo=0, hi=n - 1)[0])
    H, Bh, Kh = np.empty_like(A), np.empty_like(B), np.empty((A.shape[0], *np.shape(K)))
    for p, (a, b) in enumerate(zip(A, B)):
        ab, lo, hi, ps, info = gebal(a, scale=1, permute=0)
        scale = np.ones(n)
        scale[lo:hi + 1] = ps[lo:hi + 1]
        ab, lo, hi, _, info2 = gebal(ab, permute=0)
        hq, tau, info3 = gehrd(ab, lo=lo, hi=hi, lwork=lwork, overwrite_a=1)
        H[p] = np.triu(hq, -1)
        u, info4 = orghr(a=hq, tau=tau, lo=lo, hi=hi, lwork=lwork_q, overwrite_a=1)
        if min(info, info2, info3, info4) < 0:
            raise ValueError("LAPACK failed to reduce the plant to Hessenberg form")
        Bh[p] = u.T @ (b / scale[:, None])
        Kh[p] = (K * scale) @ u
    return H, Bh, Kh


def _hessenberg_forms_scipy(A, B, K):
    """:func:`_hessenberg_forms` through SciPy's wrappers (matrices of order 1 and 2)."""
    H, Bh, Kh = [], [], []
    for a, b in zip(A, B):
        ab, (scale, _) = sla.matrix_balance(a, permute=False, separate=True)
        h, u = sla.hessenberg(ab, calc_q=True)
        H.append(h)
        Bh.append(u.T @ (b / scale[:, None]))
        Kh.append((K * scale) @ u)
    return np.array(H), np.array(Bh), np.array(Kh)


def loop_response(A, B, K, omega) -> np.ndarray:
    """Loop transfer matrix broken at the plant input, ``L(jω) = K (jωI - A)⁻¹ B``.

    Parameters
    ----------
    A, B : array_like
        Plant (n×n, n×m).
    K : array_like
        State-feedback gain (m×n), ``v = -Kx``.
    omega : array_like
        Frequencies, rad/s (> 0).

    Returns
    -------
    ndarray, shape (nω, m, m)

    Examples
    --------
    A first-order loop, ``L(s) = 2/(s + 1)``, so ``L(j) = 1 - j``:

    >>> L = loop_response([[-1.0]], [[1.0]], [[2.0]], [1.0])
    >>> L.shape, complex(np.round(L[0, 0, 0], 12))
    ((1, 1, 1), (1-1j))
    """
    A, B, K = _check_loop(A, B, K)
    w = check_omega(omega)
    return loop_responses(A[None], B[None], K, w[None])[0]


#: Below this frequency (rad/s) the loop responses are solved on the plant itself, not on its Hessenberg form.
#: The orthogonal reduction's backward error is about ε‖A‖ ≈ 1e-8 for these time scales, which moves the
#: integrators' zero eigenvalues by as much: at ω = 1e-7 rad/s the Eq. (46) margin of a Monte Carlo stress
#: sample was 0.05 dB off, and from 1e-8 on it was meaningless (-4.7 dB against the converged +8.49 dB that
#: LU on the plant gives; at 1e-6 they agree to 6e-4 dB, at 1e-5 to round-off).
LOW_OMEGA = 1e-5


def loop_responses(A, B, K, omega) -> np.ndarray:
    """:func:`loop_response` of a batch of plants with one gain, in one vectorised solve.

    Each plant is balanced and reduced on its own, then the solves of all plants at all their
    frequencies run together (:func:`_hessenberg_solve`): to the last bit what :func:`loop_response`
    returns for each plant alone.

    Parameters
    ----------
    A, B : array_like
        The plants, shape (P, n, n) and (P, n, m).
    K : array_like
        State-feedback gain (m×n), the same for every plant.
    omega : array_like
        Frequencies, rad/s (> 0): shape (N,), the same for every plant, or (P, N), each plant's own.

    Returns
    -------
    ndarray, shape (P, N, m, m)

    Examples
    --------
    Two first-order loops, ``2/(s + 1)`` and ``2/(s + 2)``, at ω = 1 and 2:

    >>> L = loop_responses([[[-1.0]], [[-2.0]]], [[[1.0]], [[1.0]]], [[2.0]], [1.0, 2.0])
    >>> L.shape, bool(np.allclose(L[1, :, 0, 0], 2 / (np.array([1j, 2j]) + 2)))
    ((2, 2, 1, 1), True)
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if A.ndim != 3 or B.ndim != 3 or B.shape[0] != A.shape[0]:
        raise ValueError(f"A and B must be stacks (P, n, n) and (P, n, m), got shapes {A.shape} and {B.shape}")
    K = _check_loop(A[0], B[0], K)[2]
    w = np.asarray(omega, dtype=float)
    w = check_omega(w)[None].repeat(A.shape[0], 0) if w.ndim == 1 else check_omega(w.ravel()).reshape(w.shape)
    if w.shape[0] != A.shape[0]:
        raise ValueError(f"omega must have one row per plant ({A.shape[0]}), got shape {w.shape}")
    low = w < LOW_OMEGA
    if not low.any():
        H, Bh, Kh = _hessenberg_forms(A, B, K)
        return Kh[:, None] @ _hessenberg_solve(H, Bh, w)
    out = np.empty((*w.shape, K.shape[0], B.shape[2]), dtype=complex)
    high = ~low.any(axis=0)                             # the frequencies above the threshold for every plant
    if high.any():
        H, Bh, Kh = _hessenberg_forms(A, B, K)
        out[:, high] = Kh[:, None] @ _hessenberg_solve(H, Bh, np.ascontiguousarray(w[:, high]))
    M = _pencil(A, w[:, ~high])                         # the low ones by LU on the plants (LOW_OMEGA), batched
    out[:, ~high] = K @ _solve(M, np.broadcast_to(B[:, None].astype(complex), (*M.shape[:2], *B.shape[1:])))
    return out
