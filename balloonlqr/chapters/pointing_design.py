"""Chapter VIII, a design that meets 0.1° over the envelope (beyond the paper; issues 19, C and 31): its parameters
and its results record (``08_pointing_design.json``).

The notebook designs the remedies of :mod:`balloonlqr.studies.pointing_design`, flies each one over the
pointing chapter's envelope map and over Monte Carlo samples, and shows the comparison with
:mod:`balloonlqr.book.pages.pointing_design`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial
from typing import ClassVar

import numpy as np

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
                                      Size("bound_samples"), Size("limits_seeds"), Size("substeps")),
              costs=("dt", "envelope_amplitudes_deg", "envelope_rates_deg_s", "race_limits_amplitudes_deg",
                     "race_limits_periods_s", "race_limits_rates_deg_s", "ripple_race_rates_deg_s", "ripple_fractions",
                     "dither_search_amplitudes_A", "dither_search_frequencies_hz", "backup_amplitudes_deg",
                     "backup_rates_deg_s", "bound_amplitudes_deg"))


def _axis(lower=0.0, closed=False):
    return partial(pe.check_axis, lower=lower, closed=closed)


def _ripples(name, value):
    v = pe.check_axis(name, value, closed=True)
    if v[-1] >= 1:
        raise ValueError(f"{name} = {value!r}: every value must be < 1 (a fraction of the friction torque)")
    return v


def _fraction(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < 1:
        raise ValueError(f"{name} = {value!r}: must be a number >= 0 and < 1 (a fraction of the friction torque)")
    return float(value)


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
    friction_ripple: float = param(0.0, "every run: each bearing's friction torque T (1 + ε sin(k θ + φ)) around its "
                                   "revolution θ, ε (0: constant; a guess)", check=_fraction)
    friction_ripple_harmonic: int = param(1, "every run: the ripple's cycles per revolution k",
                                          check=pt.check_config_field)
    limits_seeds: int = param(2, "seeds per cell of the race's map, the ripple sweep, the dither search and the "
                                 "backup loop's map", check=pe.check_envelope_seeds, limit=SIZES.note("limits_seeds"))
    race_limits_amplitudes_deg: list[float] = param([0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0],
                                                    "the race's map: twist amplitudes", unit="deg",
                                                    check=_axis(closed=True))
    race_limits_periods_s: list[float] = param([40.0, 58.0, 80.0], "the race's map: twist periods", unit="s",
                                               check=_axis())
    race_limits_rates_deg_s: list[float] = param([-0.6, -0.2, 0.2, 0.6], "the race's map: balloon rates "
                                                 "(negative: against the race)", unit="deg/s",
                                                 check=_axis(lower=-math.inf))
    bound_amplitudes_deg: list[float] = param([30.0, 40.0, 50.0, 60.0], "the yield by twist bound: the bounds a_max "
                                              "on the amplitude", unit="deg", check=_axis())
    bound_period_min_s: float = param(40.0, "the yield by twist bound: the shortest twist period drawn (up to the "
                                      "top of mc_torsion_period_s)", unit="s",
                                      check=pt.check_positive("a period, s"))
    bound_samples: int = param(60, "the yield by twist bound: samples per design, drawn up to the largest bound",
                               check=_count, limit=SIZES.note("bound_samples"))
    ripple_race_rates_deg_s: list[float] = param([0.0, 1.0, 2.0, 4.0, 8.0, 15.0, 30.0, 60.0],
                                                 "the ripple sweep: race rates (0: no race)", unit="deg/s",
                                                 check=_axis(closed=True))
    ripple_fractions: list[float] = param([0.0, 0.02, 0.05, 0.1, 0.2], "the ripple sweep: ripples ε",
                                          check=_ripples)
    ripple_design_fraction: float = param(0.1, "the ripple the race's rate is chosen for (a guess)", check=_fraction)
    dither_search_amplitudes_A: list[float] = param([0.5, 1.0, 1.5, 2.0, 2.5], "the dither search: current "
                                                    "amplitudes", unit="A", check=_axis())
    dither_search_frequencies_hz: list[float] = param([0.5, 1.0, 1.5, 2.0, 3.0], "the dither search: frequencies "
                                                      "(below the sampling's Nyquist frequency)", unit="Hz",
                                                      check=_axis())
    budget_coulomb_factors: list[float] = param([1.0, 2.0], "the race's budget: factors on the Coulomb torques",
                                                check=_axis())
    backup_amplitudes_deg: list[float] = param([0.0, 10.0, 20.0, 30.0], "the backup loop's map: twist amplitudes",
                                               unit="deg", check=_axis(closed=True))
    backup_rates_deg_s: list[float] = param([0.2, 0.4, 0.6], "the backup loop's map: balloon rates", unit="deg/s",
                                            check=_axis())
    reference_runs_duration_s: float = param(10.0, "length of the runs checked against the event-based reference",
                                             unit="s", check=pt.check_positive("a length, s"))
    plant: dict = param({}, "Table 1 / assumed-parameter overrides, e.g. {k_BD: 5.34}", check=check_plant)

    def validate(self) -> None:
        """The runs are within their bounds, the plant exists, the holds are whole sample intervals, and every
        design's gains exist at ``dt``."""
        SIZES.check(self)
        params = plant_params(self)
        discretize.check_multiple("design_hold_duration_s", self.design_hold_duration_s, self.dt)
        discretize.check_multiple("reference_runs_duration_s", self.reference_runs_duration_s, self.dt)
        for d in self.designs(self.dither_search_amplitudes_A[0], self.dither_search_frequencies_hz[0]).values():
            synthesis.check_loop_weights(params, d.weights(self.weights), self.dt)
            check_sample_rule(params, d.weights(self.weights), self.dt)
        self.disturbances                                                   # noqa: B018 (its checks)
        nyquist = 0.5 / self.dt
        if self.dither_search_frequencies_hz[-1] >= nyquist:
            raise ValueError(f"dither_search_frequencies_hz = {self.dither_search_frequencies_hz!r}: every frequency "
                             f"must be below the sampling's Nyquist frequency, {nyquist:g} Hz at dt = {self.dt:g} s")
        headroom = self.config.current_limit_D_A - pd_.breakaway_current_A(params, self.config)
        if self.dither_search_amplitudes_A[0] > headroom:
            raise ValueError(f"dither_search_amplitudes_A = {self.dither_search_amplitudes_A!r}: every amplitude "
                             f"exceeds the {headroom:.3g} A the amplifier's limit leaves above the breakaway current")
        if not self.bound_period_min_s < self.mc_torsion_period_s[1]:
            raise ValueError(f"bound_period_min_s = {self.bound_period_min_s!r}: must be below the top of "
                             f"mc_torsion_period_s, {self.mc_torsion_period_s[1]:g} s")

    @property
    def config(self) -> pt.PointingConfig:
        """The pointing chapter's disturbances at their defaults, with this chapter's friction ripple."""
        return pt.PointingConfig(friction_ripple=self.friction_ripple,
                                 friction_ripple_harmonic=self.friction_ripple_harmonic)

    def designs(self, dither_amplitude_A: float, dither_frequency_hz: float) -> dict:
        """The designs compared (:func:`balloonlqr.studies.pointing_design.designs`), with the dither's settings
        (the search's choice, :func:`balloonlqr.studies.pointing_design.dither_search`)."""
        return pd_.designs(race_rate_deg_s=self.race_rate_deg_s, feedforward_estimate=self.feedforward_estimate,
                           weights_factor=self.weights_factor, dither_amplitude_A=dither_amplitude_A,
                           dither_frequency_hz=dither_frequency_hz)

    @property
    def bound_disturbances(self) -> pd_.DisturbanceSpec:
        """The distributions of the yield by twist bound: the amplitude up to the largest bound, the period from
        ``bound_period_min_s``, the rest as the Monte Carlo's."""
        return pd_.DisturbanceSpec((0.0, self.bound_amplitudes_deg[-1]), tuple(self.mc_balloon_rate_deg_s),
                                   tuple(self.mc_coulomb_factor),
                                   (self.bound_period_min_s, self.mc_torsion_period_s[1]))

    @property
    def disturbances(self) -> pd_.DisturbanceSpec:
        """The Monte Carlo distributions of the disturbances' magnitudes."""
        return pd_.DisturbanceSpec(tuple(self.mc_amplitude_deg), tuple(self.mc_balloon_rate_deg_s),
                                   tuple(self.mc_coulomb_factor), tuple(self.mc_torsion_period_s))


def _cell(cfg) -> dict:
    return {"amplitude_deg": cfg.torsion_amplitude_deg, "balloon_rate_deg_s": cfg.balloon_rate_deg_s,
            "period_s": cfg.torsion_period_s}


def limits_record(P: Params, limits: dict) -> dict:
    """The results of the race's limits: ``race_limits``, ``yield_by_amplitude_bound``, ``friction_ripple``,
    ``race_budget``, ``dither_search``, ``backup`` (each as :mod:`balloonlqr.studies.pointing_design` returns it,
    with its axes), and ``recommendation`` (the design, its settings and the twist bound it holds to)."""
    rl, yb, rp, ds, bk = (limits[k] for k in ("race_limits", "bounds", "ripple", "dither_search", "backup"))
    return {
        "race_limits": {"amplitude_deg": P.race_limits_amplitudes_deg, "period_s": P.race_limits_periods_s,
                        "balloon_rate_deg_s": P.race_limits_rates_deg_s, "race_rate_deg_s": P.race_rate_deg_s,
                        "seeds": P.limits_seeds, "yield": rl["yield"], "peak_median_arcsec": rl["peak_median_arcsec"],
                        "boundary_amplitude_deg": rl["boundary_amplitude_deg"],
                        "as_designed_boundary_amplitude_deg": rl["as_designed_boundary_amplitude_deg"]},
        "yield_by_amplitude_bound": {
            "amplitude_max_deg": yb["amplitude_max_deg"], "period_min_s": P.bound_period_min_s,
            "period_max_s": P.mc_torsion_period_s[1], "n_samples": yb["n_samples"],
            "designs": {n: {k: v for k, v in d.items() if k != "peak_arcsec"} for n, d in yb["designs"].items()}},
        "friction_ripple": {"ripple_fraction": P.ripple_fractions, "race_rate_deg_s": P.ripple_race_rates_deg_s,
                            "cell": _cell(limits["corner"]), "seeds": P.limits_seeds,
                            "peak_arcsec": rp["peak_median_arcsec"], "yield": rp["yield"], "ripple_hz": rp["ripple_hz"],
                            "design_ripple": P.ripple_design_fraction,
                            "chosen_race_rate_deg_s": limits["chosen_race_rate_deg_s"]},
        "race_budget": {"balloon_rate_deg_s": limits["budget_balloon_rate"], **limits["budget"]},
        "dither_search": {"amplitude_A": P.dither_search_amplitudes_A, "frequency_hz": P.dither_search_frequencies_hz,
                          "cell": _cell(limits["corner"]), "seeds": P.limits_seeds,
                          "peak_median_arcsec": ds["peak_median_arcsec"], "yield": ds["yield"],
                          "within_limit": ds["within_limit"], "headroom_A": ds["headroom_A"], "chosen": ds["chosen"]},
        "backup": {"loop": pd_.BACKUP_LOOP, "amplitudes_deg": P.backup_amplitudes_deg, "rates_deg_s": P.backup_rates_deg_s,
                   "seeds": P.limits_seeds,
                   "designs": {n: {k: v for k, v in d.items() if k != "peak_error_arcsec"} for n, d in bk.items()}},
        "recommendation": limits["recommendation"],
        "reference": {"tolerance_relative": pt.REFERENCE_TOLERANCE, "duration_s": P.reference_runs_duration_s,
                      "substeps": P.substeps, "cases": limits["reference"]},
    }


#: The yields of the limits' studies, by key pattern (each group has a tolerance of its own).
_IDX = r"(\[\d+\])+"
LIMIT_YIELDS = {"race_limits": rf"race_limits\.yield{_IDX}", "friction_ripple": rf"friction_ripple\.yield{_IDX}",
                "dither_search": rf"dither_search\.yield{_IDX}",
                "backup": rf"backup\.designs\.\w+\.(yield{_IDX}|envelope_yield)",
                "yield_by_amplitude_bound": rf"yield_by_amplitude_bound\.designs\.\w+\.(value{_IDX}|interval{_IDX})"}


def limits_peaks(limits: dict) -> dict:
    """The runs behind each yield of :data:`LIMIT_YIELDS`, as arrays whose last axis holds the runs of one yield
    (peak errors, arcsec), for :func:`~balloonlqr.studies.pointing_design.yield_tolerance`."""
    amp, bounds = limits["bound_amplitudes"], limits["bounds"]
    samples = []
    for d in bounds["designs"].values():
        peaks = np.array([np.inf if p is None else p for p in d["peak_arcsec"]])
        samples += [peaks[amp <= b] for b in bounds["amplitude_max_deg"]]
    return {"race_limits": [limits["race_limits"]["peak_error_arcsec"]],
            "friction_ripple": [limits["ripple"]["peak_error_arcsec"]],
            "dither_search": [limits["dither_search"]["peak_error_arcsec"]],
            "backup": [d["peak_error_arcsec"] for d in limits["backup"].values()],
            "yield_by_amplitude_bound": samples}


def record(P: Params, params, res: dict, recommended: str | None, limits: dict) -> dict:
    """The results file: ``designs`` -> {name -> yields, interval, margins, budgets}, ``recommended``, and the
    race's limits (:func:`limits_record`).

    ``res`` holds each design's ``design``, ``envelope`` (:func:`~balloonlqr.studies.pointing_design.envelope_yield`),
    ``monte_carlo`` (:func:`~balloonlqr.studies.pointing_design.monte_carlo_yield`) and ``margins``
    (:func:`~balloonlqr.studies.pointing_design.design_margins`); ``limits`` the studies of the race's limits.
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
    idx = r"(\[\d+\])+"
    limit_stat = (rf"race_limits\.peak_median_arcsec{idx}|friction_ripple\.peak_arcsec{idx}|"
                  rf"dither_search\.(peak_median_arcsec{idx}|chosen\.peak_median_arcsec)|"
                  rf"backup\.designs\.\w+\.peak_median_arcsec{idx}|"
                  r"reference\.cases\[\d+\]\.(max_difference_arcsec|max_error_arcsec|max_difference_relative)")
    peaks = limits_peaks(limits)
    design_yields = r"(envelope_yield|envelope_cell_yield\[\d+\]\[\d+\]|monte_carlo_yield\.(value|interval\[\d\]))"
    groups = [{"atol": pd_.yield_tolerance({}, peaks[k]), "keys": [pattern]} for k, pattern in LIMIT_YIELDS.items()]
    return {
        "criterion_yield": pd_.CRITERION_YIELD,
        "designs": designs,
        "recommended": recommended,
        **limits_record(P, limits),
        "statistical": {
            "rtol": pt.STATISTICAL_RTOL, "keys": [rf"designs\.\w+\.({stat})", limit_stat],
            "why": "stick-slip statistics depend on round-off in their last digits (see the pointing chapter)",
            "absolute": {"atol": pd_.yield_tolerance({k: v for k, v in res.items() if k != "dither"}),
                         "keys": [rf"designs\.(?!dither\.)\w+\.{design_yields}"],
                         "groups": [{"atol": pd_.yield_tolerance({k: v for k, v in res.items() if k == "dither"}),
                                     "keys": [rf"designs\.dither\.{design_yields}"]}] + groups,
                         "why": "a yield moves by one run for every run whose peak lies within the statistical "
                                "tolerance of 0.1°; atol is the largest fraction of a design's runs that do (the "
                                "dither and each study of the limits: their own group)"}},
        "parameters": {"notebook": P.record(), "plant": params.as_dict()},
    }


def save(P: Params, rec: dict, directory=".") -> None:
    """Write the results file ``08_pointing_design.json`` into ``directory``."""
    print(f"wrote {results.save(P.stem, rec, directory).name}")
