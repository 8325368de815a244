"""Chapter 10, a design that meets 0.1° over the envelope (beyond the paper; issue 19, C): its parameters and
its results record (``08_pointing_design.json``).

The notebook designs the remedies of :mod:`balloonlqr.studies.pointing_design`, flies each one over the
pointing chapter's envelope map and over Monte Carlo samples, and shows the comparison with
:mod:`balloonlqr.book.pages.pointing_design`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import ClassVar

from ..book import results
from ..design import problem, synthesis
from ..sim import discretize
from ..studies import pointing as pt
from ..studies import pointing_design as pd_
from ..studies.pointing import envelope as pe
from ..limits import costs
from .base import WeightParams, check_plant, param, plant_params
from ..limits.bounds import DT_NOTE, SEED_NOTE, Size, Sizes, check_sample_rule

__all__ = ["Params", "record", "save"]

#: The size parameters and their bounds (:func:`balloonlqr.limits.costs.pointing_design`).
SIZES = Sizes(costs.pointing_design, (Size("design_hold_duration_s", "s"), Size("mc_samples"), Size("envelope_seeds"),
                                      Size("substeps")),
              costs=("dt", "envelope_amplitudes_deg", "envelope_rates_deg_s"))


def _count(name, value):
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{name} = {value!r}: must be an integer >= 1")
    return value


@dataclass(frozen=True)
class Params(WeightParams):
    """The design chapter's parameters."""

    stem: ClassVar[str] = "08_pointing_design"
    race_rate_deg_s: float = param(4.0, "the race design: rate of the decoupler bearing's driven race", unit="deg/s",
                                   check=pt.check_positive("the race's rate, deg/s"))
    feedforward_estimate: float = param(1.0, "the feed-forward design: its estimate of T_C over the true one",
                                        check=pt.check_positive("a ratio"))
    weights_factor: float = param(100.0, "the re-weighted design: factor on every LQR state weight",
                                  check=pt.check_positive("a factor"))
    sources: list[str] = param(list(pt.SOURCES), "error sources switched on in every run", check=pt.check_sources)
    design_hold_duration_s: float = param(300.0, "length of every hold (envelope cells and Monte Carlo samples)",
                                   unit="s", check=pt.check_hold_length, limit=SIZES.note("design_hold_duration_s"))
    mc_samples: int = param(100, "Monte Carlo samples per design (the same samples for every design)",
                            check=_count, limit=SIZES.note("mc_samples"))
    mc_amplitude_deg: list[float] = param([0.0, 30.0], "Monte Carlo: the twist's amplitude, uniform on [low, high] "
                                          "(a guess)", unit="deg", check=partial(pd_.check_range, closed=True))
    mc_balloon_rate_deg_s: list[float] = param([0.2, 0.6], "Monte Carlo: the balloon's turn rate, uniform (EBEX 2013)",
                                               unit="deg/s", check=pd_.check_range)
    mc_coulomb_factor: list[float] = param([0.5, 2.0], "Monte Carlo: one factor on every Coulomb torque, "
                                           "log-uniform (a ratio)", check=pd_.check_range)
    mc_torsion_period_s: list[float] = param([58.0, 79.0], "Monte Carlo: the twist's period, uniform (EBEX 2013: "
                                             "58 s modelled, 79 s observed)", unit="s", check=pd_.check_range)
    envelope_amplitudes_deg: list[float] = param([0.0, 2.0, 4.0, 5.0, 8.0, 15.0, 30.0],
                                                 "twist amplitudes of the envelope map", unit="deg",
                                                 check=partial(pe.check_axis, closed=True))
    envelope_rates_deg_s: list[float] = param([0.1, 0.2, 0.4, 0.6, 0.8], "balloon rates of the envelope map",
                                              unit="deg/s", check=pe.check_axis)
    envelope_seeds: int = param(5, "seeds per cell of the envelope map (spawned from seed)",
                                check=pe.check_envelope_seeds, limit=SIZES.note("envelope_seeds"))
    seed: int = param(2026, "seed of the samples and of all the noise (numpy SeedSequence)", check=pt.check_seed,
                      limit=SEED_NOTE)
    substeps: int = param(40, "engine substeps per sample interval", check=pt.check_substeps,
                          limit=SIZES.note("substeps"))
    dt: float = param(0.1, "controller sample interval (Table 2)", unit="s",
                      check=partial(problem.check_dt, what="the controller sample interval, s"), limit=DT_NOTE)
    plant: dict = param({}, "Table 1 / assumed-parameter overrides, e.g. {k_BD: 5.34}", check=check_plant)

    def validate(self) -> None:
        """The runs are within their bounds, the plant exists, the holds are whole sample intervals, and every
        design's gains exist at ``dt``."""
        SIZES.check(self)
        params = plant_params(self)
        discretize.check_multiple("design_hold_duration_s", self.design_hold_duration_s, self.dt)
        for d in self.designs.values():
            synthesis.check_loop_weights(params, d.weights(self.weights), self.dt)
            check_sample_rule(params, d.weights(self.weights), self.dt)
        self.disturbances                                                   # noqa: B018 (its checks)

    @property
    def designs(self) -> dict:
        """The designs compared (:func:`balloonlqr.studies.pointing_design.designs`)."""
        return pd_.designs(race_rate_deg_s=self.race_rate_deg_s, feedforward_estimate=self.feedforward_estimate,
                           weights_factor=self.weights_factor)

    @property
    def disturbances(self) -> pd_.DisturbanceSpec:
        """The Monte Carlo distributions of the disturbances' magnitudes."""
        return pd_.DisturbanceSpec(tuple(self.mc_amplitude_deg), tuple(self.mc_balloon_rate_deg_s),
                                   tuple(self.mc_coulomb_factor), tuple(self.mc_torsion_period_s))


def record(P: Params, params, res: dict, recommended: str | None) -> dict:
    """The results file: ``designs`` -> {name -> yields, interval, margins, budgets}, ``recommended``.

    ``res`` holds each design's ``design``, ``envelope`` (:func:`~balloonlqr.studies.pointing_design.envelope_yield`),
    ``monte_carlo`` (:func:`~balloonlqr.studies.pointing_design.monte_carlo_yield`) and ``margins``
    (:func:`~balloonlqr.studies.pointing_design.design_margins`).
    """
    designs = {}
    for name, r in res.items():
        mc, m, b = r["monte_carlo"], r["margins"], r["monte_carlo"]["budgets"]
        designs[name] = {
            **r["design"].record(),
            "envelope_yield": r["envelope"]["yield"], "envelope_cell_yield": r["envelope"]["map"]["yield"],
            **pd_.envelope_medians(r["design"], r["envelope"]["map"]),
            "monte_carlo_yield": {"value": mc["yield"], "interval": mc["interval"], "n": mc["n"]},
            "disk_margin_db": m["disk_margin_db"], "disk_margin_deg": m["disk_margin_deg"],
            "flywheel_rpm_min": b["flywheel_rpm_min"], "flywheel_rpm_max": b["flywheel_rpm_max"],
            "max_abs_voltage": b["max_abs_voltage"],
            "monte_carlo_peak_arcsec": [h["peak_error_arcsec"] if h else None for h in mc["holds"]],
        }
    stat = (r"flywheel_rpm_(min|max)|max_abs_voltage|monte_carlo_peak_arcsec\[\d+\]|"
            r"envelope_(rms|peak)_arcsec_median\[\d+\]\[\d+\]")
    return {
        "criterion_yield": pd_.CRITERION_YIELD,
        "designs": designs,
        "recommended": recommended,
        "statistical": {
            "rtol": pt.STATISTICAL_RTOL, "keys": [rf"designs\.\w+\.({stat})"],
            "why": "stick-slip statistics depend on round-off in their last digits (see the pointing chapter)",
            "absolute": {"atol": pd_.yield_tolerance(res),
                         "keys": [r"designs\.\w+\.(envelope_yield|envelope_cell_yield\[\d+\]\[\d+\]|"
                                  r"monte_carlo_yield\.(value|interval\[\d\]))"],
                         "why": "a yield moves by one run for every run whose peak lies within the statistical "
                                "tolerance of 0.1°; atol is the largest fraction of a design's runs that do"}},
        "parameters": {"notebook": P.record(), "plant": params.as_dict()},
    }


def save(P: Params, rec: dict, directory=".") -> None:
    """Write the results file ``08_pointing_design.json`` into ``directory``."""
    print(f"wrote {results.save(P.stem, rec, directory).name}")
