"""The Monte Carlo chapter's results file (``07_monte_carlo.json``) and its per-sample table: the record, the
round-off-sized growth rates as bounds, and the ``statistical`` record of the hold statistics.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..book import results
from ..studies import montecarlo as mc, pointing

__all__ = ["SAMPLES_SUFFIX", "HOLD_STATISTICS", "statistical_spec", "growth_record", "record", "save"]

#: Suffix of the per-sample table written beside the results JSON.
SAMPLES_SUFFIX = "_samples.parquet"

#: Keys of the results file that are chaotic statistics of the stick-slip hold (see the pointing chapter).
HOLD_STATISTICS = r"hold\.(rms_arcsec|peak_arcsec)\.(min|median|max)"

#: The parts of a summary that the results file keeps, for the samples and for the stress test.
_SUMMARY_KEYS = ("yield", "yield_ci", "yield_n", "stable_fraction", "design_stable_fraction",
                 "eq46_certified_fraction", "mu_box_fraction", "exact_box_fraction", "certified_but_unstable",
                 "inside_mu_box_but_unstable", "unstable_only_sampled", "n_diverged", "slowest_decay_per_s")


def statistical_spec() -> dict:
    """The results file's ``statistical`` record for the hold statistics (as the pointing chapter's)."""
    return {"rtol": pointing.STATISTICAL_RTOL, "keys": [HOLD_STATISTICS],
            "why": "stick-slip statistics depend on round-off in their last digits (see the pointing chapter)"}


def growth_record(g: float, tolerance: float):
    """A growth rate for the results file: ``{"below": tol}`` when it is round-off, else the number."""
    if g is None or not np.isfinite(g):
        return None
    return {"below": float(tolerance)} if g < tolerance else float(g)


def _worst(worst: list, tol: float) -> list:
    return [{"sample": w["sample"], "parameters": w["parameters"],
             "metrics": {**w["metrics"], "growth_rate_per_s": growth_record(w["metrics"]["growth_rate_per_s"], tol)}}
            for w in worst]


def _step(step: dict, tol: float) -> dict:
    return {k: (growth_record(v, tol) if k == "growth_rate_per_s" else v)
            for k, v in step.items() if not (isinstance(v, float) and math.isnan(v))}


def record(P, *, params, spec, scenario, nominal: dict, population: dict, boxes: dict, summary: dict, worst: list,
           hold: dict | None, sensitivity: dict | None, stress_summary: dict | None = None,
           stress_worst: list | None = None, samples_file: str) -> dict:
    """The results record of ``07_monte_carlo.json`` from the notebook's named results: the samples'
    ``summary`` (:func:`balloonlqr.studies.montecarlo.summarise`) and ``worst`` samples, the μ and exact
    ``boxes``, the ``sensitivity`` and the stress test's summary and worst samples (None: no stress test)."""
    tol = scenario.growth_tolerance_per_s
    return {
        "n_samples": P.n_samples, "seed": P.seed, "chunk_size": P.chunk_size,
        **{k: summary[k] for k in _SUMMARY_KEYS},
        "certificate_grid": mc.certificate_grid(scenario.omega),
        "boxes": {k: v for k, v in boxes.items() if k != "blocks"} | {"blocks": boxes["blocks"]},
        "limits": {"overshoot_deg": scenario.overshoot_limit_deg, "voltage_V": scenario.voltage_limit_V,
                   "growth_tolerance_per_s": tol},
        "nominal": _step(nominal, tol), "population_median": _step(population, tol),
        "worst": _worst(worst, tol),
        "sensitivity": sensitivity,
        "hold": hold,
        "stress": None if stress_summary is None else
        {**{k: stress_summary[k] for k in (*_SUMMARY_KEYS, "n_samples")}, "worst": _worst(stress_worst, tol)},
        "distributions": {n: d.as_mapping() for n, d in spec.distributions.items()},
        "back_emf_tied": spec.back_emf_tied,
        "samples_file": samples_file,
        "statistical": statistical_spec(),
        "parameters": {"notebook": P.record(), "plant": params.as_dict()},
    }


def save(P, table, directory=".", **named) -> dict:
    """Write the table of samples (``<stem>_samples.parquet``, atomically) and the results file of
    :func:`record` (``named``: its keyword arguments but ``samples_file``); return the record."""
    samples_file = f"{P.stem}{SAMPLES_SUFFIX}"
    results.atomic_write(Path(directory) / samples_file,
                         lambda tmp: table.to_parquet(tmp, index=False, engine="pyarrow"))
    rec = record(P, samples_file=samples_file, **named)
    path = results.save(P.stem, rec, directory)
    print(f"wrote {path.name} and {samples_file}")
    return rec
