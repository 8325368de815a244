"""The paper's quantitative claims judged against this study: tolerances, comparisons, verdicts.

:mod:`balloonlqr.paper` holds what the paper prints; this module decides whether the
computation matches it, by criteria stated here in advance:

* continuous Table 2 gains within :data:`CONTINUOUS_GAIN_RTOL` (0.5 %) of the printed value;
  two-decimal discrete gains within half a unit of the last digit plus 0.2 %
  (:func:`rounding_tolerance`);
* closed-loop eigenvalues within :data:`EIGENVALUE_ATOL`, open-loop ones within half a unit of
  the last printed digit;
* Sec. V margins matched when they round to the quoted digits (:func:`compare_margins`);
* the Sec. V claims about Figs. 6-8 by :func:`sec5_response_claims`;
* every claim of the summary chapter by :func:`summary`, with the thresholds named below.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linear_sum_assignment

from . import loops, models, report, robustness as rb, simulate as sm, study, synthesis
from .paper import RECONSTRUCTED_PLANT, SEC5, TABLE2, PRINTED_SIGN, printed_decimals, table2_eigenvalues, table2_gain
from .params import BalloonParams

__all__ = [
    "CONTINUOUS_GAIN_RTOL", "EIGENVALUE_ATOL", "MOTOR_GAIN_RATIO_MAX", "MOTOR_DYNAMICS_COST_FACTOR",
    "INTEGRAL_WEIGHT_PROBE", "INTEGRAL_GAIN_MAX", "FINAL_ERROR_MAX_DEG", "SUMMARY_GRID",
    "rounding_tolerance", "compare_gains", "compare_eigenvalues", "agreement", "compare_margins",
    "sec5_response_claims", "summary", "counts",
]

def rounding_tolerance(printed, decimals: int = 2, rel: float = 0.002) -> np.ndarray:
    """Tolerance for comparing with a rounded printed value: ``half a unit in the
    last printed place + rel·|value|``.

    For Table 2's two-decimal discrete gains this is ``0.005 + 0.2 %·|value|``.
    """
    printed = np.asarray(printed, dtype=float)
    return 0.5 * 10.0 ** (-decimals) + rel * np.abs(printed)


#: Relative tolerance for the four-decimal continuous gains: 0.5 %.
CONTINUOUS_GAIN_RTOL = 0.005

#: Absolute tolerance for the closed-loop eigenvalues.
EIGENVALUE_ATOL = 2e-4


def compare_gains(loop: str, kind: str, K) -> list[dict]:
    """Entry-by-entry comparison of computed gains with Table 2.

    Parameters
    ----------
    loop : {"mimo", "siso"}
    kind : {"continuous", "discrete"}
    K : array_like
        Computed gains in this package's convention ``v = -K x``, on the
        motor-free states (2×5 or 1×3).

    Returns
    -------
    list of dict
        One row per entry: ``row``, ``col`` (indices), ``printed`` (the
        paper's G), ``computed`` (``-K``, in the paper's sign), ``abs_error``,
        ``rel_error``, ``tolerance`` and ``within``.  Continuous gains are
        judged against 0.5 % of the value; discrete gains, printed to two
        decimals, against ``0.005 + 0.2 %·|value|``.
    """
    G = table2_gain(loop, kind)
    K = np.asarray(K, dtype=float)
    if K.shape != G.shape:
        raise ValueError(f"K must have shape {G.shape} for the {loop} loop, got {K.shape}")
    ours = PRINTED_SIGN * K
    if kind == "continuous":
        tol = CONTINUOUS_GAIN_RTOL * np.abs(G)
    else:
        tol = rounding_tolerance(G, decimals=2)
    rows = []
    for (i, j), printed in np.ndenumerate(G):
        err = abs(ours[i, j] - printed)
        rows.append(
            {
                "row": i,
                "col": j,
                "printed": float(printed),
                "computed": float(ours[i, j]),
                "abs_error": float(err),
                "rel_error": float(err / abs(printed)) if printed else float("nan"),
                "tolerance": float(tol[i, j]),
                "within": bool(err <= tol[i, j]),
            }
        )
    return rows


def compare_eigenvalues(loop: str, which: str, E, atol: float | None = None) -> list[dict]:
    """Pair computed eigenvalues with the printed ones and give the distances.

    Pairs are chosen to minimise the total distance (an assignment problem).
    The default tolerance is :data:`EIGENVALUE_ATOL` for closed-loop
    eigenvalues and half a unit in the last printed place for open-loop ones.
    """
    P = table2_eigenvalues(loop, which)
    E = np.asarray(E, dtype=complex)
    if E.shape != P.shape:
        raise ValueError(f"expected {P.size} eigenvalues for the {loop} loop, got {E.size}")
    cost = np.abs(P[:, None] - E[None, :])
    rows_i, cols_j = linear_sum_assignment(cost)
    out = []
    for i, j in zip(rows_i, cols_j):
        if atol is not None:
            tol = atol
        elif which == "closed":
            tol = EIGENVALUE_ATOL
        else:
            tol = 0.5 * 10.0 ** -printed_decimals(P[i].real)
        out.append(
            {
                "printed": complex(P[i]),
                "computed": complex(E[j]),
                "abs_error": float(cost[i, j]),
                "tolerance": float(tol),
                "within": bool(cost[i, j] <= tol),
            }
        )
    return out


def agreement(params) -> dict:
    """How closely the Table 2 designs on ``params`` match the printed Table 2.

    Designs both loops with the paper's weights and sample interval on the
    motor-free models, and summarises :func:`compare_gains` and
    :func:`compare_eigenvalues`.

    Parameters
    ----------
    params : BalloonParams

    Returns
    -------
    dict
        Per loop: the largest relative error of the continuous gains, the
        largest absolute error of the discrete (ZOH) gains, the largest
        closed-loop eigenvalue distance, and whether each set is within its
        tolerance; overall: ``discrete_all_within``, ``max_eigenvalue_distance``
        and ``eigenvalues_all_within``.
    """
    out: dict = {}
    for loop, t in TABLE2.items():
        d = synthesis.design(models.design_model(loop, params, motor=False), t["Q_diag"], t["R_diag"], t["dt"])
        cont = compare_gains(loop, "continuous", d.K_continuous)
        disc = compare_gains(loop, "discrete", d.K_discrete_zoh)
        eo = compare_eigenvalues(loop, "open", d.open_loop_eigenvalues)
        ec = compare_eigenvalues(loop, "closed", d.closed_loop_eigenvalues)
        out[loop] = {
            "continuous_max_rel_error": max(r["rel_error"] for r in cont),
            "continuous_all_within": all(r["within"] for r in cont),
            "discrete_max_abs_error": max(r["abs_error"] for r in disc),
            "discrete_all_within": all(r["within"] for r in disc),
            "closed_loop_max_distance": max(r["abs_error"] for r in ec),
            "closed_loop_all_within": all(r["within"] for r in ec),
            "open_loop_all_within": all(r["within"] for r in eo),
        }
    loops = [out[k] for k in TABLE2]
    out["discrete_all_within"] = all(x["discrete_all_within"] for x in loops)
    out["max_eigenvalue_distance"] = max(x["closed_loop_max_distance"] for x in loops)
    out["eigenvalues_all_within"] = all(
        x["closed_loop_all_within"] and x["open_loop_all_within"] for x in loops
    )
    return out


def compare_margins(min_sv_db: float, gain_margin_db, phase_margin_deg: float) -> list[dict]:
    """Compare computed Sec. V margins with the quoted ones, at the paper's rounding.

    The paper quotes the minimum of σ(I + L) to 0.1 dB and the margins to
    whole dB and degrees; a computed value matches when it rounds to the
    quoted one.

    Returns
    -------
    list of dict
        ``quantity``, ``printed``, ``computed``, ``rounded``, ``matched``.
    """
    rows = []
    for quantity, printed, computed, decimals in (
        ("min σ(I + L), dB", SEC5["min_sv_return_difference_db"], min_sv_db, 1),
        ("lower gain margin, dB", SEC5["gain_margin_db"][0], gain_margin_db[0], 0),
        ("upper gain margin, dB", SEC5["gain_margin_db"][1], gain_margin_db[1], 0),
        ("phase margin, deg", SEC5["phase_margin_deg"], phase_margin_deg, 0),
    ):
        rounded = round(float(computed), decimals)
        rows.append({"quantity": quantity, "printed": float(printed), "computed": float(computed),
                     "rounded": rounded, "matched": bool(rounded == printed)})
    return rows


def sec5_response_claims(mimo: dict, siso: dict, sensitivity: dict, *, flywheel_rpm: float,
                         siso_decoupler_change: float, mimo_motor_change: float) -> list[dict]:
    """Check the Sec. V claims about Figs. 6-8 against computed step metrics.

    Parameters
    ----------
    mimo, siso : dict
        ``{"nominal": m, "P": m, "M": m}`` of :func:`balloonlqr.simulate.step_metrics` dicts.
    sensitivity : dict
        ``{"friction": (mimo_m, siso_m), "motor_constant": (mimo_m, siso_m)}`` for
        one-at-a-time changes of equal size.
    flywheel_rpm : float
        Commanded wheel speed.
    siso_decoupler_change, mimo_motor_change : float
        The relative motor-constant changes of the two loops' P cases.

    Returns
    -------
    list of dict
        ``claim``, ``evidence`` (the numbers, as text) and ``holds``.

    Notes
    -----
    "Not seriously degraded" is read as neither overshoot nor settling time
    doubling; "more sensitive" is judged per unit of parameter change.
    """
    n, s = mimo["nominal"], siso["nominal"]

    def r(case, key, base=n):
        """Ratio of a metric to its nominal value; a run that did not settle counts as infinitely slow."""
        a, b = case[key], base[key]
        a = math.inf if a is None else a
        b = math.inf if b is None else b
        if math.isinf(b):
            return math.nan if math.isinf(a) else 0.0
        if b == 0:
            return math.nan if a == 0 else math.inf
        return a / b

    def later(a, b):
        """Whether settling time a is longer than b (None: did not settle)."""
        return (math.inf if a is None else a) > (math.inf if b is None else b)

    per_unit_siso = (r(siso["P"], "settling_time_s", s) - 1) / abs(siso_decoupler_change)
    per_unit_mimo = (r(mimo["P"], "settling_time_s") - 1) / abs(mimo_motor_change)
    fr, mc = sensitivity["friction"], sensitivity["motor_constant"]
    less_friction = all(
        abs(fr[i]["overshoot_deg"] - base["overshoot_deg"]) < abs(mc[i]["overshoot_deg"] - base["overshoot_deg"])
        for i, base in enumerate((n, s)))
    return [
        {"claim": "the flywheel returns to its commanded speed",
         "evidence": f"final {n['final_flywheel_rpm']:.3f} rpm (P {mimo['P']['final_flywheel_rpm']:.3f}, "
                     f"M {mimo['M']['final_flywheel_rpm']:.3f})",
         "holds": all(abs(v["final_flywheel_rpm"] - flywheel_rpm) < 0.01 for v in mimo.values())},
        {"claim": "MIMO not seriously degraded by P or M",
         "evidence": f"overshoot ×{r(mimo['P'], 'overshoot_deg'):.2f} (P), ×{r(mimo['M'], 'overshoot_deg'):.2f} (M); "
                     f"settling ×{r(mimo['P'], 'settling_time_s'):.2f} (P), ×{r(mimo['M'], 'settling_time_s'):.2f} (M)",
         "holds": all(r(mimo[c], k) < 2 for c in ("P", "M") for k in ("overshoot_deg", "settling_time_s"))},
        {"claim": "decoupler-only is poorer than MIMO",
         "evidence": f"overshoot {s['overshoot_deg']:.2f} vs {n['overshoot_deg']:.2f} deg; "
                     f"settling {report.settling(s['settling_time_s'])} vs {report.settling(n['settling_time_s'], unit=' s')}",
         "holds": s["overshoot_deg"] > n["overshoot_deg"] and later(s["settling_time_s"], n["settling_time_s"])},
        {"claim": "decoupler-only is more sensitive, above all to a lower K_D",
         "evidence": f"settling ×{r(siso['P'], 'settling_time_s', s):.2f} for K_D {siso_decoupler_change:+.0%} vs MIMO "
                     f"×{r(mimo['P'], 'settling_time_s'):.2f} for all K {mimo_motor_change:+.0%} "
                     f"(per unit of change: {per_unit_siso:.2f} vs {per_unit_mimo:.2f})",
         "holds": per_unit_siso > per_unit_mimo},
        {"claim": "both loops less sensitive to friction than to motor constants",
         "evidence": f"friction change: overshoot MIMO {fr[0]['overshoot_deg']:.2f}, decoupler-only "
                     f"{fr[1]['overshoot_deg']:.2f} deg; motor-constant change: MIMO {mc[0]['overshoot_deg']:.2f}, "
                     f"decoupler-only {mc[1]['overshoot_deg']:.2f} deg (nominal {n['overshoot_deg']:.2f}, "
                     f"{s['overshoot_deg']:.2f})",
         "holds": less_friction},
    ]


# ---------------------------------------------------------------------------
# The summary chapter: every quantitative claim of Secs. III-VI

#: "Extremely small" gains on the motor-current states (Sec. III.B): below this fraction of the largest gain.
MOTOR_GAIN_RATIO_MAX = 1e-3
#: "Little or no performance degradation" from dropping the motor dynamics (Sec. III.B): neither
#: overshoot nor settling time grows by this factor.  An ad hoc reading of the paper's words.
MOTOR_DYNAMICS_COST_FACTOR = 1.5
#: The integrator weight Q₁₁ at which the integral gain is probed (Sec. III.B: "→ 0 as Q₁₁ → 0").
INTEGRAL_WEIGHT_PROBE = 1e-6
#: Integral gain that counts as "→ 0" at :data:`INTEGRAL_WEIGHT_PROBE`: twice √(Q₁₁/R) = 1e-3.
INTEGRAL_GAIN_MAX = 2e-3
#: Final error that counts as zero steady-state error (integral action, Sec. V), deg.
FINAL_ERROR_MAX_DEG = 0.01
#: Frequency grid of the summary's singular-value claims: ω_min, ω_max (rad/s), points.
SUMMARY_GRID = (1e-4, 1e3, 4000)


def _change(x: float) -> str:
    """A relative change as a signed percentage: ``+100 %``, ``−50 %``."""
    return f"{'+' if x > 0 else '−'}{abs(x) * 100:.0f} %"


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
    a, b = (sm.step_metrics(sm.simulate(sm.azimuth_loop("mimo", params, K), run["t_final"], run["dt"],
                                        mode="continuous"), run["command_deg"])[0]
            for K in (designs["mimo"].K_continuous, K7[:, :5]))
    f = MOTOR_DYNAMICS_COST_FACTOR
    rows.append(_row("III.B", "removing the motor dynamics costs little or no performance", "little or none",
                     f"overshoot {report.num(a['overshoot_deg'], 2)} vs {report.num(b['overshoot_deg'], 2)} deg, "
                     f"settling {report.settling(a['settling_time_s'])} vs {report.settling(b['settling_time_s'], unit=' s')} "
                     "(motor omitted vs kept, continuous gains)",
                     _verdict(a["overshoot_deg"] < f * b["overshoot_deg"]
                              and (a["settling_time_s"] or math.inf) < f * (b["settling_time_s"] or math.inf))))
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
    for x in compare_margins(rb.db(mot["min_sv"]), m.gain_margin_db, m.phase_margin_deg):
        rows.append(_row("V", x["quantity"] + " (7-state loop)", report.num(x["printed"], 1), report.num(x["computed"], 2),
                         "matched" if x["matched"] else f"differs by {report.num(x['computed'] - x['printed'], 2)}"))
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
                     f"gap {report.num(g_k, 2)} dB (K {_change(v.motor_constant)}) vs {report.num(g_f, 2)} dB "
                     f"(μ {_change(v.friction)})", _verdict(g_k < g_f)))
    return rows


def _response_claims(params: BalloonParams, designs: dict) -> list[dict]:
    run = study.RUN
    gm, gs = designs["mimo"].K_discrete_zoh, designs["siso"].K_discrete_zoh

    def steps(loop, plants):
        K, t_final = (gm, run["t_final"]) if loop == "mimo" else (gs, run["siso_t_final"])
        rpm = run["flywheel_rpm"] if loop == "mimo" else 0.0
        lp = sm.azimuth_loop(loop, plants, K, command_deg=run["command_deg"], flywheel_rpm=rpm)
        return sm.step_metrics(sm.simulate(lp, t_final, run["dt"]), run["command_deg"])

    cm, cs = study.cases(params, "mimo"), study.cases(params, "siso")
    rm, rs = dict(zip(cm, steps("mimo", list(cm.values())))), dict(zip(cs, steps("siso", list(cs.values()))))
    v = study.CASES["mimo"]["P"]
    sens = {key: (steps("mimo", [p])[0], steps("siso", [p])[0])
            for key, p in (("friction", params.varied(friction=v.friction)),
                           ("motor_constant", params.varied(motor_constant=v.motor_constant)))}
    rows = [_row("V", c["claim"], "yes", c["evidence"], _verdict(c["holds"]))
            for c in sec5_response_claims(rm, rs, sens, flywheel_rpm=run["flywheel_rpm"],
                                          siso_decoupler_change=study.CASES["siso"]["P"].motor_constant,
                                          mimo_motor_change=v.motor_constant)]
    final = max(abs(x["final_error_deg"]) for x in (*rm.values(), *rs.values()))
    rows.append(_row("V", "zero steady-state error under parameter changes (integral action)", "yes",
                     f"largest final error {report.num(final, 4)} deg", _verdict(final < FINAL_ERROR_MAX_DEG)))
    rows.append(_row("V", "Fig. 7 speed axis labels 65.0 and 70.1 rpm", "65.0, 70.1 (axis ticks)",
                     f"over-speed to {report.num(rm['nominal']['max_flywheel_rpm'], 1)} (nominal), "
                     f"{report.num(rm['P']['max_flywheel_rpm'], 1)} rpm (P)", "not checkable (figure lost); consistent"))
    rows.append(_row("VI", "pointing accuracy of 0.1 deg or better", "potential",
                     "needs all the nonlinearities (friction stiction, pendulum modes)", "not checkable yet"))
    return rows


def _row(section, claim, printed, ours, verdict) -> dict:
    return {"section": section, "claim": claim, "paper": printed, "ours": ours, "verdict": verdict}


def summary(params: BalloonParams) -> list[dict]:
    """Every quantitative claim of Secs. III-VI with the paper's value, this study's and a verdict.

    Designs, simulations and singular values are computed on ``params`` with the setup of
    :mod:`balloonlqr.study`.  A verdict is ``"matched"`` (within the stated tolerance or the
    paper's rounding), ``"differs"`` (with by how much) or ``"not checkable"``.

    Returns
    -------
    list of dict
        ``section``, ``claim``, ``paper``, ``ours`` (formatted text), ``verdict``.
    """
    designs = {loop: synthesis.design(models.design_model(loop, params, motor=False), *study.weights(loop),
                                      study.RUN["dt"]) for loop in ("mimo", "siso")}
    return [*_table2_claims(params, designs), *_sec3_claims(params, designs), *_robustness_claims(params),
            *_response_claims(params, designs)]


def counts(rows: list[dict]) -> dict[str, int]:
    """How many verdicts are matched, differ, and not checkable."""
    return {k: sum(r["verdict"].startswith(k) for r in rows) for k in ("matched", "differs", "not checkable")}
