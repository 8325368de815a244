"""The Monte Carlo chapter's results file (``07_monte_carlo.json``) and its per-sample table: the records, the
round-off-sized growth rates as bounds, and the ``statistical`` record of the hold statistics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import lazy
from ..book import results
from ..studies import pointing

pd = lazy.module("pandas")  # executed at first use (balloonlqr.lazy)

__all__ = ["SAMPLES_SUFFIX", "HOLD_STATISTICS", "statistical_spec", "growth_record", "stress_record", "write_samples"]

#: Suffix of the per-sample table written beside the results JSON.
SAMPLES_SUFFIX = "_samples.parquet"


#: Keys of the results file that are chaotic statistics of the stick-slip hold (see the pointing chapter).
HOLD_STATISTICS = r"hold\.(rms_arcsec|peak_arcsec)\.(min|median|max)"


def statistical_spec() -> dict:
    """The results file's ``statistical`` record for the hold statistics (as the pointing chapter's)."""
    return {"rtol": pointing.STATISTICAL_RTOL, "keys": [HOLD_STATISTICS],
            "why": "stick-slip statistics depend on round-off in their last digits (see the pointing chapter)"}


def growth_record(g: float, tolerance: float):
    """A growth rate for the results file: ``{"below": tol}`` when it is round-off, else the number."""
    if g is None or not np.isfinite(g):
        return None
    return {"below": float(tolerance)} if g < tolerance else float(g)


def _worst_records(worst: list, tol: float) -> list:
    out = []
    for w in worst:
        m = dict(w["metrics"])
        m["growth_rate_per_s"] = growth_record(m["growth_rate_per_s"], tol)
        out.append({"sample": w["sample"], "parameters": w["parameters"], "metrics": m})
    return out


#: The parts of a summary that the results file keeps, for the samples and for the stress test.
_SUMMARY_KEYS = ("yield", "yield_ci", "yield_n", "stable_fraction", "design_stable_fraction",
                 "eq46_certified_fraction", "mu_box_fraction", "exact_box_fraction", "certified_but_unstable",
                 "inside_mu_box_but_unstable", "unstable_only_sampled", "n_diverged", "slowest_decay_per_s")


def stress_record(summary: dict, worst: list, tol: float) -> dict:
    """The stress test's part of the results file."""
    return {**{k: summary[k] for k in (*_SUMMARY_KEYS, "n_samples")}, "worst": _worst_records(worst, tol)}


def write_samples(table: pd.DataFrame, stem: str, directory=".") -> str:
    """Write the per-sample table as ``<stem>_samples.parquet`` (atomically); return its file name."""
    name = f"{stem}{SAMPLES_SUFFIX}"
    results.atomic_write(Path(directory) / name, lambda tmp: table.to_parquet(tmp, index=False, engine="pyarrow"))
    return name
