"""Chapter 05, time responses (Sec. V, Figs. 6-8): the steps of the three loops on the nonlinear plant.

:func:`compute` runs everything the chapter shows (the nominal, P and M steps of both
azimuth loops with both command entries, the overshoot budget, the Sec. V claims with
their sensitivity runs, the back-emf cases, the other sampling, the stiffness scan and the
elevation step); :class:`TimeResponses` tabulates, plots and records it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..book import plotting, report, results
from ..design import study, synthesis
from ..model import design_models, dynamics, paper
from ..model.params import BalloonParams
from ..sim import closed_loop, discretize, engine, metrics
from ..sim.closed_loop import azimuth_loop, elevation_loop
from ..studies import budget, claims
from . import costs
from .base import ASSUMED_FIELDS, WeightParams, assumed_plant, check_plant, param, plant_params
from .bounds import COMMAND_NOTE, DT_NOTE, Size, Sizes, check_command, check_sample_rule
from .. import lazy

plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["Params", "TimeResponses", "compute", "sec5_evidence", "ELEVATION_T_FINAL"]

#: The chapter's own Table 1 fields: the five values the paper does not give.
#: Length of the elevation run, s.
ELEVATION_T_FINAL = 30.0
#: The scales of k_BD, k_GBH and I_B of the stiffness table (the last: the budget's rigid plant),
#: and those whose curves the figure shows.
STIFFNESS_SCALES = (0.01, 0.1, 1.0, 10.0, 100.0, budget.RIGID_SCALE)
STIFFNESS_CURVES = (0.01, 1.0, 100.0)
#: Loop names as the tables and messages call them.
LOOP_NAMES = {"mimo": "MIMO", "siso": "decoupler-only", "elevation": "elevation"}

_RUN, _CASES = study.RUN, study.CASES

#: The run lengths and their bounds (:func:`balloonlqr.chapters.costs.time_responses`); dt sets their cost too.
SIZES = Sizes(costs.time_responses, (Size("mimo_duration_s", "s"), Size("siso_duration_s", "s")), costs=("dt",))


def _variation(parameter: str):
    """The validator of a relative change of a motor parameter: :meth:`BalloonParams.varied`'s own check."""
    def check(name, value):
        try:
            BalloonParams().varied(**{parameter: value})
        except ValueError as exc:
            raise ValueError(f"{name} = {value!r}: {exc}") from None
    return check


def _length(what: str):
    return lambda name, value: dynamics.check_t_final(name, value, what)


@dataclass(frozen=True)
class Params(WeightParams):
    """The time-response chapter's parameters."""

    stem: ClassVar[str] = "05_time_responses"
    renamed: ClassVar[dict] = {"mode": "sampling", "t_final": "mimo_duration_s", "siso_t_final": "siso_duration_s"}
    command_deg: float = param(_RUN["command_deg"], "azimuth step command (Sec. V)", unit="deg",
                               check=check_command, limit=COMMAND_NOTE)
    flywheel_rpm: float = param(_RUN["flywheel_rpm"], "flywheel speed, commanded and initial, absolute (Sec. V)",
                                unit="rpm", check=closed_loop.check_finite)
    mimo_duration_s: float = param(_RUN["t_final"], "length of the MIMO runs", unit="s",
                           check=_length("the length of the MIMO runs, s"), limit=SIZES.note("mimo_duration_s"))
    siso_duration_s: float = param(_RUN["siso_t_final"], "length of the decoupler-only runs", unit="s",
                                check=_length("the length of the decoupler-only runs, s"),
                                limit=SIZES.note("siso_duration_s"))
    dt: float = param(_RUN["dt"], "controller sample interval (Table 2)", unit="s",
                      check=lambda name, value: synthesis.check_dt(name, value, "the controller sample interval, s"),
                      limit=DT_NOTE)
    sampling: str = param("sampled", '"sampled" (ZOH outputs, discrete gains) or "continuous" (continuous gains)',
                          check=discretize.check_sampling, choices=discretize.SAMPLINGS)
    command_entry: str = param(_RUN["command_entry"], '"error" (the step enters the P term too) or "integral" '
                               "(integrators only, I-PD)", check=closed_loop.check_command_entry,
                               choices=closed_loop.COMMAND_ENTRIES)
    drive: str = param(_RUN["drive"], "\"voltage\" (Table 2's gains as voltage rates) or \"current\" (ideal "
                       "current amplifiers)", check=closed_loop.check_drive, choices=closed_loop.DRIVES)
    P_friction: float = param(_CASES["mimo"]["P"].friction, "P case: relative change of the friction "
                              "coefficients (MIMO)", check=_variation("friction"))
    P_motor_constant: float = param(_CASES["mimo"]["P"].motor_constant, "P case: relative change of the motor "
                                    "constants (MIMO)", check=_variation("motor_constant"))
    P_siso_decoupler_constant: float = param(_CASES["siso"]["P"].motor_constant, "P case of the decoupler-only "
                                             "loop: decoupler motor constant only", check=_variation("motor_constant"))
    M_friction: float = param(_CASES["mimo"]["M"].friction, "M case: relative change of the friction coefficients",
                              check=_variation("friction"))
    M_motor_constant: float = param(_CASES["mimo"]["M"].motor_constant, "M case: relative change of the motor "
                                    "constants", check=_variation("motor_constant"))
    back_emf_varies: bool = param(False, "whether the back-emf constants change with the motor constants")
    I_B: float = assumed_plant("I_B")
    I_D: float = assumed_plant("I_D")
    I_BH: float = assumed_plant("I_BH")
    k_BD: float = assumed_plant("k_BD")
    k_GBH: float = assumed_plant("k_GBH")
    plant: dict = param({}, "further overrides of Table 1 values by field name", check=check_plant)


    def run_length(self, loop: str) -> float:
        """The length of the steps of ``loop``, s."""
        return {"mimo": self.mimo_duration_s, "siso": self.siso_duration_s, "elevation": ELEVATION_T_FINAL}[loop]

    def loop_rpm(self, loop: str) -> float:
        """The flywheel's speed in the steps of ``loop``: at rest in the decoupler-only runs (failed wheel)."""
        return self.flywheel_rpm if loop == "mimo" else 0.0

    def validate(self) -> None:
        """The run lengths are within their bounds and hold whole sample intervals, the designs exist at a
        sample interval the closed loops allow, and the nominal steps settle."""
        SIZES.check(self)
        params = plant_params(self, ASSUMED_FIELDS)
        for name in ("mimo_duration_s", "siso_duration_s"):
            discretize.check_multiple(name, getattr(self, name), self.dt)
        if not discretize.divides(self.dt, ELEVATION_T_FINAL):
            raise ValueError(f"dt = {self.dt!r}: the sample interval must divide the elevation run's "
                             f"{ELEVATION_T_FINAL:g} s")
        synthesis.check_loop_weights(params, self.weights, self.dt)
        check_sample_rule(params, self.weights, self.dt)
        designs = synthesis.design_loops(params, {k: self.weights[k] for k in ("mimo", "siso")}, self.dt)
        for loop, name in (("mimo", "mimo_duration_s"), ("siso", "siso_duration_s")):
            lp = azimuth_loop(loop, params, _gain(designs[loop], self.sampling), command_deg=self.command_deg,
                              flywheel_rpm=self.loop_rpm(loop), command_entry=self.command_entry, drive=self.drive)
            engine.check_settles(name, lp, self.run_length(loop), self.dt, self.command_deg, sampling=self.sampling,
                                 what=f"the nominal {LOOP_NAMES[loop]} step",
                                 hint=", and the chapter's Sec. V claims compare settling times; use a longer run "
                                      f"(the paper's: {getattr(Params, name):g} s)")

    @property
    def source(self) -> str:
        """The provenance line of the chapter's tables and figures (its label ``mode`` is the sampling)."""
        return plotting.provenance(self.stem, {
            "command_deg": self.command_deg, "mode": self.sampling, "command_entry": self.command_entry,
            "drive": self.drive, "dt": self.dt, "P": (self.P_friction, self.P_motor_constant),
            "M": (self.M_friction, self.M_motor_constant), "back_emf_varies": self.back_emf_varies})

    def variations(self) -> dict:
        """This chapter's P and M cases per azimuth loop (defaults: :data:`balloonlqr.design.study.CASES`)."""
        M = study.Variation(self.M_friction, self.M_motor_constant)
        return {"mimo": {"P": study.Variation(self.P_friction, self.P_motor_constant), "M": M},
                "siso": {"P": study.Variation(motor_constant=self.P_siso_decoupler_constant, motors="D"), "M": M}}


def _gain(design: synthesis.LQRDesign, sampling: str) -> np.ndarray:
    """The gain a run of ``sampling`` uses: the discrete ZOH gain when sampled, else the continuous one."""
    return design.K_discrete_zoh if sampling == "sampled" else design.K_continuous


def _record(m: dict) -> dict:
    """A step-metrics dict as the results file holds it: the peak outputs keep their key ``max_abs_voltage``."""
    return {("max_abs_voltage" if k == "max_abs_drive" else k): v for k, v in m.items()}


def sec5_evidence(figures: dict, changes: dict, damping: dict) -> dict:
    """The numbers behind each Sec. V claim, as the claims table shows them (``{claim: text}``).

    Parameters
    ----------
    figures : dict
        From :func:`balloonlqr.studies.claims.sec5_figures`.
    changes : dict
        The relative changes behind the sensitivity runs: ``friction``, ``motor_constant``,
        ``decoupler_constant``.
    damping : dict
        ``{"W": r, "D": r}``: the back-emf damping ``K K_b/R`` of each motor over its bearing
        friction (:func:`balloonlqr.model.dynamics.back_emf_damping`).
    """
    sp = report.signed_pct
    f, mimo = figures, figures["mimo"]
    n, s, r = mimo["nominal"], figures["siso"]["nominal"], figures["ratio"]
    drive, other = f["drive"], f["other"]
    ch, cho = f["iae_change"][drive], f["iae_change"][other]
    shared = {"decoupler_constant": f"K_D {sp(changes['decoupler_constant'])}",
              "mimo_P": f"μ {sp(changes['friction'])} with K {sp(changes['motor_constant'])}"}
    texts = (
        f"final {n['final_flywheel_rpm']:.3f} rpm (P {mimo['P']['final_flywheel_rpm']:.3f}, "
        f"M {mimo['M']['final_flywheel_rpm']:.3f})",
        f"overshoot ×{r['P']['overshoot_deg']:.2f} (P), ×{r['M']['overshoot_deg']:.2f} (M); "
        f"IAE ×{r['P']['iae_deg_s']:.2f} (P), ×{r['M']['iae_deg_s']:.2f} (M)",
        f"overshoot {s['overshoot_deg']:.2f} vs {n['overshoot_deg']:.2f} deg; "
        f"IAE {s['iae_deg_s']:.1f} vs {n['iae_deg_s']:.1f} deg·s",
        "; ".join(f"{label} on both loops: IAE {sp(ch[k][1], 1)} decoupler-only vs {sp(ch[k][0], 1)} MIMO"
                  for k, label in shared.items()),
        f"μ {sp(changes['friction'])}: IAE {sp(ch['friction'][0], 1)} MIMO, {sp(ch['friction'][1], 1)} "
        f"decoupler-only; K {sp(changes['motor_constant'])}: {sp(ch['motor_constant'][0], 1)}, "
        f"{sp(ch['motor_constant'][1], 1)} ({drive} drive). Context: the back-emf damping K·K_b/R is "
        f"{damping['W']:.1f}× the flywheel's and {damping['D']:.1f}× the decoupler's bearing friction with "
        f"voltage drive; with {other} drive the claim {'holds too' if f['friction_smaller'][other] else 'fails'} "
        f"(IAE {sp(cho['friction'][0], 1)} vs {sp(cho['motor_constant'][0], 1)} MIMO)",
    )
    return dict(zip(claims.SEC5_CLAIMS, texts))


@dataclass
class TimeResponses:
    """What the time-response chapter shows: computed by :func:`compute`."""

    P: Params
    params: BalloonParams
    designs: dict
    cases: dict                 # loop -> {case: BalloonParams}
    runs: dict                  # command entry -> loop -> SimResult (nominal, P, M)
    metrics: dict               # command entry -> loop -> {case: step metrics}
    damping: dict
    budget: dict
    overspeed: dict
    sec5: list                  # the judged claims, each with its evidence
    back_emf: list              # (case, varies, step metrics)
    other_sampling: tuple       # (sampling, SimResult, step metrics) of the nominal MIMO step
    stiffness: tuple            # (rows of (scale, metrics, max |ψ - ψ_design|), curves)
    elevation: tuple            # (SimResult, step metrics)

    @property
    def entries(self) -> tuple:
        """This chapter's command entry, then the other."""
        return tuple(self.runs)

    @property
    def unit(self) -> str:
        return closed_loop.drive_unit(self.P.drive)

    def show(self, markdown: str) -> None:
        report.show(markdown, self.P.source)

    def print_damping(self) -> None:
        """The back-emf damping of each motor with the voltage drive, against its bearing friction."""
        d, p = self.damping, self.params
        report.glue("tr_damp_W", d["W"])
        report.glue("tr_damp_ratio_W", d["W"] / p.mu_W)
        print("back-emf damping K·K_b/R with voltage drive: "
              f"flywheel {d['W']:.3f} lbf·ft·s against its bearing friction μ_W = {p.mu_W:g} "
              f"({d['W'] / p.mu_W:.1f}×); decoupler {d['D']:.3f} against "
              f"μ_D = {p.mu_D:g} ({d['D'] / p.mu_D:.1f}×)")

    def show_gains(self) -> None:
        """The gains of the azimuth loops that the runs use."""
        for loop, controls in (("mimo", ["u_W", "u_D"]), ("siso", ["u_D"])):
            d = self.designs[loop]
            self.show(report.matrix_table(_gain(d, self.P.sampling), controls,
                                          design_models.tex_labels(d.model.state_labels),
                                          corner=f"{LOOP_NAMES[loop]} K ({self.P.sampling})"))

    def metric_table(self, loop: str) -> str:
        """The step metrics of a loop, this chapter's command entry first, then the other's."""
        rows = []
        for entry in self.entries:
            for case, m in self.metrics[entry][loop].items():
                row = [f"{case}, {entry}", report.num(m["overshoot_deg"], 3), report.num(m["undershoot_deg"], 4),
                       report.settling(m["settling_time_s"]), report.settling(m["settling_time_2pct_spread_s"]),
                       report.settling(m["settling_time_5pct_s"]), report.num(m["iae_deg_s"], 1),
                       report.num(m["final_error_deg"], 5)]
                if loop == "mimo":
                    row += [report.num(m[k], d) for k, d in (("min_flywheel_rpm", 2), ("max_flywheel_rpm", 2),
                                                              ("final_flywheel_rpm", 3))]
                rows.append(row + [report.num(v, 2) for v in m["max_abs_drive"].values()])
        head = ["case, command entry", "overshoot (deg)", "undershoot (deg)", "2 % settling (s)",
                "its spread, 1.9–2.1 % (s)", "5 % settling (s)", "IAE (deg·s)", "final error (deg)"]
        if loop == "mimo":
            head += ["min wheel (rpm)", "max wheel (rpm)", "final wheel (rpm)"]
        head += [f"max |u_W| ({self.unit})", f"max |u_D| ({self.unit})"]
        return report.markdown_table(head, rows)

    def _panels(self, loop: str, signal: str) -> dict:
        return {f"command entry: {e}": {case: getattr(self.runs[e][loop], signal)[j]
                                        for j, case in enumerate(self.cases[loop])} for e in self.entries}

    def step_figure(self, loop: str) -> None:
        """Fig. 6 (MIMO) or Fig. 8 (decoupler-only): both command entries side by side, and the metrics."""
        fig_no = {"mimo": 6, "siso": 8}[loop]
        with plotting.style():
            fig = plotting.response_panels(
                self.runs[self.P.command_entry][loop].t, self._panels(loop, "angle_deg"), ylabel="azimuth ψ (deg)",
                title=f"Fig. {fig_no}: {LOOP_NAMES[loop]} azimuth, {self.P.command_deg:g} deg step",
                level=self.P.command_deg)
            plotting.show(fig, self.P.source)
        self.show(self.metric_table(loop))

    def flywheel_figure(self) -> None:
        """Fig. 7: the flywheel speed during the MIMO step, its surviving axis labels dotted."""
        with plotting.style():
            fig = plotting.response_panels(self.runs[self.P.command_entry]["mimo"].t,
                                           self._panels("mimo", "flywheel_rpm"), ylabel="flywheel speed (rpm)",
                                           title="Fig. 7: flywheel speed, MIMO step")
            for ax in fig.axes:
                for level in paper.SEC5["fig7_speed_axis_rpm"]:
                    ax.axhline(level, color="0.6", lw=0.8, ls=":")
            plotting.show(fig, self.P.source)
        m = self.metrics[self.P.command_entry]["mimo"]
        report.glue("tr_max_rpm_nominal", m["nominal"]["max_flywheel_rpm"])
        report.glue("tr_max_rpm_P", m["P"]["max_flywheel_rpm"])
        report.glue("tr_min_rpm_nominal", m["nominal"]["min_flywheel_rpm"])
        for e, r in self.overspeed.items():
            print(f"command entry {e}: flywheel from {r['nominal'][0]:.2f} to {r['nominal'][1]:.2f} rpm "
                  f"(P: {r['P'][0]:.2f} to {r['P'][1]:.2f} rpm)")
        print("final speeds: " + "; ".join(f"{c} {v['final_flywheel_rpm']:.3f} rpm" for c, v in m.items()))

    def show_budget(self) -> None:
        """The overshoot budget of both azimuth loops, and the MIMO loop's shares of the extra overshoot."""
        rows = []
        for a, b in zip(self.budget["mimo"], self.budget["siso"]):
            row = [a["step"], f"{a['command_entry']} entry, {a['drive']} drive, {a['sampling']}, {a['plant']} plant"]
            for x in (a, b):
                row += [report.num(x["overshoot_deg"], 3),
                        "" if x["step"] == budget.BUDGET_STEPS[0] else f"{x['change_deg']:+.3f}",
                        report.num(x["iae_deg_s"], 1)]
            rows.append(row)
        self.show(report.markdown_table(
            ["step", "level", "MIMO overshoot (deg)", "change (deg)", "MIMO IAE (deg·s)",
             "decoupler-only overshoot (deg)", "change (deg)", "decoupler-only IAE (deg·s)"], rows))
        print(f"rigid plant: k_BD, k_GBH and I_B × {budget.RIGID_SCALE:.0e}")
        mimo = self.budget["mimo"]
        extra = mimo[-1]["overshoot_deg"] - mimo[0]["overshoot_deg"]
        print("MIMO: share of the extra overshoot " + ", ".join(f"{r['step']} {r['change_deg'] / extra:.0%}"
                                                                 for r in mimo[1:])
              if extra > 0 else "MIMO: no extra overshoot")

    def drive_figure(self) -> None:
        """The amplifier outputs and motor currents of the steps, and the peak currents."""
        runs = self.runs[self.P.command_entry]
        with plotting.style():
            fig, axes = plt.subplots(2, 2, figsize=(10, 6.4), sharex="col")
            for col, loop in enumerate(("mimo", "siso")):
                r = runs[loop]
                for j, case in enumerate(self.cases[loop]):
                    for i, (u, cur, ls) in enumerate((("u_W", "i_W", "-"), ("u_D", "i_D", "--"))):
                        if loop == "mimo" or u == "u_D":
                            axes[0, col].plot(r.t, r.u[:, :, i][j], ls, color=f"C{j}", label=f"{u} {case}")
                            axes[1, col].plot(r.t, r.state(cur)[j], ls, color=f"C{j}", label=f"{cur} {case}")
                axes[0, col].set_title(LOOP_NAMES[loop])
                axes[0, col].set_ylabel(f"amplifier output ({self.unit})")
                axes[1, col].set_ylabel("current (A)")
                axes[1, col].set_xlabel("time (s)")
            for ax in axes.ravel():
                ax.legend(fontsize=7, ncol=2)
            fig.tight_layout()
            plotting.show(fig, self.P.source)
        for loop, r in runs.items():
            print(f"{loop}: peak |current| " + ", ".join(
                f"{case}: i_W {metrics.peak(r.state('i_W')[j]):.3f} A, i_D {metrics.peak(r.state('i_D')[j]):.3f} A"
                for j, case in enumerate(self.cases[loop])))

    def show_claims(self) -> None:
        """The Sec. V claims, the numbers that decide them, and the verdicts."""
        self.show(report.markdown_table(["claim (Sec. V)", "here", "holds"],
                                        [[c["claim"], c["evidence"], "yes" if c["holds"] else "**no**"]
                                         for c in self.sec5]))

    def show_back_emf(self) -> None:
        """The MIMO P and M cases with the back-emf constants fixed and varied with the motor constants."""
        rows = [[label, "yes" if varies else "no", report.num(m["overshoot_deg"], 3), report.num(m["iae_deg_s"], 1),
                 report.num(m["max_flywheel_rpm"], 2), report.num(m["max_abs_drive"]["u_W"], 2)]
                for label, varies, m in self.back_emf]
        self.show(report.markdown_table(["case", "back-emf varies", "overshoot (deg)", "IAE (deg·s)",
                                         "max wheel (rpm)", f"max |u_W| ({self.unit})"], rows))

    def print_sampling(self) -> None:
        """The nominal MIMO step sampled and continuous: overshoot, undershoot, settling, IAE, largest gap."""
        other, r_other, m_other = self.other_sampling
        band = metrics.SETTLING_BANDS[0] * abs(self.P.command_deg)
        for name, m in ((self.P.sampling, self.metrics[self.P.command_entry]["mimo"]["nominal"]), (other, m_other)):
            print(f"{name}: overshoot {m['overshoot_deg']:.3f} deg, undershoot {m['undershoot_deg']:.4f} deg "
                  f"(2 % band: {band:.2f} deg); settling 2 % {report.settling(m['settling_time_s'], unit=' s')} "
                  f"(spread over 1.9–2.1 %: {report.settling(m['settling_time_2pct_spread_s'], unit=' s')}), 5 % "
                  f"{report.settling(m['settling_time_5pct_s'], unit=' s')}; IAE {m['iae_deg_s']:.1f} deg·s")
        gap = metrics.peak(r_other.angle_deg[0] - self.runs[self.P.command_entry]["mimo"].angle_deg[0])
        print(f"max |Δψ| between the two runs: {gap:.4f} deg")

    def stiffness_figure(self) -> None:
        """The MIMO step with the suspensions and balloon inertia scaled, against the design model (Eq. (40))."""
        rows, curves = self.stiffness
        self.show(report.markdown_table(
            ["scale of k_BD, k_GBH, I_B", "overshoot (deg)", "settling (s)", "max |ψ - ψ_design| (rad)"],
            [[report.num(scale, 2), report.num(m["overshoot_deg"], 3), report.settling(m["settling_time_s"]),
              report.sci(gap, 2)] for scale, m, gap in rows]))
        with plotting.style():
            fig, ax = plt.subplots()
            plotting.response_plot(ax, self.runs[self.P.command_entry]["mimo"].t, curves, ylabel="azimuth ψ (deg)",
                                   title="MIMO step against the design model (continuous)")
            plotting.show(fig, self.P.source)

    def elevation_figure(self) -> None:
        """The elevation step (Fig. 3's loop), and its overshoot, settling time and peaks."""
        r, m = self.elevation
        with plotting.style():
            fig, ax = plt.subplots()
            plotting.response_plot(ax, r.t, {"elevation φ": r.angle_deg[0]}, ylabel="elevation φ (deg)",
                                   title=f"elevation, {self.P.command_deg:g} deg step")
            ax.axhline(self.P.command_deg, color="0.5", lw=0.8)
            plotting.show(fig, self.P.source)
        print(f"elevation: overshoot {m['overshoot_deg']:.3f} deg, settling "
              f"{report.settling(m['settling_time_s'], unit=' s')}, max |u_E| {m['max_abs_drive']['u_E']:.3f} "
              f"{self.unit}, peak current {metrics.peak(r.state('i_E')[0]):.4f} A")

    def record(self) -> dict:
        """The results record of ``05_time_responses.json``."""
        entry, other = self.entries
        out = {loop: {case: _record(m) for case, m in ms.items()} for loop, ms in self.metrics[entry].items()}
        out["elevation"] = {"nominal": _record(self.elevation[1])}
        out["claims"] = {c["claim"]: c["holds"] for c in self.sec5}
        out.update(sampling=self.P.sampling, command_entry=entry, drive=self.P.drive)
        out["other_command_entry"] = {"command_entry": other, **{
            loop: {case: _record(m) for case, m in ms.items()} for loop, ms in self.metrics[other].items()}}
        out["overshoot_budget"] = self.budget
        out["back_emf_damping"] = self.damping
        out["fig7_flywheel_rpm_range"] = {e: {c: list(v) for c, v in r.items()} for e, r in self.overspeed.items()}
        out["claim_evidence"] = {c["claim"]: c["evidence"] for c in self.sec5}
        out["parameters"] = {"notebook": self.P.record(), "plant": self.params.as_dict()}
        return out

    def save(self, directory=".") -> None:
        """Write the results file and name its headline numbers."""
        out = self.record()
        path = results.save(self.P.stem, out, directory)
        print(f"wrote {path.name}: MIMO overshoot {out['mimo']['nominal']['overshoot_deg']:.3f} deg, "
              f"decoupler-only {out['siso']['nominal']['overshoot_deg']:.3f} deg")


# -- the computation ------------------------------------------------------------------------


def _steps(P: Params, loop: str, plants, K, *, sampling=None, command_entry=None, **kw):
    """A run of ``plants`` with the chapter's command, wheel speed, drive and run length."""
    lp = azimuth_loop(loop, plants, K, command_deg=P.command_deg, flywheel_rpm=P.loop_rpm(loop),
                      command_entry=command_entry or P.command_entry, drive=P.drive, **kw)
    return engine.simulate(lp, P.run_length(loop), P.dt, sampling=sampling or P.sampling)


def _sec5(P: Params, params: BalloonParams, gain: dict, mets: dict, damping: dict) -> list:
    """The Sec. V claims judged on the chapter's runs and its sensitivity runs, with their evidence."""
    changes = {"friction": P.P_friction, "motor_constant": P.P_motor_constant,
               "decoupler_constant": P.P_siso_decoupler_constant}
    sens = claims.sensitivity_runs(params, gain, **changes, command_deg=P.command_deg, flywheel_rpm=P.flywheel_rpm,
                                   t_final=P.mimo_duration_s, siso_t_final=P.siso_duration_s, dt=P.dt, sampling=P.sampling,
                                   command_entry=P.command_entry)
    figures = claims.sec5_figures(mets["mimo"], mets["siso"], sens, P.drive)
    evidence = sec5_evidence(figures, changes, {"W": damping["W"] / params.mu_W, "D": damping["D"] / params.mu_D})
    return [{**c, "evidence": evidence[c["claim"]]}
            for c in claims.sec5_response_claims(figures, flywheel_rpm=P.flywheel_rpm)]


def _stiffness(P: Params, params: BalloonParams, designs: dict, t) -> tuple:
    """The continuous MIMO step with k_BD, k_GBH and I_B scaled, against the design model's step."""
    K_c = designs["mimo"].K_continuous
    ref = budget.design_model_step("mimo", params, K_c, P.command_deg, t, command_entry=P.command_entry,
                                   drive=P.drive)
    rows, curves = [], {}
    for scale in STIFFNESS_SCALES:
        r = _steps(P, "mimo", budget.scaled_suspension(params, scale), K_c, sampling="continuous",
                   relative_emf=False)
        rows.append((scale, metrics.step_metrics(r, P.command_deg)[0],
                     metrics.peak(np.radians(r.angle_deg[0]) - ref)))
        if scale in STIFFNESS_CURVES:
            curves[f"k, I_B × {scale:g}"] = r.angle_deg[0]
    curves["design model, Eq. (40)"] = np.degrees(ref)
    return rows, curves


def _budget(P: Params, params: BalloonParams, designs: dict) -> dict:
    return {loop: budget.overshoot_budget(loop, params, designs[loop].K_continuous, designs[loop].K_discrete_zoh,
                                          command_deg=P.command_deg, flywheel_rpm=P.loop_rpm(loop),
                                          t_final=P.run_length(loop), dt=P.dt, command_entry=P.command_entry,
                                          drive=P.drive, sampling=P.sampling) for loop in ("mimo", "siso")}


def _back_emf(P: Params, params: BalloonParams, K) -> list:
    """The MIMO P and M steps with the back-emf constants fixed, then varied with the motor constants."""
    out = []
    for label, fr, mc in (("P", P.P_friction, P.P_motor_constant), ("M", P.M_friction, P.M_motor_constant)):
        for varies in (False, True):
            p = params.varied(friction=fr, motor_constant=mc, back_emf=mc if varies else 0.0)
            out.append((label, varies, metrics.step_metrics(_steps(P, "mimo", p, K), P.command_deg)[0]))
    return out


def compute(P: Params) -> TimeResponses:
    """Run every step of the chapter (see the module docstring)."""
    params = plant_params(P, ASSUMED_FIELDS)
    designs = synthesis.design_loops(params, P.weights, P.dt)
    gain = {loop: _gain(d, P.sampling) for loop, d in designs.items()}
    cases = {loop: {"nominal": params, **{c: v.apply(params, back_emf_varies=P.back_emf_varies)
                                          for c, v in vs.items()}} for loop, vs in P.variations().items()}
    entries = (P.command_entry, *(e for e in closed_loop.COMMAND_ENTRIES if e != P.command_entry))
    runs = {e: {loop: _steps(P, loop, list(cases[loop].values()), gain[loop], command_entry=e) for loop in cases}
            for e in entries}
    mets = {e: {loop: dict(zip(cases[loop], metrics.step_metrics(r, P.command_deg))) for loop, r in rr.items()}
            for e, rr in runs.items()}
    damping = dynamics.back_emf_damping(params)
    overspeed = claims.fig7_overspeed(params, gain["mimo"], command_deg=P.command_deg, flywheel_rpm=P.flywheel_rpm,
                                      t_final=P.mimo_duration_s, dt=P.dt, sampling=P.sampling, drive=P.drive)
    other = next(s for s in discretize.SAMPLINGS if s != P.sampling)
    r_other = _steps(P, "mimo", params, _gain(designs["mimo"], other), sampling=other)
    lp_el = elevation_loop(params, gain["elevation"], command_deg=P.command_deg, command_entry=P.command_entry,
                           drive=P.drive)
    r_el = engine.simulate(lp_el, ELEVATION_T_FINAL, P.dt, sampling=P.sampling)
    return TimeResponses(
        P, params, designs, cases, runs, mets, damping, _budget(P, params, designs), overspeed,
        _sec5(P, params, gain, mets[P.command_entry], damping), _back_emf(P, params, gain["mimo"]),
        (other, r_other, metrics.step_metrics(r_other, P.command_deg)[0]),
        _stiffness(P, params, designs, runs[P.command_entry]["mimo"].t),
        (r_el, metrics.step_metrics(r_el, P.command_deg)[0]))
