"""Chapter 06, pointing accuracy with every nonlinearity (the paper's Sec. VI question).

:class:`Params` holds the chapter's parameters (the magnitudes of the error
sources are :class:`~balloonlqr.studies.pointing.PointingConfig`'s, whose
defaults they take); :class:`Pointing` runs the study section by section
(:mod:`balloonlqr.studies.pointing`) and shows each section's tables, figures
and text; the second half of this module formats them and builds the results record.

The precision policy of :mod:`balloonlqr.book.report` applies, with one
addition for stick-slip: a statistic of a run whose stick/slip transitions
round-off decides (:func:`balloonlqr.studies.pointing.chaotic`) is shown by
its decade, and round-off-sized ones as the bound ``< 0.001``
(:func:`show_arcsec`); the results file stores the values, with the tolerance
that ``balloonlqr verify`` applies to them (:func:`statistical_spec`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import partial
from typing import ClassVar

import numpy as np

from ..book import plotting, report, results
from ..design import problem, study, synthesis
from ..model import torsion
from ..model.torsion import k_BD_for_period, torsion_period_locked
from ..model.params import BalloonParams
from ..sim import closed_loop, discretize
from ..studies import pointing as pt
from ..studies.pointing import envelope as pe
from ..studies.progress import bar
from . import costs, pointing_disturbances as pdist, pointing_envelope as penv
from .pointing_records import (DRIFT_BOUND_RAD, bounded, budget_records, chapter_results, feedforward_group, record,
                               statistical_spec)
from .base import WeightParams, check_plant, param, plant_params
from .bounds import COMMAND_NOTE, DT_NOTE, SEED_NOTE, Size, Sizes, check_command, check_sample_rule

__all__ = ["Params", "Pointing", "start", "CHAOTIC_MARK", "EBEX_PERIODS_S", "show_arcsec", "config_table", "noise_density_text", "torsion_text", "reference_table", "holding_text", "hold_table", "flywheel_text", "spread_text", "budget_table", "noise_table", "slew_table", "improvements_table", "verdict_text", "budget_records", "statistical_spec", "record", "chapter_results"]

_CFG, _RUN = pt.PointingConfig(), study.RUN
#: The sensor-noise factors of the noise-level study, and the length of its runs (at most), s.
NOISE_LEVELS = (0.5, 1.0, 2.0, 4.0)
NOISE_RUN_S = 600.0
#: The seeds of the seed-to-seed spread.
SPREAD_SEEDS = 4
#: The run lengths and the substeps, and their bounds (:func:`balloonlqr.chapters.costs.pointing`); dt sets
#: their cost too.
SIZES = Sizes(costs.pointing, (Size("hold_duration_s", "s"), Size("slew_duration_s", "s"), Size("reference_duration_s", "s"),
                               Size("substeps"), Size("envelope_duration_s", "s"), Size("envelope_seeds")),
              costs=("dt", "envelope_amplitudes_deg", "envelope_rates_deg_s", "envelope_coulomb_factors"))


def _config(name: str, help: str):
    """A parameter that is a :class:`~balloonlqr.studies.pointing.PointingConfig` field: its default, unit
    (:data:`~balloonlqr.studies.pointing.CONFIG_NOTES`) and check are the study's."""
    return param(getattr(_CFG, name), help, unit=pt.CONFIG_NOTES[name][1], check=pt.check_config_field)


@dataclass(frozen=True)
class Params(WeightParams):
    """The pointing chapter's parameters."""

    stem: ClassVar[str] = "06_pointing_accuracy"
    renamed: ClassVar[dict] = {"duration_s": "hold_duration_s", "reference_s": "reference_duration_s"}
    sources: list[str] = param(list(pt.SOURCES), "error sources switched on; [] is the ideal loop",
                               check=pt.check_sources)
    hold_duration_s: float = param(3600.0, f"length of the hold runs (statistics after the first {pt.HOLD_WINDOW_S:g} s)",
                              unit="s", check=pt.check_hold_length, limit=SIZES.note("hold_duration_s"))
    slew_duration_s: float = param(600.0, "length of the slew runs (the Fig. 6 step, then a hold)", unit="s",
                                   check=pt.check_positive("the length of the slews, s"),
                                   limit=SIZES.note("slew_duration_s"))
    seed: int = param(2026, "seed of all the noise (numpy SeedSequence)", check=pt.check_seed, limit=SEED_NOTE)
    substeps: int = param(40, "engine substeps per sample interval", check=pt.check_substeps,
                          limit=SIZES.note("substeps"))
    reference_duration_s: float = param(30.0, "length of the check against the event-based solve_ivp reference", unit="s",
                               check=pt.check_positive("the length of the reference check, s"),
                               limit=SIZES.note("reference_duration_s"))
    dt: float = param(_RUN["dt"], "controller sample interval (Table 2)", unit="s",
                      check=partial(problem.check_dt, what="the controller sample interval, s"), limit=DT_NOTE)
    command_deg: float = param(_RUN["command_deg"], "the slew's step (Fig. 6)", unit="deg", check=check_command,
                               limit=COMMAND_NOTE)
    flywheel_rpm: float = param(_RUN["flywheel_rpm"], "flywheel speed, commanded and initial (Sec. V)", unit="rpm",
                                check=closed_loop.check_finite)
    coulomb_D: float = _config("coulomb_D", "decoupler bearing's kinetic dry friction")
    coulomb_W: float = _config("coulomb_W", "flywheel bearing's kinetic dry friction")
    coulomb_E: float = _config("coulomb_E", "elevation bearing's kinetic dry friction")
    static_ratio: float = _config("static_ratio", "breakaway over kinetic friction")
    stribeck_deg_s: float = _config("stribeck_deg_s", "Stribeck velocity")
    voltage_limit_V: float = _config("voltage_limit_V", "amplifier output limit, ±")
    current_limit_D_A: float = _config("current_limit_D_A", "decoupler amplifier current limit, ±")
    current_limit_W_A: float = _config("current_limit_W_A", "flywheel amplifier current limit, ±")
    current_limit_E_A: float = _config("current_limit_E_A", "elevation amplifier current limit, ±")
    antiwindup: bool = _config("antiwindup", "back-calculation anti-windup of the integrators")
    antiwindup_tracking_s: float = _config("antiwindup_tracking_s", "its tracking time")
    azimuth_noise_arcsec: float = _config("azimuth_noise_arcsec", "azimuth sensor noise, rms per sample")
    elevation_noise_arcsec: float = _config("elevation_noise_arcsec", "elevation encoder noise, rms per sample")
    gyro_noise_deg_s: float = _config("gyro_noise_deg_s", "rate gyro noise, rms per sample")
    tach_noise_rpm: float = _config("tach_noise_rpm", "tachometer noise, rms per sample")
    azimuth_lsb_arcsec: float = _config("azimuth_lsb_arcsec", "azimuth sensor quantisation step (16 bits)")
    elevation_lsb_arcsec: float = _config("elevation_lsb_arcsec", "elevation encoder quantisation step (16 bits)")
    gyro_lsb_deg_s: float = _config("gyro_lsb_deg_s", "rate gyro quantisation step (12 bits over ±5 deg/s)")
    tach_lsb_rpm: float = _config("tach_lsb_rpm", "tachometer quantisation step")
    balloon_rate_deg_s: float = _config("balloon_rate_deg_s", "balloon's steady turn rate (EBEX 2013: 0.2-0.6)")
    wind_torque_rms: float = _config("wind_torque_rms", "rms wind torque on the balloon (random_walk only)")
    wind_correlation_s: float = _config("wind_correlation_s", "its correlation time")
    balloon_rate_model: str = _config("balloon_rate_model", "how the wind moves the balloon's rate (or random_walk)")
    balloon_rate_sigma_deg_s: float = _config("balloon_rate_sigma_deg_s", "its standard deviation (Gauss-Markov)")
    balloon_rate_correlation_s: float = _config("balloon_rate_correlation_s", "its correlation time (Gauss-Markov)")
    torsion_amplitude_deg: float = _config("torsion_amplitude_deg", "flight-train torsion amplitude (a guess; EBEX 2013, "
                                           "a free payload: tens of degrees)")
    torsion_period_s: float = _config("torsion_period_s", "flight-train torsion period (EBEX 2013: 79 ± 12 s "
                                      "observed, 58 s modelled)")
    torsion_model: str = _config("torsion_model", "the torsion as a prescribed twist (or mode: released)")
    feedforward_deadband_deg_s: float = _config("feedforward_deadband_deg_s", "rate below which the friction "
                                                "feed-forward counts a bearing as stuck")
    encoder_bits: int = _config("encoder_bits", "the bearing encoder the feed-forward reads")
    friction_estimate_errors: list[float] = param([0.5, 0.8, 1.0, 1.2], "the feed-forward's friction estimate over "
                                                  "the true T_C, each run", check=pe.check_axis)
    envelope_amplitudes_deg: list[float] = param([0.0, 2.0, 4.0, 5.0, 8.0, 15.0, 30.0], "torsion amplitudes of the "
                                                 "envelope maps", unit="deg", check=partial(pe.check_axis, closed=True))
    envelope_rates_deg_s: list[float] = param([0.1, 0.2, 0.4, 0.6, 0.8], "balloon rates of the first envelope map",
                                              unit="deg/s", check=pe.check_axis)
    envelope_coulomb_factors: list[float] = param([0.25, 0.5, 1.0, 2.0, 3.0], "factors on every Coulomb torque of the "
                                                  "second envelope map", check=pe.check_axis)
    envelope_seeds: int = param(5, "seeds per cell of the envelope maps (spawned from seed); the yield is over them",
                                check=pe.check_envelope_seeds, limit=SIZES.note("envelope_seeds"))
    envelope_duration_s: float = param(300.0, "length of each envelope hold", unit="s", check=pt.check_hold_length,
                                       limit=SIZES.note("envelope_duration_s"))
    envelope_wind: bool = param(False, "wind in the envelope maps (False: each cell's balloon keeps its rate)")
    plant: dict = param({}, "Table 1 / assumed-parameter overrides, e.g. {k_BD: 5.34}", check=check_plant)


    @property
    def config(self) -> pt.PointingConfig:
        """The magnitudes of the error sources."""
        return pt.PointingConfig(**{f.name: getattr(self, f.name) for f in dataclasses.fields(pt.PointingConfig)})

    def validate(self) -> None:
        """The runs are within their bounds, the plant exists, every run holds whole sample intervals, and
        the designs exist at a ``dt`` the closed loops allow."""
        SIZES.check(self)
        params = plant_params(self)
        for name, what in (("hold_duration_s", "the hold runs"), ("slew_duration_s", "the slews"),
                           ("reference_duration_s", "the reference check")):
            try:
                discretize.check_multiple(name, getattr(self, name), self.dt)
            except ValueError as exc:
                raise ValueError(f"{exc} ({what})") from None
        synthesis.check_loop_weights(params, self.weights, self.dt)
        check_sample_rule(params, self.weights, self.dt)

    @property
    def source(self) -> str:
        """The provenance line of the chapter's tables and figures."""
        return plotting.provenance(self.stem, {"sources": len(self.sources), "hold_duration_s": self.hold_duration_s,
                                               "seed": self.seed})


@dataclass
class Pointing:
    """The pointing study of one set of :class:`Params`, run section by section as the chapter shows it."""

    P: Params
    params: BalloonParams
    gains: dict
    computed: dict = field(default_factory=dict)

    @property
    def common(self) -> dict:
        """The run settings every section shares (the keywords of :func:`balloonlqr.studies.pointing.setup`)."""
        P = self.P
        return dict(config=P.config, seed=P.seed, dt=P.dt, substeps=P.substeps, flywheel_rpm=P.flywheel_rpm,
                    command_deg=P.command_deg)

    def show(self, markdown: str) -> None:
        """Display Markdown with the chapter's provenance line."""
        report.show(markdown, self.P.source)

    def figure(self, fig) -> None:
        """Display a figure with the chapter's provenance line."""
        plotting.show(fig, self.P.source)

    def loop_run(self, loop: str, **kw) -> pt.Run:
        """One run of ``loop`` with the chapter's settings (``kw`` overrides them)."""
        return pt.run(pt.setup(loop, self.params, self.gains[loop], **{**self.common, **kw}))

    # -- the sections ---------------------------------------------------------------------

    def show_assumptions(self) -> None:
        """The table of every magnitude with its reason, and the noise densities they stand for."""
        self.show(config_table(self.P.config))
        print(noise_density_text(pt.noise_density(self.P.config, self.P.dt)))

    def show_torsion(self) -> None:
        """The locked-decoupler torsion period against EBEX's, and the k_BD that would give it."""
        print(torsion_text(self.params))

    def check_friction(self) -> None:
        """The engine against the event-based reference, and a stuck bearing's holding."""
        P = self.P
        check = pt.stiction_checks(self.params, self.gains, config=P.config, duration_s=P.reference_duration_s, seed=P.seed,
                                   dt=P.dt, substeps=P.substeps)
        self.computed["check"] = check
        self.show(reference_table(check))
        print(holding_text(check))

    def hold(self) -> None:
        """Every loop holds its target for ``hold_duration_s`` with every source; the error figure."""
        runs = {loop: self.loop_run(loop, sources=self.P.sources, scenario="hold", duration_s=self.P.hold_duration_s)
                for loop in bar(pt.LOOPS, "hold runs")}
        self.computed["hold_runs"] = runs
        self.computed["modes"] = {loop: pt.hold_metrics(r) for loop, r in runs.items()}
        with plotting.style():
            self.figure(plotting.pointing_hold_figure(runs, requirement_arcsec=pt.REQUIREMENT_ARCSEC,
                                                      window_s=pt.HOLD_WINDOW_S))

    def show_drive(self) -> None:
        """The flywheel speed and amplifier outputs of the holds, their statistics, the wheel's speed range."""
        with plotting.style():
            self.figure(plotting.pointing_drive_figure(self.computed["hold_runs"], voltage_limit=self.P.voltage_limit_V))
        modes = self.computed["modes"]
        self.show(report.markdown_table(*hold_table(modes, self.P.sources)))
        if "mimo" in modes:
            print(flywheel_text(modes["mimo"]))

    def seed_spread(self) -> None:
        """The all-sources rms over :data:`SPREAD_SEEDS` seeds."""
        spread = pt.seed_spread(self.params, self.gains, sources=self.P.sources, duration_s=self.P.hold_duration_s,
                                n_seeds=SPREAD_SEEDS, **self.common)
        self.computed["spread"] = spread
        print(spread_text(spread, SPREAD_SEEDS))

    def error_budget(self) -> None:
        """Each source alone and all but each, per loop: the table and its bars."""
        budget = {loop: pt.error_budget(loop, self.params, self.gains[loop], sources=self.P.sources,
                                        duration_s=self.P.hold_duration_s, **self.common) for loop in pt.LOOPS}
        self.computed["budget"] = budget
        head, rows, bars = budget_table(budget, self.P.sources)
        self.show(report.markdown_table(head, rows))
        print(f"{CHAOTIC_MARK}: a chaotic statistic (a run with stick-slip); its value is in the figure "
              "and in the results file")
        with plotting.style():
            self.figure(plotting.budget_figure(bars, requirement_arcsec=pt.REQUIREMENT_ARCSEC))

    def noise_levels(self) -> None:
        """The rms error of each loop with the sensor noise alone, at the factors :data:`NOISE_LEVELS`."""
        T = min(self.P.hold_duration_s, NOISE_RUN_S)
        noise = {loop: [pt.hold_metrics(self.loop_run(loop, sources=["sensor_noise"], duration_s=T,
                                                      noise_scale=k))["rms_error_arcsec"] for k in NOISE_LEVELS]
                 for loop in bar(pt.LOOPS, "sensor-noise runs")}
        self.computed["noise_levels"] = {"scales": list(NOISE_LEVELS), "rms_arcsec": noise}
        self.show(noise_table(NOISE_LEVELS, noise))

    def slews(self) -> None:
        """The MIMO slew with saturation alone, anti-windup on and off (figure), then every loop's slew."""
        P = self.P
        runs = {aw: self.loop_run("mimo", sources=["saturation"], scenario="slew", duration_s=P.slew_duration_s,
                                  config=dataclasses.replace(P.config, antiwindup=aw)) for aw in (True, False)}
        windup = {("on" if aw else "off"): pt.slew_metrics(r) for aw, r in runs.items()}
        with plotting.style():
            self.figure(plotting.windup_figure(runs, command_deg=P.command_deg))
        slew = {loop: pt.slew_metrics(self.loop_run(loop, sources=pt.loop_sources(loop, P.sources), scenario="slew",
                                                    duration_s=P.slew_duration_s)) for loop in bar(pt.LOOPS, "slews")}
        self.computed.update(windup=windup, slew=slew)
        self.show(report.markdown_table(*slew_table(windup, slew, P.sources)))

    def improvements(self) -> None:
        """The four changes against the design as it is: table, bars, the most helpful for MIMO."""
        imp = pt.improvements(self.params, self.P.weights, sources=self.P.sources, duration_s=self.P.hold_duration_s,
                              **self.common)
        self.computed["improvements"] = imp
        self.show(report.markdown_table(*improvements_table(imp, self.P.sources)))
        with plotting.style():
            self.figure(plotting.budget_figure([(name, {m: v[m]["rms_error_arcsec"] for m in pt.LOOPS})
                                                for name, v in imp.items()], requirement_arcsec=pt.REQUIREMENT_ARCSEC))
        rank = pt.rank_improvements(imp, "mimo")
        print(f"MIMO: the most helpful change is {rank[0]}, the next {rank[1]}")

    def envelope(self) -> None:
        """The verdict as two maps (twist amplitude × balloon rate, Coulomb torque × amplitude), the conditions."""
        env = self.computed["envelope"] = penv.compute(self)
        with plotting.style():
            for fig in penv.figures(self.P, env):
                self.figure(fig)
        self.show(penv.envelope_text(self.P, env))

    def flight_disturbances(self) -> None:
        """The torsion released as a mode, the balloon's rate bounded, the feed-forward on its encoder."""
        dist = self.computed["disturbances"] = pdist.compute(self)
        pdist.show(self, dist)

    def show_verdict(self) -> None:
        """The chapter's answer to Sec. VI, from this run's numbers."""
        c = self.computed
        self.show(verdict_text(pt.verdict(c["modes"]), c["modes"], c["improvements"], self.P.sources,
                                      c["budget"]))
        if "envelope" in c:
            self.show(penv.headline(self.P, c["envelope"]))

    # -- the results file -----------------------------------------------------------------

    def record(self) -> dict:
        """The results record of ``06_pointing_accuracy.json`` (round-off-sized statistics as bounds)."""
        c = self.computed
        return chapter_results(
            modes=c["modes"], budget=c["budget"], sources=self.P.sources, slew=c["slew"], windup=c["windup"],
            noise_levels=c["noise_levels"], improvements=c["improvements"], check=c["check"], spread=c["spread"],
            torsion={"locked_period_s": torsion.torsion_period_locked(self.params),
                     "k_BD_for_ebex": [torsion.k_BD_for_period(self.params, T) for T in EBEX_PERIODS_S]},
            envelope=penv.envelope_records(self.P, c["envelope"]), yield_atol=penv.yield_tolerance(c["envelope"]),
            disturbances=pdist.records(c["disturbances"]) if "disturbances" in c else None,
            groups=[feedforward_group(c["disturbances"]["feedforward"]["roundoff_spread"])] if "disturbances" in c else (),
            parameters={"notebook": self.P.record(), "plant": self.params.as_dict()})

    def save(self, directory=".") -> None:
        path = results.save(self.P.stem, self.record(), directory)
        print(f"wrote {path.name}")


def start(P: Params) -> Pointing:
    """The chapter's plant and the discrete (ZOH) gains of its three loops; the sections run on demand."""
    params = plant_params(P)
    return Pointing(P, params, pt.loop_gains(params, P.weights, P.dt))


# -- the tables, texts and results record ---------------------------------------------------

#: What a table shows for a chaotic statistic that is not a headline value (the figure and the results
#: file carry it).
CHAOTIC_MARK = "†"
#: EBEX 2013's flight-train torsion periods, s: observed (79 ± 12 s) and from its bifilar model (58 s).
EBEX_PERIODS_S = (79.0, 58.0)


def show_arcsec(value, sources, *, headline: bool = True) -> str:
    """An error statistic for the book: a bound if round-off-sized, else 3 digits if not chaotic.

    A chaotic one shows its decade when ``headline`` (the chapter's headline
    values lie well inside their decades), split at the 0.1° requirement where
    the decade holds it (``10²–360``, ``360–10³``), else :data:`CHAOTIC_MARK`.
    """
    if value is None:
        return "n/a"
    if value < pt.ROUND_OFF_ARCSEC:
        return "< 0.001"
    if pt.chaotic(sources):
        return report.decade(value, split=pt.REQUIREMENT_ARCSEC) if headline else CHAOTIC_MARK
    return report.sig(value, 3)


# -- the assumptions, the torsion period, the friction checks ---------------------------------


def config_table(cfg: pt.PointingConfig) -> str:
    """Every magnitude with its source, unit and reason (:data:`~balloonlqr.studies.pointing.CONFIG_NOTES`)."""
    rows = []
    for f in dataclasses.fields(cfg):
        source, unit, why = pt.CONFIG_NOTES[f.name]
        v = getattr(cfg, f.name)
        rows.append([source, f"`{f.name}`", str(v) if isinstance(v, (bool, str)) else report.sig(v, 6), unit, why])
    return report.markdown_table(["source", "parameter", "value", "unit", "why this value"], rows)


def noise_density_text(dens: dict) -> str:
    """The white-noise densities that the per-sample rms values stand for."""
    return ("the per-sample noise stands for white-noise densities of "
            f"{dens['azimuth_arcsec_rtHz']:.3g}″/√Hz (azimuth), {dens['elevation_arcsec_rtHz']:.3g}″/√Hz "
            f"(elevation), {dens['gyro_deg_s_rtHz']:.3g} °/s/√Hz (gyros), "
            f"{dens['tach_rpm_rtHz']:.3g} rpm/√Hz (tachometer)")


def torsion_text(params) -> str:
    """The locked-decoupler period with this k_BD, and the k_BD that EBEX's periods would need."""
    T_locked = torsion_period_locked(params)
    k_ebex = [k_BD_for_period(params, T) for T in EBEX_PERIODS_S]
    return (f"locked-decoupler torsion period with k_BD = {params.k_BD:g} lbf·ft/rad: {T_locked:.1f} s; "
            f"EBEX's observed 79 s and modelled 58 s would need k_BD = {k_ebex[0]:.2f}–{k_ebex[1]:.2f} lbf·ft/rad, "
            f"{params.k_BD / k_ebex[1]:.0f}–{params.k_BD / k_ebex[0]:.0f} times softer "
            "(a longer flight train, or a larger balloon-plus-train inertia than the gondola alone)")


def reference_table(check: dict) -> str:
    """The engine against the event-based reference, by the criterion fixed in advance."""
    rows = [[c["case"], report.below(c["max_difference_relative"], pt.REFERENCE_TOLERANCE),
             "yes" if c["matched"] else "no"] for c in check["reference"]]
    return report.markdown_table(["run", "max |Δangle| / max |error|", "within 0.1 %"], rows)


def holding_text(check: dict) -> str:
    """How far a stuck bearing moved under 0.9 T_S in an hour, as a bound."""
    return ("holding under 0.9 T_S for an hour: relative angle moved by "
            + "; ".join(f"{k} {report.below(v, DRIFT_BOUND_RAD)} rad" for k, v in check["holding_drift_rad"].items()))


# -- the holds -------------------------------------------------------------------------------


def hold_table(modes: dict, sources) -> tuple[list, list]:
    """Headers and rows of the hold statistics of every loop."""
    rows = []
    for loop, m in modes.items():
        src = pt.loop_sources(loop, sources)
        rows.append([loop] + [show_arcsec(m[k], src) for k in ("rms_error_arcsec", "p95_error_arcsec",
                                                                 "peak_error_arcsec")]
                    + ["yes" if m["meets_0p1_deg"] else "no", "yes" if m["saturated_fraction"] > 0 else "no",
                       ", ".join(f"{b} {'yes' if k else 'no'}" for b, k in m["stick_events"].items())])
    return ["mode", "rms (″)", "95 % (″)", "peak (″)", "peak ≤ 0.1°", "at a limit", "stick-slip"], rows


def flywheel_text(m: dict) -> str:
    """The MIMO wheel's speed range over the hold, rounded outward to 10 rpm."""
    return (f"MIMO flywheel speed over the run stays within {10 * np.floor(m['flywheel_rpm_min'] / 10):.0f}–"
            f"{10 * np.ceil(m['flywheel_rpm_max'] / 10):.0f} rpm (rounded outward to 10 rpm)")


def spread_text(spread: dict, n_seeds: int) -> str:
    """The relative seed-to-seed spread of each loop's rms, as a decade."""
    return (f"rms error over {n_seeds} seeds (relative spread, max/min − 1): "
            + "; ".join(f"{loop} {report.decade(v['max'] / v['min'] - 1) if v['min'] > 0 else 'n/a'}"
                        for loop, v in spread.items()))


def budget_table(budget: dict, sources) -> tuple[list, list, list]:
    """Headers and rows of the error budget, and the bars of its figure (label, {loop: rms})."""
    rows, bars = [], []
    for s in sources:
        row = [s]
        for loop in pt.LOOPS:
            a, w = budget[loop]["alone"][s], budget[loop]["without"][s]
            rest = [x for x in pt.loop_sources(loop, sources) if x != s]
            row += [show_arcsec(a and a["rms_error_arcsec"], [s]),
                    show_arcsec(w and w["rms_error_arcsec"], rest, headline=False)]
        rows.append(row)
        bars.append((f"{s} alone", {m: budget[m]["alone"][s] and budget[m]["alone"][s]["rms_error_arcsec"]
                                    for m in pt.LOOPS}))
    total, combined = ["all together"], ["RSS of the single sources"]
    for loop in pt.LOOPS:
        b = budget[loop]
        total += [show_arcsec(b["all"]["rms_error_arcsec"], pt.loop_sources(loop, sources)), ""]
        combined += [show_arcsec(pt.rss_alone(b), []), ""]
    bars.append(("all together", {m: budget[m]["all"]["rms_error_arcsec"] for m in pt.LOOPS}))
    head = ["source"] + [f"{loop} {k} (″ rms)" for loop in pt.LOOPS for k in ("alone", "all but")]
    return head, rows + [total, combined], bars


def noise_table(levels, noise: dict) -> str:
    """The rms error of each loop at each sensor-noise factor."""
    return report.markdown_table(["mode"] + [f"noise ×{k:g} (″ rms)" for k in levels],
                                 [[loop] + [report.sig(v, 3) for v in vals] for loop, vals in noise.items()])


def slew_table(windup: dict, slew: dict, sources) -> tuple[list, list]:
    """Headers and rows of the slews: saturation alone with anti-windup on and off, then every source."""
    rows = [[f"mimo, saturation only, anti-windup {k}", report.sig(v["overshoot_deg"], 3),
             report.settling(v["time_to_0p1_deg_s"], unit=" s"), report.sig(v["saturated_fraction"], 3)]
            for k, v in windup.items()]
    for loop, v in slew.items():
        c = pt.chaotic(pt.loop_sources(loop, sources))
        t_in = v["time_to_0p1_deg_s"]
        shown = report.decade if c else (lambda x: report.sig(x, 3))
        rows.append([f"{loop}, all sources", shown(v["overshoot_deg"]),
                     "never (in the run)" if t_in is None
                     else (report.decade(t_in) + " s" if c else report.settling(t_in, unit=" s")),
                     "yes" if v["saturated_fraction"] > 0 else "no"])
    return ["run", "overshoot (deg)", "time to stay within 0.1°", "fraction at a limit"], rows


def improvements_table(improvements: dict, sources) -> tuple[list, list]:
    """Headers and rows of the four changes against the design as it is."""
    rows = [[name] + [show_arcsec(v[m]["rms_error_arcsec"], pt.loop_sources(m, sources)) for m in pt.LOOPS]
            + [", ".join(m for m in pt.LOOPS if v[m]["meets_0p1_deg"]) or "none"]
            for name, v in improvements.items()]
    return ["change"] + [f"{m} rms (″)" for m in pt.LOOPS] + ["meets 0.1°"], rows


# -- the verdict -----------------------------------------------------------------------------


def _loop_verdict(loop: str, v: dict, m: dict, src) -> list[str]:
    """The verdict lines of one loop: 0.1° met or missed, and the anchors its rms reaches."""
    peak = show_arcsec(m["peak_error_arcsec"], src)
    lines = [f"- **{loop}: meets 0.1°** (peak {peak}″ over the hold)." if v["meets_0p1_deg"]
             else f"- **{loop}: misses 0.1°** (peak {peak}″ against 360″)."]
    if loop == "elevation" and not any(m["stick_events"].values()) and "stiction" in src:
        lines.append("  The paper's elevation axis (Eqs. (20)-(21)) has no disturbance torque, so its stuck "
                     "bearing never breaks away and the payload does not move: this verdict is only as "
                     "good as that model.")
    reached = v["anchors_reached"]
    lines.append(f"  Its rms ({show_arcsec(m['rms_error_arcsec'], src)}″) "
                 + (f"is within the level of {', '.join(reached)}." if reached
                    else "reaches none of the anchors (BLAST 30″, SPIDER 60″, EBEX 1800″)."))
    return lines


def verdict_text(verdict: dict, modes: dict, improvements: dict, sources, budget: dict | None = None) -> str:
    """The chapter's answer to Sec. VI, in Markdown, from this run's numbers (decades where chaotic)."""
    lines = []
    for loop, v in verdict.items():
        lines += _loop_verdict(loop, v, modes[loop], pt.loop_sources(loop, sources))
    az = [m for m in ("mimo", "decoupler_only") if m in improvements["as designed"]]
    best = {m: pt.rank_improvements(improvements, m)[0] for m in az}
    lines.append("")
    if set(sources) >= {"stiction", "flight_train_torsion"} and budget is not None:
        drops = [f"{m} without {s}: "
                 + report.decade(budget[m]['all']['rms_error_arcsec'] / budget[m]['without'][s]['rms_error_arcsec'])
                 for m in az for s in ("stiction", "flight_train_torsion")]
        lines.append("What limits the azimuth loops is the decoupler bearing's dry friction, reversed twice "
                     "per flight-train torsion period, against loops whose bandwidth is of the same order "
                     "as that period. Without stiction, or without the torsion, the rms error falls by a "
                     "factor of " + "; ".join(drops) + ".")
    lines.append("Of the four changes, the one that buys the most is: "
                 + "; ".join(f"{m}: **{best[m]}**" for m in az) + ".")
    return "\n".join(lines)
