"""The pointing chapter's results file (``06_pointing_accuracy.json``): its records, the round-off-sized
statistics stored as bounds, and the ``statistical`` record that tells ``balloonlqr verify`` which keys are
chaotic statistics and their tolerance.
"""

from __future__ import annotations

from ..book import results
from ..studies import pointing as pt

__all__ = ["DRIFT_BOUND_RAD", "FEEDFORWARD_KEYS", "feedforward_group", "budget_records", "statistical_spec", "record", "bounded", "chapter_results"]

#: The bound below which a stuck bearing's drift is round-off, rad.
DRIFT_BOUND_RAD = 1e-12


def budget_records(budget: dict, sources) -> list[dict]:
    """The error budget as the results file's list of ``{"source", "mode", "rms_arcsec", ...}``."""
    out = []
    for loop, b in budget.items():
        for s in sources:
            a, w = b["alone"][s], b["without"][s]
            out.append({"source": s, "mode": loop,
                        "rms_arcsec": None if a is None else a["rms_error_arcsec"],
                        "peak_arcsec": None if a is None else a["peak_error_arcsec"],
                        "rms_all_but_arcsec": None if w is None else w["rms_error_arcsec"]})
        out.append({"source": "all", "mode": loop, "rms_arcsec": b["all"]["rms_error_arcsec"],
                    "peak_arcsec": b["all"]["peak_error_arcsec"], "rms_all_but_arcsec": None})
        out.append({"source": "rss", "mode": loop, "rms_arcsec": pt.rss_alone(b), "peak_arcsec": None,
                    "rms_all_but_arcsec": None})
    return out


#: The keys of the friction feed-forward's runs, whose tolerance is derived from their measured round-off spread.
FEEDFORWARD_KEYS = r"friction_feedforward\.\w+\.(rms|peak)_error_arcsec\[\d+\]"


def feedforward_group(spread: float) -> dict:
    """The ``statistical.groups`` entry of the feed-forward runs: :data:`~balloonlqr.studies.pointing.ROUNDOFF_MARGIN`
    times their measured round-off spread (never below the file's own ``rtol``)."""
    return {"rtol": max(pt.STATISTICAL_RTOL, pt.ROUNDOFF_MARGIN * spread), "keys": [FEEDFORWARD_KEYS],
            "measured_spread": spread, "margin": pt.ROUNDOFF_MARGIN,
            "why": "the runs with the feed-forward's estimate off chatter; the chapter reruns them on the plant "
                   f"changed by ±{pt.ROUNDOFF_DELTA:g} and takes this margin over the largest relative change"}


def statistical_spec(yield_atol: float = 0.0, groups=()) -> dict:
    """The results file's ``statistical`` record: which keys are chaotic statistics, and their tolerance.

    Every error, voltage and time statistic of a run (the round-off-sized
    ones are stored as bounds, see :func:`record`).  The tolerance is set
    from the measured sensitivity: a relative change of 1e-12 of the plant
    moves an hour's stick-slip statistics by 1e-9 to 2e-2 (the decoupler
    loop, whose light body rattles against its bearing, the most).
    """
    stat = r"(rms|peak|p95)_error_arcsec|max_abs_voltage|saturated_fraction|flywheel_rpm_(min|max)"
    return {
        "rtol": pt.STATISTICAL_RTOL,
        "keys": [
            rf"modes\.\w+\.({stat})",
            r"error_budget\[\d+\]\.(rms_arcsec|peak_arcsec|rms_all_but_arcsec)",
            rf"slew\.\w+\.(overshoot_deg|time_to_0p1_deg_s|rms_error_after_arcsec|{stat})",
            rf"improvements\.[^.]+\.\w+\.({stat})",
            r"verdict\.\w+\.peak_over_requirement",
            r"seed_spread\.\w+\.(min|max|mean)",
            r"stiction_check\.reference\[\d+\]\.(max_difference_arcsec|max_error_arcsec|"
            r"max_difference_relative)",
            r"torsion_mode\.\w+\.(rms_error_arcsec|peak_error_arcsec|amplitude_after_window_deg)",
            r"envelope\.\w+_(rms|peak)_arcsec_median\[\d+\]\[\d+\]",
        ],
        "why": "stick-slip statistics depend on round-off in their last digits: a 1e-12 change of the plant "
               "moves them by up to 2 % (see the pointing chapter)",
        "groups": list(groups),
        "absolute": {"atol": yield_atol, "keys": [r"(coulomb_)?envelope\.\w+_yield\[\d+\]\[\d+\]"],
                     "why": "a cell's yield moves by one seed for every seed whose peak lies within the statistical "
                            "tolerance of 0.1°; atol is the largest fraction of a cell's seeds that do "
                            "(pointing_envelope.yield_tolerance)"},
    }


def record(value):
    """A statistic for the results file: ``{"below": 0.001}`` if round-off-sized, else the number."""
    if value is None or isinstance(value, bool):
        return value
    return results.below(value, pt.ROUND_OFF_ARCSEC)


_ARCSEC_KEYS = ("rms_error_arcsec", "peak_error_arcsec", "p95_error_arcsec", "rms_arcsec", "peak_arcsec",
                "rms_all_but_arcsec", "rms_error_after_arcsec", "min", "max", "mean")


def bounded(obj):
    """``obj`` with every arcsec statistic (:data:`_ARCSEC_KEYS`) passed through :func:`record`."""
    if isinstance(obj, dict):
        return {k: (record(v) if k in _ARCSEC_KEYS and not isinstance(v, (dict, list)) else bounded(v))
                for k, v in obj.items()}
    if isinstance(obj, list):
        return [bounded(v) for v in obj]
    return obj


def chapter_results(*, modes, budget, sources, slew, windup, noise_levels, improvements, check, spread, torsion,
                    envelope, yield_atol, parameters, disturbances=None, groups=()) -> dict:
    """The pointing chapter's results file: the keys the chapter documents, round-off-sized values as bounds."""
    out = {
        "modes": {loop: {k: v for k, v in m.items() if k != "stick_events"}
                  | {"stick_slip": {b: bool(k) for b, k in m["stick_events"].items()}} for loop, m in modes.items()},
        "error_budget": budget_records(budget, sources),
        "slew": slew,
        "windup": windup,
        "noise_levels": noise_levels,
        "improvements": {name: {m: {k: v[m][k] for k in ("rms_error_arcsec", "peak_error_arcsec", "meets_0p1_deg")}
                                for m in pt.LOOPS} for name, v in improvements.items()},
        "verdict": pt.verdict(modes),
        "stiction_check": {**check, "holding_drift_rad": {k: results.below(v, DRIFT_BOUND_RAD)
                                                          for k, v in check["holding_drift_rad"].items()}},
        "torsion": torsion,
        "seed_spread": spread,
        **envelope,
        **(disturbances or {}),
        "statistical": statistical_spec(yield_atol, groups),
        "parameters": parameters,
    }
    return bounded(out)
