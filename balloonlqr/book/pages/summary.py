"""The summary chapter's page: the rows of the claims table, written from the notebook's named results.

Each function takes what the notebook computed (comparisons of :mod:`balloonlqr.studies.claims`,
loop analyses, step metrics) and returns rows ``{section, claim, paper, ours, verdict}``; only the
clauses that depend on the results are written here.  :func:`tally` counts the verdicts once, for
the chapter's prose and its results record alike.
"""

from __future__ import annotations

import math

import numpy as np

from .. import report
from ...design.robustness import db
from ...model.paper import printed_decimals
from ...studies.claims import FINAL_ERROR_MAX_DEG, INTEGRAL_GAIN_MAX, INTEGRAL_WEIGHT_PROBE, MOTOR_GAIN_RATIO_MAX

__all__ = ["VERDICTS", "table2_rows", "sec3_rows", "motor_cost_row", "robustness_rows", "response_rows",
           "overspeed_row", "pointing_row", "tally", "glue_tally", "show_table"]

#: The verdicts that :func:`tally` counts; a row judged otherwise (Sec. VI's goal, beyond the paper) is not counted.
VERDICTS = ("matched", "differs", "not checkable")
_NAMES = {"mimo": "MIMO", "siso": "decoupler-only", "elevation": "elevation"}


def _row(section, claim, printed, ours, verdict) -> dict:
    return {"section": section, "claim": claim, "paper": printed, "ours": ours, "verdict": verdict}


def _verdict(ok: bool, detail: str = "") -> str:
    return ("matched" if ok else "differs") + (f" ({detail})" if detail else "")


def table2_rows(gains: dict, eigenvalues: dict, reconstructed: dict) -> list[dict]:
    """Table 2's rows: per loop, each gain row (continuous to 4 decimals, discrete to 2), the open- and
    closed-loop eigenvalues, then every gain on the reconstructed plant.

    ``gains[(loop, kind)]``, ``eigenvalues[(loop, which)]``: the lists of
    :func:`~balloonlqr.studies.claims.compare_gains` and :func:`~balloonlqr.studies.claims.compare_eigenvalues`;
    ``reconstructed``: :func:`~balloonlqr.studies.claims.agreement` on it.
    """
    rows = []
    for loop in ("mimo", "siso"):
        for kind, digits, label in (("continuous", 4, "continuous gains"), ("discrete", 2, "discrete gains, Δt = 0.1 s")):
            for i, row_name in enumerate(["u̇_W", "u̇_D"] if loop == "mimo" else ["u̇_D"]):
                r = [x for x in gains[loop, kind] if x["row"] == i]
                rows.append(_row("Table 2", f"{_NAMES[loop]} {label}, row {row_name}",
                                 ", ".join(report.num(x["printed"], digits) for x in r),
                                 ", ".join(report.num(x["computed"], digits) for x in r),
                                 _verdict(all(x["within"] for x in r),
                                          f"largest error {report.pct(max(x['rel_error'] for x in r), 2)}")))
        for which in ("open", "closed"):
            r = eigenvalues[loop, which]
            rows.append(_row("Table 2", f"{_NAMES[loop]} {which}-loop eigenvalues",
                             ", ".join(report.cnum(x["printed"], printed_decimals(x["printed"].real)) for x in r),
                             ", ".join(report.cnum(x["computed"], max(4, printed_decimals(x["printed"].real)))
                                       for x in r),
                             _verdict(all(x["within"] for x in r),
                                      f"largest distance {report.sci(max(x['abs_error'] for x in r), 1)}")))
    worst = max(reconstructed["mimo"]["continuous_max_rel_error"], reconstructed["siso"]["continuous_max_rel_error"])
    rows.append(_row("Table 2", "all gains, with g = 32.2 and K_D = 0.3105", "as printed",
                     f"largest error {report.pct(worst, 3)}",
                     _verdict(reconstructed["discrete_all_within"] and reconstructed["eigenvalues_all_within"])))
    return rows


def sec3_rows(pbh: dict, K_motor, cost: dict, K_probe, command_entry: str) -> list[dict]:
    """Sec. III's rows: PBH controllability per loop, the motor-current gains of ``K_motor`` (the 7-state
    MIMO design), the cost of omitting the motor (:func:`~balloonlqr.studies.claims.motor_dynamics_cost`),
    and the integral gain ``K_probe`` at ``Q₁₁ =`` :data:`~balloonlqr.studies.claims.INTEGRAL_WEIGHT_PROBE`."""
    rows = [_row("III.A", f"{_NAMES[loop]} state space controllable", "yes", f"PBH min σ {report.sci(p.min_sigma, 2)}",
                 _verdict(p.controllable)) for loop, p in pbh.items()]
    largest = np.abs(K_motor[:, 5:]).max()
    ratio = largest / np.abs(K_motor[:, :5]).max()
    rows.append(_row("III.B", "gains on the motor-current states extremely small", "negligible",
                     f"largest {report.sci(largest, 1)}, {report.sci(ratio, 1)} of the largest gain",
                     _verdict(ratio < MOTOR_GAIN_RATIO_MAX)))
    rows.append(motor_cost_row(cost, command_entry))
    rows.append(_row("III.B", "integral gain → 0 as the integrator weight → 0", "→ 0",
                     f"|K₁| = {report.num(abs(K_probe[0, 0]), 4)} at Q₁₁ = "
                     f"1e{round(math.log10(INTEGRAL_WEIGHT_PROBE))}", _verdict(abs(K_probe[0, 0]) < INTEGRAL_GAIN_MAX)))
    return rows


def motor_cost_row(cost: dict, command_entry: str) -> dict:
    """Sec. III.B's "removing the motor dynamics costs little": the step's overshoot and IAE with the gains
    designed with the motor omitted and kept, per command entry (``cost``:
    :func:`~balloonlqr.studies.claims.motor_dynamics_cost`); the verdict quotes ``command_entry``'s."""
    text = "; ".join(
        f"{e} entry: overshoot {report.num(c['omitted']['overshoot_deg'], 2)} vs "
        f"{report.num(c['kept']['overshoot_deg'], 2)} deg ({report.signed_pct(c['overshoot_change'])}), IAE "
        f"{report.signed_pct(c['iae_change'])}" for e, c in cost.items())
    return _row("III.B", "removing the motor dynamics costs little or no performance", "little or none",
                f"{text} (gains with the motor omitted vs kept, continuous)",
                "differs (\"little\" is not quantified; the overshoot grows by "
                f"{report.signed_pct(cost[command_entry]['overshoot_change'])})")


def robustness_rows(margins: list, other_min_sv_db: float, equal: dict, test, gaps: dict, case) -> list[dict]:
    """Secs. IV-V's singular-value rows: the margins of :func:`~balloonlqr.studies.claims.compare_margins`
    (with the minimum ``other_min_sv_db`` of the Table 2 gains on the 7-state plant), the equal-weight
    loop ``equal`` (a :func:`balloonlqr.design.loops.analyse` result), Eq. (46)'s ``test`` for the P case,
    and its smallest gaps with the friction or the motor constants of ``case`` changed alone."""
    rows = []
    for x in margins:
        verdict = "matched" if x["matched"] else f"differs by {report.num(x['computed'] - x['printed'], 2)}"
        if x["matched"] and x["quantity"].startswith("min σ"):
            verdict += (f" by rounding; consistent with a voltage-input loop, not a unique model: the Table 2 "
                        f"gains on the 7-state plant give {report.num(other_min_sv_db, 2)} dB, which rounds alike")
        rows.append(_row("V", x["quantity"] + " (7-state loop)", report.num(x["printed"], 1),
                         report.num(x["computed"], 2), verdict))
    rows.append(_row("IV", "equal control weights give min σ(I+L) ≥ 0 dB, (−6, ∞) dB, ±60°", "0 dB",
                     f"{report.num(db(equal['min_sv']), 2)} dB, "
                     f"PM {report.num(equal['margins'].phase_margin_deg, 1)}°", _verdict(equal["min_sv"] >= 1 - 1e-9)))
    rows.append(_row("V", "Fig. 10: σ̄(L_p) < σ(T) for the P case", "holds",
                     f"smallest gap {report.num(test.min_gap_db, 2)} dB", _verdict(test.passed)))
    rows.append(_row("V", "more sensitive to motor constants than to friction (singular values)", "yes",
                     f"gap {report.num(gaps['motor_constant'], 2)} dB (K {report.signed_pct(case.motor_constant)}) vs "
                     f"{report.num(gaps['friction'], 2)} dB (μ {report.signed_pct(case.friction)})",
                     _verdict(gaps["motor_constant"] < gaps["friction"])))
    return rows


def response_rows(judged: list, evidence: dict, steps: dict) -> list[dict]:
    """Sec. V's rows on the time responses: the claims ``judged`` by
    :func:`~balloonlqr.studies.claims.sec5_response_claims` with their ``evidence`` texts, then the largest
    final error of ``steps`` (:func:`balloonlqr.studies.claim_runs.case_steps`)."""
    rows = [_row("V", c["claim"], "yes", evidence[c["claim"]], _verdict(c["holds"])) for c in judged]
    final = max(abs(x["final_error_deg"]) for cases in steps.values() for x in cases.values())
    rows.append(_row("V", "zero steady-state error under parameter changes (integral action)", "yes",
                     f"largest final error {report.num(final, 4)} deg", _verdict(final < FINAL_ERROR_MAX_DEG)))
    return rows


def overspeed_row(overspeed: dict) -> dict:
    """Fig. 7's speed axis labels against the wheel's speeds per command entry
    (:func:`~balloonlqr.studies.claims.fig7_overspeed`): not checkable, the figure being lost."""
    return _row("V", "Fig. 7 speed axis labels 65.0 and 70.1 rpm", "65.0, 70.1 (axis ticks)",
                "; ".join(f"{e} entry: {report.num(r['nominal'][0], 1)} to {report.num(r['nominal'][1], 1)} rpm "
                          f"(P to {report.num(r['P'][1], 1)})" for e, r in overspeed.items()),
                "not checkable (figure lost); not diagnostic: axis ticks bound the plot, not the "
                "curve, and both command-entry structures fit under them")


def pointing_row(boundary_deg: float, cfg) -> dict:
    """Sec. VI's goal of 0.1°, judged beyond the paper: met below the twist amplitude ``boundary_deg``
    (:func:`balloonlqr.studies.pointing.envelope.boundary_amplitude_deg`) of the pointing configuration ``cfg``."""
    return _row("VI", "pointing accuracy of 0.1 deg or better", "potential",
                "the pointing chapter, with every nonlinearity: the azimuth loops meet it while the flight "
                f"train's twist stays below Ω_B P/(2π) = {report.sig(boundary_deg, 3)}° "
                f"(Ω_B = {cfg.balloon_rate_deg_s:g}°/s, P = {cfg.torsion_period_s:g} s, both assumed), and miss "
                "above it; its envelope maps show where the verdict flips", "conditional (beyond the paper)")


def tally(rows: list[dict]) -> dict[str, int]:
    """How many rows each of :data:`VERDICTS` judges: the one count of the chapter, its record and its prose."""
    return {k: sum(r["verdict"].startswith(k) for r in rows) for k in VERDICTS}


def glue_tally(counts: dict[str, int]) -> None:
    """Glue the counts for the prose: ``n_judged`` (their sum) and ``n_matched``, ``n_differs``, ``n_not_checkable``."""
    report.glue("n_judged", sum(counts.values()))
    for k, v in counts.items():
        report.glue("n_" + k.replace(" ", "_"), v)


def show_table(rows: list[dict], source: str) -> None:
    """The claims table (:func:`balloonlqr.book.report.claims_table`), stamped with ``source``."""
    report.show(report.claims_table(rows), source)
