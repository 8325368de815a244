"""The margin of the test of Eq. (46) for a batch of plants, refined between the points of its frequency grid.

Eq. (46) certifies a perturbed plant when ``σ̄[L_p(jω)] < σ[T(jω)]`` at every frequency
(``T`` of Eq. (45) of the nominal loop, ``L_p`` of Eqs. (48)-(51)).  On a grid the smallest
margin can fall between two points and certify a plant the test does not certify, so every
local minimum of a plant's margin near zero is searched for between its neighbouring points
(:func:`eq46_plant_gaps`).  The maps and boxes built on the test are in
:mod:`balloonlqr.design.stability`.
"""

from __future__ import annotations

import math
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


def _eq46_curve(lp: LoopTransfer, star, w, G=None, sv_T=None) -> np.ndarray:
    """The Eq. (46) margin of one plant's design model ``star`` at each frequency of ``w``, dB.

    ``20 log10 σ(T) - 20 log10 σ̄(L_p)``, with ``T`` of Eq. (45) and ``L_p = G⁻¹ G* - I`` of
    Eqs. (48)-(51); ``G`` and ``sv_T`` (the nominal loop's response and σ(T) in dB on ``w``) are
    computed when not given.
    """
    if G is None:
        G = rb.loop_response(lp.A, lp.B, lp.K, w)
        sv_T = rb.db(rb.inverse_return_difference_sv(G)[:, -1])
    Lp = np.linalg.solve(G, rb.loop_response(np.asarray(star.A), np.asarray(star.B), lp.K, w)) - np.eye(G.shape[-1])
    with np.errstate(divide="ignore"):                  # L_p = 0 (the nominal plant): no error, gap +inf
        return sv_T - rb.db(rb.singular_values(Lp)[:, 0])


def _refined_minimum(lp: LoopTransfer, star, w, curve, below: float) -> float:
    """The smallest margin of ``curve`` (on the grid ``w``), each local minimum below ``below`` refined.

    A local minimum at grid point i is searched for between its neighbours (the grid's ends at
    the ends) by a bounded Brent minimisation in log10 ω (:func:`scipy.optimize.minimize_scalar`),
    so that a dip between two grid points cannot certify a plant the test does not certify.
    """
    from scipy.optimize import minimize_scalar

    best = float(np.min(curve))
    n = curve.size
    for i in np.flatnonzero(curve < below):
        if (i > 0 and curve[i - 1] < curve[i]) or (i < n - 1 and curve[i + 1] < curve[i]):
            continue                                    # not a local minimum
        lo, hi = math.log10(w[max(i - 1, 0)]), math.log10(w[min(i + 1, n - 1)])
        r = minimize_scalar(lambda x: float(_eq46_curve(lp, star, np.array([10.0 ** x]))[0]), bounds=(lo, hi),
                            method="bounded", options={"xatol": 1e-7})
        best = min(best, float(r.fun))
    return best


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
    (:func:`_refined_minimum`), so that the verdict does not depend on where the grid's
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
    G = rb.loop_response(lp.A, lp.B, lp.K, w)
    sv_T = rb.db(rb.inverse_return_difference_sv(G)[:, -1])
    motor = lp.loop_model != "design"
    gaps = np.empty(len(plants))
    for i, p in enumerate(plants):
        star = models.design_model(lp.loop, p, motor=motor)
        curve = _eq46_curve(lp, star, w, G, sv_T)
        gaps[i] = _refined_minimum(lp, star, w, curve, refine_below_db) if curve.min() < refine_below_db \
            else curve.min()
    return gaps
