"""A yield that is not by construction: each design's Monte Carlo yield as a function of the bound assumed on the
twist's amplitude.

The design chapter's Monte Carlo draws the twist's amplitude from ``[0, a_max]``; a yield under one bound says
nothing about a larger twist.  Here one set of samples draws the amplitude uniformly up to the largest bound (and
the period from a lower minimum); the yield under a bound b is the yield over the samples with ``a ≤ b``.  That is
exact, not an approximation: conditioned on ``a ≤ b``, a uniform amplitude on ``[0, a_max]`` is uniform on
``[0, b]``, and every other draw is independent of it, so those samples are a Monte Carlo of the bound b (rejection
sampling), of ``n · b/a_max`` samples on average.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..montecarlo.analysis import binomial_ci
from .evaluate import CRITERION_YIELD, monte_carlo_yield

__all__ = ["bound_samples_seed", "bound_designs", "yield_by_amplitude_bound", "holds_up_to", "recommendation",
           "RACE_AT_CHOSEN_RATE"]

#: The name of the race flown at the rate the ripple sweep chose, in the bound study.
RACE_AT_CHOSEN_RATE = "race_chosen"


def bound_samples_seed(seed: int) -> int:
    """The seed of the bound study's samples: a child of ``seed`` (:class:`numpy.random.SeedSequence`, spawn key
    (1,)), so that they differ from the main Monte Carlo's, which ``seed`` draws.

    >>> bound_samples_seed(2026) == bound_samples_seed(2026) != 2026
    True
    """
    return int(np.random.SeedSequence(seed, spawn_key=(1,)).generate_state(1)[0])


def bound_designs(designs: dict, gains: dict, chosen_race_rate_deg_s: float | None) -> tuple[dict, dict]:
    """The designs of the bound study, and their gains: ``designs``, and the race at the rate the ripple sweep chose
    (:data:`RACE_AT_CHOSEN_RATE`, the same gain) when there is one and it differs from the race's own.

    Examples
    --------
    >>> from balloonlqr.studies.pointing_design import designs as make
    >>> d = make(race_rate_deg_s=4.0, feedforward_estimate=1.0, weights_factor=100.0, dither_amplitude_A=1.0,
    ...          dither_frequency_hz=2.0)
    >>> b, g = bound_designs(d, {n: n for n in d}, 15.0)
    >>> b[RACE_AT_CHOSEN_RATE].race_rate_deg_s, g[RACE_AT_CHOSEN_RATE]
    (15.0, 'race')
    """
    out, g = dict(designs), dict(gains)
    race = designs.get("race")
    if race is not None and chosen_race_rate_deg_s and chosen_race_rate_deg_s != race.race_rate_deg_s:
        r = float(chosen_race_rate_deg_s)
        out[RACE_AT_CHOSEN_RATE] = replace(race, name=RACE_AT_CHOSEN_RATE, title=f"race {r:g} °/s",
                                           race_rate_deg_s=r)
        g[RACE_AT_CHOSEN_RATE] = gains["race"]
    return out, g


def yield_by_amplitude_bound(designs: dict, gains: dict, samples, bounds_deg, **kw) -> dict:
    """Each design's yield of 0.1° under each bound on the twist's amplitude, from one set of ``samples`` drawn
    up to the largest bound.

    ``gains`` holds each design's MIMO gain; ``kw`` goes to
    :func:`~balloonlqr.studies.pointing_design.monte_carlo_yield`.

    Returns
    -------
    dict
        ``amplitude_max_deg`` (the bounds), ``n_samples`` and, per design, ``value``, ``interval`` (Clopper-Pearson
        95 %) and ``n`` for each bound, and ``peak_arcsec`` (every sample's peak; None where it diverged).
    """
    amp = np.array([s.magnitudes["amplitude_deg"] for s in samples])
    out = {"amplitude_max_deg": [float(b) for b in bounds_deg], "n_samples": len(samples), "designs": {}}
    for name, d in designs.items():
        mc = monte_carlo_yield(d, samples, gains[name], **kw)
        meets = np.array([bool(h and h["meets_0p1_deg"]) for h in mc["holds"]])
        rows = {"value": [], "interval": [], "n": []}
        for b in bounds_deg:
            inside = amp <= b
            n, k = int(inside.sum()), int(meets[inside].sum())
            rows["value"].append(k / n if n else None)
            rows["interval"].append(list(binomial_ci(k, n)) if n else [None, None])
            rows["n"].append(n)
        rows["peak_arcsec"] = [h["peak_error_arcsec"] if h else None for h in mc["holds"]]
        out["designs"][name] = rows
    return out


def holds_up_to(bounds: dict, name: str) -> float | None:
    """The largest bound up to which the design meets :data:`~.evaluate.CRITERION_YIELD` under every bound (None if
    it fails the smallest)."""
    best = None
    for b, v in zip(bounds["amplitude_max_deg"], bounds["designs"][name]["value"]):
        if v is None or v < CRITERION_YIELD:
            break
        best = b
    return best


def recommendation(designs: dict, recommended: str | None, bounds: dict, *, chosen_race_rate_deg_s,
                   design_ripple: float) -> dict:
    """What the chapter recommends, from the numbers: the design (:func:`~.evaluate.recommend`), its settings (the
    race's rate, or the dither's amplitude and frequency), and the largest twist bound up to which its yield meets
    the criterion (:func:`holds_up_to`, None if it fails the smallest).

    A race is recommended at the rate the ripple sweep supports at ``design_ripple``
    (``chosen_race_rate_deg_s``, :func:`~.race.choose_race_rate`) when the bound study flew it
    (:data:`RACE_AT_CHOSEN_RATE`), and its bound is that rate's; ``holds_to_amplitude_deg_at_design_rate`` is the
    bound at the rate of the comparison."""
    d = designs.get(recommended) if recommended else None
    row = recommended
    if d is not None and d.race_rate_deg_s and RACE_AT_CHOSEN_RATE in bounds["designs"]:
        row = RACE_AT_CHOSEN_RATE
    race = d is not None and bool(d.race_rate_deg_s)
    return {"design": recommended, "bound_design": row,
            "race_rate_deg_s": (chosen_race_rate_deg_s if row == RACE_AT_CHOSEN_RATE else d.race_rate_deg_s)
            if race else None,
            "dither_amplitude_A": d.dither_amplitude_A if d is not None and d.dither_amplitude_A else None,
            "dither_frequency_hz": d.dither_frequency_hz if d is not None and d.dither_amplitude_A else None,
            "holds_to_amplitude_deg": holds_up_to(bounds, row) if recommended else None,
            "holds_to_amplitude_deg_at_design_rate": holds_up_to(bounds, recommended) if race else None,
            "design_ripple": design_ripple, "race_rate_for_ripple_deg_s": chosen_race_rate_deg_s}
