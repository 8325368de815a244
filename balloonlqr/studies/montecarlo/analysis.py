"""What the table of samples says: yields with Clopper-Pearson intervals, stable against certified, the worst samples.

Every function here reads the table of :func:`~balloonlqr.studies.montecarlo.scheduling.run_study`
(one row per sample) and returns plain numbers, lists and dicts; the chapter's page
(:mod:`balloonlqr.book.pages.monte_carlo`) formats them.
"""

from __future__ import annotations

import math

import numpy as np

from ...model import torsion
from ...model.params import BalloonParams
from ...sim import metrics
from .. import pointing
from .scenario import Scenario
from ... import lazy

pd = lazy.module("pandas")  # executed at first use (balloonlqr.lazy)
stats = lazy.module("scipy.stats")

__all__ = ["SPECIFICATIONS", "CONFIDENCE", "WORST_COLUMNS", "peak_drive", "binomial_ci", "pass_columns",
           "summarise", "worst_samples", "with_factors", "hold_summary", "settling_split", "torsion_periods"]

#: The specifications of the yield, in the order of the chapter's table.
SPECIFICATIONS = ("stable", "overshoot", "settled", "voltage", "all_step", "pointing")

#: Confidence level of the yields' intervals (Clopper-Pearson).
CONFIDENCE = 0.95

#: The figures kept for each worst sample.
WORST_COLUMNS = ("overshoot_deg", "settling_time_s", "max_abs_voltage_D", "max_abs_voltage_W", "growth_rate_per_s",
                 "decay_rate_per_s", "stable", "eq46_gap_db")


def peak_drive(table: pd.DataFrame) -> pd.Series:
    """Each sample's larger peak amplifier output of the two motors (V, or A under current drive)."""
    return table[["max_abs_voltage_D", "max_abs_voltage_W"]].max(axis=1)


def binomial_ci(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Clopper-Pearson (exact) interval of a proportion ``k/n``."""
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="exact")
    return float(ci.low), float(ci.high)


def pass_columns(table: pd.DataFrame, scenario: Scenario) -> dict[str, pd.Series]:
    """Whether each sample meets each specification (pointing: only the samples with a hold)."""
    out = {
        "stable": table["stable"].astype(bool),
        "overshoot": table["overshoot_deg"] <= scenario.overshoot_limit_deg,
        "settled": table["settling_time_s"].notna(),
        "voltage": peak_drive(table) <= scenario.voltage_limit_V,
    }
    out["all_step"] = out["stable"] & out["overshoot"] & out["settled"] & out["voltage"]
    if "hold_peak_arcsec" in table:
        held = table["hold_peak_arcsec"].notna()
        out["pointing"] = (table["hold_peak_arcsec"] <= pointing.REQUIREMENT_ARCSEC)[held]
    return out


def _yields(passes: dict) -> dict:
    out: dict = {"yield": {}, "yield_ci": {}, "yield_n": {}}
    for name in SPECIFICATIONS:
        if name not in passes or passes[name].size == 0:
            continue
        col = passes[name]
        k, n = int(col.sum()), int(col.size)
        out["yield"][name] = k / n if n else None
        out["yield_ci"][name] = list(binomial_ci(k, n)) if n else None
        out["yield_n"][name] = n
    return out


def summarise(table: pd.DataFrame, scenario: Scenario, *, k_mu: float, k_exact: float) -> dict:
    """Yields with intervals, and the certified fractions against the stable ones.

    Returns
    -------
    dict
        ``yield`` (specification -> fraction), ``yield_ci`` (-> [low, high]),
        ``yield_n`` (-> samples judged), ``stable_fraction``,
        ``design_stable_fraction``, ``eq46_certified_fraction``,
        ``mu_box_fraction`` (samples whose friction and motor-constant changes
        lie in the μ-certified box), ``exact_box_fraction`` (in the largest box
        the eigenvalues show stable), ``certified_but_unstable`` (Eq. (46)'s counts of
        samples certified by Eq. (46) or inside the μ box, yet unstable in the
        design model, or with ``_sampled``, in the sampled loop),
        ``unstable_only_sampled`` (unstable sampled loop, stable design model)
        ``n_diverged`` and ``slowest_decay_per_s`` (the stable samples' slowest
        decay, :func:`balloonlqr.sim.mcengine.decay_rate`; None without one).
    """
    out = _yields(pass_columns(table, scenario))
    in_mu = table["mu_variation"] < k_mu
    in_exact = table["mu_variation"] < k_exact
    out.update(
        stable_fraction=float(table["stable"].mean()),
        design_stable_fraction=float(table["design_stable"].mean()),
        eq46_certified_fraction=float(table["eq46_certified"].mean()),
        mu_box_fraction=float(in_mu.mean()),
        exact_box_fraction=float(in_exact.mean()),
        certified_but_unstable={                     # Eq. (46) certifies a sample with all its parameters
            "eq46": int((table["eq46_certified"] & ~table["design_stable"]).sum()),
            "eq46_sampled": int((table["eq46_certified"] & ~table["stable"]).sum()),
        },
        # the μ box certifies only the family that varies the frictions and motor constants (everything else
        # nominal); a sample varies more, so being inside the box certifies nothing (issue 21)
        inside_mu_box_but_unstable={
            "continuous": int((in_mu & ~table["design_stable"]).sum()),
            "sampled": int((in_mu & ~table["stable"]).sum()),
        },
        unstable_only_sampled=int((~table["stable"] & table["design_stable"]).sum()),
        n_diverged=int(table["diverged_at_s"].notna().sum()),
        slowest_decay_per_s=_slowest_decay(table),
        n_samples=len(table),
    )
    return out


def _slowest_decay(table: pd.DataFrame) -> float | None:
    """The largest decay rate (closest to 0, 1/s) of the stable samples' loops, or None."""
    d = table.loc[table["stable"].astype(bool), "decay_rate_per_s"]
    return float(d.max()) if len(d) else None


def _value(row, column: str):
    x = row[column]
    if isinstance(x, float) and math.isnan(x):
        return None
    return bool(x) if column == "stable" else float(x)


def worst_samples(table: pd.DataFrame, varied, n: int = 5) -> list[dict]:
    """The ``n`` worst samples: unstable ones first (fastest growth), then by overshoot.

    Each is ``{"sample", "parameters": {name: value}, "metrics": {column: value or None}}``
    with the columns of :data:`WORST_COLUMNS`.
    """
    key = np.where(table["stable"], table["overshoot_deg"].fillna(np.inf), np.inf)
    order = np.lexsort((-table["growth_rate_per_s"].to_numpy(), -key))[:n]
    out = []
    for i in order:
        row = table.iloc[int(i)]
        out.append({"sample": int(row["sample"]),
                    "parameters": {v: float(row[v]) for v in varied},
                    "metrics": {c: _value(row, c) for c in WORST_COLUMNS}})
    return out


def with_factors(worst: list, nominal: BalloonParams) -> list:
    """The worst samples with each parameter also as its factor of the nominal value."""
    return [{**w, "factors": {k: v / getattr(nominal, k) for k, v in w["parameters"].items()}} for w in worst]


def hold_summary(table: pd.DataFrame) -> dict | None:
    """Minimum, median and maximum of the hold's rms and peak error over the samples that ran it."""
    held = table["hold_peak_arcsec"].notna()
    if not held.any():
        return None
    out = {"n": int(held.sum())}
    for key in ("rms", "peak"):
        v = table.loc[held, f"hold_{key}_arcsec"].to_numpy()
        out[f"{key}_arcsec"] = {"min": float(v.min()), "median": float(np.median(v)), "max": float(v.max())}
    return out


def settling_split(table: pd.DataFrame, command_deg: float) -> dict:
    """The 2 % settling times of the samples whose undershoot leaves the ±2 % band, and of the others.

    Returns ``{"outside": (n, min, max), "inside": (n, min, max)}`` (times in s; None where empty).
    """
    band = metrics.SETTLING_BANDS[0] * abs(command_deg)
    out = {}
    for key, mask in (("outside", table["undershoot_deg"] > band), ("inside", table["undershoot_deg"] <= band)):
        t = table.loc[mask, "settling_time_s"].dropna()
        out[key] = (int(mask.sum()), float(t.min()), float(t.max())) if len(t) else (int(mask.sum()), None, None)
    return out


def torsion_periods(table: pd.DataFrame, nominal: BalloonParams) -> np.ndarray:
    """Each sample's locked-decoupler torsion period, s (:func:`balloonlqr.model.torsion.locked_period`);
    parameters not in the table are nominal."""
    col = {n: (table[n].to_numpy() if n in table else np.full(len(table), getattr(nominal, n)))
           for n in ("I_D", "I_G", "k_BD")}
    return torsion.locked_period(col["I_D"], col["I_G"], col["k_BD"], nominal.g)
