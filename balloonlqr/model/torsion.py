"""The flight train's torsion pendulum with the decoupler locked.

With the decoupler motor locked, the gondola and the decoupler body turn
together on the suspension's torsional stiffness ``k_BD`` (Table 1): a
pendulum of inertia ``I_D + I_G``.  Its period is what balloon flights
measure (EBEX 2013 observed 79 ± 12 s; its bifilar model gives 58 s); with the decoupler free, the gondola is
isolated and only the light decoupler body swings (the 1.9 s mode of the
dynamics chapter).  Inertias are in lbm·ft² and ``k_BD`` in lbf·ft/rad, so
the factor ``g`` (ft/s², Table 1) turns lbm into slugs.

The same formula serves one plant (:func:`torsion_period_locked`), a table
of sampled plants (:func:`locked_period` on arrays) and the inverse problem
(:func:`k_BD_for_period`).
"""

from __future__ import annotations

import math

import numpy as np

from balloonlqr.model.params import BalloonParams

__all__ = ["locked_period", "torsion_period_locked", "isolated_period", "k_BD_for_period"]


def locked_period(I_D, I_G, k_BD, g):
    """Locked-decoupler torsion period ``2π √((I_D + I_G) / (g k_BD))``, s, elementwise.

    Parameters
    ----------
    I_D, I_G : float or array_like
        Decoupler and gondola azimuth inertias, lbm·ft².
    k_BD : float or array_like
        Suspension torsional stiffness, lbf·ft/rad.
    g : float or array_like
        Gravity, ft/s² (turns lbm into slugs).

    Returns
    -------
    float or numpy.ndarray
        The period, s (a float for scalar inputs).

    Examples
    --------
    A pendulum of 1 slug·ft² on 1 lbf·ft/rad swings with period 2π:

    >>> import math
    >>> math.isclose(locked_period(10.0, 22.2, 1.0, 32.2), 2 * math.pi)
    True
    >>> locked_period([10.0, 10.0], [22.2, 118.8], [1.0, 1.0], 32.2).round(4)
    array([ 6.2832, 12.5664])
    """
    period = 2 * np.pi * np.sqrt((np.asarray(I_D) + np.asarray(I_G)) / (g * np.asarray(k_BD)))
    return float(period) if np.ndim(period) == 0 else period


def torsion_period_locked(p: BalloonParams) -> float:
    """Period of the flight train's torsion with the decoupler locked, s, for one plant.

    ``2π √((I_D + I_G) / (g k_BD))`` with Table 1's fields of ``p``
    (see :func:`locked_period`).

    Examples
    --------
    Table 1's suspension is stiffer than EBEX 2013's (79 ± 12 s observed):

    >>> round(torsion_period_locked(BalloonParams()), 2)
    14.13
    """
    return locked_period(p.I_D, p.I_G, p.k_BD, p.g)


def isolated_period(p: BalloonParams) -> float:
    """Period of the flight train's own torsion mode with the gondola isolated, s.

    With the decoupler bearing free, the suspension's twist ``q_D - q_B``
    swings the decoupler body against the balloon on ``k_BD`` (Eq. (1),
    linearised): a two-inertia oscillator of reduced inertia
    ``I_B I_D / (I_B + I_D)``, period ``2π √(I_B I_D / ((I_B + I_D) g k_BD))``.
    This is the mode that a twist released above an isolated gondola excites
    (the pointing chapter's ``torsion_model: mode``).

    Examples
    --------
    Table 1's light decoupler body swings fast:

    >>> round(isolated_period(BalloonParams()), 3)
    0.697
    """
    I_red = p.I_B * p.I_D / (p.I_B + p.I_D)
    return 2 * math.pi * math.sqrt(I_red / (p.g * p.k_BD))


def k_BD_for_period(p: BalloonParams, period_s: float) -> float:
    """The ``k_BD`` (lbf·ft/rad) that gives the locked-decoupler torsion a period of ``period_s``.

    The inverse of :func:`torsion_period_locked`: ``(2π / T)² (I_D + I_G) / g``.

    Examples
    --------
    >>> p = BalloonParams()
    >>> k = k_BD_for_period(p, 60.0)
    >>> import dataclasses, math
    >>> math.isclose(torsion_period_locked(dataclasses.replace(p, k_BD=k)), 60.0)
    True
    """
    return (2 * math.pi / period_s) ** 2 * (p.I_D + p.I_G) / p.g
