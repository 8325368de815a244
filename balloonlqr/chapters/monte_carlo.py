"""Chapter 07, Monte Carlo robustness (beyond the paper: Sec. V's robustness question at scale).

:class:`Params` holds the chapter's parameters; :func:`setup` designs the nominal controller and
runs the nominal plant; :class:`MonteCarlo` runs the samples, the stress test and the Sobol design
when first asked for, and gives every table, figure, printed line and the results record of
``07_monte_carlo.json`` (with the table of samples, ``07_monte_carlo_samples.parquet``, beside it).
The computation is :mod:`balloonlqr.studies.montecarlo` and :mod:`balloonlqr.studies.uncertainty`;
what is here is how the chapter shows it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import ClassVar

import numpy as np

from ..book import plotting, report, results
from ..design import loops, problem, study, synthesis
from ..model import dynamics
from ..model.params import BalloonParams
from ..sim import closed_loop as cl, discretize, metrics
from ..studies import montecarlo as mc, pointing, uncertainty as uq
from . import costs
from .monte_carlo_sensitivity import sensitivity_table, sensitivity_text
from .monte_carlo_records import (_SUMMARY_KEYS, HOLD_STATISTICS, SAMPLES_SUFFIX, _worst_records, growth_record,
                                  statistical_spec, stress_record, write_samples)
from .base import ParameterError, WeightParams, check_plant, param, plant_params
from .bounds import (COMMAND_NOTE, check_count, DT_NOTE, SEED_NOTE, Size, Sizes, check_command, check_design_models,
                     check_sample_rule)

from .. import lazy

pd = lazy.module("pandas")  # executed at first use (balloonlqr.lazy)

__all__ = ["Params", "Samples", "MonteCarlo", "setup", "SAMPLES_SUFFIX", "write_samples", "spec_table",
           "back_emf_text", "yield_table", "certification_table", "worst_table", "sensitivity_table", "ecdf_panels",
           "settling_text", "sensitivity_text", "verdict_text", "growth_record", "HOLD_STATISTICS", "statistical_spec", "stress_record"]


#: N·m per lbf·ft: the motor constants in SI units, where torque and back-emf constants are one.
_NM_PER_LBF_FT = 1.3558179483314


# -- validators: the domain checks, as ``check(name, value)`` ---------------------------------


def _check_overshoot_ratio(name, value):
    pointing.check_positive("times the nominal overshoot")(name, value)
    if value < 1:
        raise ValueError(f"{name} = {value!r}: must be >= 1: the nominal plant itself must meet the overshoot "
                         "specification")


_RUN = study.RUN
#: The sample counts, run lengths and workers, and their bounds (:func:`balloonlqr.chapters.costs.monte_carlo`),
#: higher on a cluster, where only this machine's memory counts.
SIZES = Sizes(costs.monte_carlo, tuple(Size(n) for n in ("n_samples", "hold_samples", "stress_samples"))
              + (Size("sobol_base_samples", powers_of_two=True), Size("sobol_max_base_samples", powers_of_two=True),
                 Size("step_duration_s", "s"), Size("sample_hold_duration_s", "s"),
                 Size("chunk_size"), Size("n_workers")),
              costs=("dt", "eq46_points_per_decade", "distributions", "scheduler"), keep=("scheduler",),
              contexts=(("in-process", {}), ("on a LocalCluster", {"scheduler": "local"}),
                        ("on a tcp:// or tls:// cluster", {"scheduler": "tcp://scheduler:8786"})))


@dataclass(frozen=True)
class Params(WeightParams):
    """The Monte Carlo chapter's parameters."""

    stem: ClassVar[str] = "07_monte_carlo"
    renamed: ClassVar[dict] = {"t_final": "step_duration_s", "hold_duration_s": "sample_hold_duration_s"}
    removed: ClassVar[dict] = {"progress": "balloonlqr run shows the chunks' progress itself (--no-progress hides it)"}
    coupled: ClassVar[dict] = {"hold_samples": lambda v: min(200, v["n_samples"])}
    n_samples: int = param(10000, "number of sampled plants", check=check_count(2, 10**9, "the number of sampled plants"),
                           limit=SIZES.note("n_samples"))
    seed: int = param(2026, "seed of the samples (numpy SeedSequence, one child per chunk; the stress test's "
                      "stream is SeedSequence([seed, 1]))", check=pointing.check_seed,
                      limit=SEED_NOTE)
    chunk_size: int = param(500, "samples per chunk, the unit of work of a Dask task, and part of the seed (each "
                            "chunk draws from its own stream): results depend on it, not on the scheduler", check=check_count(1, 10**6, "samples per chunk, the unit of work of a "
                                                                   "Dask task"), limit=SIZES.note("chunk_size"))
    scheduler: str = param("none", '"none" (in-process), "local" (a LocalCluster) or a Dask scheduler\'s '
                           'address, "tcp://host:8786"', check=mc.check_scheduler)
    n_workers: int = param(2, 'processes of the LocalCluster (scheduler "local")',
                           check=check_count(1, 1024, "processes of the LocalCluster"), limit=SIZES.note("n_workers"))
    distributions: dict = param({}, "distributions that replace the defaults, e.g. {K_D: {dist: normal, sd: "
                                "0.05}}; null fixes one")
    back_emf_tied: bool = param(True, "each back-emf constant follows its motor constant (one magnet flux sets "
                                "both)")
    loop: str = param("mimo", 'azimuth loop: "mimo" (Fig. 6) or "siso" (the decoupler-only loop, Fig. 8)',
                      choices=cl.AZIMUTH_LOOPS)
    step_duration_s: float = param(_RUN["t_final"], "length of the step runs (Fig. 6)", unit="s",
                                   check=dynamics.check_t_final, limit=SIZES.note("step_duration_s"))
    dt: float = param(_RUN["dt"], "controller sample interval (Table 2)", unit="s", check=problem.check_dt,
                      limit=DT_NOTE)
    command_deg: float = param(_RUN["command_deg"], "azimuth step command (Sec. V)", unit="deg", check=check_command,
                               limit=COMMAND_NOTE)
    flywheel_rpm: float = param(_RUN["flywheel_rpm"], "flywheel speed, commanded and initial (Sec. V)",
                                unit="rpm", check=cl.check_finite)
    command_entry: str = param(_RUN["command_entry"], '"error" (the step enters the P term too) or "integral" '
                               '(I-PD)', check=cl.check_command_entry)
    drive: str = param(_RUN["drive"], '"voltage" (Table 2\'s gains as voltage rates) or "current" (ideal '
                       'current amplifiers)', check=cl.check_drive)
    overshoot_limit_ratio: float = param(2.0, "overshoot specification: at most this times the overshoot "
                                         "of the population's median plant", check=_check_overshoot_ratio)
    voltage_limit_V: float = param(pointing.PointingConfig().voltage_limit_V, "amplifier limit, +-V (pointing "
                                   "chapter)", check=pointing.check_positive("the amplifier limit, V"))
    hold_samples: int = param(200, "samples that also run the pointing hold, evenly spread (0: none)",
                              check=check_count(0, 10**9, "samples that also run the pointing hold"),
                              limit=lambda cls: f"default min(200, n_samples), at most n_samples; "
                                                f"{SIZES.note('hold_samples')(cls)}")
    sample_hold_duration_s: float = param(360.0, "length of each sample's pointing hold (statistics after the first "
                                          "60 s)", unit="s",
                                          check=pointing.check_positive("the length of the pointing hold, s"),
                                          limit=SIZES.note("sample_hold_duration_s"))
    hold_seed: int = param(2026, "seed of the hold's noise, the same for every sample", check=pointing.check_seed,
                           limit=SEED_NOTE)
    stress_samples: int = param(2000, "samples of the stress test (0: none)",
                                check=check_count(0, 10**9, "samples of the stress test; 0: none"),
                                limit=SIZES.note("stress_samples"))
    stress_distributions: dict = param(dict(uq.STRESS_DISTRIBUTIONS), "the stress test's changes to the spec")
    sobol_base_samples: int = param(128, "first base of SALib's Sobol design (base * (d + 2) step runs), doubled "
                                    "until the ranking has converged; 0 skips the sensitivity",
                                    check=mc.check_base_samples, limit=SIZES.note("sobol_base_samples"))
    sobol_max_base_samples: int = param(2048, "largest base the doubling may reach (not converged there: said so)",
                                        check=mc.check_base_samples, limit=SIZES.note("sobol_max_base_samples"))
    eq46_points_per_decade: int = param(20, "frequencies per decade of the Eq. (46) test",
                                        check=check_count(5, 1000, "frequencies per decade of the Eq. (46) test"))
    loop_model: str = param("motor", 'design model of the Eq. (46) test and μ: "design", "motor" or '
                            '"design_gains_on_motor"', choices=loops.LOOP_MODELS)
    plant: dict = param({}, "overrides of Table 1 values by field name: the nominal plant the factors multiply",
                        check=check_plant)

    def validate(self) -> None:
        SIZES.check(self)
        params = plant_params(self)
        if self.hold_samples > self.n_samples:
            check_count(0, self.n_samples, "samples that also run the pointing hold; at most n_samples")(
                "hold_samples", self.hold_samples)
        if self.sobol_base_samples and self.sobol_max_base_samples < self.sobol_base_samples:
            raise ValueError(f"sobol_max_base_samples = {self.sobol_max_base_samples}: must be at least "
                             f"sobol_base_samples = {self.sobol_base_samples}")
        discretize.check_multiple("step_duration_s", self.step_duration_s, self.dt)
        if self.hold_samples:
            pointing.check_hold_length("sample_hold_duration_s", self.sample_hold_duration_s)
        discretize.check_multiple("sample_hold_duration_s", self.sample_hold_duration_s, self.dt)
        self.spec(params)
        self.stress_spec(params)
        synthesis.check_loop_weights(params, self.weights, self.dt)
        check_sample_rule(params, self.weights, self.dt)
        check_design_models(params, self.plant, {self.loop: self.weights[self.loop]}, motor=(True,))

    def spec(self, params: BalloonParams) -> uq.Spec:
        """The samples' distributions: the defaults with ``distributions`` over them."""
        return uq.parse_spec(self.distributions, back_emf_tied=self.back_emf_tied, nominal=params)

    def stress_spec(self, params: BalloonParams) -> uq.Spec:
        """The stress test's distributions: ``stress_distributions`` over :meth:`spec`'s."""
        try:
            return uq.parse_spec({**self.distributions, **self.stress_distributions},
                                 back_emf_tied=self.back_emf_tied, nominal=params)
        except ValueError as exc:
            raise ParameterError(f"stress_distributions (over distributions): {exc}") from None


# -- tables and texts ----------------------------------------------------------------------


def _corner(factor: float, lo: float, hi: float) -> str:
    if factor == 1.0:
        return "—"
    return f"×{report.sig(factor, 3)} ({'inside' if lo <= factor <= hi else 'outside'})"


def spec_table(spec: uq.Spec, nominal: BalloonParams, loop: str = "mimo") -> tuple[list, list]:
    """Rows (parameter, nominal, distribution, range, Sec. V's corners, reason) of the spec.

    The corners are the P and M cases of Sec. V for ``loop`` (:data:`balloonlqr.design.study.CASES`) as factors
    of each parameter, marked inside or outside the distribution's support (issue 21: only the stress test's
    wider spec reaches them).
    """
    corners = {k: v.apply(nominal) for k, v in study.CASES[loop].items()}
    rows = []
    for name, d in spec.distributions.items():
        lo, hi = d.support
        v = getattr(nominal, name)
        unit = BalloonParams.__dataclass_fields__[name].metadata["unit"]
        marks = "; ".join(f"{k} {_corner(getattr(c, name) / v, lo, hi)}" for k, c in corners.items())
        rows.append([name, f"{report.sig(v)} {unit}", d.describe(), f"{report.sig(lo * v)} … {report.sig(hi * v)}",
                     marks, uq.REASONS.get(name, "given by the user")])
    return ["parameter", "nominal", "distribution of the factor", "range", "Sec. V's corners", "why"], rows


def back_emf_text(params: BalloonParams, back_emf_tied: bool) -> str:
    """Why a back-emf constant follows its motor constant: the two in SI units."""
    si = _NM_PER_LBF_FT
    return (f"back_emf_tied = {back_emf_tied}. In SI units the decoupler's torque constant is "
            f"{params.K_D * si:.3f} N·m/A and its back-emf constant {params.Kb_D:.3f} V·s/rad; the flywheel's "
            f"{params.K_W * si:.3f} N·m/A and {params.Kb_W:.3f} V·s/rad, within "
            f"{100 * abs(params.Kb_W / (params.K_W * si) - 1):.1f} %. In SI units the two are one constant (the "
            "magnet's flux), so a sample that changes one changes the other by the same factor. With "
            "back_emf_tied = False the back-emf constants stay nominal unless given distributions of their own.")


def yield_table(summary: dict, scenario: mc.Scenario) -> tuple[list, list]:
    """Rows (specification, criterion, samples, yield, 95 % interval)."""
    crit = {
        "stable": f"linearised sampled loop: growth rate < {scenario.growth_tolerance_per_s:g} /s",
        "overshoot": f"overshoot ≤ {scenario.overshoot_limit_deg:.3g}°",
        "settled": f"inside ±2 % of the step by t = {scenario.t_final:g} s, for good",
        "voltage": f"peak amplifier voltage ≤ {scenario.voltage_limit_V:g} V",
        "all_step": "all four above",
        "pointing": f"hold peak error ≤ 0.1° ({pointing.REQUIREMENT_ARCSEC:g}″), all error sources",
    }
    rows = []
    for name in mc.SPECIFICATIONS:
        if summary["yield"].get(name) is None:
            continue
        lo, hi = summary["yield_ci"][name]
        rows.append([name, crit[name], summary["yield_n"][name], report.pct(summary["yield"][name], 2),
                     f"{report.pct(lo, 2)} … {report.pct(hi, 2)}"])
    return ["specification", "criterion", "samples", "yield", "95 % interval (Clopper-Pearson)"], rows


def certification_table(summary: dict, boxes: dict) -> tuple[list, list]:
    """Rows (what, fraction of the samples): actually stable against certified."""
    pct = lambda key: report.pct(summary[key], 2)                                     # noqa: E731
    cu = summary["certified_but_unstable"]
    rows = [
        ["stable: the sampled loop on the full nonlinear plant, linearised", pct("stable_fraction")],
        ["stable: the robustness chapter's continuous loop, A* − B*K", pct("design_stable_fraction")],
        ["certified by the Eq. (46) test (on that continuous loop)", pct("eq46_certified_fraction")],
        [f"inside the μ box, every friction and motor constant within ±{boxes['k_mu']:.4f} (μ certifies that "
         "family with everything else nominal; the samples vary more, so inside is not certified)",
         pct("mu_box_fraction")],
        [f"inside the box of the same shape that the eigenvalues show stable (on a grid), "
         f"±{boxes['k_exact_independent']:.4f}", pct("exact_box_fraction")],
        ["certified by Eq. (46), yet unstable: continuous loop; sampled loop",
         f"{cu['eq46']}; {cu['eq46_sampled']} samples"],
        ["inside the μ box, yet unstable: continuous loop; sampled loop",
         f"{summary['inside_mu_box_but_unstable']['continuous']}; {summary['inside_mu_box_but_unstable']['sampled']} "
         "samples"],
        ["the slowest decay of a stable sample's sampled loop (its neutral modes aside)",
         _decay(summary.get("slowest_decay_per_s"))],
    ]
    return ["", "fraction of the samples"], rows


def _num(x, d):
    return "—" if x is None else report.num(x, d)


def _growth(m):
    if not m["stable"]:
        return f"grows at {m['growth_rate_per_s']:.2e} /s"
    d = m.get("decay_rate_per_s")
    return "stable" if d is None else f"stable, slowest decay {d:.2g} /s"


def _decay(rate) -> str:
    """A stable loop's slowest decay rate and its time constant."""
    if rate is None:
        return "no stable sample"
    tau = -1.0 / rate
    value, unit = next((tau / u, name) for u, name, at in ((3600.0, "h", 3600.0), (60.0, "min", 120.0),
                                                            (1.0, "s", 0.0)) if tau >= at)
    return f"{rate:.2g} /s (time constant {value:.2g} {unit})"


def worst_table(worst: list, varied) -> tuple[list, list]:
    """Columns: the worst samples; rows: overshoot, settling, peak voltage, Eq. (46) margin, then every
    varied parameter as its factor of the nominal value."""
    head = ["", *[f"sample {w['sample']}" for w in worst]]
    ms = [w["metrics"] for w in worst]
    rows = [
        ["linearised sampled loop", *[_growth(m) for m in ms]],
        ["overshoot (deg)", *[_num(m["overshoot_deg"], 3) for m in ms]],
        ["2 % settling time (s)", *[report.settling(m["settling_time_s"]) for m in ms]],
        ["peak flywheel voltage (V)", *[_num(m["max_abs_voltage_W"], 2) for m in ms]],
        ["Eq. (46) margin (dB)", *[_num(m["eq46_gap_db"], 3) for m in ms]],
        *[[f"{v} / nominal", *[_num(w["factors"][v], 3) for w in worst]] for v in varied],
    ]
    return head, rows


def ecdf_panels(table: pd.DataFrame, scenario: mc.Scenario) -> list:
    """The chapter's ECDF panels: (label, values, specification or None, log x) per metric."""
    return [
        ("overshoot (deg)", table["overshoot_deg"], scenario.overshoot_limit_deg, False),
        ("2 % settling time (s)", table["settling_time_s"], None, False),
        ("5 % settling time (s)", table["settling_time_5pct_s"], None, False),
        ("peak amplifier voltage (V)", mc.peak_drive(table), scenario.voltage_limit_V, False),
        ("flywheel speed range, max − min (rpm)", table["max_flywheel_rpm"] - table["min_flywheel_rpm"], None,
         False),
        ("hold peak error (arcsec)", table["hold_peak_arcsec"], pointing.REQUIREMENT_ARCSEC, True),
    ]


def settling_text(table: pd.DataFrame, command_deg: float, nominal_undershoot_deg: float) -> str:
    """The line under the ECDFs: the nominal undershoot against the 2 % band, and the settling split."""
    band = metrics.SETTLING_BANDS[0] * abs(command_deg)
    split = mc.settling_split(table, command_deg)
    parts = [f"{n} samples whose undershoot {where} the band settle at "
             + (f"{lo:.1f}–{hi:.1f} s" if lo is not None else "no time (none settles)")
             for where, (n, lo, hi) in (("leaves", split["outside"]), ("stays within", split["inside"]))]
    return (f"the nominal plant's undershoot is {nominal_undershoot_deg:.4f}° against the 2 % band's "
            f"{band:.4g}°; 2 % settling: " + "; ".join(parts))


def _ci(ci) -> str:
    return f"{report.pct(ci[0], 2)} … {report.pct(ci[1], 2)}"


def _step_verdict(summary: dict) -> str:
    y, n, ci = summary["yield"], summary["yield_n"], summary["yield_ci"]
    k = round(y["all_step"] * n["all_step"])
    text = (f"- **The step.** {k} of {n['all_step']} samples ({report.pct(y['all_step'], 2)}, 95 % interval "
            f"{_ci(ci['all_step'])}) meet all four step specifications.")
    failing = [s for s in ("stable", "overshoot", "settled", "voltage") if y[s] < 1]
    if failing:
        worst = min(failing, key=lambda s: y[s])
        text += f" The specification missed most often is `{worst}` ({report.pct(1 - y[worst], 2)} of the samples)."
    return text


def _pointing_verdict(summary: dict, hold: dict) -> str:
    y, n = summary["yield"], summary["yield_n"]
    kp = round(y["pointing"] * n["pointing"])
    lo, hi = hold["peak_arcsec"]["min"], hold["peak_arcsec"]["max"]
    span = report.decade(lo) if report.decade(lo) == report.decade(hi) else \
        f"{report.decade(lo)} to {report.decade(hi)}"
    return (f"- **Pointing.** {kp} of {n['pointing']} samples that ran the hold meet 0.1° with every error "
            f"source: their peak errors lie in {span}″, against the requirement's "
            f"{pointing.REQUIREMENT_ARCSEC:g}″, and their median rms error in "
            f"{report.decade(hold['rms_arcsec']['median'])}″. For the nominal plant, the pointing chapter's "
            "budget traces this error to the decoupler's dry friction under the flight train's torsion; "
            "this chapter does not decompose it again per sample.")


def _certified_verdict(summary: dict, boxes: dict) -> str:
    pct = lambda key: report.pct(summary[key], 2)                                     # noqa: E731
    text = (f"- **Stable against certified.** {pct('stable_fraction')} of the samples are stable (sampled loop) "
            f"and {pct('design_stable_fraction')} (continuous loop). Eq. (46) certifies "
            f"{pct('eq46_certified_fraction')}. The μ box (±{boxes['k_mu']:.4f}) contains {pct('mu_box_fraction')}, "
            f"and the box the eigenvalues show stable {pct('exact_box_fraction')}; both boxes vary only the frictions "
            "and motor constants, everything else nominal, so a sample inside them is not certified by them.")
    if summary["stable_fraction"] == 1 and summary["design_stable_fraction"] == 1:
        return text + (" No sample is unstable, so this spread cannot test whether the certificates are sound; "
                       "what they miss is the stable region outside them.")
    return text + (f" Certified by Eq. (46) yet unstable: {summary['certified_but_unstable']}; inside the μ box yet "
                   f"unstable: {summary['inside_mu_box_but_unstable']}.")


def _stress_verdict(stress: dict) -> str:
    pct = lambda key: report.pct(stress[key], 2)                                      # noqa: E731
    cu, mu = stress["certified_but_unstable"], stress["inside_mu_box_but_unstable"]
    return (f"- **The stress test.** {pct('stable_fraction')} of its {stress['n_samples']} samples are stable "
            f"(sampled loop), {pct('design_stable_fraction')} (continuous loop); Eq. (46) certifies "
            f"{pct('eq46_certified_fraction')} and the μ box contains {pct('mu_box_fraction')}. Certified by Eq. (46), "
            f"yet unstable: {cu['eq46']} in the continuous loop, {cu['eq46_sampled']} in the sampled loop. Inside the "
            f"μ box (not a certificate for these samples), yet unstable: {mu['continuous']} and {mu['sampled']}. "
            "Unstable in the sampled loop but stable in the "
            f"continuous loop: {stress['unstable_only_sampled']}. The certificates speak of the continuous loop (its "
            "continuous gain, no sampling, no suspension), so they cannot see these.")


def verdict_text(summary: dict, hold: dict | None, boxes: dict, stress: dict | None = None) -> str:
    """The chapter's conclusions, as Markdown bullets, from the numbers."""
    lines = [_step_verdict(summary)]
    if hold is not None and summary["yield"].get("pointing") is not None:
        lines.append(_pointing_verdict(summary, hold))
    lines.append(_certified_verdict(summary, boxes))
    if stress is not None:
        lines.append(_stress_verdict(stress))
    return "\n".join(lines)


# -- the chapter -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Samples:
    """One run of samples: their distributions, the table (one row per sample), its summary, the worst samples."""

    spec: uq.Spec
    table: pd.DataFrame
    summary: dict
    worst: list


@dataclass
class MonteCarlo:
    """The chapter's study: the nominal design and plant, then the samples, the stress test and the
    Sobol design, each run when first asked for, and what the notebook shows of them."""

    P: Params
    params: BalloonParams
    spec: uq.Spec
    design: mc.Design
    scenario: mc.Scenario
    nominal: dict
    population: dict = field(default_factory=dict)

    @property
    def source(self) -> str:
        return plotting.provenance(self.P.stem, {"n_samples": self.P.n_samples, "seed": self.P.seed,
                                                 "loop": self.P.loop})

    def show_table(self, head_rows: tuple) -> None:
        """A Markdown table from ``(head, rows)``, with the chapter's caption."""
        report.show(report.markdown_table(*head_rows), self.source)

    def show_text(self, markdown: str) -> None:
        """Markdown text, with the chapter's caption."""
        report.show(markdown, self.source)

    def figure(self, make, *args, **kw) -> None:
        """``make(*args, **kw)`` in the book's style, shown with the chapter's caption."""
        with plotting.style():
            plotting.show(make(*args, **kw), self.source)

    def run(self, n: int, spec: uq.Spec, scenario: mc.Scenario, desc: str = "Monte Carlo chunks",
            stream: int = mc.MAIN_STREAM) -> Samples:
        """``n`` samples of ``spec`` flown in ``scenario`` (:func:`balloonlqr.studies.montecarlo.run_study`),
        drawn from ``seed``'s ``stream``."""
        P = self.P
        table = mc.run_study(n, P.seed, spec, scenario, self.params, self.design, chunk_size=P.chunk_size,
                             scheduler=P.scheduler, n_workers=P.n_workers, desc=desc, stream=stream)
        summary = mc.summarise(table, scenario, k_mu=self.boxes["k_mu"], k_exact=self.boxes["k_exact_independent"])
        return Samples(spec, table, summary, mc.with_factors(mc.worst_samples(table, spec.names), self.params))

    @cached_property
    def samples(self) -> Samples:
        return self.run(self.P.n_samples, self.spec, self.scenario)

    @cached_property
    def stress(self) -> Samples | None:
        """The stress test's samples (no hold), or None with ``stress_samples = 0``."""
        P = self.P
        if not P.stress_samples:
            return None
        return self.run(P.stress_samples, P.stress_spec(self.params), replace(self.scenario, hold_samples=0),
                        desc="stress-test chunks", stream=mc.STRESS_STREAM)

    @cached_property
    def boxes(self) -> dict:
        """The μ-certified box and the exact box (:func:`balloonlqr.studies.montecarlo.mu_boxes`)."""
        return mc.mu_boxes(self.design, self.params)

    @cached_property
    def sensitivity(self) -> dict | None:
        """Sobol indices (:func:`balloonlqr.studies.montecarlo.sensitivity`), None with ``sobol_base_samples = 0``."""
        P = self.P
        if not P.sobol_base_samples:
            return None
        return mc.sensitivity(self.spec, self.scenario, self.params, self.design, base_samples=P.sobol_base_samples,
                              max_base_samples=P.sobol_max_base_samples, seed=P.seed, chunk_size=P.chunk_size,
                              scheduler=P.scheduler, n_workers=P.n_workers)

    # -- what the notebook shows

    def run_text(self) -> str:
        P, table = self.P, self.samples.table
        periods = mc.torsion_periods(table, self.params)
        lo, hi = uq.TORSION_PERIOD_RANGE_S
        return (f"{P.n_samples} samples in {-(-P.n_samples // P.chunk_size)} chunks of up to {P.chunk_size}, "
                f"scheduler {P.scheduler!r}; {self.samples.summary['n_diverged']} runs diverged. The nominal plant "
                f"overshoots {self.nominal['overshoot_deg']:.4f}° and settles (2 %) at "
                f"{report.settling(self.nominal['settling_time_s'])} s. Its k_BD lies outside the sampled range; "
                f"the population's median plant (every factor at its median, k_BD "
                f"{self.population['k_BD']:.4g} lbf·ft/rad) overshoots {self.population['overshoot_deg']:.4f}° and "
                f"settles at {report.settling(self.population['settling_time_s'])} s, so the overshoot "
                f"specification is {self.scenario.overshoot_limit_deg:.4g}°.\n"
                f"locked-decoupler torsion periods of the samples: {periods.min():.1f}–{periods.max():.1f} s "
                f"({100 * np.mean((periods < lo) | (periods > hi)):.1f} % outside EBEX 2013's {lo:g}–{hi:g} s)")

    def certification_text(self) -> str:
        modes = mc.neutral_modes(self.scenario, self.params, self.design)
        b = self.boxes
        return (f"neutral modes of the nominal sampled loop (|growth rate| < {mc.NEUTRAL_RATE_PER_S:g} /s), by the "
                f"states of their eigenvectors: {'; '.join(', '.join(m) for m in modes)}\n"
                f"μ peak {b['mu_peak']:.4f} at {b['omega_at_peak']:.4g} rad/s (over ω = 0 and "
                f"{b['mu_grid']['omega_min']:g} to {b['mu_grid']['omega_max']:g} rad/s, {b['mu_grid']['points']} "
                "frequencies with the refinement) over the blocks "
                f"{', '.join(b['blocks'])}.")

    def certification_figure(self, table: pd.DataFrame) -> None:
        self.figure(plotting.certification_figure, table["mu_variation"], table["eq46_gap_db"],
                    table["stable"].to_numpy(), table["design_stable"].to_numpy(), k_mu=self.boxes["k_mu"],
                    k_exact=self.boxes["k_exact_independent"])

    def show_stress(self) -> None:
        """The stress test's yields, certification and worst samples, and its certification figure."""
        s = self.stress
        if s is None:
            print("stress_samples = 0: no stress test")
            return
        self.show_table(yield_table(s.summary, self.scenario))
        self.show_table(certification_table(s.summary, self.boxes))
        self.show_table(worst_table(s.worst, s.spec.names))
        self.certification_figure(s.table)

    def rerun_figure(self) -> None:
        """The nominal plant, the worst sample and the stress test's worst (if it has a step) flown again."""
        first = self.samples.worst[0]
        plants = {"nominal": self.params,
                  f"sample {first['sample']} (worst)": self.params.replace(**first["parameters"])}
        if self.stress is not None and self.stress.worst[0]["metrics"]["overshoot_deg"] is not None:
            sw = self.stress.worst[0]
            plants[f"stress test, sample {sw['sample']} (worst)"] = self.params.replace(**sw["parameters"])
        r = mc.rerun(self.scenario, self.design, plants.values())
        self.figure(plotting.rerun_figure, r.t, dict(zip(plants, r.angle_deg)), dict(zip(plants, r.flywheel_rpm)),
                    command_deg=self.P.command_deg)

    def show_sensitivity(self) -> None:
        sens = self.sensitivity
        if sens is None:
            print("sobol_base_samples = 0: no sensitivity analysis")
            return
        self.show_text(sensitivity_text(sens))
        self.show_table(sensitivity_table(sens))
        self.figure(plotting.sobol_figure, sens)

    def verdict(self) -> str:
        return verdict_text(self.samples.summary, mc.hold_summary(self.samples.table), self.boxes,
                            None if self.stress is None else self.stress.summary)

    # -- the files

    def record(self, samples_file: str) -> dict:
        """The results record of ``07_monte_carlo.json``."""
        P, s, tol = self.P, self.samples, self.scenario.growth_tolerance_per_s
        boxes = self.boxes
        return {
            "n_samples": P.n_samples, "seed": P.seed, "chunk_size": P.chunk_size,
            **{k: s.summary[k] for k in _SUMMARY_KEYS},
            "certificate_grid": mc.certificate_grid(self.scenario.omega),
            "boxes": {k: v for k, v in boxes.items() if k != "blocks"} | {"blocks": boxes["blocks"]},
            "limits": {"overshoot_deg": self.scenario.overshoot_limit_deg, "voltage_V": self.scenario.voltage_limit_V,
                       "growth_tolerance_per_s": tol},
            "nominal": {k: (growth_record(v, tol) if k == "growth_rate_per_s" else v)
                        for k, v in self.nominal.items() if not (isinstance(v, float) and math.isnan(v))},
            "population_median": {k: (growth_record(v, tol) if k == "growth_rate_per_s" else v)
                                  for k, v in self.population.items() if not (isinstance(v, float) and math.isnan(v))},
            "worst": _worst_records(s.worst, tol),
            "sensitivity": self.sensitivity,
            "hold": mc.hold_summary(s.table),
            "stress": None if self.stress is None else stress_record(self.stress.summary, self.stress.worst, tol),
            "distributions": {n: d.as_mapping() for n, d in self.spec.distributions.items()},
            "back_emf_tied": self.spec.back_emf_tied,
            "samples_file": samples_file,
            "statistical": statistical_spec(),
            "parameters": {"notebook": P.record(), "plant": self.params.as_dict()},
        }

    def save(self, directory=".") -> None:
        """Write the table of samples and the results file."""
        samples_file = write_samples(self.samples.table, self.P.stem, directory)
        path = results.save(self.P.stem, self.record(samples_file), directory)
        print(f"wrote {path.name} and {samples_file}")


def setup(P: Params) -> MonteCarlo:
    """The nominal design and the scenario every sample flies, its overshoot limit from the nominal plant's step."""
    params = plant_params(P)
    design = mc.nominal_design(params, P.weights, P.loop, P.dt, P.loop_model)
    scenario = mc.Scenario(loop=P.loop, t_final=P.step_duration_s, dt=P.dt, command_deg=P.command_deg,
                           flywheel_rpm=P.flywheel_rpm if P.loop == "mimo" else 0.0, command_entry=P.command_entry,
                           drive=P.drive, voltage_limit_V=P.voltage_limit_V, hold_samples=P.hold_samples,
                           n_samples=P.n_samples, hold_duration_s=P.sample_hold_duration_s, hold_seed=P.hold_seed,
                           omega=mc.eq46_omega(P.eq46_points_per_decade))
    nominal = mc.nominal_step(scenario, params, design)
    spec = P.spec(params)
    median = mc.population_median(spec, params)
    population = {"k_BD": median.k_BD, **mc.nominal_step(scenario, median, design)}
    # the specification is judged against the population's own median plant (issue 21): the project's nominal
    # lies outside the sampled k_BD range
    scenario = replace(scenario, overshoot_limit_deg=P.overshoot_limit_ratio * population["overshoot_deg"])
    return MonteCarlo(P, params, spec, design, scenario, nominal, population)
