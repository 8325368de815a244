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

This module is the linear algebra only, on plain matrices ``A, B, K``; which
loops are analysed, with which model and gain, is :mod:`balloonlqr.design.loops`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .frequency_response import (_check_loop, _pencil, _resolvent_times, _solve, check_omega, loop_response,
                                 loop_responses)

__all__ = [
    "check_omega",
    "frequency_grid",
    "MIN_POINTS_PER_DECADE",
    "min_grid_points",
    "check_frequency_grid",
    "loop_response",
    "loop_responses",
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
]


def db(x):
    """Magnitude in decibels, ``20 log10 x``.

    Examples
    --------
    >>> float(db(10.0)), round(float(db(0.5)), 4)
    (20.0, -6.0206)
    """
    return 20.0 * np.log10(x)


def frequency_grid(omega_min: float, omega_max: float, n: int) -> np.ndarray:
    """``n`` log-spaced frequencies from ``omega_min`` to ``omega_max`` (rad/s).

    Raises
    ------
    ValueError
        Unless ``0 < omega_min < omega_max`` are finite and ``n >= 2`` is an integer.

    Examples
    --------
    >>> frequency_grid(1.0, 100.0, 3).tolist()
    [1.0, 10.0, 100.0]
    >>> frequency_grid(10.0, 1.0, 3)
    Traceback (most recent call last):
    ...
    ValueError: omega_max must exceed omega_min, got 1.0 <= 10.0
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

    Examples
    --------
    >>> min_grid_points(1e-4, 1e3)   # seven decades
    351
    """
    frequency_grid(omega_min, omega_max, 2)
    return int(math.ceil(MIN_POINTS_PER_DECADE * math.log10(omega_max / omega_min))) + 1


def check_frequency_grid(omega_min: float, omega_max: float, n_omega: int, name: str = "n_omega") -> None:
    """Refuse a log grid too coarse to find the minimum of σ(I + L).

    The ends are checked as by :func:`frequency_grid`; ``n_omega`` (the
    parameter ``name``) must reach :func:`min_grid_points`, or the narrow dip
    of the MIMO loops' return difference falls between two frequencies.

    Raises
    ------
    ValueError
        Naming the end or ``name = n_omega`` and the fewest frequencies that work.

    Examples
    --------
    >>> check_frequency_grid(1e-4, 1e3, 4000)
    >>> check_frequency_grid(1e-4, 1e3, 100)
    Traceback (most recent call last):
    ...
    ValueError: n_omega = 100: too coarse a grid: at least 351 frequencies are needed from 0.0001 to 1000 rad/s (50 per decade over 7 decades), or the narrow dip of σ(I + L) is missed (at 5 per decade its minimum comes out up to 0.25 dB too high)
    """
    need = min_grid_points(omega_min, omega_max)
    if isinstance(n_omega, bool) or not isinstance(n_omega, (int, np.integer)):
        raise ValueError(f"{name} = {n_omega!r}: must be an integer number of frequencies")
    if n_omega < need:
        decades = math.log10(omega_max / omega_min)
        raise ValueError(
            f"{name} = {n_omega!r}: too coarse a grid: at least {need} frequencies are needed from "
            f"{omega_min:g} to {omega_max:g} rad/s ({MIN_POINTS_PER_DECADE} per decade over {decades:.3g} "
            "decades), or the narrow dip of σ(I + L) is missed (at 5 per decade its minimum comes out "
            "up to 0.25 dB too high)")


def singular_values(M) -> np.ndarray:
    """Singular values of a stack of square matrices (nω, m, m), in descending order.

    1×1 and 2×2 stacks use a closed form (the eigenvalues of the 2×2 MᴴM),
    larger ones a batched SVD.

    Examples
    --------
    >>> singular_values(np.array([[[3.0, 0.0], [0.0, 4.0j]]])).tolist()
    [[4.0, 3.0]]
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
    """Singular values of the return difference ``I + L(jω)``, Eq. (44). Shape (nω, m).

    Examples
    --------
    ``|1 + L(j)| = |2 - j| = √5`` for ``L(s) = 2/(s + 1)``:

    >>> L = loop_response([[-1.0]], [[1.0]], [[2.0]], [1.0])
    >>> round(float(return_difference_sv(L)[0, 0]) ** 2, 12)
    5.0
    """
    m = L.shape[-1]
    return singular_values(np.eye(m) + L)


def inverse_return_difference_sv(L) -> np.ndarray:
    """Singular values of the inverse return difference ``T = I + L(jω)⁻¹``, Eq. (45).

    Examples
    --------
    ``|1 + 1/L(j)| = |1.5 + 0.5j|`` for ``L(s) = 2/(s + 1)``:

    >>> L = loop_response([[-1.0]], [[1.0]], [[2.0]], [1.0])
    >>> round(float(inverse_return_difference_sv(L)[0, 0]) ** 2, 12)
    2.5
    """
    m = L.shape[-1]
    try:
        Linv = np.linalg.inv(L)
    except np.linalg.LinAlgError:
        raise ValueError("L(jω) is singular at a frequency of the grid; T = I + L⁻¹ is undefined") from None
    return singular_values(np.eye(m) + Linv)


def min_singular_value(sv, omega):
    """The smallest singular value over the grid and the frequency where it occurs.

    Examples
    --------
    >>> min_singular_value([[3.0, 2.0], [3.0, 1.0], [3.0, 1.5]], [1.0, 2.0, 3.0])
    (1.0, 2.0)
    """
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

    Examples
    --------
    The classical guarantees of an LQR loop with ``R = rI`` (s = 1), and the
    Sec. V minimum of -0.9 dB:

    >>> m = lehtomaki_margins(1.0)
    >>> round(m.gain_margin_db[0], 2), m.gain_margin_db[1], round(m.phase_margin_deg, 6)
    (-6.02, inf, 60.0)
    >>> m = lehtomaki_margins(10 ** (-0.9 / 20))
    >>> [round(x, 2) for x in (*m.gain_margin_db, m.phase_margin_deg)]
    [-5.58, 20.14, 53.59]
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

    Examples
    --------
    Halving the input matrix of ``L(s) = 2/(s + 1)`` (``ΔB = B/2``) halves
    the plant at every frequency, ``L_p = -1/2``:

    >>> Lp = multiplicative_error([[-1.0]], [[1.0]], [[2.0]], [[0.0]], [[0.5]], [0.1, 10.0])
    >>> np.round(Lp.real.ravel(), 12).tolist()
    [-0.5, -0.5]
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
    """``G_p⁻¹ G_p* - I`` from the perturbed plant directly, for checking Eq. (51).

    Examples
    --------
    >>> Lp = multiplicative_error_direct([[-1.0]], [[1.0]], [[2.0]], [[-1.0]], [[0.5]], [1.0])
    >>> round(float(Lp.real[0, 0, 0]), 12)
    -0.5
    """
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

    Examples
    --------
    >>> t = robustness_test([[2.0], [1.0]], [[0.5], [0.5]], [1.0, 2.0])
    >>> t.passed, round(t.min_gap_db, 2), t.omega_at_min_gap
    (True, 6.02, 2.0)
    """
    w = check_omega(omega)
    gap = db(np.asarray(sv_T)[:, -1]) - db(np.asarray(sv_Lp)[:, 0])
    k = int(np.argmin(gap))
    return RobustnessTest(bool(np.all(gap > 0)), float(gap[k]), float(w[k]))
