"""Chapter 10, a design that meets 0.1° over the envelope (beyond the paper; issue 19, C).

:class:`Params` holds the chapter's parameters; :func:`start` designs every remedy of
:mod:`balloonlqr.studies.pointing_design` and :class:`DesignStudy` runs and shows the comparison: each
design's yield of 0.1° over the pointing chapter's envelope map and over Monte Carlo samples (the Monte
Carlo chapter's plant spread with the disturbances drawn), its disk margins, its flywheel and voltage
budgets, and the recommendation.  The second half of this module formats them and builds the results
record (``10_pointing_design.json``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial
from typing import ClassVar

import numpy as np

from ..book import plotting, report, results
from ..design import problem, synthesis
from ..model.params import BalloonParams
from ..sim import discretize
from ..studies import pointing as pt
from ..studies import pointing_design as pd_
from ..studies.pointing import envelope as pe
from . import costs
from .base import WeightParams, check_plant, param, plant_params
from .bounds import DT_NOTE, SEED_NOTE, Size, Sizes, check_sample_rule

__all__ = ["Params", "DesignStudy", "start", "share", "yield_tolerance", "designs_table",
           "verdict_text", "record"]

_CFG = pt.PointingConfig()
#: The size parameters and their bounds (:func:`balloonlqr.chapters.costs.pointing_design`).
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

    stem: ClassVar[str] = "10_pointing_design"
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

    @property
    def source(self) -> str:
        """The provenance line of the chapter's tables and figures."""
        return plotting.provenance(self.stem, {"mc_samples": self.mc_samples, "design_hold_duration_s": self.design_hold_duration_s,
                                               "seed": self.seed})


@dataclass
class DesignStudy:
    """The comparison of one set of :class:`Params`, run as the chapter shows it."""

    P: Params
    params: BalloonParams
    computed: dict = field(default_factory=dict)

    def show(self, markdown: str) -> None:
        report.show(markdown, self.P.source)

    def figure(self, fig) -> None:
        plotting.show(fig, self.P.source)

    def show_designs(self) -> None:
        """The designs and what each changes."""
        rows = [[f"`{n}`", d.title, d.remedy] for n, d in self.P.designs.items()]
        self.show(report.markdown_table(["design", "label", "what it changes"], rows))

    def compare(self) -> None:
        """Every design over the envelope and the Monte Carlo samples; the table of the results."""
        P = self.P
        samples = pd_.draw_samples(P.mc_samples, P.seed, config=_CFG, nominal=self.params, disturbances=P.disturbances)
        env = {"config": _CFG, "amplitudes_deg": P.envelope_amplitudes_deg, "rates_deg_s": P.envelope_rates_deg_s,
               "seeds": pt.spawned_seeds(P.seed, P.envelope_seeds)}
        res = pd_.compare(P.designs, self.params, P.weights, dt=P.dt, samples=samples, envelope=env,
                          sources=P.sources, duration_s=P.design_hold_duration_s, substeps=P.substeps)
        self.computed.update(results=res, samples=samples, recommended=pd_.recommend(res))
        self.show(report.markdown_table(*designs_table(res)))

    def show_maps(self) -> None:
        """The envelope map of every design, with the line a = Ω_B P/(2π)."""
        P, res = self.P, self.computed["results"]
        rates = np.asarray(P.envelope_rates_deg_s, dtype=float)
        with plotting.style():
            self.figure(plotting.envelope_figure(
                [(r["design"].title, r["envelope"]["map"]["yield"]) for r in res.values()], x=P.envelope_rates_deg_s,
                y=P.envelope_amplitudes_deg, xlabel="balloon rate Ω_B (°/s)", ylabel="torsion amplitude a (°)",
                lines={"a = Ω_B P/(2π)": (rates, pe.boundary_amplitude_deg(rates, _CFG.torsion_period_s))}))

    def show_verdict(self) -> None:
        """The recommendation, from this run's numbers."""
        self.show(verdict_text(self.P, self.computed["results"], self.computed["recommended"]))

    def record(self) -> dict:
        return record(self.P, self.params, self.computed)

    def save(self, directory=".") -> None:
        path = results.save(self.P.stem, self.record(), directory)
        print(f"wrote {path.name}")


def start(P: Params) -> DesignStudy:
    """The chapter's plant; the comparison runs on demand."""
    return DesignStudy(P, plant_params(P))


# -- tables, texts, the results record -------------------------------------------------------------------


def share(k: int, n: int) -> str:
    """A count of runs that meet 0.1°, to the digits round-off cannot move: ``all``, ``none``, or the percentage
    to the nearest 10 % (a run whose peak lies near 0.1° can cross it when its stick/slip statistics move).

    >>> share(175, 175), share(0, 175), share(21, 175), share(66, 175)
    ('all', 'none', '≈ 10 %', '≈ 40 %')
    """
    if k == n:
        return "all"
    if k == 0:
        return "none"
    return f"≈ {10 * round(10 * k / n):g} %"


def _env_share(r: dict) -> str:
    peaks = np.asarray(r["envelope"]["map"]["peak_error_arcsec"])
    return share(int((peaks <= pt.REQUIREMENT_ARCSEC).sum()), peaks.size)


def _interval(mc: dict) -> str:
    lo, hi = mc["interval"]
    return f"{mc['meets']} of {mc['n']} ({report.sig(100 * lo, 3)}–{report.sig(100 * hi, 3)} %)"


def designs_table(res: dict) -> tuple[list, list]:
    """One row per design: envelope yield, Monte Carlo yield with its interval, margins, budgets."""
    head = ["design", "envelope runs within 0.1°", "Monte Carlo: meets 0.1° (95 % interval)", "disk margin (dB, °)",
            "flywheel (rpm)", "max |V|"]
    rows = []
    for r in res.values():
        mc, b, m = r["monte_carlo"], r["monte_carlo"]["budgets"], r["margins"]
        rows.append([r["design"].title, _env_share(r), _interval(mc),
                     f"{report.sig(m['disk_margin_db'], 3)}, {report.sig(m['disk_margin_deg'], 3)}",
                     f"{report.sig(b['flywheel_rpm_min'], 2)}–{report.sig(b['flywheel_rpm_max'], 2)}",
                     f"{report.sig(b['max_abs_voltage'], 2)} V"])
    return head, rows


def verdict_text(P, res: dict, recommended: str | None) -> str:
    """Which design meets 0.1°, by the criterion stated in advance, and where."""
    crit = pd_.CRITERION_YIELD
    lines = [f"The criterion, stated before the runs: a design meets 0.1° when at least {100 * crit:g} % of the "
             f"{P.mc_samples} Monte Carlo samples hold within 0.1° (peak, after the first "
             f"{pt.HOLD_WINDOW_S:g} s of each {P.design_hold_duration_s:g} s hold)."]
    for name, r in res.items():
        mc = r["monte_carlo"]
        ok = "meets it" if mc["yield"] >= crit else "misses it"
        lines.append(f"* **{r['design'].title}** {ok}: {_interval(mc)} of the samples.")
    if recommended is None:
        lines.append("No design meets the criterion.")
    else:
        r = res[recommended]
        lines.append(f"**Recommended: {r['design'].title}** ({r['design'].remedy}). Of the envelope map's runs it "
                     f"holds {_env_share(r)} within 0.1°, against {_env_share(res['as_designed'])} for the paper's "
                     "design as designed" + (" (the same linear loop, so the same margins)."
                                             if r["margins"] == res["as_designed"]["margins"] else "."))
    return "\n\n".join(lines[:1]) + "\n\n" + "\n".join(lines[1:-1]) + "\n\n" + lines[-1]


def yield_tolerance(res: dict) -> float:
    """How far round-off can move a yield: the largest fraction of a design's Monte Carlo samples (or of an
    envelope cell's seeds) whose peak lies within :data:`~balloonlqr.studies.pointing.STATISTICAL_RTOL` of 0.1°."""
    req, rt = pt.REQUIREMENT_ARCSEC, pt.STATISTICAL_RTOL
    worst = 0.0
    for r in res.values():
        peaks = np.array([h["peak_error_arcsec"] if h else np.inf for h in r["monte_carlo"]["holds"]])
        worst = max(worst, float(np.mean(np.abs(peaks - req) <= rt * req)))
        env = np.asarray(r["envelope"]["map"]["peak_error_arcsec"])
        worst = max(worst, float((np.abs(env - req) <= rt * req).mean(axis=-1).max()))
    return worst


def _cell_medians(design, env: dict) -> dict:
    """Each envelope cell's median rms and peak error over its seeds (the Explore page shows them); null for a
    design with the friction feed-forward, whose holds chatter: between the book's execution and its
    ``--perturb 1e-12`` execution its cells' medians moved by up to 25 % (the other designs' by under 3e-7),
    so no digit of them is fixed (December 2026; the pointing chapter measures the same chatter, 15 %)."""
    out = {}
    for stat in ("rms", "peak"):
        m = np.median(env[f"{stat}_error_arcsec"], axis=-1)
        out[f"envelope_{stat}_arcsec_median"] = (np.full(m.shape, None).tolist() if design.friction_feedforward
                                                 else m)
    return out


def record(P, params, computed: dict) -> dict:
    """The results file: ``designs`` -> {name -> yields, interval, margins, budgets}, ``recommended``."""
    res = computed["results"]
    designs = {}
    for name, r in res.items():
        mc, m, b = r["monte_carlo"], r["margins"], r["monte_carlo"]["budgets"]
        designs[name] = {
            **r["design"].record(),
            "envelope_yield": r["envelope"]["yield"],
            "envelope_cell_yield": r["envelope"]["map"]["yield"],
            **_cell_medians(r["design"], r["envelope"]["map"]),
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
        "recommended": computed["recommended"],
        "statistical": {
            "rtol": pt.STATISTICAL_RTOL, "keys": [rf"designs\.\w+\.({stat})"],
            "why": "stick-slip statistics depend on round-off in their last digits (see the pointing chapter)",
            "absolute": {"atol": yield_tolerance(res),
                         "keys": [r"designs\.\w+\.(envelope_yield|envelope_cell_yield\[\d+\]\[\d+\]|"
                                  r"monte_carlo_yield\.(value|interval\[\d\]))"],
                         "why": "a yield moves by one run for every run whose peak lies within the statistical "
                                "tolerance of 0.1°; atol is the largest fraction of a design's runs that do"}},
        "parameters": {"notebook": P.record(), "plant": params.as_dict()},
    }
