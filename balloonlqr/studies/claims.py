"""The paper's quantitative claims judged against this study: tolerances, comparisons, verdicts.

:mod:`balloonlqr.model.paper` holds what the paper prints; this module decides whether the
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

from ..model import dynamics, design_models as models
from ..design import loops, robustness as rb, study, synthesis
from ..book import report
from ..sim import simulate as sm
from ..model.paper import RECONSTRUCTED_PLANT, SEC5, TABLE2, PRINTED_SIGN, printed_decimals, table2_eigenvalues, table2_gain
from ..model.params import BalloonParams

__all__ = [
    "CONTINUOUS_GAIN_RTOL", "EIGENVALUE_ATOL", "MOTOR_GAIN_RATIO_MAX",
    "INTEGRAL_WEIGHT_PROBE", "INTEGRAL_GAIN_MAX", "FINAL_ERROR_MAX_DEG", "SUMMARY_GRID", "SHARED_PERTURBATIONS",
    "rounding_tolerance", "compare_gains", "compare_eigenvalues", "agreement", "compare_margins",
    "sensitivity_runs", "sec5_response_claims", "motor_dynamics_cost", "fig7_overspeed", "summary", "counts",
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


#: The one-at-a-time perturbations that :func:`sensitivity_runs` applies to both loops alike.
SHARED_PERTURBATIONS = ("friction", "motor_constant", "decoupler_constant", "mimo_P")


def sensitivity_runs(params: BalloonParams, gains: dict, *, friction: float, motor_constant: float,
                     decoupler_constant: float, command_deg: float, flywheel_rpm: float, t_final: float,
                     siso_t_final: float, dt: float, mode: str = "sampled", command_entry: str = "error") -> dict:
    """The same perturbations on both azimuth loops, with both drives, for the Sec. V sensitivity claims.

    Parameters
    ----------
    params : BalloonParams
    gains : dict
        ``{"mimo": K, "siso": K}``, the gains of ``mode``.
    friction, motor_constant : float
        Relative changes of all friction coefficients and of all motor constants (the MIMO P case's).
    decoupler_constant : float
        Relative change of the decoupler motor constant alone (the decoupler-only P case's).
    command_deg, flywheel_rpm, t_final, siso_t_final, dt, mode, command_entry
        The runs of the chapter (the decoupler-only loop with its flywheel at rest).

    Returns
    -------
    dict
        ``{drive: {name: (mimo_metrics, siso_metrics)}}`` for both drives and the names
        ``"nominal"`` and :data:`SHARED_PERTURBATIONS` (``"mimo_P"``: friction and motor
        constants changed together), each a :func:`balloonlqr.sim.simulate.step_metrics` dict.
    """
    plants = {"nominal": params, "friction": params.varied(friction=friction),
              "motor_constant": params.varied(motor_constant=motor_constant),
              "decoupler_constant": params.varied(motor_constant=decoupler_constant, motors="D"),
              "mimo_P": params.varied(friction=friction, motor_constant=motor_constant)}
    out = {}
    for drive in sm.DRIVES:
        per_loop = []
        for loop, T, rpm in (("mimo", t_final, flywheel_rpm), ("siso", siso_t_final, 0.0)):
            lp = sm.azimuth_loop(loop, list(plants.values()), gains[loop], command_deg=command_deg,
                                 flywheel_rpm=rpm, command_entry=command_entry, drive=drive)
            per_loop.append(sm.step_metrics(sm.simulate(lp, T, dt, mode=mode), command_deg))
        out[drive] = {name: (per_loop[0][j], per_loop[1][j]) for j, name in enumerate(plants)}
    return out


def _iae_change(m: dict, base: dict) -> float:
    """Relative change of the IAE of step metrics ``m`` from ``base``."""
    return _rel(m["iae_deg_s"], base["iae_deg_s"])


def _rel(a: float, b: float) -> float:
    """Relative change of a from b."""
    return a / b - 1.0


def sec5_response_claims(mimo: dict, siso: dict, sensitivity: dict, *, flywheel_rpm: float, drive: str,
                         damping: dict, changes: dict) -> list[dict]:
    """Check the Sec. V claims about Figs. 6-8 against computed step metrics.

    Settling times are not used to decide: the 2 % settling time jumps where a
    late excursion grazes the band (``settling_time_2pct_spread_s`` of
    :func:`balloonlqr.sim.simulate.step_metrics`), so every comparison of speed is
    made on the integral of the absolute error (IAE), which changes
    continuously, next to the overshoot.

    Parameters
    ----------
    mimo, siso : dict
        ``{"nominal": m, "P": m, "M": m}`` of :func:`balloonlqr.sim.simulate.step_metrics` dicts.
    sensitivity : dict
        From :func:`sensitivity_runs`.
    flywheel_rpm : float
        Commanded wheel speed.
    drive : {"voltage", "current"}
        The chapter's drive: its claims are judged on it; the other drive is shown as context.
    damping : dict
        ``{"W": r, "D": r}``: the back-emf damping ``K K_b/R`` of each motor over its
        bearing friction (:func:`balloonlqr.model.dynamics.back_emf_damping`).
    changes : dict
        The relative changes behind ``sensitivity``: ``friction``, ``motor_constant``,
        ``decoupler_constant``.

    Returns
    -------
    list of dict
        ``claim``, ``evidence`` (the numbers, as text) and ``holds``.

    Notes
    -----
    Criteria, stated in advance:

    * "not seriously degraded": neither the overshoot nor the IAE doubles in P or M;
    * "poorer": a larger overshoot and a larger IAE;
    * "more sensitive": for each perturbation applied alike to both loops (the
      decoupler-only P case, K_D alone, and the MIMO P case, friction and all motor
      constants), the decoupler-only loop's IAE changes by a larger fraction;
    * "less sensitive to friction": for both loops, the friction change moves the
      overshoot and the IAE less than the motor-constant change.
    """
    n, s = mimo["nominal"], siso["nominal"]
    sens = sensitivity[drive]
    other = next(d for d in sm.DRIVES if d != drive)

    def ratio(case, key, base):
        return case[key] / base[key] if base[key] else math.inf

    def rel_iae(pair):
        return [abs(_rel(pair[i]["iae_deg_s"], base["iae_deg_s"])) for i, base in enumerate(sens["nominal"])]

    def friction_smaller(table):
        fr, mc, nom = table["friction"], table["motor_constant"], table["nominal"]
        return all(abs(fr[i][k] - nom[i][k]) < abs(mc[i][k] - nom[i][k])
                   for i in (0, 1) for k in ("overshoot_deg", "iae_deg_s"))

    shared = {"decoupler_constant": f"K_D {report.signed_pct(changes['decoupler_constant'])}",
              "mimo_P": f"μ {report.signed_pct(changes['friction'])} with K {report.signed_pct(changes['motor_constant'])}"}
    more = {k: rel_iae(sens[k]) for k in shared}
    fr, mc = sens["friction"], sens["motor_constant"]
    return [
        {"claim": "the flywheel returns to its commanded speed",
         "evidence": f"final {n['final_flywheel_rpm']:.3f} rpm (P {mimo['P']['final_flywheel_rpm']:.3f}, "
                     f"M {mimo['M']['final_flywheel_rpm']:.3f})",
         "holds": all(abs(v["final_flywheel_rpm"] - flywheel_rpm) < 0.01 for v in mimo.values())},
        {"claim": "MIMO not seriously degraded by P or M",
         "evidence": f"overshoot ×{ratio(mimo['P'], 'overshoot_deg', n):.2f} (P), "
                     f"×{ratio(mimo['M'], 'overshoot_deg', n):.2f} (M); IAE ×{ratio(mimo['P'], 'iae_deg_s', n):.2f} (P), "
                     f"×{ratio(mimo['M'], 'iae_deg_s', n):.2f} (M)",
         "holds": all(ratio(mimo[c], k, n) < 2 for c in ("P", "M") for k in ("overshoot_deg", "iae_deg_s"))},
        {"claim": "decoupler-only is poorer than MIMO",
         "evidence": f"overshoot {s['overshoot_deg']:.2f} vs {n['overshoot_deg']:.2f} deg; "
                     f"IAE {s['iae_deg_s']:.1f} vs {n['iae_deg_s']:.1f} deg·s",
         "holds": s["overshoot_deg"] > n["overshoot_deg"] and s["iae_deg_s"] > n["iae_deg_s"]},
        {"claim": "decoupler-only is more sensitive, above all to a lower K_D",
         "evidence": "; ".join(f"{label} on both loops: IAE {report.signed_pct(_iae_change(sens[k][1], sens['nominal'][1]), 1)} "
                               f"decoupler-only vs {report.signed_pct(_iae_change(sens[k][0], sens['nominal'][0]), 1)} MIMO"
                               for k, label in shared.items()),
         "holds": all(v[1] > v[0] for v in more.values())},
        {"claim": "both loops less sensitive to friction than to motor constants",
         "evidence": f"μ {report.signed_pct(changes['friction'])}: IAE {report.signed_pct(_iae_change(fr[0], sens['nominal'][0]), 1)} MIMO, "
                     f"{report.signed_pct(_iae_change(fr[1], sens['nominal'][1]), 1)} decoupler-only; K {report.signed_pct(changes['motor_constant'])}: "
                     f"{report.signed_pct(_iae_change(mc[0], sens['nominal'][0]), 1)}, {report.signed_pct(_iae_change(mc[1], sens['nominal'][1]), 1)} "
                     f"({drive} drive). Context: the back-emf damping K·K_b/R is {damping['W']:.1f}× the flywheel's "
                     f"and {damping['D']:.1f}× the decoupler's bearing friction with voltage drive; with {other} "
                     f"drive the claim {'holds too' if friction_smaller(sensitivity[other]) else 'fails'} "
                     f"(IAE {report.signed_pct(_iae_change(sensitivity[other]['friction'][0], sensitivity[other]['nominal'][0]), 1)} "
                     f"vs {report.signed_pct(_iae_change(sensitivity[other]['motor_constant'][0], sensitivity[other]['nominal'][0]), 1)} MIMO)",
         "holds": friction_smaller(sens)},
    ]


def motor_dynamics_cost(params: BalloonParams, K_table2, *, command_deg: float, flywheel_rpm: float,
                        t_final: float, dt: float) -> dict:
    """Table 2's gains (motor dynamics omitted) against the 7-state design's, on the nonlinear MIMO loop.

    Sec. III.B says that removing the motor dynamics from the design costs "little or no"
    performance.  Both gains run the continuous MIMO step with each command-entry structure.

    Returns
    -------
    dict
        ``{command_entry: {"omitted": m, "kept": m, "overshoot_change": r, "iae_change": r}}``
        with :func:`balloonlqr.sim.simulate.step_metrics` dicts and the relative changes of
        omitted over kept.
    """
    Q, R = study.weights("mimo")
    K7, _, _ = synthesis.padded_lqr(models.design_model("mimo", params, motor=True), Q, R)
    out = {}
    for entry in sm.COMMAND_ENTRIES:
        a, b = (sm.step_metrics(sm.simulate(sm.azimuth_loop("mimo", params, K, command_deg=command_deg,
                                                            flywheel_rpm=flywheel_rpm, command_entry=entry),
                                            t_final, dt, mode="continuous"), command_deg)[0]
                for K in (K_table2, K7[:, :5]))
        out[entry] = {"omitted": a, "kept": b, "overshoot_change": _rel(a["overshoot_deg"], b["overshoot_deg"]),
                      "iae_change": _rel(a["iae_deg_s"], b["iae_deg_s"])}
    return out


def fig7_overspeed(params: BalloonParams, K, *, command_deg: float, flywheel_rpm: float, t_final: float,
                   dt: float, mode: str = "sampled", drive: str = "voltage") -> dict:
    """The flywheel's speed range in the nominal and P MIMO steps, for both command-entry structures.

    Fig. 7's surviving axis labels (65.0 and 70.1 rpm) are set against it: they can tell the
    structures apart only if one of them never reaches that range.

    Returns
    -------
    dict
        ``{command_entry: {"nominal": (min_rpm, max_rpm), "P": (min_rpm, max_rpm)}}``.
    """
    plants = [params, study.case_params(params, "mimo", "P")]
    out = {}
    for entry in sm.COMMAND_ENTRIES:
        lp = sm.azimuth_loop("mimo", plants, K, command_deg=command_deg, flywheel_rpm=flywheel_rpm,
                             command_entry=entry, drive=drive)
        ms = sm.step_metrics(sm.simulate(lp, t_final, dt, mode=mode), command_deg)
        out[entry] = {c: (m["min_flywheel_rpm"], m["max_flywheel_rpm"]) for c, m in zip(("nominal", "P"), ms)}
    return out


# ---------------------------------------------------------------------------
# The summary chapter: every quantitative claim of Secs. III-VI

#: "Extremely small" gains on the motor-current states (Sec. III.B): below this fraction of the largest gain.
MOTOR_GAIN_RATIO_MAX = 1e-3
#: The integrator weight Q₁₁ at which the integral gain is probed (Sec. III.B: "→ 0 as Q₁₁ → 0").
INTEGRAL_WEIGHT_PROBE = 1e-6
#: Integral gain that counts as "→ 0" at :data:`INTEGRAL_WEIGHT_PROBE`: twice √(Q₁₁/R) = 1e-3.
INTEGRAL_GAIN_MAX = 2e-3
#: Final error that counts as zero steady-state error (integral action, Sec. V), deg.
FINAL_ERROR_MAX_DEG = 0.01
#: Frequency grid of the summary's singular-value claims: ω_min, ω_max (rad/s), points.
SUMMARY_GRID = (1e-4, 1e3, 4000)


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
        lp = sm.azimuth_loop(loop, plants, K, command_deg=run["command_deg"], flywheel_rpm=rpm,
                             command_entry=entry, drive=drive)
        return sm.step_metrics(sm.simulate(lp, t_final, run["dt"]), run["command_deg"])

    cm, cs = study.cases(params, "mimo"), study.cases(params, "siso")
    rm, rs = dict(zip(cm, steps("mimo", list(cm.values())))), dict(zip(cs, steps("siso", list(cs.values()))))
    v = study.CASES["mimo"]["P"]
    changes = {"friction": v.friction, "motor_constant": v.motor_constant,
               "decoupler_constant": study.CASES["siso"]["P"].motor_constant}
    sens = sensitivity_runs(params, {"mimo": gm, "siso": gs}, **changes, command_deg=run["command_deg"],
                            flywheel_rpm=run["flywheel_rpm"], t_final=run["t_final"],
                            siso_t_final=run["siso_t_final"], dt=run["dt"], command_entry=entry)
    damp = dynamics.back_emf_damping(params)
    rows = [_row("V", c["claim"], "yes", c["evidence"], _verdict(c["holds"]))
            for c in sec5_response_claims(rm, rs, sens, flywheel_rpm=run["flywheel_rpm"], drive=drive,
                                          damping={"W": damp["W"] / params.mu_W, "D": damp["D"] / params.mu_D},
                                          changes=changes)]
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
    rows.append(_row("VI", "pointing accuracy of 0.1 deg or better", "potential",
                     "needs all the nonlinearities (friction stiction, pendulum modes)", "not checkable yet"))
    return rows


def _row(section, claim, printed, ours, verdict) -> dict:
    return {"section": section, "claim": claim, "paper": printed, "ours": ours, "verdict": verdict}


def summary(params: BalloonParams) -> list[dict]:
    """Every quantitative claim of Secs. III-VI with the paper's value, this study's and a verdict.

    Designs, simulations and singular values are computed on ``params`` with the setup of
    :mod:`balloonlqr.design.study`.  A verdict is ``"matched"`` (within the stated tolerance or the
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
