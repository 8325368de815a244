"""Disturbances that behave like flight data: the torsion released as a mode of the plant, the balloon's
rate bounded by its aerodynamic damping, and the friction feed-forward on what its encoder measures.

Each function runs the holds of one question with the settings it is given (the keywords of
:func:`~balloonlqr.studies.pointing.setup.setup`) and returns plain numbers:

* :func:`released_torsion`: the flight train's twist released at t = 0 (``torsion_model: mode``), its
  period against :func:`balloonlqr.model.torsion.isolated_period`, and the amplitude it keeps with the
  loop closed;
* :func:`balloon_rates`: the balloon's rate over long runs of every seed, for both
  ``balloon_rate_model`` choices;
* :func:`feedforward_errors`: the all-sources holds with the friction feed-forward's estimate of T_C off
  by each factor.
"""

from __future__ import annotations

from functools import partial

import numpy as np

from ...model.dynamics import QB, QD, VB
from ...model.torsion import isolated_period
from .budget import ROUNDOFF_DELTA
from .checks import perturbed_plant
from .config import CHOICES, HOLD_WINDOW_S, LOOPS, loop_sources
from .runs import hold_metrics, run, run_many
from .setup import setup

__all__ = ["TORSION_LOOPS", "PERIOD_CHECK", "twist", "mode_period", "twist_amplitude", "released_torsion",
           "balloon_rates", "feedforward_errors"]

#: The loops that see the flight train (the azimuth loops).
TORSION_LOOPS = ("mimo", "decoupler_only")
#: The period check: a small twist (deg) released on the ideal MIMO loop, and the run's length (s).
PERIOD_CHECK = {"amplitude_deg": 1.0, "duration_s": 60.0}
#: The window over which the twist's amplitude is measured (half its peak-to-peak), s.
AMPLITUDE_WINDOW_S = 5.0


def twist(r) -> np.ndarray:
    """The suspension's twist ``q_D - q_B`` at the samples of a run, rad (Eq. (1)'s angle)."""
    return r.x[:, QD] - r.x[:, QB]


def mode_period(t, x) -> float:
    """The mean period of an oscillation ``x(t)`` about its mean, from its first and last zero crossings.

    Each crossing is placed by linear interpolation between the samples around it.

    Examples
    --------
    >>> t = np.arange(0, 20, 0.01)
    >>> round(mode_period(t, np.sin(2 * np.pi * t / 0.7)), 6)
    0.7
    """
    y = np.asarray(x, dtype=float) - np.mean(x)
    i = np.nonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)[0]
    if i.size < 3:
        raise ValueError("the oscillation crosses its mean fewer than 3 times: no period")
    tc = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    return float((tc[-1] - tc[0]) / ((tc.size - 1) / 2))


def twist_amplitude(r, window_s: float = AMPLITUDE_WINDOW_S) -> tuple[np.ndarray, np.ndarray]:
    """``(t, a)``: the twist's amplitude (half its peak-to-peak, deg) over consecutive windows of a run."""
    n = max(1, int(round(window_s / r.setup.dt)))
    tw = np.degrees(twist(r))
    k = (tw.size - 1) // n
    blocks = tw[:k * n].reshape(k, n)
    return r.t[:k * n].reshape(k, n).mean(axis=1), 0.5 * np.ptp(blocks, axis=1)


def released_torsion(params, gains: dict, *, config, sources, duration_s: float, **kw) -> dict:
    """The flight train's twist released from ``torsion_amplitude_deg`` with the loop closed.

    The period check releases :data:`PERIOD_CHECK`'s small twist on the MIMO loop with no other source
    and compares the measured period with :func:`~balloonlqr.model.torsion.isolated_period`.  Then each
    azimuth loop holds for ``duration_s`` with ``sources`` and the twist released (``torsion_model:
    mode``).

    Returns
    -------
    dict
        ``period_s`` (measured), ``period_model_s``, and per loop ``rms_error_arcsec``,
        ``peak_error_arcsec``, ``meets_0p1_deg``, ``amplitude_after_window_deg`` (the largest windowed
        amplitude after the first :data:`HOLD_WINDOW_S`; a hold too short for a whole window after it:
        the amplitude of the samples after it), with ``series`` (t, amplitude) for the figure.
    """
    mode = config.replace(torsion_model="mode")
    small = mode.replace(torsion_amplitude_deg=PERIOD_CHECK["amplitude_deg"])
    check = run(setup("mimo", params, gains["mimo"], sources=["flight_train_torsion"], config=small,
                      duration_s=PERIOD_CHECK["duration_s"], **kw))
    out = {"period_s": mode_period(check.t, twist(check)), "period_model_s": isolated_period(params),
           "released_deg": config.torsion_amplitude_deg}
    src = list(sources) + ([] if "flight_train_torsion" in sources else ["flight_train_torsion"])
    runs = run_many([partial(setup, loop, params, gains[loop], sources=src, config=mode, duration_s=duration_s,
                             **kw) for loop in TORSION_LOOPS], desc="released-torsion runs")
    for loop, r in zip(TORSION_LOOPS, runs):
        m = hold_metrics(r)
        t, a = twist_amplitude(r)
        after = a[t >= HOLD_WINDOW_S]
        if not after.size:  # a hold shorter than HOLD_WINDOW_S + a window: the samples after HOLD_WINDOW_S
            after = 0.5 * np.ptp(np.degrees(twist(r))[r.t >= HOLD_WINDOW_S], keepdims=True)
        out[loop] = {"rms_error_arcsec": m["rms_error_arcsec"], "peak_error_arcsec": m["peak_error_arcsec"],
                     "meets_0p1_deg": m["meets_0p1_deg"],
                     "amplitude_after_window_deg": float(after.max()), "series": (t, a)}
    return out


def balloon_rates(params, gain, *, config, seeds, duration_s: float, **kw) -> dict:
    """The balloon's rate over ``duration_s`` for each seed, with the wind and its turn rate, for both models.

    No bearing sticks in these runs (no stiction), so one engine substep per sample is exact
    (:mod:`balloonlqr.sim.stickslip`: the step is the exact zero-order hold of the linear plant).

    Returns
    -------
    dict
        Per ``balloon_rate_model``: ``std_deg_s`` (each seed's rms of the rate about the turn rate),
        ``pooled_std_deg_s`` (over all seeds), ``final_deg_s`` (each seed's last rate), ``min_deg_s``
        (the lowest over all seeds), ``reversed`` (how many seeds' balloons turned backwards) and
        ``series`` (t and the first seed's rate, for the figure); and ``sigma_deg_s``, the stated σ.
    """
    kw = {**kw, "substeps": 1}
    out = {"sigma_deg_s": config.balloon_rate_sigma_deg_s, "turn_rate_deg_s": config.balloon_rate_deg_s}
    for model in CHOICES["balloon_rate_model"]:
        cfg = config.replace(balloon_rate_model=model)
        runs = run_many([partial(setup, "mimo", params, gain, sources=["balloon_rotation", "wind"], config=cfg,
                                 duration_s=duration_s, seed=s, **kw) for s in seeds], desc=f"balloon rate ({model})")
        rates = [np.degrees(r.x[:, VB]) for r in runs]
        dev = [v - config.balloon_rate_deg_s for v in rates]
        out[model] = {"std_deg_s": [float(np.sqrt(np.mean(d * d))) for d in dev],
                      "pooled_std_deg_s": float(np.sqrt(np.mean([np.mean(d * d) for d in dev]))),
                      "final_deg_s": [float(v[-1]) for v in rates],
                      "min_deg_s": float(min(v.min() for v in rates)),
                      "reversed": int(sum(bool(v.min() < 0) for v in rates)),
                      "series": (runs[0].t, rates[0])}
    return out


def _relative_change(a: float, b: float) -> float:
    """``|b/a - 1|``; from an exact zero (an ideal hold, ``sources: []``): 0 if ``b`` is zero too, else 1.

    Examples
    --------
    >>> _relative_change(2.0, 3.0), _relative_change(0.0, 0.0), _relative_change(0.0, 1e-9)
    (0.5, 0.0, 1.0)
    """
    if a == 0:
        return 0.0 if b == 0 else 1.0
    return abs(b / a - 1)


#: The perturbations of the plant on which :func:`feedforward_errors` reruns the azimuth runs, as multiples of its
#: ``roundoff_delta``: one perturbation is one draw of the round-off spread, and the chattering runs' spread varies
#: between draws by a factor of two or more (one draw gave 6.5 %, the CLI's ``--perturb`` another 18 %), so the
#: tolerance is taken over several.
ROUNDOFF_MULTIPLES = (1.0, -1.0, 2.0, -2.0)


def feedforward_errors(params, gains: dict, *, factors, sources, duration_s: float,
                       roundoff_delta: float = ROUNDOFF_DELTA, **kw) -> dict:
    """The all-sources hold of every loop with the friction feed-forward's estimate of T_C at each factor.

    The feed-forward reads the bearing's encoder (``encoder_bits``) differenced over the sample interval
    (:func:`~balloonlqr.studies.pointing.setup.controller`); a factor of 0.5 feeds forward half the
    true kinetic friction.

    The azimuth runs are repeated on the plant perturbed by each multiple :data:`ROUNDOFF_MULTIPLES` of
    ``roundoff_delta`` (:func:`perturbed_plant`, the gains kept): the over-compensated runs chatter, and their
    statistics move with round-off by more than the chapter's other ones.

    Returns
    -------
    dict
        ``factors``, per loop ``rms_error_arcsec`` and ``peak_error_arcsec`` (lists over the factors), and
        ``roundoff_spread``: the largest relative change of an azimuth statistic on a perturbed plant.
    """
    cases = [(loop, f) for loop in LOOPS for f in factors]
    shaken = [perturbed_plant(params, m * roundoff_delta) for m in ROUNDOFF_MULTIPLES]
    again = [(loop, f) for loop, f in cases if loop != "elevation"]
    plans = [(params, cases)] + [(p, again) for p in shaken]
    jobs = [partial(setup, loop, p, gains[loop], sources=loop_sources(loop, sources), duration_s=duration_s,
                    friction_feedforward=f, **kw) for p, cs in plans for loop, f in cs]
    runs = [hold_metrics(r) for r in run_many(jobs, desc="feed-forward runs")]
    first = runs[:len(cases)]
    out = {"factors": [float(f) for f in factors]}
    for loop in LOOPS:
        ms = [m for (lp, _), m in zip(cases, first) if lp == loop]
        out[loop] = {"rms_error_arcsec": [m["rms_error_arcsec"] for m in ms],
                     "peak_error_arcsec": [m["peak_error_arcsec"] for m in ms]}
    spread, base = 0.0, dict(zip(cases, first))
    for case, m in zip(again * len(shaken), runs[len(cases):]):
        for k in ("rms_error_arcsec", "peak_error_arcsec"):
            spread = max(spread, _relative_change(base[case][k], m[k]))
    out["roundoff_spread"] = spread
    return out

