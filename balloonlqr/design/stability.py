"""The true stability region of the perturbed loops, the Eq. (46) region, and μ.

Sec. V of the paper judges robustness to the motor parameters by the test of
Eq. (46), a sufficient condition only.  This module computes what the test
approximates, for a loop of :mod:`balloonlqr.design.loops` whose gain ``K`` stays the
nominal one while the plant's friction coefficients and motor constants are
varied by relative amounts ``(δ_f, δ_k)``:

* the perturbed closed loop ``A_cl(δ) = A* - B* K`` and its largest real
  eigenvalue, vectorised over a grid of variations (:func:`max_real_eigenvalue`,
  :func:`stability_map`);
* the Eq. (46) test at each point of a grid (:func:`eq46_map`);
* μ of the loop's linear fractional transformation (:mod:`balloonlqr.design.lft`
  builds it, :mod:`balloonlqr.design.mu` bounds it);
* the boxes ``|δ_f| <= k, |δ_k| <= k`` that each certifies: ``k_mu`` (μ),
  ``k_eq46`` (Eq. (46) on a grid of the box) and ``k_exact`` (eigenvalues on a
  grid of the box), :func:`certified_boxes`.

The perturbed closed loop is affine in the variations,
``A_cl(δ) = A_0 + Σ_j δ_j E_j`` (:func:`balloonlqr.design.lft.parametric_loop`).
Each motor's parameter is its own block (see :mod:`balloonlqr.design.mu`);
:func:`k_exact_independent` is the exact box of the set μ then certifies.

Every function takes either the loop's :class:`~balloonlqr.design.lft.ParametricLoop` and arrays of
variations, or a batch of plants (:func:`closed_loop_max_real`,
:func:`eq46_plant_gaps`), as the Monte Carlo study's samples are.
"""

from __future__ import annotations

import itertools
import math
from typing import Sequence

import numpy as np

from ..model.params import BalloonParams
from . import robustness as rb
from .eq46 import EQ46_REFINE_BELOW_DB, eq46_plant_gaps
from .lft import ParametricLoop, closed_loop_matrices, parametric_loop
from .loops import LoopTransfer
from .mu import MU_COMPLEX_FRACTION, k_mu, mu_peak, mu_upper_bound

__all__ = [
    "BISECTION_TOL", "per_decade_grid", "spectral_abscissa", "closed_loop_max_real", "closed_loop_matrix",
    "max_real_eigenvalue", "check_grid", "variation_grid", "stability_map", "EQ46_REFINE_BELOW_DB", "eq46_plant_gaps",
    "varied_plants",
    "eq46_gaps", "eq46_map", "MU_COMPLEX_FRACTION", "mu_upper_bound", "mu_peak", "bisect_box",
    "k_exact", "k_exact_independent", "k_eq46", "k_mu", "certified_boxes",
]

#: Width of the final bracket of every box-size bisection: k is known to this
#: absolute accuracy, and is reported as the lower end of the bracket, rounded
#: down to 4 decimals.
BISECTION_TOL = 1e-4


def per_decade_grid(omega_min: float, omega_max: float, points_per_decade: int) -> np.ndarray:
    """Log-spaced frequencies from ``omega_min`` to ``omega_max`` (rad/s), ``points_per_decade`` a decade.

    The grid of the μ bound and of the Monte Carlo study's Eq. (46) test:
    ``round(points_per_decade · log10(omega_max / omega_min)) + 1`` points, both
    ends included (checked as by :func:`~balloonlqr.design.robustness.frequency_grid`).

    Examples
    --------
    >>> w = per_decade_grid(1e-2, 1e2, 5)
    >>> w.size, float(w[0]), float(w[-1])
    (21, 0.01, 100.0)
    >>> float(w[5])
    0.1
    """
    rb.frequency_grid(omega_min, omega_max, 2)
    n = int(round(points_per_decade * math.log10(omega_max / omega_min))) + 1
    return rb.frequency_grid(omega_min, omega_max, n)


def spectral_abscissa(A) -> np.ndarray:
    """Largest real part of the eigenvalues of each matrix of a stack ``A`` (..., n, n): stable where < 0.

    Examples
    --------
    >>> spectral_abscissa(np.array([[[-1.0, 5.0], [0.0, -2.0]], [[0.0, 1.0], [-1.0, 0.0]]])).tolist()
    [-1.0, 0.0]
    """
    return np.linalg.eigvals(A).real.max(axis=-1)


def closed_loop_max_real(lp: LoopTransfer, plants: Sequence[BalloonParams]) -> np.ndarray:
    """Largest real part of the eigenvalues of ``A* - B* K``, per plant
    (:func:`~balloonlqr.design.lft.closed_loop_matrices`).

    Examples
    --------
    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("mimo", "motor", p, *study.weights("mimo"))
    >>> bool(closed_loop_max_real(lp, [p])[0] < 0)
    True
    """
    return spectral_abscissa(closed_loop_matrices(lp, plants))


def closed_loop_matrix(pl: ParametricLoop, friction, motor_constant) -> np.ndarray:
    """``A_cl(δ_f, δ_k) = A_0 + δ_f E_f + δ_k E_k`` for arrays of variations (broadcast), shape (..., n, n).

    Examples
    --------
    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> pl = parametric_loop(lp, p)
    >>> bool(np.allclose(closed_loop_matrix(pl, 1.0, -0.5), closed_loop_matrices(lp, [p.varied(friction=1.0,
    ...      motor_constant=-0.5)])[0], rtol=0, atol=1e-12))
    True
    >>> closed_loop_matrix(pl, [0.0, 1.0], 0.0).shape
    (2, 4, 4)
    """
    f = np.asarray(friction, dtype=float)[..., None, None]
    k = np.asarray(motor_constant, dtype=float)[..., None, None]
    return pl.A0 + f * pl.E[0] + k * pl.E[1]


def max_real_eigenvalue(pl: ParametricLoop, friction, motor_constant) -> np.ndarray:
    """Largest real part of the eigenvalues of the perturbed closed loop, one batched eigensolve.

    The loop is stable where it is negative.  Arrays broadcast; the result has
    their broadcast shape.

    Examples
    --------
    The decoupler-only loop with its motor constant cut by 99 % is unstable:

    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> (max_real_eigenvalue(parametric_loop(lp, p), 0.0, [0.0, -0.99]) < 0).tolist()
    [True, False]
    """
    return spectral_abscissa(closed_loop_matrix(pl, friction, motor_constant))


def check_grid(name: str, spec, lower: float, closed: bool) -> np.ndarray:
    """A variation grid ``[start, stop, n]`` validated and expanded (``n`` points, linspace).

    Raises ValueError naming ``name`` unless ``start < stop`` are finite, ``n >= 2``
    is an integer and ``start`` is within the variation's range (``>= lower`` or
    ``> lower``, as ``closed``).

    Examples
    --------
    >>> check_grid("friction grid", [-1.0, 1.0, 5], -1.0, True).tolist()
    [-1.0, -0.5, 0.0, 0.5, 1.0]
    >>> check_grid("motor-constant grid", [-1.0, 1.0, 5], -1.0, False)
    Traceback (most recent call last):
    ...
    ValueError: motor-constant grid = [-1.0, 1.0, 5]: start must be > -1 (a relative variation)
    """
    if not isinstance(spec, (list, tuple)) or len(spec) != 3:
        raise ValueError(f"{name} = {spec!r}: must be [start, stop, number of points]")
    start, stop, n = spec
    for v in (start, stop):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise ValueError(f"{name} = {spec!r}: start and stop must be finite numbers")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f"{name} = {spec!r}: the number of points must be an integer >= 2")
    if not stop > start:
        raise ValueError(f"{name} = {spec!r}: stop must exceed start")
    if start < lower or (start == lower and not closed):
        bound = f">= {lower:g}" if closed else f"> {lower:g}"
        raise ValueError(f"{name} = {spec!r}: start must be {bound} (a relative variation)")
    return np.linspace(float(start), float(stop), int(n))


def variation_grid(friction_spec, motor_constant_spec) -> tuple[np.ndarray, np.ndarray]:
    """The friction and motor-constant axes of a stability map, from ``[start, stop, n]`` each.

    Examples
    --------
    >>> f, k = variation_grid([-1.0, 4.0, 51], [-0.99, 2.01, 61])
    >>> f.size, float(f[1]), k.size, float(k[0])
    (51, -0.9, 61, -0.99)
    """
    return (check_grid("friction grid", friction_spec, -1.0, True),
            check_grid("motor-constant grid", motor_constant_spec, -1.0, False))


def stability_map(pl: ParametricLoop, friction, motor_constant) -> np.ndarray:
    """Largest real eigenvalue over a grid: rows by friction, columns by motor constant.

    Examples
    --------
    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> m = stability_map(parametric_loop(lp, p), [0.0, 1.0], [-0.99, 0.0, 1.0])
    >>> m.shape, (m < 0).tolist()
    ((2, 3), [[False, True, True], [False, True, True]])
    """
    f = np.asarray(friction, dtype=float)
    k = np.asarray(motor_constant, dtype=float)
    return max_real_eigenvalue(pl, f[:, None], k[None, :])


def varied_plants(params: BalloonParams, points) -> list[BalloonParams]:
    """``params`` with the friction and motor constants of all motors varied by each ``(δ_f, δ_k)`` of ``points``.

    Examples
    --------
    >>> p = BalloonParams()
    >>> q = varied_plants(p, [(1.0, -0.5)])[0]
    >>> bool(np.isclose(q.mu_D, 2 * p.mu_D)), bool(np.isclose(q.K_W, 0.5 * p.K_W))
    (True, True)
    """
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must be (friction, motor_constant) pairs, got shape {pts.shape}")
    return [params.varied(friction=float(f), motor_constant=float(k)) for f, k in pts]


def eq46_gaps(lp: LoopTransfer, params: BalloonParams, points, omega) -> np.ndarray:
    """The margin of the test of Eq. (46) at each variation of ``points``, in dB.

    :func:`eq46_plant_gaps` for the plants :func:`varied_plants` of ``params``:
    ``L_p`` of Eq. (51) for the plant varied by ``(δ_f, δ_k)`` (all motors),
    ``T`` of Eq. (45) of the nominal loop; the test passes where it is positive.

    Parameters
    ----------
    points : array_like (p, 2)
        ``(friction, motor_constant)`` variations.
    omega : array_like
        The frequency grid, rad/s.

    Examples
    --------
    Sec. V's P case (friction doubled, motor constants halved) passes the test
    on the MIMO loop with motors; a motor constant cut by 80 % does not:

    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("mimo", "motor", p, *study.weights("mimo"))
    >>> (eq46_gaps(lp, p, [(1.0, -0.5), (1.0, -0.8)], per_decade_grid(1e-4, 1e3, 10)) > 0).tolist()
    [True, False]
    """
    w = rb.check_omega(omega)
    return eq46_plant_gaps(lp, varied_plants(params, points), w)


def eq46_map(lp: LoopTransfer, params: BalloonParams, friction, motor_constant, omega) -> np.ndarray:
    """The Eq. (46) margin (dB) over a grid: rows by friction, columns by motor constant.

    Examples
    --------
    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> m = eq46_map(lp, p, [0.0, 1.0], [-0.5, 0.5], per_decade_grid(1e-3, 1e2, 5))
    >>> m.shape, bool(np.all(m > 0))
    ((2, 2), True)
    """
    f = np.asarray(friction, dtype=float)
    k = np.asarray(motor_constant, dtype=float)
    F, K = np.meshgrid(f, k, indexing="ij")
    return eq46_gaps(lp, params, np.column_stack([F.ravel(), K.ravel()]), omega).reshape(F.shape)


def bisect_box(stable, upper: float = 1.0, tol: float = BISECTION_TOL) -> float:
    """The largest box size ``k`` in ``[0, upper]`` for which ``stable(k)`` holds, by bisection.

    ``stable`` must be True at 0.  Returns the lower end of the final bracket
    (width <= ``tol``), rounded down to the decimals of ``tol``, so that it
    is the same on any machine unless a bisection decision is within
    round-off of its threshold.

    Examples
    --------
    >>> bisect_box(lambda k: k <= 0.123456)
    0.1234
    >>> bisect_box(lambda k: True, 0.5)
    0.5
    """
    lo, hi = 0.0, float(upper)
    if stable(hi):
        return hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    digits = int(round(-np.log10(tol)))
    return float(np.floor(lo * 10 ** digits) / 10 ** digits)


def _box_points(k: float, n: int, dim: int = 2) -> np.ndarray:
    """The n^dim points of a regular grid of ``[-k, k]^dim``, corners and edges included."""
    axis = np.linspace(-k, k, n)
    return np.array(list(itertools.product(axis, repeat=dim)))


#: Largest box size searched: at a motor-constant variation of -1 the motors give no torque.
K_UPPER = 1.0 - 1e-9


def k_exact(pl: ParametricLoop, n_box: int = 41, tol: float = BISECTION_TOL) -> float:
    """Largest ``k`` with the closed loop stable on an ``n_box × n_box`` grid of ``|δ_f|, |δ_k| <= k``.

    By bisection (:func:`bisect_box`) on the largest real eigenvalue over the grid.

    Examples
    --------
    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> k_exact(parametric_loop(lp, p))
    0.754
    """
    def stable(k):
        p = _box_points(k, n_box)
        return bool(np.all(max_real_eigenvalue(pl, p[:, 0], p[:, 1]) < 0))
    return bisect_box(stable, K_UPPER, tol)


def k_exact_independent(pl: ParametricLoop, n_box: int = 7, tol: float = BISECTION_TOL) -> float:
    """Largest ``k`` with the closed loop stable when every block's δ_j varies independently in ``±k``.

    The uncertainty set that μ with 1×1 blocks certifies: each motor's
    friction and motor constant on its own.  Checked on an ``n_box^q`` grid of
    the q-dimensional box, by bisection.

    Examples
    --------
    One motor: its friction and motor constant are the two axes of the box, so
    this is :func:`k_exact` (on a coarser grid):

    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> k_exact_independent(parametric_loop(lp, p))
    0.754
    """
    q = pl.U.shape[1]
    def stable(k):
        d = _box_points(k, n_box, q)
        A = pl.A0 + np.einsum("iq,pq,qj->pij", pl.U, d, pl.V)
        return bool(np.all(spectral_abscissa(A) < 0))
    return bisect_box(stable, K_UPPER, tol)


def k_eq46(lp: LoopTransfer, params: BalloonParams, omega, n_box: int = 3,
           tol: float = BISECTION_TOL) -> float:
    """Largest ``k`` with the Eq. (46) test passing on an ``n_box × n_box`` grid of ``|δ_f|, |δ_k| <= k``.

    Examples
    --------
    The test is sufficient only: its box is smaller than the exact one (0.754).

    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> k_eq46(lp, p, per_decade_grid(1e-3, 1e2, 5))
    0.635
    """
    w = rb.check_omega(omega)

    def passes(k):
        return bool(np.all(eq46_plant_gaps(lp, varied_plants(params, _box_points(k, n_box)), w) > 0))
    return bisect_box(passes, K_UPPER, tol)


def certified_boxes(lp: LoopTransfer, params: BalloonParams, omega, mu_omega, *,
                    complex_fraction: float = MU_COMPLEX_FRACTION, eq46_box: int = 3) -> dict:
    """μ against the exact stability box and the Eq. (46) box, for one loop.

    Parameters
    ----------
    lp, params
        The loop and its nominal plant.
    omega : array_like
        Frequency grid of the Eq. (46) test, rad/s.
    mu_omega : array_like
        Frequency grid of the μ bound (ω = 0 is added, and the peak refined,
        by :func:`mu_peak`).
    complex_fraction : float
        See :data:`MU_COMPLEX_FRACTION`.
    eq46_box : int
        Grid points per side of the box on which :func:`k_eq46` tests Eq. (46).

    Returns
    -------
    dict
        ``peak_upper_bound``, ``omega_at_peak``, ``k_mu``, ``k_exact``,
        ``k_exact_independent``, ``k_eq46``, ``omega_mu`` and ``mu`` (every
        frequency evaluated and the bound there), ``parametric``
        (:class:`~balloonlqr.design.lft.ParametricLoop`).

    Examples
    --------
    μ certifies less than the exact box, and more than Eq. (46):

    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> w = per_decade_grid(1e-3, 1e2, 5)
    >>> b = certified_boxes(lp, p, w, w)
    >>> b["k_mu"], b["k_exact"], b["k_eq46"]
    (0.6982, 0.754, 0.635)
    """
    pl = parametric_loop(lp, params)
    peak, w_peak, wm, mu = mu_peak(pl, mu_omega, complex_fraction)
    return {
        "peak_upper_bound": peak, "omega_at_peak": w_peak, "k_mu": k_mu(peak),
        "k_exact": k_exact(pl), "k_exact_independent": k_exact_independent(pl),
        "k_eq46": k_eq46(lp, params, omega, eq46_box), "omega_mu": wm, "mu": mu, "parametric": pl,
    }
