"""Chapter 00, the paper against this study: every quantitative claim of Secs. III–VI judged.

The criteria and the judging computations are :mod:`balloonlqr.studies.claims`'s (its thresholds
:data:`~balloonlqr.studies.claims.MOTOR_GAIN_RATIO_MAX` and the others); here they are run on the
chapter's plant with the setup of :mod:`balloonlqr.design.study` and written out as the rows of the
table (:func:`claim_rows`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..book import plotting, report, results
from ..design import loops, robustness as rb, study, synthesis
from ..model import design_models as models, dynamics
from ..model.paper import RECONSTRUCTED_PLANT, printed_decimals
from ..model.params import BalloonParams
from ..sim.closed_loop import azimuth_loop
from ..sim.engine import SimulationError, simulate
from ..sim.metrics import step_metrics
from ..studies import pointing
from ..studies.pointing import envelope
from ..studies.claims import (FINAL_ERROR_MAX_DEG, INTEGRAL_GAIN_MAX, INTEGRAL_WEIGHT_PROBE, MOTOR_GAIN_RATIO_MAX,
                              SUMMARY_GRID, agreement, compare_eigenvalues, compare_gains, compare_margins,
                              fig7_overspeed, motor_dynamics_cost, sec5_figures, sec5_response_claims,
                              sensitivity_runs)
from .time_responses import sec5_evidence
from .base import ChapterParams, check_plant, param, plant_params
from .bounds import check_design_models

__all__ = ["Params", "Summary", "compute", "claim_rows", "counts"]


@dataclass(frozen=True)
class Params(ChapterParams):
    """The summary chapter's parameters."""

    stem: ClassVar[str] = "00_summary"
    plant: dict = param({}, "overrides of Table 1 values by field name, e.g. {g: 32.2, K_D: 0.3105}",
                        check=check_plant)

    def validate(self) -> None:
        """The plant exists, its design models have Table 2's designs, and the claims' steps do not diverge."""
        params = plant_params(self)
        check_design_models(params, self.plant, {loop: study.weights(loop) for loop in models.LOOPS})
        run, designs = study.RUN, designs_of(params)
        for loop, t_final, rpm in (("mimo", run["t_final"], run["flywheel_rpm"]), ("siso", run["siso_t_final"], 0.0)):
            d = designs[loop]
            lp = azimuth_loop(loop, list(study.cases(params, loop).values()), d.K_discrete_zoh,
                              command_deg=run["command_deg"], flywheel_rpm=rpm, command_entry=run["command_entry"],
                              drive=run["drive"])
            try:
                simulate(lp, t_final, run["dt"])
            except SimulationError as exc:
                raise ValueError(f"plant = {self.plant!r}: the {loop} steps of Sec. V's claims (nominal, P, M) "
                                 f"diverge on this plant: {exc}") from None
        try:
            _sensitivity(params, designs)
        except SimulationError as exc:
            raise ValueError(f"plant = {self.plant!r}: the steps of Sec. V's sensitivity claims (both drives, the "
                             f"friction and motor-constant changes) diverge on this plant: {exc}") from None


@dataclass
class Summary:
    """The judged claims of the summary chapter."""

    P: Params
    rows: list
    counts: dict

    @property
    def source(self) -> str:
        return plotting.provenance(self.P.stem, {"plant": self.P.plant})

    def show_table(self) -> None:
        """The claims table, with its caption, and the count line."""
        report.show(report.claims_table(self.rows), self.source)
        print(f"{len(self.rows)} claims: " + ", ".join(f"{v} {k}" for k, v in self.counts.items()))

    def record(self) -> dict:
        """The results record of ``00_summary.json``."""
        claims = [_claim_record(r) for r in self.rows]
        return {"claims": claims, "counts": self.counts,
                "parameters": {"notebook": self.P.record(), "plant": plant_params(self.P).as_dict()}}

    def save(self, directory=".") -> None:
        path = results.save(self.P.stem, self.record(), directory)
        print(f"wrote {path.name}")


def _claim_record(row: dict) -> dict:
    """A claim for the results file: a value that shows numbers holds them (:func:`balloonlqr.book.results.shown`);
    a list of them keeps its text as printed beside it (``paper_text``, ``ours_text``: the digits shown)."""
    out = results.shown(row, ("paper", "ours"))
    for k in ("paper", "ours"):
        if isinstance(out[k], list):
            out[f"{k}_text"] = row[k]
    return out


def compute(P: Params) -> Summary:
    """Judge every claim (:func:`balloonlqr.studies.claims.summary`) on the chapter's plant."""
    rows = claim_rows(plant_params(P))
    return Summary(P, rows, counts(rows))

def _verdict(ok: bool, detail: str = "") -> str:
    return ("matched" if ok else "differs") + (f" ({detail})" if detail else "")


def _table2_claims(params: BalloonParams, designs: dict) -> list[dict]:
    rows = []
    for loop, name in (("mimo", "MIMO"), ("siso", "decoupler-only")):
        d = designs[loop]
        for kind, K, label in (("continuous", d.K_continuous, f"{name} continuous gains"),
                               ("discrete", d.K_discrete_zoh, f"{name} discrete gains, Δt = 0.1 s")):
            digits = 4 if kind == "continuous" else 2
            cmp = compare_gains(loop, kind, K)
            for i, row_name in enumerate(["u̇_W", "u̇_D"] if loop == "mimo" else ["u̇_D"]):
                r = [x for x in cmp if x["row"] == i]
                rows.append(_row("Table 2", f"{label}, row {row_name}",
                                 ", ".join(report.num(x["printed"], digits) for x in r),
                                 ", ".join(report.num(x["computed"], digits) for x in r),
                                 _verdict(all(x["within"] for x in r),
                                          f"largest error {report.pct(max(x['rel_error'] for x in r), 2)}")))
        for which in ("open", "closed"):
            E = d.open_loop_eigenvalues if which == "open" else d.closed_loop_eigenvalues
            r = compare_eigenvalues(loop, which, E)
            rows.append(_row("Table 2", f"{name} {which}-loop eigenvalues",
                             ", ".join(report.cnum(x["printed"], printed_decimals(x["printed"].real)) for x in r),
                             ", ".join(report.cnum(x["computed"], max(4, printed_decimals(x["printed"].real))) for x in r),
                             _verdict(all(x["within"] for x in r),
                                      f"largest distance {report.sci(max(x['abs_error'] for x in r), 1)}")))
    recon = agreement(BalloonParams().replace(**RECONSTRUCTED_PLANT))
    worst = max(recon["mimo"]["continuous_max_rel_error"], recon["siso"]["continuous_max_rel_error"])
    rows.append(_row("Table 2", "all gains, with g = 32.2 and K_D = 0.3105", "as printed",
                     f"largest error {report.pct(worst, 3)}",
                     _verdict(recon["discrete_all_within"] and recon["eigenvalues_all_within"])))
    return rows


def _sec3_claims(params: BalloonParams, designs: dict) -> list[dict]:
    rows = []
    for loop, name in (("elevation", "elevation"), ("siso", "decoupler-only"), ("mimo", "MIMO")):
        p = models.pbh_test(models.design_model(loop, params, motor=True))
        rows.append(_row("III.A", f"{name} state space controllable", "yes", f"PBH min σ {report.sci(p.min_sigma, 2)}",
                         _verdict(p.controllable)))
    Q, R = study.weights("mimo")
    K7, _, _ = synthesis.padded_lqr(models.design_model("mimo", params, motor=True), Q, R)
    ratio = np.abs(K7[:, 5:]).max() / np.abs(K7[:, :5]).max()
    rows.append(_row("III.B", "gains on the motor-current states extremely small", "negligible",
                     f"largest {report.sci(np.abs(K7[:, 5:]).max(), 1)}, {report.sci(ratio, 1)} of the largest gain",
                     _verdict(ratio < MOTOR_GAIN_RATIO_MAX)))
    run = study.RUN
    cost = motor_dynamics_cost(params, designs["mimo"].K_continuous, command_deg=run["command_deg"],
                               flywheel_rpm=run["flywheel_rpm"], t_final=run["t_final"], dt=run["dt"])
    text = "; ".join(
        f"{e} entry: overshoot {report.num(c['omitted']['overshoot_deg'], 2)} vs "
        f"{report.num(c['kept']['overshoot_deg'], 2)} deg ({report.signed_pct(c['overshoot_change'])}), IAE "
        f"{report.signed_pct(c['iae_change'])}" for e, c in cost.items())
    rows.append(_row("III.B", "removing the motor dynamics costs little or no performance", "little or none",
                     f"{text} (gains with the motor omitted vs kept, continuous)",
                     "differs (\"little\" is not quantified; the overshoot grows by "
                     f"{report.signed_pct(cost[run['command_entry']]['overshoot_change'])})"))
    Qs, Rs = study.weights("siso")
    Ks = synthesis.lqr(models.design_model("siso", params, motor=False), [INTEGRAL_WEIGHT_PROBE, *Qs[1:]], Rs)[0]
    rows.append(_row("III.B", "integral gain → 0 as the integrator weight → 0", "→ 0",
                     f"|K₁| = {report.num(abs(Ks[0, 0]), 4)} at Q₁₁ = 1e{round(math.log10(INTEGRAL_WEIGHT_PROBE))}",
                     _verdict(abs(Ks[0, 0]) < INTEGRAL_GAIN_MAX)))
    return rows


def _robustness_claims(params: BalloonParams) -> list[dict]:
    rows = []
    w = rb.frequency_grid(*SUMMARY_GRID)
    Q, R = study.weights("mimo")
    P = study.case_params(params, "mimo", "P")
    lp = loops.build_loop("mimo", "motor", params, Q, R)
    mot = loops.analyse(lp, w, P)
    m = mot["margins"]
    # the Table 2 gains on the same voltage-input plant: a second model whose minimum rounds alike
    other = loops.analyse(loops.build_loop("mimo", "design_gains_on_motor", params, Q, R), w)
    for x in compare_margins(rb.db(mot["min_sv"]), m.gain_margin_db, m.phase_margin_deg):
        verdict = "matched" if x["matched"] else f"differs by {report.num(x['computed'] - x['printed'], 2)}"
        if x["matched"] and x["quantity"].startswith("min σ"):
            verdict += (f" by rounding; consistent with a voltage-input loop, not a unique model: the Table 2 "
                        f"gains on the 7-state plant give {report.num(rb.db(other['min_sv']), 2)} dB, which rounds alike")
        rows.append(_row("V", x["quantity"] + " (7-state loop)", report.num(x["printed"], 1), report.num(x["computed"], 2),
                         verdict))
    equal_R = [float(np.mean(R))] * len(R)
    eq = loops.analyse(loops.build_loop("mimo", "design", params, Q, equal_R), w)
    rows.append(_row("IV", "equal control weights give min σ(I+L) ≥ 0 dB, (−6, ∞) dB, ±60°", "0 dB",
                     f"{report.num(rb.db(eq['min_sv']), 2)} dB, PM {report.num(eq['margins'].phase_margin_deg, 1)}°",
                     _verdict(eq["min_sv"] >= 1 - 1e-9)))
    rows.append(_row("V", "Fig. 10: σ̄(L_p) < σ(T) for the P case", "holds",
                     f"smallest gap {report.num(mot['test'].min_gap_db, 2)} dB", _verdict(mot["test"].passed)))
    v = study.CASES["mimo"]["P"]
    g_f = loops.analyse(lp, w, params.varied(friction=v.friction))["test"].min_gap_db
    g_k = loops.analyse(lp, w, params.varied(motor_constant=v.motor_constant))["test"].min_gap_db
    rows.append(_row("V", "more sensitive to motor constants than to friction (singular values)", "yes",
                     f"gap {report.num(g_k, 2)} dB (K {report.signed_pct(v.motor_constant)}) vs {report.num(g_f, 2)} dB "
                     f"(μ {report.signed_pct(v.friction)})", _verdict(g_k < g_f)))
    return rows


def _response_claims(params: BalloonParams, designs: dict) -> list[dict]:
    run = study.RUN
    gm, gs = designs["mimo"].K_discrete_zoh, designs["siso"].K_discrete_zoh
    entry, drive = run["command_entry"], run["drive"]

    def steps(loop, plants):
        K, t_final = (gm, run["t_final"]) if loop == "mimo" else (gs, run["siso_t_final"])
        rpm = run["flywheel_rpm"] if loop == "mimo" else 0.0
        lp = azimuth_loop(loop, plants, K, command_deg=run["command_deg"], flywheel_rpm=rpm,
                          command_entry=entry, drive=drive)
        return step_metrics(simulate(lp, t_final, run["dt"]), run["command_deg"])

    cm, cs = study.cases(params, "mimo"), study.cases(params, "siso")
    rm, rs = dict(zip(cm, steps("mimo", list(cm.values())))), dict(zip(cs, steps("siso", list(cs.values()))))
    changes, sens = _sensitivity(params, designs)
    damp = dynamics.back_emf_damping(params)
    figures = sec5_figures(rm, rs, sens, drive)
    evidence = sec5_evidence(figures, changes, {"W": damp["W"] / params.mu_W, "D": damp["D"] / params.mu_D})
    rows = [_row("V", c["claim"], "yes", evidence[c["claim"]], _verdict(c["holds"]))
            for c in sec5_response_claims(figures, flywheel_rpm=run["flywheel_rpm"])]
    final = max(abs(x["final_error_deg"]) for x in (*rm.values(), *rs.values()))
    rows.append(_row("V", "zero steady-state error under parameter changes (integral action)", "yes",
                     f"largest final error {report.num(final, 4)} deg", _verdict(final < FINAL_ERROR_MAX_DEG)))
    over = fig7_overspeed(params, gm, command_deg=run["command_deg"], flywheel_rpm=run["flywheel_rpm"],
                          t_final=run["t_final"], dt=run["dt"], drive=drive)
    rows.append(_row("V", "Fig. 7 speed axis labels 65.0 and 70.1 rpm", "65.0, 70.1 (axis ticks)",
                     "; ".join(f"{e} entry: {report.num(r['nominal'][0], 1)} to {report.num(r['nominal'][1], 1)} rpm "
                               f"(P to {report.num(r['P'][1], 1)})" for e, r in over.items()),
                     "not checkable (figure lost); not diagnostic: axis ticks bound the plot, not the "
                     "curve, and both command-entry structures fit under them"))
    cfg = pointing.PointingConfig()
    rows.append(_row("VI", "pointing accuracy of 0.1 deg or better", "potential",
                     "the pointing chapter, with every nonlinearity: the azimuth loops meet it while the flight "
                     "train's twist stays below Ω_B P/(2π) = "
                     f"{report.sig(envelope.boundary_amplitude_deg(cfg.balloon_rate_deg_s, cfg.torsion_period_s), 3)}° "
                     f"(Ω_B = {cfg.balloon_rate_deg_s:g}°/s, P = {cfg.torsion_period_s:g} s, both assumed), and miss "
                     "above it; its envelope maps where", "conditional (beyond the paper)"))
    return rows


def _sensitivity(params: BalloonParams, designs: dict) -> tuple[dict, dict]:
    """The relative changes of the P cases and the Sec. V sensitivity runs on them (both drives)."""
    run = study.RUN
    v = study.CASES["mimo"]["P"]
    changes = {"friction": v.friction, "motor_constant": v.motor_constant,
               "decoupler_constant": study.CASES["siso"]["P"].motor_constant}
    gains = {loop: designs[loop].K_discrete_zoh for loop in ("mimo", "siso")}
    return changes, sensitivity_runs(params, gains, **changes, command_deg=run["command_deg"],
                                     flywheel_rpm=run["flywheel_rpm"], t_final=run["t_final"],
                                     siso_t_final=run["siso_t_final"], dt=run["dt"],
                                     command_entry=run["command_entry"])


def designs_of(params: BalloonParams) -> dict:
    """The Table 2 designs of the two azimuth loops on ``params`` (motor dynamics omitted, ZOH gains)."""
    return {loop: synthesis.design(models.design_model(loop, params, motor=False), *study.weights(loop),
                                   study.RUN["dt"]) for loop in ("mimo", "siso")}


def _row(section, claim, printed, ours, verdict) -> dict:
    return {"section": section, "claim": claim, "paper": printed, "ours": ours, "verdict": verdict}


def claim_rows(params: BalloonParams) -> list[dict]:
    """Every quantitative claim of Secs. III-VI with the paper's value, this study's and a verdict.

    Designs, simulations and singular values are computed on ``params`` with the setup of
    :mod:`balloonlqr.design.study`.  A verdict is ``"matched"`` (within the stated tolerance or the
    paper's rounding), ``"differs"`` (with by how much) or ``"not checkable"``.

    Returns
    -------
    list of dict
        ``section``, ``claim``, ``paper``, ``ours`` (formatted text), ``verdict``.
    """
    designs = designs_of(params)
    return [*_table2_claims(params, designs), *_sec3_claims(params, designs), *_robustness_claims(params),
            *_response_claims(params, designs)]


def counts(rows: list[dict]) -> dict[str, int]:
    """How many verdicts are matched, differ, and not checkable."""
    return {k: sum(r["verdict"].startswith(k) for r in rows) for k in ("matched", "differs", "not checkable")}
