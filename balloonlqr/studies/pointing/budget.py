"""The error budget of a loop: each source alone, all but each, all together; and the verdict on 0.1°.

Stick-slip makes the statistics chaotic: every stick and breakaway is a
threshold decision, and thousands of them in an hour amplify the last bit of
the input (:func:`chaotic`).  Such statistics are compared within
:data:`STATISTICAL_RTOL`, and the ones that are round-off itself (below
:data:`ROUND_OFF_ARCSEC`) only as bounds.
"""

from __future__ import annotations

from functools import partial

import numpy as np

from .config import REQUIREMENT_ARCSEC, SOURCES, check_sources, loop_sources
from .runs import hold_metrics, run_many
from .setup import setup

__all__ = ["ANCHORS", "ROUND_OFF_ARCSEC", "STATISTICAL_RTOL", "ROUNDOFF_MARGIN", "ROUNDOFF_DELTA", "error_budget", "rss_alone", "verdict", "chaotic"]

#: What modern balloon pointing systems of the same pivot-plus-reaction-wheel kind achieve.
ANCHORS = (
    ("BLAST", 30.0, "about 30″ in real time (pivot + reaction wheel, with a friction feed-forward "
                    "'pivot law')"),
    ("SPIDER", 60.0, "sub-arcminute"),
    ("EBEX 2013", 1800.0, "0.5° requirement"),
)

#: Hold statistics below this are round-off (the ideal loop's error is ~1e-10″): shown and stored as a bound.
ROUND_OFF_ARCSEC = 1e-3

#: Relative tolerance with which verify compares the chaotic statistics: five times the largest change
#: the round-off check measured (2 %, the decoupler-only rms with the friction feed-forward).
STATISTICAL_RTOL = 0.1
#: A tolerance derived from a measured round-off spread is this many times the spread.
ROUNDOFF_MARGIN = 2.0
#: The relative change of every plant value with which the chapters measure a round-off spread (as the CLI's
#: ``--perturb 1e-12``).
ROUNDOFF_DELTA = 1e-12


def error_budget(loop, params, gain, *, sources=SOURCES, **kw) -> dict:
    """Each source alone, all but each, and all together, for one loop (hold scenario).

    ``kw`` goes to :func:`~balloonlqr.studies.pointing.setup.setup`.

    Returns
    -------
    dict
        ``{"none": metrics, "alone": {source: metrics or None}, "without": {source: metrics},
        "all": metrics, "runs": {...}}``; a source with no path to the loop
        (azimuth-only sources on the elevation axis) has ``None``.
    """
    src = check_sources("sources", sources)
    applicable = loop_sources(loop, src)
    jobs = {"none": []}
    for s in applicable:
        jobs[f"alone:{s}"] = [s]
    jobs["all"] = list(applicable)
    for s in applicable:
        jobs[f"without:{s}"] = [x for x in applicable if x != s]
    made = run_many([partial(setup, loop, params, gain, sources=v, **kw) for v in jobs.values()],
                    desc=f"{loop} error budget")
    runs = dict(zip(jobs, made))
    met = {k: hold_metrics(r) for k, r in runs.items()}
    return {
        "none": met["none"],
        "alone": {s: met.get(f"alone:{s}") for s in src},
        "without": {s: met.get(f"without:{s}") for s in src},
        "all": met["all"],
        "runs": runs,
    }


def rss_alone(budget: dict) -> float:
    """The root sum of squares of the single sources' rms errors of one loop's budget, arcsec."""
    return float(np.linalg.norm([m["rms_error_arcsec"] for m in budget["alone"].values() if m]))


def verdict(loops: dict) -> dict:
    """Does each loop meet 0.1° (peak ``|error|`` over the hold window), and which anchors does its rms reach?"""
    out = {}
    for loop, m in loops.items():
        out[loop] = {"meets_0p1_deg": m["meets_0p1_deg"],
                     "peak_over_requirement": m["peak_error_arcsec"] / REQUIREMENT_ARCSEC,
                     "anchors_reached": [name for name, level, _ in ANCHORS if m["rms_error_arcsec"] <= level]}
    return out


def chaotic(sources) -> bool:
    """Whether a run's statistics depend on round-off: with stiction and anything that moves a bearing.

    Every stick and breakaway is a threshold decision, and thousands of them
    in an hour amplify the last bit: a relative change of 1e-12 of the
    plant's parameters moves an hour's rms error by up to 2 % (the pointing
    chapter's round-off check).  Their digits are therefore not shown; the
    decade is, and verify compares them with :data:`STATISTICAL_RTOL`.
    """
    s = set(sources)
    return "stiction" in s and bool(s - {"stiction", "saturation", "delay"})
