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
* the thresholds of the summary chapter's claims, named below (its table is built in the summary
  chapter's notebook and formatted by :mod:`balloonlqr.book.pages.summary`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..design import study, synthesis
from ..model import design_models as models
from ..sim.closed_loop import COMMAND_ENTRIES, DRIVES, azimuth_loop
from ..sim.engine import simulate
from ..sim.metrics import step_metrics
from ..model.paper import SEC5, TABLE2, PRINTED_SIGN, printed_decimals, table2_eigenvalues, table2_gain
from ..model.params import BalloonParams

__all__ = [
    "CONTINUOUS_GAIN_RTOL", "EIGENVALUE_ATOL", "MOTOR_GAIN_RATIO_MAX",
    "INTEGRAL_WEIGHT_PROBE", "INTEGRAL_GAIN_MAX", "FINAL_ERROR_MAX_DEG", "SUMMARY_GRID", "SHARED_PERTURBATIONS",
    "rounding_tolerance", "compare_gains", "compare_eigenvalues", "agreement", "compare_margins",
    "SEC5_CLAIMS", "FLYWHEEL_RETURN_RPM", "DEGRADED_RATIO", "sensitivity_runs", "sec5_figures",
    "sec5_response_claims", "motor_dynamics_cost", "fig7_overspeed",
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

#: The Sec. V claims about Figs. 6-8 that :func:`sec5_response_claims` judges, in order.
SEC5_CLAIMS = ("the flywheel returns to its commanded speed", "MIMO not seriously degraded by P or M",
               "decoupler-only is poorer than MIMO", "decoupler-only is more sensitive, above all to a lower K_D",
               "both loops less sensitive to friction than to motor constants")
#: "Returns to its commanded speed": the final wheel speed within this of the command, rpm.
FLYWHEEL_RETURN_RPM = 0.01
#: "Seriously degraded": the overshoot or the IAE grows by this factor.
DEGRADED_RATIO = 2.0


def sensitivity_runs(params: BalloonParams, gains: dict, *, friction: float, motor_constant: float,
                     decoupler_constant: float, command_deg: float, flywheel_rpm: float, t_final: float,
                     siso_t_final: float, dt: float, sampling: str = "sampled", command_entry: str = "error") -> dict:
    """The same perturbations on both azimuth loops, with both drives, for the Sec. V sensitivity claims.

    Parameters
    ----------
    params : BalloonParams
    gains : dict
        ``{"mimo": K, "siso": K}``, the gains of ``sampling``.
    friction, motor_constant : float
        Relative changes of all friction coefficients and of all motor constants (the MIMO P case's).
    decoupler_constant : float
        Relative change of the decoupler motor constant alone (the decoupler-only P case's).
    command_deg, flywheel_rpm, t_final, siso_t_final, dt, sampling, command_entry
        The runs of the chapter (the decoupler-only loop with its flywheel at rest).

    Returns
    -------
    dict
        ``{drive: {name: (mimo_metrics, siso_metrics)}}`` for both drives and the names
        ``"nominal"`` and :data:`SHARED_PERTURBATIONS` (``"mimo_P"``: friction and motor
        constants changed together), each a :func:`balloonlqr.sim.metrics.step_metrics` dict.
    """
    plants = {"nominal": params, "friction": params.varied(friction=friction),
              "motor_constant": params.varied(motor_constant=motor_constant),
              "decoupler_constant": params.varied(motor_constant=decoupler_constant, motors="D"),
              "mimo_P": params.varied(friction=friction, motor_constant=motor_constant)}
    out = {}
    for drive in DRIVES:
        per_loop = []
        for loop, T, rpm in (("mimo", t_final, flywheel_rpm), ("siso", siso_t_final, 0.0)):
            lp = azimuth_loop(loop, list(plants.values()), gains[loop], command_deg=command_deg,
                              flywheel_rpm=rpm, command_entry=command_entry, drive=drive)
            per_loop.append(step_metrics(simulate(lp, T, dt, sampling=sampling), command_deg))
        out[drive] = {name: (per_loop[0][j], per_loop[1][j]) for j, name in enumerate(plants)}
    return out


def _rel(a: float, b: float) -> float | None:
    """Relative change of a from b; ``None`` when b is zero (a step without overshoot: no relative change exists)."""
    return None if b == 0 else a / b - 1.0


def _friction_smaller(table: dict) -> bool:
    """For both loops, the friction change moves the overshoot and the IAE less than the motor-constant change."""
    fr, mc, nom = table["friction"], table["motor_constant"], table["nominal"]
    return all(abs(fr[i][k] - nom[i][k]) < abs(mc[i][k] - nom[i][k])
               for i in (0, 1) for k in ("overshoot_deg", "iae_deg_s"))


def sec5_figures(mimo: dict, siso: dict, sensitivity: dict, drive: str) -> dict:
    """The numbers the Sec. V claims are judged on (:func:`sec5_response_claims`).

    Parameters
    ----------
    mimo, siso : dict
        ``{"nominal": m, "P": m, "M": m}`` of :func:`balloonlqr.sim.metrics.step_metrics` dicts.
    sensitivity : dict
        From :func:`sensitivity_runs`.
    drive : {"voltage", "current"}
        The drive the claims are judged on; the other drive's figures are kept as context.

    Returns
    -------
    dict
        ``mimo``, ``siso`` (the case metrics), ``drive``, ``other`` (the other drive),
        ``ratio[case][key]`` (P or M over nominal, MIMO, for the overshoot and the IAE),
        ``iae_change[drive][name]`` (``(mimo, siso)`` relative IAE changes of each shared
        perturbation) and ``friction_smaller[drive]``.
    """
    n = mimo["nominal"]
    keys = ("overshoot_deg", "iae_deg_s")
    return {
        "mimo": mimo, "siso": siso, "drive": drive, "other": next(d for d in DRIVES if d != drive),
        "ratio": {c: {k: mimo[c][k] / n[k] if n[k] else math.inf for k in keys} for c in ("P", "M")},
        "iae_change": {d: {name: tuple(_rel(pair[i]["iae_deg_s"], table["nominal"][i]["iae_deg_s"]) for i in (0, 1))
                           for name, pair in table.items() if name != "nominal"}
                       for d, table in sensitivity.items()},
        "friction_smaller": {d: _friction_smaller(table) for d, table in sensitivity.items()},
    }


def sec5_response_claims(figures: dict, *, flywheel_rpm: float) -> list[dict]:
    """Judge the Sec. V claims about Figs. 6-8 (:data:`SEC5_CLAIMS`) on :func:`sec5_figures`.

    Settling times are not used to decide: the 2 % settling time jumps where a
    late excursion grazes the band (``settling_time_2pct_spread_s`` of
    :func:`balloonlqr.sim.metrics.step_metrics`), so every comparison of speed is
    made on the integral of the absolute error (IAE), which changes
    continuously, next to the overshoot.

    Returns
    -------
    list of dict
        ``claim`` and ``holds``, in the order of :data:`SEC5_CLAIMS`.

    Notes
    -----
    Criteria, stated in advance:

    * "returns to its commanded speed": every case ends within :data:`FLYWHEEL_RETURN_RPM`;
    * "not seriously degraded": neither the overshoot nor the IAE grows by
      :data:`DEGRADED_RATIO` in P or M;
    * "poorer": a larger overshoot and a larger IAE;
    * "more sensitive": for each perturbation applied alike to both loops (the
      decoupler-only P case, K_D alone, and the MIMO P case, friction and all motor
      constants), the decoupler-only loop's IAE changes by a larger fraction;
    * "less sensitive to friction": for both loops, the friction change moves the
      overshoot and the IAE less than the motor-constant change.
    """
    f = figures
    mimo, n, s = f["mimo"], f["mimo"]["nominal"], f["siso"]["nominal"]
    change = f["iae_change"][f["drive"]]
    holds = (
        all(abs(v["final_flywheel_rpm"] - flywheel_rpm) < FLYWHEEL_RETURN_RPM for v in mimo.values()),
        all(r < DEGRADED_RATIO for case in f["ratio"].values() for r in case.values()),
        s["overshoot_deg"] > n["overshoot_deg"] and s["iae_deg_s"] > n["iae_deg_s"],
        all(abs(change[k][1]) > abs(change[k][0]) for k in ("decoupler_constant", "mimo_P")),
        f["friction_smaller"][f["drive"]],
    )
    return [{"claim": c, "holds": bool(h)} for c, h in zip(SEC5_CLAIMS, holds)]


def motor_dynamics_cost(params: BalloonParams, K_table2, *, command_deg: float, flywheel_rpm: float,
                        t_final: float, dt: float) -> dict:
    """Table 2's gains (motor dynamics omitted) against the 7-state design's, on the nonlinear MIMO loop.

    Sec. III.B says that removing the motor dynamics from the design costs "little or no"
    performance.  Both gains run the continuous MIMO step with each command-entry structure.

    Returns
    -------
    dict
        ``{command_entry: {"omitted": m, "kept": m, "overshoot_change": r, "iae_change": r}}``
        with :func:`balloonlqr.sim.metrics.step_metrics` dicts and the relative changes of
        omitted over kept.
    """
    Q, R = study.weights("mimo")
    K7, _, _ = synthesis.padded_lqr(models.design_model("mimo", params, motor=True), Q, R)
    out = {}
    for entry in COMMAND_ENTRIES:
        a, b = (step_metrics(simulate(azimuth_loop("mimo", params, K, command_deg=command_deg,
                                                   flywheel_rpm=flywheel_rpm, command_entry=entry),
                                      t_final, dt, sampling="continuous"), command_deg)[0]
                for K in (K_table2, K7[:, :5]))
        out[entry] = {"omitted": a, "kept": b, "overshoot_change": _rel(a["overshoot_deg"], b["overshoot_deg"]),
                      "iae_change": _rel(a["iae_deg_s"], b["iae_deg_s"])}
    return out


def fig7_overspeed(params: BalloonParams, K, *, command_deg: float, flywheel_rpm: float, t_final: float,
                   dt: float, sampling: str = "sampled", drive: str = "voltage") -> dict:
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
    for entry in COMMAND_ENTRIES:
        lp = azimuth_loop("mimo", plants, K, command_deg=command_deg, flywheel_rpm=flywheel_rpm,
                          command_entry=entry, drive=drive)
        ms = step_metrics(simulate(lp, t_final, dt, sampling=sampling), command_deg)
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
