"""The records of ``06_pointing_accuracy.json``: round-off-sized statistics as bounds, the error budget, the
envelope maps, the disturbances, and the ``statistical`` record (which keys ``verify`` treats as chaotic)."""

from __future__ import annotations

import numpy as np

from ..book import results
from ..studies import pointing as pt
from ..studies.pointing.disturbances import ROUNDOFF_MULTIPLES

__all__ = ["DRIFT_BOUND_RAD", "FEEDFORWARD_KEYS", "ENVELOPE_LOOPS", "bound", "bounded", "budget_records",
           "envelope_records", "yield_tolerance", "disturbance_records", "feedforward_group", "statistical_spec"]

#: The bound below which a stuck bearing's drift is round-off, rad.
DRIFT_BOUND_RAD = 1e-12
#: The keys of the friction feed-forward's runs, whose tolerance is derived from their measured round-off spread:
#: the disturbance section's runs at each estimate factor, and the improvements table's feed-forward row (the
#: same kind of run, the estimate at the true T_C, which chatters as they do).
FEEDFORWARD_KEYS = (r"friction_feedforward\.\w+\.(rms|peak)_error_arcsec\[\d+\]"
                    r"|improvements\.friction feed-forward\.\w+\.(rms|peak)_error_arcsec")
#: The loops of the envelope maps: the azimuth loops (the elevation axis sees neither twist nor balloon).
ENVELOPE_LOOPS = ("mimo", "decoupler_only")
_ARCSEC_KEYS = ("rms_error_arcsec", "peak_error_arcsec", "p95_error_arcsec", "rms_arcsec", "peak_arcsec",
                "rms_all_but_arcsec", "rms_error_after_arcsec", "min", "max", "mean")


def bound(value):
    """A statistic for the results file: ``{"below": 0.001}`` if round-off-sized, else the number."""
    if value is None or isinstance(value, bool):
        return value
    return results.below(value, pt.ROUND_OFF_ARCSEC)


def bounded(obj):
    """``obj`` with every arcsec statistic (:data:`_ARCSEC_KEYS`) passed through :func:`bound`."""
    if isinstance(obj, dict):
        return {k: (bound(v) if k in _ARCSEC_KEYS and not isinstance(v, (dict, list)) else bounded(v))
                for k, v in obj.items()}
    return [bounded(v) for v in obj] if isinstance(obj, list) else obj


def budget_records(budget: dict, sources) -> list[dict]:
    """The error budget as the results file's list of ``{"source", "mode", "rms_arcsec", ...}``."""
    out = []
    for loop, b in budget.items():
        for s in sources:
            a, w = b["alone"][s], b["without"][s]
            out.append({"source": s, "mode": loop, "rms_arcsec": None if a is None else a["rms_error_arcsec"],
                        "peak_arcsec": None if a is None else a["peak_error_arcsec"],
                        "rms_all_but_arcsec": None if w is None else w["rms_error_arcsec"]})
        out.append({"source": "all", "mode": loop, "rms_arcsec": b["all"]["rms_error_arcsec"],
                    "peak_arcsec": b["all"]["peak_error_arcsec"], "rms_all_but_arcsec": None})
        out.append({"source": "rss", "mode": loop, "rms_arcsec": pt.rss_alone(b), "peak_arcsec": None,
                    "rms_all_but_arcsec": None})
    return out


def envelope_records(P, env: dict) -> dict:
    """The ``envelope`` and ``coulomb_envelope`` records: each cell's yield, the first map's median rms and
    peak error over the seeds per cell (the Explore page shows them), and the analytic lines."""
    def yields(grid):
        return {f"{loop}_yield": np.asarray(grid[loop]["yield"]).tolist() for loop in ENVELOPE_LOOPS}
    medians = {f"{loop}_{stat}_arcsec_median": np.median(env["rate"][loop][f"{stat}_error_arcsec"], axis=-1).tolist()
               for loop in ENVELOPE_LOOPS for stat in ("rms", "peak")}
    common = {"n_seeds": len(env["seeds"]), "duration_s": P.envelope_duration_s, "sources": P.envelope_sources}
    return {
        "envelope": {"amplitude_deg": list(P.envelope_amplitudes_deg), "balloon_rate_deg_s": list(P.envelope_rates_deg_s),
                     **yields(env["rate"]), **medians,
                     "boundary_amplitude_deg": np.asarray(env["boundary_deg"]).tolist(), **common},
        "coulomb_envelope": {"coulomb_factor": list(P.envelope_coulomb_factors),
                             "amplitude_deg": list(P.envelope_amplitudes_deg), **yields(env["coulomb"]),
                             "breakaway_limit_factor": env["limit_factor"],
                             "boundary_amplitude_deg": env["default_boundary_deg"], **common},
    }


def yield_tolerance(env: dict) -> float:
    """How far round-off can move a cell's yield: the largest fraction of one cell's seeds whose peak lies
    within :data:`~balloonlqr.studies.pointing.STATISTICAL_RTOL` of 0.1° (those seeds can cross it when the
    stick/slip statistics move by that much)."""
    req, rt, worst = pt.REQUIREMENT_ARCSEC, pt.STATISTICAL_RTOL, 0.0
    for grid in (env["rate"], env["coulomb"]):
        for m in grid.values():
            near = np.abs(np.asarray(m["peak_error_arcsec"]) - req) <= rt * req
            worst = max(worst, float(near.mean(axis=-1).max()))
    return worst


def _plain(v):
    return {k: x for k, x in v.items() if k != "series"} if isinstance(v, dict) else v


def disturbance_records(dist: dict) -> dict:
    """The ``torsion_mode``, ``balloon_rate`` and ``friction_feedforward`` records of the disturbances ``dist``
    (``torsion``, ``balloon``, ``feedforward``, ``boundary_deg``), series left out."""
    ff = dist["feedforward"]           # its round-off spread goes under statistical.groups
    return {"torsion_mode": {k: _plain(v) for k, v in dist["torsion"].items()}
            | {"boundary_amplitude_deg": dist["boundary_deg"]},
            "balloon_rate": {k: _plain(v) for k, v in dist["balloon"].items()},
            "friction_feedforward": {"factors": ff["factors"]}
            | {loop: {k: [bound(x) for x in v] for k, v in ff[loop].items()} for loop in pt.LOOPS}}


def feedforward_group(spread: float) -> dict:
    """The ``statistical.groups`` entry of the feed-forward runs: :data:`~balloonlqr.studies.pointing.ROUNDOFF_MARGIN`
    times their measured round-off spread (never below the file's own ``rtol``)."""
    return {"rtol": max(pt.STATISTICAL_RTOL, pt.ROUNDOFF_MARGIN * spread), "keys": [FEEDFORWARD_KEYS],
            "measured_spread": spread, "margin": pt.ROUNDOFF_MARGIN,
            "why": "the runs with the feed-forward's estimate off chatter; the chapter reruns them on "
                   f"{len(ROUNDOFF_MULTIPLES)} plants changed by {', '.join(f'{m * pt.ROUNDOFF_DELTA:+g}' for m in ROUNDOFF_MULTIPLES)} "
                   "and takes this margin over the largest relative change"}


def statistical_spec(yield_atol: float = 0.0, groups=()) -> dict:
    """The results file's ``statistical`` record: which keys are chaotic statistics, and their tolerance.

    Every error, voltage and time statistic of a run (round-off-sized ones are bounds, :func:`bound`), within
    five times the measured sensitivity: a 1e-12 change of the plant moves them by 1e-9 to 2e-2.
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
