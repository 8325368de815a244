"""Singular-value robustness analysis of Sec. IV: Eqs. (44)-(51).

The loop is broken at the plant input: with state feedback ``v = -Kx`` the
loop transfer matrix is ``L(s) = K (sI - A)⁻¹ B`` (m×m).  From it:

* the return difference ``I + L`` (Eq. (44)), whose smallest singular value
  gives guaranteed gain and phase margins by the formulas of Lehtomaki et al.
  (the paper's Ref. 9), :func:`lehtomaki_margins`;
* the inverse return difference ``T = I + L⁻¹`` (Eq. (45)), whose smallest
  singular value bounds the multiplicative plant error that the loop
  tolerates (Eq. (46));
* the multiplicative error ``L_p`` of a parameter change ``ΔA, ΔB``
  (Eqs. (47)-(51)), :func:`multiplicative_error`.

Frequency responses are computed for the whole grid at once: one batched
linear solve and one batched SVD, no Python loop over frequencies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

__all__ = [
    "check_omega",
    "frequency_grid",
    "MIN_POINTS_PER_DECADE",
    "min_grid_points",
    "loop_response",
    "singular_values",
    "return_difference_sv",
    "inverse_return_difference_sv",
    "lehtomaki_margins",
    "Margins",
    "min_singular_value",
    "multiplicative_error",
    "multiplicative_error_direct",
    "RobustnessTest",
    "robustness_test",
    "db",
    "LOOP_MODELS",
    "Loop",
    "check_loop_model",
    "build_loop",
    "analyse",
    "disk_margins",
    "summary",
]


def db(x):
    """Magnitude in decibels, ``20 log10 x``."""
    return 20.0 * np.log10(x)


def check_omega(omega) -> np.ndarray:
    """Validate a frequency grid (rad/s): non-empty, 1-D, finite and > 0.

    ω = 0 is refused because the design loops contain integrators, so
    ``(jωI - A)`` is singular there and L is infinite.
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


def frequency_grid(omega_min: float, omega_max: float, n: int) -> np.ndarray:
    """``n`` log-spaced frequencies from ``omega_min`` to ``omega_max`` (rad/s).

    Raises
    ------
    ValueError
        Unless ``0 < omega_min < omega_max`` are finite and ``n >= 2`` is an integer.
    """
    for name, v in (("omega_min", omega_min), ("omega_max", omega_max)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v <= 0:
            raise ValueError(
                f"{name} must be a finite frequency > 0 rad/s, got {v!r}"
                + (" (at ω = 0 the loop's integrators make L infinite)" if v == 0 else "")
            )
    if omega_max <= omega_min:
        raise ValueError(f"omega_max must exceed omega_min, got {omega_max!r} <= {omega_min!r}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f"the number of frequencies must be an integer >= 2, got {n!r}")
    return np.logspace(np.log10(omega_min), np.log10(omega_max), int(n))


#: Fewest log-spaced frequencies per decade that resolve the minimum of
#: σ(I + L).  The dip of the MIMO loops' return difference near their
#: crossover is narrow: over the loops and loop models of the singular-value
#: chapter, and grids shifted within a grid step, the minimum found on a
#: grid overestimates the dense-grid value by up to 0.25 dB at 5 points per
#: decade, 0.009 dB at 30 and 0.0017 dB at 50.  The chapter prints the
#: minimum to 0.01 dB, so 50 points per decade keep it exact to the digits shown.
MIN_POINTS_PER_DECADE = 50


def min_grid_points(omega_min: float, omega_max: float) -> int:
    """The fewest frequencies for a log grid from ``omega_min`` to ``omega_max`` (rad/s).

    :data:`MIN_POINTS_PER_DECADE` per decade, plus one; the frequencies are
    checked as by :func:`frequency_grid`.
    """
    frequency_grid(omega_min, omega_max, 2)
    return int(math.ceil(MIN_POINTS_PER_DECADE * math.log10(omega_max / omega_min))) + 1


def _pencil(A, w):
    """The stack ``jωI - A`` over the grid, shape (nω, n, n)."""
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    M = np.empty((w.size, n, n), dtype=complex)
    M[:] = -A
    idx = np.arange(n)
    M[:, idx, idx] += 1j * w[:, None]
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
    """``(jωI - H)⁻¹ Bh`` for all ω, with H upper Hessenberg (Laub, 1981).

    Gaussian elimination with partial pivoting between adjacent rows, which is
    all a Hessenberg matrix needs, then back substitution: O(n²) work per
    frequency instead of O(n³).  The frequency is the last, contiguous axis,
    so every step is one vectorised operation over the whole grid.

    Returns
    -------
    ndarray, shape (nω, n, m)
    """
    n, m = Bh.shape
    N = w.size
    M = np.empty((n, n + m, N), dtype=complex)
    M[:, :n, :] = -H[:, :, None]
    M[:, n:, :] = Bh[:, :, None]
    idx = np.arange(n)
    M[idx, idx, :] += 1j * w
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(n - 1):
            top, bot = M[k, k:, :], M[k + 1, k:, :]
            swap = np.abs(bot[0]) > np.abs(top[0])
            new_top = np.where(swap, bot, top)
            new_bot = np.where(swap, top, bot)
            new_bot -= (new_bot[0] / new_top[0]) * new_top
            M[k, k:, :], M[k + 1, k:, :] = new_top, new_bot
        X = np.empty((n, m, N), dtype=complex)
        for k in range(n - 1, -1, -1):
            rhs = M[k, n:, :] - np.einsum("jw,jmw->mw", M[k, k + 1:n, :], X[k + 1:])
            X[k] = rhs / M[k, k, :]
    if not np.all(np.isfinite(X)):
        raise ValueError("(jωI - A) is singular at a frequency of the grid: "
                         "A has an eigenvalue on the imaginary axis there")
    return np.moveaxis(X, -1, 0)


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
    """
    A, B, K = _check_loop(A, B, K)
    w = check_omega(omega)
    # Balance first (a diagonal similarity, exact in floating point): the motor
    # and gondola time scales differ by six decades, and without it the
    # orthogonal Hessenberg reduction loses relative accuracy.
    Ab, (scale, perm) = sla.matrix_balance(A, permute=False, separate=True)
    H, U = sla.hessenberg(Ab, calc_q=True)
    return ((K * scale) @ U) @ _hessenberg_solve(H, U.T @ (B / scale[:, None]), w)


def singular_values(M) -> np.ndarray:
    """Singular values of a stack of square matrices (nω, m, m), in descending order.

    1×1 and 2×2 stacks use a closed form (the eigenvalues of the 2×2 MᴴM),
    larger ones a batched SVD.
    """
    M = np.asarray(M)
    if M.shape[-2:] == (1, 1):
        return np.abs(M[..., 0])
    if M.shape[-2:] == (2, 2):
        # Eigenvalues of the Hermitian G = MᴴM = [[p, r], [r*, q]]: the
        # discriminant ((p - q)/2)² + |r|² is a sum of squares, so nothing
        # cancels when the singular values are close; the smaller one comes
        # from |det M| = σ_max σ_min.
        a, b, c, d = M[..., 0, 0], M[..., 0, 1], M[..., 1, 0], M[..., 1, 1]
        p = np.abs(a) ** 2 + np.abs(c) ** 2
        q = np.abs(b) ** 2 + np.abs(d) ** 2
        r = np.conj(a) * b + np.conj(c) * d
        smax = np.sqrt(0.5 * (p + q) + np.hypot(0.5 * (p - q), np.abs(r)))
        det = np.abs(a * d - b * c)
        with np.errstate(divide="ignore", invalid="ignore"):
            smin = np.where(smax > 0, det / smax, 0.0)
        return np.stack([smax, smin], axis=-1)
    return np.linalg.svd(M, compute_uv=False)


def return_difference_sv(L) -> np.ndarray:
    """Singular values of the return difference ``I + L(jω)``, Eq. (44). Shape (nω, m)."""
    m = L.shape[-1]
    return singular_values(np.eye(m) + L)


def inverse_return_difference_sv(L) -> np.ndarray:
    """Singular values of the inverse return difference ``T = I + L(jω)⁻¹``, Eq. (45)."""
    m = L.shape[-1]
    try:
        Linv = np.linalg.inv(L)
    except np.linalg.LinAlgError:
        raise ValueError("L(jω) is singular at a frequency of the grid; T = I + L⁻¹ is undefined") from None
    return singular_values(np.eye(m) + Linv)


def min_singular_value(sv, omega):
    """The smallest singular value over the grid and the frequency where it occurs."""
    w = check_omega(omega)
    smin = np.asarray(sv)[:, -1]
    k = int(np.argmin(smin))
    return float(smin[k]), float(w[k])


@dataclass(frozen=True)
class Margins:
    """Guaranteed multiloop margins from ``s = min σ(I + L)`` (Lehtomaki et al., Ref. 9).

    Attributes
    ----------
    s : float
        Smallest singular value of the return difference.
    gain_margin : tuple of float
        ``(1/(1+s), 1/(1-s))`` as factors; the upper is ``inf`` when s >= 1.
    gain_margin_db : tuple of float
        The same in dB.
    phase_margin_deg : float
        ``2 asin(s/2)`` in degrees (180 when s >= 2).
    """

    s: float
    gain_margin: tuple
    gain_margin_db: tuple
    phase_margin_deg: float


#: ``s`` this close below 1 counts as 1.  A scalar-R LQR loop reaches its
#: guaranteed ``s = 1`` only as ω → ∞, where round-off leaves the computed
#: minimum a few units of 1e-16 below 1; ``1/(1 - s)`` would turn that noise
#: into a meaningless finite "upper gain margin" of hundreds of dB.
UNIT_ATOL = 1e-9


def lehtomaki_margins(s: float) -> Margins:
    """Gain and phase margins guaranteed by ``σ(I + L) >= s`` at all frequencies.

    Simultaneous, independent gain changes in every loop within
    ``[1/(1+s), 1/(1-s)]`` and phase changes within ``±2 asin(s/2)`` keep the
    loop stable (Lehtomaki, Sandell and Athans, the paper's Ref. 9; the paper
    quotes them in Sec. V).  For ``s >= 1`` the upper gain margin is
    infinite, so an LQR design with ``R = rI`` (s >= 1) has the familiar
    ``(-6 dB, ∞)`` and ±60°.  An ``s`` within :data:`UNIT_ATOL` below 1 is
    taken as 1 for the upper gain margin.

    Parameters
    ----------
    s : float
        Minimum singular value of ``I + L``, > 0.
    """
    s = float(s)
    if not np.isfinite(s) or s <= 0:
        raise ValueError(f"s = min σ(I + L) must be finite and > 0, got {s!r}")
    low = 1.0 / (1.0 + s)
    high = 1.0 / (1.0 - s) if s < 1.0 - UNIT_ATOL else np.inf
    pm = 180.0 if s >= 2 else float(np.degrees(2.0 * np.arcsin(s / 2.0)))
    return Margins(s, (low, high), (float(db(low)), float(db(high)) if np.isfinite(high) else np.inf), pm)


def _check_delta(A, B, dA, dB):
    dA = np.asarray(dA, dtype=float)
    dB = np.asarray(dB, dtype=float)
    if dA.shape != A.shape:
        raise ValueError(f"ΔA must have the shape of A {A.shape}, got {dA.shape}")
    if dB.shape != B.shape:
        raise ValueError(f"ΔB must have the shape of B {B.shape}, got {dB.shape}")
    return dA, dB


def multiplicative_error(A, B, K, dA, dB, omega) -> np.ndarray:
    """Multiplicative error ``L_p(jω)`` of a parameter change, Eq. (51).

    The perturbed plant of Eq. (48) is ``C[ψ⁻¹ + ΔA]⁻¹(B - ΔB)`` with
    ``ψ = (sI - A)⁻¹``, i.e. ``A* = A - ΔA`` and ``B* = B - ΔB``.  With the
    matrix inversion lemma, Eq. (49), ``G_p* = G_p (I + L_p)`` where

    ``L_p = -G_p⁻¹ C ψ [ΔB + ΔA (I + ψΔA)⁻¹ ψ B - ΔA (I + ψΔA)⁻¹ ψ ΔB]``,

    whose largest singular value is Eq. (51).  The output map is the gain,
    ``C = K``, so that ``G_p = KψB`` is the square loop transfer matrix.

    Returns
    -------
    ndarray, shape (nω, m, m)
    """
    A, B, K = _check_loop(A, B, K)
    dA, dB = _check_delta(A, B, dA, dB)
    w = check_omega(omega)
    n = A.shape[0]
    M = _pencil(A, w)                             # ψ⁻¹ = jωI - A
    psiB = _solve(M, B)                           # ψB
    psidA = _solve(M, dA)                         # ψΔA
    psidB = _solve(M, dB)                         # ψΔB
    X = np.linalg.solve(np.eye(n) + psidA, psiB - psidB)   # (I + ψΔA)⁻¹ ψ(B - ΔB)
    bracket = dB + dA @ X                         # ΔB + ΔA(I+ψΔA)⁻¹ψB - ΔA(I+ψΔA)⁻¹ψΔB
    Gp = K @ psiB
    return -np.linalg.solve(Gp, K @ _solve(M, bracket))


def multiplicative_error_direct(A, B, K, A_star, B_star, omega) -> np.ndarray:
    """``G_p⁻¹ G_p* - I`` from the perturbed plant directly, for checking Eq. (51)."""
    A, B, K = _check_loop(A, B, K)
    A_star, B_star = _check_loop(A_star, B_star, K)[:2]
    w = check_omega(omega)
    Gp = K @ _resolvent_times(A, B, w)
    Gs = K @ _resolvent_times(A_star, B_star, w)
    return np.linalg.solve(Gp, Gs) - np.eye(B.shape[1])


@dataclass(frozen=True)
class RobustnessTest:
    """Outcome of the test of Eq. (46), ``σ̄(L_p) < σ(T)`` at every frequency.

    Attributes
    ----------
    passed : bool
    min_gap_db : float
        Smallest ``20 log10(σ(T) / σ̄(L_p))`` over the grid (> 0 when passed).
    omega_at_min_gap : float
        Where it occurs, rad/s.
    """

    passed: bool
    min_gap_db: float
    omega_at_min_gap: float


def robustness_test(sv_T, sv_Lp, omega) -> RobustnessTest:
    """Eq. (46): stability is guaranteed if ``σ̄(L_p(jω)) < σ(T(jω))`` for all ω.

    Parameters
    ----------
    sv_T : ndarray (nω, m)
        Singular values of T, descending.
    sv_Lp : ndarray (nω, m)
        Singular values of L_p, descending.
    omega : array_like
        The grid.
    """
    w = check_omega(omega)
    gap = db(np.asarray(sv_T)[:, -1]) - db(np.asarray(sv_Lp)[:, 0])
    k = int(np.argmin(gap))
    return RobustnessTest(bool(np.all(gap > 0)), float(gap[k]), float(w[k]))


#: Loop models compared in the singular-value chapter.
#:
#: ``"design"``: the motor-free design model with its own LQR gains (Table 2);
#: ``"motor"``: the model with motor dynamics (Eqs. (38)-(40) as printed) with
#: its own LQR gains (zero weight on the motor states); ``"design_gains_on_motor"``:
#: the Table 2 gains, with zero gain on the motor states, applied to the model
#: with motor dynamics.
LOOP_MODELS = ("design", "motor", "design_gains_on_motor")


@dataclass(frozen=True)
class Loop:
    """A state-feedback loop for analysis: plant ``(A, B)``, gain K, and how it was built."""

    loop: str
    loop_model: str
    A: np.ndarray
    B: np.ndarray
    K: np.ndarray
    states: tuple
    inputs: tuple


def check_loop_model(loop_model: str) -> str:
    """Return ``loop_model`` if it is one of :data:`LOOP_MODELS`, else raise ValueError naming it."""
    if loop_model not in LOOP_MODELS:
        raise ValueError(f"loop_model must be one of {LOOP_MODELS}, got {loop_model!r}")
    return loop_model


def build_loop(loop: str, loop_model: str, params, Q_diag, R_diag) -> Loop:
    """Plant and gain of one of :data:`LOOP_MODELS` for a loop of Eqs. (38)-(40).

    Parameters
    ----------
    loop : {"mimo", "siso", "elevation"}
    loop_model : one of :data:`LOOP_MODELS`
    params : BalloonParams
        Plant parameters, for the plant and for the LQR design.
    Q_diag, R_diag : sequence of float
        LQR weights on the motor-free states (the motor states get zero weight).
    """
    from . import models, synthesis

    check_loop_model(loop_model)
    free = models.design_model(loop, params, motor=False)
    full = models.design_model(loop, params, motor=True)
    n, nf = free.nstates, full.nstates
    if loop_model == "design":
        K, _, _ = synthesis.lqr(free, Q_diag, R_diag)
        sys_ = free
    else:
        sys_ = full
        if loop_model == "motor":
            Q = np.zeros((nf, nf))
            Q[:n, :n] = synthesis.as_weight("Q", Q_diag, n)
            K, _, _ = synthesis.lqr(full, Q, R_diag)
        else:
            K5, _, _ = synthesis.lqr(free, Q_diag, R_diag)
            K = np.hstack([K5, np.zeros((K5.shape[0], nf - n))])
    return Loop(loop, loop_model, np.asarray(sys_.A), np.asarray(sys_.B), np.asarray(K),
                tuple(sys_.state_labels), tuple(sys_.input_labels))


def analyse(lp: Loop, omega, perturbed_params=None) -> dict:
    """Singular values, margins and (optionally) the Eq. (46) test for one loop.

    Parameters
    ----------
    lp : Loop
    omega : array_like
        Frequency grid, rad/s.
    perturbed_params : BalloonParams, optional
        Off-nominal plant for the error model of Eq. (51); the gain stays
        the nominal one.

    Returns
    -------
    dict
        ``omega``, ``sv_return_difference``, ``sv_inverse_return_difference``,
        ``min_sv``, ``omega_at_min``, ``margins`` (:class:`Margins`) and, with
        ``perturbed_params``, ``sv_error`` and ``test`` (:class:`RobustnessTest`).
    """
    from . import models

    w = check_omega(omega)
    L = loop_response(lp.A, lp.B, lp.K, w)
    sv_rd = return_difference_sv(L)
    sv_T = inverse_return_difference_sv(L)
    smin, wmin = min_singular_value(sv_rd, w)
    out = {
        "omega": w,
        "sv_return_difference": sv_rd,
        "sv_inverse_return_difference": sv_T,
        "min_sv": smin,
        "omega_at_min": wmin,
        "margins": lehtomaki_margins(smin),
    }
    if perturbed_params is not None:
        motor = lp.loop_model != "design"
        star = models.design_model(lp.loop, perturbed_params, motor=motor)
        Lp = multiplicative_error(lp.A, lp.B, lp.K, lp.A - star.A, lp.B - star.B, w)
        sv_Lp = singular_values(Lp)
        out["sv_error"] = sv_Lp
        out["test"] = robustness_test(sv_T, sv_Lp, w)
    return out


def disk_margins(lp: Loop, omega, skew: float = 0.0) -> dict:
    """Disk margins of the loop broken at the plant input, via :func:`control.disk_margins`.

    A less conservative, modern companion to :func:`lehtomaki_margins`: the
    disk of simultaneous gain and phase changes, in every loop at once, that
    the loop tolerates.  ``skew = 0`` is the balanced disk; ``skew = +1``
    uses the sensitivity and, for one loop, equals the σ-based margins.
    MIMO loops need slycot (a structured singular value).

    Returns
    -------
    dict
        ``alpha`` (disk size), ``gain_margin_db`` as ``[low, high]`` and
        ``phase_margin_deg``, ``skew``.
    """
    import control as ct

    w = check_omega(omega)
    alpha, dgm, dpm = ct.disk_margins(ct.ss(lp.A, lp.B, lp.K, 0), w, skew=skew)
    alpha, dgm, dpm = float(alpha), float(dgm), float(dpm)
    # gain interval of the disk: [(1 - a(1-σ)/2) / (1 + a(1+σ)/2), (1 + a(1-σ)/2) / (1 - a(1+σ)/2)]
    lo = (1 - alpha * (1 - skew) / 2) / (1 + alpha * (1 + skew) / 2)
    den = 1 - alpha * (1 + skew) / 2
    hi = (1 + alpha * (1 - skew) / 2) / den if den > 0 else np.inf
    return {"alpha": alpha, "skew": float(skew),
            "gain_margin_db": [float(db(lo)), float(db(hi)) if np.isfinite(hi) else np.inf],
            "phase_margin_deg": dpm, "control_gain_margin_db": dgm}


def summary(result: dict, loop_model: str) -> dict:
    """The scalar results of :func:`analyse`, under the results-JSON key names."""
    m = result["margins"]
    out = {
        "loop_model": loop_model,
        "min_sv_return_difference": result["min_sv"],
        "min_sv_return_difference_db": float(db(result["min_sv"])),
        "omega_at_min_rad_s": result["omega_at_min"],
        "gain_margin_db": list(m.gain_margin_db),
        "phase_margin_deg": m.phase_margin_deg,
    }
    if "test" in result:
        out.update({
            "robustness_test_passed": result["test"].passed,
            "min_gap_db": result["test"].min_gap_db,
            "omega_at_min_gap_rad_s": result["test"].omega_at_min_gap,
        })
    return out
