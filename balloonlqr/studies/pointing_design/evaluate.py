"""Each design judged: its yield of 0.1° over the envelope and over the Monte Carlo samples, its disk margins,
its flywheel and voltage budgets, and the recommendation.

The designs fly the pointing study's nonlinear plant (:mod:`balloonlqr.studies.pointing`) with its
compiled engine; a run meets 0.1° when its peak error over the hold window is within it
(:func:`~balloonlqr.studies.pointing.hold_metrics`).  The gains are designed on the nominal plant: a
Monte Carlo sample's controller does not know its plant.
"""

from __future__ import annotations

from functools import partial

import numpy as np

from ...design import loops
from ...design import robustness as rb
from ...sim.engine import SimulationError
from ..montecarlo.analysis import binomial_ci
from ..pointing import envelope as pe
from ..pointing.budget import STATISTICAL_RTOL
from ..pointing.config import REQUIREMENT_ARCSEC
from ..pointing.runs import hold_metrics, run, threaded
from ..pointing.setup import setup
from .designs import Design

__all__ = ["CRITERION_YIELD", "LOOP", "MARGIN_OMEGA", "monte_carlo_yield", "envelope_yield", "design_margins",
           "budgets", "compare", "recommend", "yield_tolerance", "envelope_medians"]

#: The criterion stated in advance: a design meets 0.1° when at least this fraction of the Monte Carlo
#: samples does.
CRITERION_YIELD = 0.95
#: The loop the designs are for (the flywheel and the decoupler).
LOOP = "mimo"
#: The frequency grid of the disk margins, rad/s (as the singular-value chapter's).
MARGIN_OMEGA = (1e-3, 1e3, 601)


def _hold(design: Design, sample, gain, *, sources, duration_s: float, **kw) -> dict | None:
    """One sample's hold metrics, or None if the run diverged (a failure of the sample)."""
    try:
        return hold_metrics(run(setup(LOOP, sample.params, gain, sources=sources, config=sample.config,
                                      seed=sample.seed, duration_s=duration_s, **design.run_settings(), **kw)))
    except SimulationError:
        return None


def monte_carlo_yield(design: Design, samples, gain, *, sources, duration_s: float, **kw) -> dict:
    """The fraction of ``samples`` whose hold meets 0.1°, with its Clopper-Pearson 95 % interval.

    Returns
    -------
    dict
        ``n``, ``meets``, ``yield``, ``interval`` ([low, high]), ``diverged``, the hold metrics of every
        sample (``holds``: None where the run diverged) and the budgets over them (:func:`budgets`).
    """
    holds = threaded([partial(_hold, design, s, gain, sources=sources, duration_s=duration_s, **kw) for s in samples],
                     desc=f"Monte Carlo, {design.title}")
    meets = sum(bool(h and h["meets_0p1_deg"]) for h in holds)
    lo, hi = binomial_ci(meets, len(holds))
    return {"n": len(holds), "meets": meets, "yield": meets / len(holds), "interval": [lo, hi],
            "diverged": sum(h is None for h in holds), "holds": holds, "budgets": budgets(holds)}


def budgets(holds) -> dict:
    """The flywheel's speed range (rpm, relative to the gondola) and the largest amplifier output (V) over
    the holds that did not diverge."""
    ok = [h for h in holds if h is not None]
    return {"flywheel_rpm_min": float(min(h["flywheel_rpm_min"] for h in ok)),
            "flywheel_rpm_max": float(max(h["flywheel_rpm_max"] for h in ok)),
            "max_abs_voltage": float(max(h["max_abs_voltage"] for h in ok))}


def envelope_yield(design: Design, params, gain, config, *, amplitudes_deg, rates_deg_s, seeds, **kw) -> dict:
    """The design's envelope map (twist amplitude × balloon rate, :func:`~balloonlqr.studies.pointing.envelope.envelope`),
    and ``yield``, the fraction of all its runs (cells × seeds) that meet 0.1°."""
    env = pe.envelope(LOOP, params, gain, config, amplitudes_deg=amplitudes_deg, rates_deg_s=rates_deg_s,
                      seeds=seeds, **design.run_settings(), **kw)
    return {"map": env, "yield": float(np.mean(env["peak_error_arcsec"] <= REQUIREMENT_ARCSEC))}


def design_margins(design: Design, params, weights: dict) -> dict:
    """The balanced disk margins (skew 0) of the design's continuous MIMO loop with its motors, broken at the
    plant input (:func:`balloonlqr.design.loops.disk_margins`).

    The race and the feed-forward leave the linear loop as designed (a constant rate, a torque by a sign),
    so their margins are the as-designed ones.  ``disk_margin_db`` is the smaller of the two gain margins'
    magnitudes.
    """
    Q, R = design.weights(weights)[LOOP]
    d = loops.disk_margins(loops.build_loop(LOOP, "motor", params, Q, R), rb.frequency_grid(*MARGIN_OMEGA))
    lo, hi = d["gain_margin_db"]
    return {"disk_margin_db": float(min(-lo, hi)), "disk_margin_deg": float(d["phase_margin_deg"]),
            "alpha": d["alpha"]}


def compare(designs: dict, params, weights: dict, *, dt: float, samples, envelope: dict, sources,
             duration_s: float, **kw) -> dict:
    """Every design's envelope yield, Monte Carlo yield, margins and budgets, by name.

    ``envelope`` holds the map's ``config``, ``amplitudes_deg``, ``rates_deg_s`` and ``seeds``; ``kw`` goes
    to :func:`~balloonlqr.studies.pointing.setup` (the substeps, the flywheel speed).
    """
    out = {}
    for name, d in designs.items():
        gain = d.gains(params, weights, dt)[LOOP]
        env = envelope_yield(d, params, gain, envelope["config"], amplitudes_deg=envelope["amplitudes_deg"],
                             rates_deg_s=envelope["rates_deg_s"], seeds=envelope["seeds"], sources=sources,
                             duration_s=duration_s, dt=dt, **kw)
        mc = monte_carlo_yield(d, samples, gain, sources=sources, duration_s=duration_s, dt=dt, **kw)
        out[name] = {"design": d, "envelope": env, "monte_carlo": mc, "margins": design_margins(d, params, weights)}
    return out


def recommend(results: dict) -> str | None:
    """The design to fly: of those whose Monte Carlo yield meets :data:`CRITERION_YIELD`, the one with the
    highest lower bound of its interval, then the highest envelope yield, then the smallest amplifier output;
    None if no design meets the criterion."""
    ok = [n for n, r in results.items() if r["monte_carlo"]["yield"] >= CRITERION_YIELD]
    if not ok:
        return None
    return max(ok, key=lambda n: (results[n]["monte_carlo"]["interval"][0], results[n]["envelope"]["yield"],
                                  -results[n]["monte_carlo"]["budgets"]["max_abs_voltage"]))


def yield_tolerance(results: dict, extra=()) -> float:
    """How far round-off can move a yield: the largest fraction of a design's Monte Carlo samples (or of an
    envelope cell's seeds, or of the runs of one yield in ``extra``: arrays whose last axis holds them) whose peak
    lies within :data:`~balloonlqr.studies.pointing.STATISTICAL_RTOL` of 0.1°.

    A run whose peak error lies that close to the requirement can cross it when its stick/slip statistics
    move in their last digits, so a yield (the fraction of runs that meet 0.1°) is reproducible only to
    within this fraction.
    """
    req, rt = REQUIREMENT_ARCSEC, STATISTICAL_RTOL
    worst = 0.0
    for r in results.values():
        peaks = np.array([h["peak_error_arcsec"] if h else np.inf for h in r["monte_carlo"]["holds"]])
        worst = max(worst, float(np.mean(np.abs(peaks - req) <= rt * req)))
        env = np.asarray(r["envelope"]["map"]["peak_error_arcsec"])
        worst = max(worst, float((np.abs(env - req) <= rt * req).mean(axis=-1).max()))
    for peaks in extra:
        peaks = np.asarray(peaks, dtype=float)
        if peaks.size:
            worst = max(worst, float((np.abs(peaks - req) <= rt * req).mean(axis=-1).max()))
    return worst


def envelope_medians(design: Design, env: dict) -> dict:
    """Each envelope cell's median rms and peak error over its seeds (``envelope_rms_arcsec_median``,
    ``envelope_peak_arcsec_median``; the Explore page shows them), from the map of :func:`envelope_yield`.

    They are null (None in every cell) for a design with the friction feed-forward, whose holds chatter:
    between the book's execution and its ``--perturb 1e-12`` execution its cells' medians moved by up to 25 %
    (the other designs' by under 3e-7), so no digit of them is fixed (December 2026; the pointing chapter
    measures the same chatter, 15 %).
    """
    out = {}
    for stat in ("rms", "peak"):
        m = np.median(env[f"{stat}_error_arcsec"], axis=-1)
        out[f"envelope_{stat}_arcsec_median"] = np.full(m.shape, None).tolist() if design.friction_feedforward else m
    return out
