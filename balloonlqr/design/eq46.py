"""The margin of the test of Eq. (46) for a batch of plants, refined between the points of its frequency grid.

Eq. (46) certifies a perturbed plant when ``σ̄[L_p(jω)] < σ[T(jω)]`` at every frequency
(``T`` of Eq. (45) of the nominal loop, ``L_p`` of Eqs. (48)-(51)).  On a grid the smallest
margin can fall between two points and certify a plant the test does not certify, so every
local minimum of a plant's margin near zero is searched for between its neighbouring points
(:func:`eq46_plant_gaps`).  The maps and boxes built on the test are in
:mod:`balloonlqr.design.stability`.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..model import design_models as models
from ..model.params import BalloonParams
from . import robustness as rb
from .loops import LoopTransfer

__all__ = ["EQ46_REFINE_BELOW_DB", "eq46_plant_gaps"]


#: A plant's Eq. (46) gap is refined around every local minimum of its grid curve below this margin, dB.
#: Over the 76 samples of the Monte Carlo chapter's default run whose grid margin lies within 1 dB, the
#: margin dips by at most 0.016 dB between grid points (against a grid 100 times finer); 0.5 dB keeps a
#: factor 30 above that, and no refinement is spent where no certificate is at stake.
EQ46_REFINE_BELOW_DB = 0.5


#: Points evaluated inside each bracket per pass of the refinement, and the passes: each pass narrows the
#: bracket around the smallest point by (16 + 1)/2 = 8.5, so seven take a bracket of two grid intervals at
#: 20 points per decade (0.1 decade) below 2e-8 decade, where the margin is flat to round-off.
_ZOOM_POINTS = 16
_ZOOM_PASSES = 7

#: Plants per vectorised solve (bounds the memory of one batch to about 20 MB).
_BATCH = 64


def _eq46_curves(lp: LoopTransfer, A, B, w, G, sv_T) -> np.ndarray:
    """The Eq. (46) margin of each design model ``(A[p], B[p])`` at each frequency, dB; shape of ``w``.

    ``20 log10 σ(T) - 20 log10 σ̄(L_p)``, with ``T`` of Eq. (45) and ``L_p = G⁻¹ G* - I`` of
    Eqs. (48)-(51); ``G`` and ``sv_T`` are the nominal loop's response and σ(T) in dB at the
    same frequencies (``w`` of shape (N,), shared, or (P, N), each plant's own).
    """
    Ls = rb.loop_responses(A, B, lp.K, w)
    Lp = np.linalg.solve(G, Ls) - np.eye(Ls.shape[-1])
    with np.errstate(divide="ignore"):                  # L_p = 0 (the nominal plant): no error, gap +inf
        return sv_T - rb.db(rb.singular_values(Lp)[..., 0])


def _nominal(lp: LoopTransfer, w):
    """The nominal loop's response and σ(T) of Eq. (45) in dB at the frequencies ``w`` (any shape)."""
    G = rb.loop_response(lp.A, lp.B, lp.K, w.ravel())
    sv_T = rb.db(rb.inverse_return_difference_sv(G)[:, -1])
    return G.reshape(*w.shape, *G.shape[1:]), sv_T.reshape(w.shape)


def _brackets(w, curves, below: float):
    """The (plant, grid index) of every local minimum of ``curves`` below ``below``, and its bracket in log10 ω.

    A minimum at grid point i is bracketed by its neighbours (the grid's ends at the ends).
    """
    n = curves.shape[1]
    padded = np.pad(curves, ((0, 0), (1, 1)), constant_values=np.inf)
    local = (curves <= padded[:, :-2]) & (curves <= padded[:, 2:]) & (curves < below)
    plant, i = np.nonzero(local)
    x = np.log10(w)
    return plant, x[np.maximum(i - 1, 0)], x[np.minimum(i + 1, n - 1)]


def _refined_minima(lp: LoopTransfer, A, B, lo, hi) -> np.ndarray:
    """The smallest margin of each model ``(A[q], B[q])`` within its bracket ``[lo[q], hi[q]]`` of log10 ω.

    A vectorised zoom: each pass evaluates :data:`_ZOOM_POINTS` frequencies evenly inside every
    bracket, together with its ends, and narrows the bracket to the neighbours of its smallest point
    (:data:`_ZOOM_PASSES` passes).  Returns the smallest margin evaluated in each bracket.
    """
    best = np.full(lo.size, np.inf)
    t = np.linspace(0.0, 1.0, _ZOOM_POINTS + 2)
    rows = np.arange(lo.size)
    for _ in range(_ZOOM_PASSES):
        x = lo[:, None] + (hi - lo)[:, None] * t
        w = 10.0 ** x
        curves = _eq46_curves(lp, A, B, w, *_nominal(lp, w))
        j = np.argmin(curves, axis=1)
        best = np.minimum(best, curves[rows, j])
        lo, hi = x[rows, np.maximum(j - 1, 0)], x[rows, np.minimum(j + 1, t.size - 1)]
    return best


def _gaps(lp: LoopTransfer, A, B, w, G, sv_T, below: float) -> np.ndarray:
    """:func:`eq46_plant_gaps` of the design models ``(A[p], B[p])``, refined below ``below`` dB."""
    curves = _eq46_curves(lp, A, B, w, G, sv_T)
    gaps = curves.min(axis=1)
    plant, lo, hi = _brackets(w, curves, below)
    if plant.size:
        np.minimum.at(gaps, plant, _refined_minima(lp, A[plant], B[plant], lo, hi))
    return gaps


def eq46_plant_gaps(lp: LoopTransfer, plants: Sequence[BalloonParams], omega, *,
                    refine_below_db: float = EQ46_REFINE_BELOW_DB) -> np.ndarray:
    """The margin of the test of Eq. (46) for each plant, in dB; the test certifies the plant where it is > 0.

    ``min_ω [20 log10 σ(T) - 20 log10 σ̄(L_p)]`` with ``T`` of Eq. (45) of the
    nominal loop ``lp`` and ``L_p = G⁻¹ G* - I`` of Eqs. (48)-(51) for the
    plant's design model (the same model kind as ``lp``), with the nominal
    gain.  Both loop responses come from the Hessenberg solve of
    :func:`~balloonlqr.design.robustness.loop_response`: the same matrix as
    Eq. (51) (``tests/test_robustness.py`` checks the two against each other),
    ten times faster than the dense solves of
    :func:`~balloonlqr.design.robustness.multiplicative_error`.

    The minimum over ω is taken on the grid, then refined: every local minimum of a plant's
    curve below ``refine_below_db`` is searched for between its neighbouring grid points
    (:func:`_refined_minima`), so that the verdict does not depend on where the grid's
    points fall (a 10× finer grid changes none; ``tests/test_stability.py``).

    Parameters
    ----------
    lp : LoopTransfer
        The nominal loop.
    plants : sequence of BalloonParams
        The perturbed plants.
    omega : array_like
        The frequency grid, rad/s.
    refine_below_db : float
        Refine the local minima below this margin (default :data:`EQ46_REFINE_BELOW_DB`);
        ``-inf`` keeps the grid's minimum.

    Examples
    --------
    The decoupler-only loop with twice the friction is certified; with four
    times the friction and a fifth of the motor constant it is not:

    >>> from balloonlqr.design import loops, study
    >>> from balloonlqr.design.stability import per_decade_grid
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> w = per_decade_grid(1e-3, 1e2, 10)
    >>> g = eq46_plant_gaps(lp, [p.varied(friction=1.0), p.varied(friction=3.0, motor_constant=-0.8)], w)
    >>> (g > 0).tolist()
    [True, False]
    """
    w = rb.check_omega(omega)
    G, sv_T = _nominal(lp, w)
    motor = lp.loop_model != "design"
    gaps = np.empty(len(plants))
    for start in range(0, len(plants), _BATCH):
        A, B = zip(*(models.design_matrices(lp.loop, p, motor=motor) for p in plants[start:start + _BATCH]))
        gaps[start:start + len(A)] = _gaps(lp, np.array(A), np.array(B), w, G, sv_T, refine_below_db)
    return gaps
