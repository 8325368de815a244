"""The figures of merit of a run, defined once: step figures, settling times with their band, error statistics.

Every figure that the book reports about a simulated run is defined here, and
every engine measures it through these definitions:

* the step figures (overshoot, undershoot, the settling times in their bands,
  IAE and ITAE, the final error) are a *streaming* accumulator,
  :func:`step_update`, advanced one sample at a time.  :func:`step_metrics`
  feeds it the samples that :func:`balloonlqr.sim.engine.simulate` kept; the
  compiled Monte Carlo kernel (:mod:`balloonlqr.sim.mcengine`) calls the same
  compiled function at every sample as it steps, and keeps no trajectory;
* the settling time is "the first sample from which the error stays in the
  band for good" (:func:`settling_time`), read off the last sample outside the
  band (:func:`settling_from_last`);
* the error statistics of a hold (:func:`rms`, :func:`peak`, :func:`p95`).

The accumulator is a float array with the layout of :data:`FIGURES`, the last
sample outside each band of :func:`settling_bands` after it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .closed_loop import check_finite

__all__ = [
    "SETTLING_BANDS",
    "SETTLING_BAND_SPREAD",
    "FIGURES",
    "check_step",
    "settling_bands",
    "new_figures",
    "step_update",
    "step_figures",
    "settling_from_last",
    "last_outside",
    "settling_time",
    "band_spread",
    "rms",
    "peak",
    "p95",
    "step_metrics",
]

#: Settling bands of :func:`step_metrics`, fractions of the step: the usual 2 % and a coarser 5 %.
SETTLING_BANDS = (0.02, 0.05)
#: Relative change of the 2 % band over which :func:`step_metrics` measures the settling time's
#: sensitivity to the band: 1.9 % to 2.1 %.
SETTLING_BAND_SPREAD = 0.05

#: The accumulator's slots, in order; the last sample outside each band follows them.
FIGURES = ("overshoot", "undershoot", "crossed", "iae", "itae", "abs_error", "t", "error")
_OVER, _UNDER, _CROSSED, _IAE, _ITAE, _ABS, _T, _ERR = range(len(FIGURES))
_LAST = len(FIGURES)


def check_step(name: str, command_deg) -> float:
    """A step command as a float: finite and nonzero, since the bands and the overshoot are relative to it.

    Raises
    ------
    ValueError
        ``name = value: why``.

    Examples
    --------
    >>> check_step("command_deg", 10)
    10.0
    >>> check_step("command_deg", 0.0)
    Traceback (most recent call last):
    ...
    ValueError: command_deg = 0.0: must be a nonzero step, deg: the overshoot and the ±2 % settling band are measured relative to it
    """
    check_finite(name, command_deg)
    if command_deg == 0:
        raise ValueError(f"{name} = {command_deg!r}: must be a nonzero step, deg: the overshoot and the "
                         "±2 % settling band are measured relative to it")
    return float(command_deg)


def settling_bands(command_deg: float) -> np.ndarray:
    """The half-widths of the settling bands of a step, deg: 2 %, 1.9 %, 2.1 % and 5 % of ``|command_deg|``.

    The 2 % band, the two ends of its spread (:data:`SETTLING_BAND_SPREAD`)
    and the 5 % band (:data:`SETTLING_BANDS`), in the order of the
    accumulator's last-outside slots.

    Examples
    --------
    >>> settling_bands(-10.0).round(12).tolist()
    [0.2, 0.19, 0.21, 0.5]
    """
    b2, b5 = SETTLING_BANDS
    return np.array([b2, b2 * (1 - SETTLING_BAND_SPREAD), b2 * (1 + SETTLING_BAND_SPREAD), b5]) * abs(command_deg)


@njit(cache=True)
def new_figures(nbands: int) -> np.ndarray:
    """A fresh step-figure accumulator for ``nbands`` bands (every band: never left, index -1).

    Examples
    --------
    >>> new_figures(2).tolist()
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, -1.0]
    """
    acc = np.zeros(_LAST + nbands)
    acc[_LAST:] = -1.0
    return acc


@njit(cache=True)
def step_update(acc, k, t, error, sign, bands):
    """Advance the step figures by sample ``k`` at time ``t`` with angle error ``error = angle - command``.

    The definitions, for a step of sign ``sign`` (the error is ``e = sign ·
    error``, negative before the command is reached):

    * overshoot: the largest ``e`` (>= 0);
    * undershoot: the largest ``-e`` from the first sample with ``e >= 0`` on
      (>= 0), the excursion back across the command;
    * last outside: per band, the last sample with ``|error| > band``
      (:func:`settling_from_last` makes the settling time of it);
    * IAE and ITAE: ``∫|error| dt`` and ``∫t|error| dt`` by the trapezoid rule
      on the samples, summed in sample order;
    * the final error: the last ``error``.

    Parameters
    ----------
    acc : ndarray
        From :func:`new_figures`, updated in place.
    k : int
        The sample's index, from 0.
    t, error : float
        Its time (s) and error (deg).
    sign : float
        +1 or -1, the sign of the step.
    bands : ndarray
        The bands' half-widths (deg), :func:`settling_bands`.

    Examples
    --------
    >>> import numpy as np
    >>> acc = new_figures(1)
    >>> for k, e in enumerate([-1.0, 0.5, -0.25]):
    ...     step_update(acc, k, float(k), e, 1.0, np.array([0.3]))
    >>> acc[:2].tolist(), float(acc[-1])      # overshoot, undershoot; the last sample outside ±0.3
    ([0.5, 0.25], 1.0)
    """
    e = sign * error
    if e > acc[_OVER]:
        acc[_OVER] = e
    if e >= 0:
        acc[_CROSSED] = 1.0
    if acc[_CROSSED] > 0 and -e > acc[_UNDER]:
        acc[_UNDER] = -e
    a = abs(error)
    for b in range(bands.shape[0]):
        if a > bands[b]:
            acc[_LAST + b] = k
    if k > 0:
        h = t - acc[_T]
        acc[_IAE] += 0.5 * (a + acc[_ABS]) * h
        acc[_ITAE] += 0.5 * (t * a + acc[_T] * acc[_ABS]) * h
    acc[_ABS] = a
    acc[_T] = t
    acc[_ERR] = error


@njit(cache=True)
def step_figures(t, error, sign, bands):
    """The step figures of one recorded run: :func:`step_update` over its samples, in order.

    Parameters
    ----------
    t, error : ndarray (nt,)
        Sample times (s) and errors ``angle - command`` (deg).
    sign : float
    bands : ndarray

    Returns
    -------
    ndarray
        The accumulator (:data:`FIGURES`, then the last sample outside each band).

    Examples
    --------
    >>> import numpy as np
    >>> acc = step_figures(np.arange(4.0), np.array([-1.0, 0.5, -0.25, 0.0]), 1.0, np.array([0.3]))
    >>> acc[:2].tolist(), float(acc[3]), float(acc[-1])   # overshoot, undershoot; IAE; last outside
    ([0.5, 0.25], 1.25, 1.0)
    """
    acc = new_figures(bands.shape[0])
    for k in range(t.shape[0]):
        step_update(acc, k, t[k], error[k], sign, bands)
    return acc


def settling_from_last(last, t):
    """Settling times from the last sample outside the band: the sample after it.

    0 where the error never left the band (``last < 0``), NaN where the last
    sample is still outside it (the run did not settle within its length).

    Parameters
    ----------
    last : array_like of int (or float holding integers)
        Index of the last sample outside, -1 for none.
    t : ndarray (nt,)
        The sample times.

    Examples
    --------
    >>> import numpy as np
    >>> settling_from_last(np.array([-1, 0, 3]), np.arange(4) * 0.5).tolist()
    [0.0, 0.5, nan]
    """
    last = np.asarray(last).astype(int)
    nt = t.shape[0]
    after = t[np.minimum(last + 1, nt - 1)]
    return np.where(last < 0, 0.0, np.where(last >= nt - 1, np.nan, after))


def last_outside(error, band: float) -> int:
    """The index of the last sample with ``|error| > band``, -1 if there is none.

    Examples
    --------
    >>> last_outside([0.5, 0.1, 0.3, 0.0], 0.2)
    2
    """
    outside = np.nonzero(np.abs(np.asarray(error, dtype=float)) > band)[0]
    return int(outside[-1]) if outside.size else -1


def settling_time(t, error, band: float):
    """The last time outside a band: the first sample from which ``|error| <= band`` for good.

    Parameters
    ----------
    t, error : array_like (nt,)
        Sample times and the error at them (any unit; ``band`` in the same).
    band : float
        Half-width of the band (> 0).

    Returns
    -------
    float or None
        0 when the error never leaves the band, None when the last sample is
        still outside it (the run never settled within its length).

    Examples
    --------
    >>> settling_time([0.0, 1.0, 2.0], [1.0, 0.05, 0.0], 0.1)
    1.0
    >>> settling_time([0.0, 1.0, 2.0], [0.0, 0.0, 1.0], 0.1) is None
    True
    """
    ts = float(settling_from_last(last_outside(error, band), np.asarray(t, dtype=float)))
    return None if math.isnan(ts) else ts


def band_spread(times):
    """How far a settling time moves with its band: the largest of ``times`` minus the smallest.

    Rounded to 1e-9 s (the times lie on the sample grid; the rounding drops
    the round-off of their difference).  ``times`` holds one time per band,
    each a number or an array over plants; None if any time is None (not
    settled), NaN where any is NaN.

    Examples
    --------
    >>> band_spread([12.3, 10.1, 10.1])
    2.2
    >>> band_spread([12.3, None, 10.1]) is None
    True
    """
    if any(x is None for x in times):
        return None
    times = np.asarray(times, dtype=float)
    spread = np.round(times.max(axis=0) - times.min(axis=0), 9)
    return float(spread) if spread.ndim == 0 else spread


def rms(x, axis=None):
    """Root mean square, ``sqrt(mean(x²))``.

    Examples
    --------
    >>> float(rms([3.0, -4.0, 3.0, -4.0]))
    3.5355339059327378
    """
    x = np.asarray(x, dtype=float)
    return np.sqrt(np.mean(x * x, axis=axis))


def peak(x, axis=None):
    """The largest magnitude, ``max |x|``.

    Examples
    --------
    >>> float(peak([3.0, -4.0]))
    4.0
    """
    return np.max(np.abs(np.asarray(x, dtype=float)), axis=axis)


def p95(x, axis=None):
    """The 95th percentile of ``|x|`` (numpy's linear interpolation between order statistics).

    Examples
    --------
    >>> float(p95(range(101)))
    95.0
    """
    return np.percentile(np.abs(np.asarray(x, dtype=float)), 95, axis=axis)


def _none_if_nan(x):
    return None if math.isnan(x) else float(x)


def step_metrics(res, command_deg: float) -> list[dict]:
    """Step-response figures of merit of a run of :func:`balloonlqr.sim.engine.simulate`, one dict per plant.

    * ``overshoot_deg``, ``undershoot_deg``, ``iae_deg_s``, ``itae_deg_s2``,
      ``final_error_deg``: as :func:`step_update` defines them;
    * ``settling_time_s``: last time outside a ±2 % band of the step;
      ``settling_time_5pct_s``: the same for ±5 % (:data:`SETTLING_BANDS`);
      ``settling_time_2pct_spread_s``: how far the 2 % settling time moves
      when the band is changed by ±:data:`SETTLING_BAND_SPREAD` of itself
      (1.9 % to 2.1 %, :func:`band_spread`).  A large spread marks a settling
      time decided by an excursion that grazes the band's edge, which a
      comparison must not rest on;
    * ``max_abs_drive``: :func:`peak` of each amplifier output, by input name,
      in the drive's unit (:func:`balloonlqr.sim.closed_loop.drive_unit`: V,
      or A with ``drive="current"``);
    * for the azimuth loops ``min_flywheel_rpm``, ``max_flywheel_rpm`` and
      ``final_flywheel_rpm`` (absolute wheel speed).

    A run whose last sample is still outside a band never settled within
    its length: its settling time is ``None`` (``null`` in the results
    JSON), and so is the spread if any of its three times is.

    Raises
    ------
    ValueError
        If ``command_deg`` is not a finite, nonzero angle (:func:`check_step`).

    Examples
    --------
    >>> from balloonlqr.sim import closed_loop as cl, engine
    >>> lp = cl.elevation_loop(None, [[-0.3, -1.3, 1.4]], command_deg=10.0)
    >>> m = step_metrics(engine.simulate(lp, 30.0, 0.1), 10.0)[0]
    >>> m["settling_time_s"] < 30.0, list(m["max_abs_drive"])
    (True, ['u_E'])
    """
    command_deg = check_step("command_deg", command_deg)
    bands = settling_bands(command_deg)
    sign = 1.0 if command_deg > 0 else -1.0
    ang = res.angle_deg
    out = []
    for j in range(ang.shape[0]):
        acc = step_figures(res.t, ang[j] - command_deg, sign, bands)
        ts = [_none_if_nan(x) for x in settling_from_last(acc[_LAST:], res.t)]
        d = {
            "overshoot_deg": float(acc[_OVER]),
            "undershoot_deg": float(acc[_UNDER]),
            "settling_time_s": ts[0],
            "settling_time_5pct_s": ts[3],
            "settling_time_2pct_spread_s": band_spread(ts[:3]),
            "iae_deg_s": float(acc[_IAE]),
            "itae_deg_s2": float(acc[_ITAE]),
            "final_error_deg": float(acc[_ERR]),
            "max_abs_drive": {name: float(peak(res.u[j, :, i])) for i, name in enumerate(res.loop.inputs)},
        }
        if res.loop.name != "elevation":
            rpm = res.flywheel_rpm[j]
            d.update(min_flywheel_rpm=float(rpm.min()), max_flywheel_rpm=float(rpm.max()),
                     final_flywheel_rpm=float(rpm[-1]))
        out.append(d)
    return out
