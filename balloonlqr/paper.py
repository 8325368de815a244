"""The paper's printed numbers, for comparison with the computation.

Values are transcribed from Table 2 and Sec. V of White & Etter as decoded in
``shared/paper/README.md`` (the OCR reordered the first gain row of Table 2).

Sign convention
---------------
Table 2 prints a gain matrix G whose every entry has the opposite sign to the
law ``v = -G x`` of Eq. (43): used that way, the printed gains give an
unstable closed loop, while ``v = +G x`` reproduces the printed closed-loop
eigenvalues.  This package reports ``K`` with ``v = -K x`` throughout, so
``K = -G_printed``.  :func:`table2_gain` returns the printed G;
:func:`table2_K` converts it to the package convention.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "PRINTED_SIGN",
    "TABLE2",
    "SEC5",
    "table2_gain",
    "table2_K",
    "table2_eigenvalues",
    "rounding_tolerance",
    "RECONSTRUCTED_PLANT",
    "compare_gains",
    "compare_eigenvalues",
    "agreement",
    "printed_decimals",
    "compare_margins",
    "ERRATA",
    "sec5_response_claims",
]

#: ``G_printed = PRINTED_SIGN * K`` for K in the convention v = -K x.
PRINTED_SIGN = -1.0

#: Table 2, as printed (gains are the paper's G).  Columns follow Eq. (40)
#: ``[E_θ̇, θ̈, E_ψ, Ė_ψ, ψ̈, d/dt(i_W), d/dt(i_D)]`` for the MIMO loop and
#: Eq. (39) ``[E_ψ, Ė_ψ, ψ̈, d/dt(i_D)]`` for the decoupler-only loop.  Rows
#: of the MIMO gains are ``[u̇_W, u̇_D]``.
TABLE2 = {
    "mimo": {
        "Q_diag": [1.0, 0.0, 50.0, 1000.0, 0.0],
        "R_diag": [1.0, 10.0],
        "G_continuous": [
            [0.4931, -0.8570, -6.1516, -68.8725, 294.7756, 0.0, 0.0],
            [-0.2751, 3.8795, -1.1026, -25.8651, 308.4734, 0.0, 0.0],
        ],
        "G_discrete": [
            [0.48, -0.88, -5.97, -67.03, 287.56, 0.0, 0.0],
            [-0.27, 3.86, -1.09, -25.67, 307.19, 0.0, 0.0],
        ],
        "dt": 0.10,
        "open_loop_eigenvalues": [0.0, 0.0, 0.0, -0.0063, -0.0001],
        "closed_loop_eigenvalues": [
            complex(-0.2547, 0.2616),
            complex(-0.2547, -0.2616),
            complex(-0.0577, 0.0769),
            complex(-0.0577, -0.0769),
            -0.1112,
        ],
    },
    "siso": {
        "Q_diag": [2.0, 20.0, 0.0],
        "R_diag": [1.0],
        "G_continuous": [[-1.4142, -32.2130, 359.6423, 0.0]],
        "G_discrete": [[-1.40, -32.00, 358.04, 0.0]],
        "dt": 0.10,
        "open_loop_eigenvalues": [0.0, 0.0, -0.00008014],
        "closed_loop_eigenvalues": [
            -0.0878,
            complex(-0.0456, 0.0770),
            complex(-0.0456, -0.0770),
        ],
    },
}

#: Quantitative claims of Sec. V (used by the robustness and time-response chapters).
SEC5 = {
    "min_sv_return_difference_db": -0.9,
    "gain_margin_db": (-5.0, 20.0),
    "phase_margin_deg": 53.0,
    "fig7_speed_axis_rpm": (65.0, 70.1),
    "flywheel_rpm": 60.0,
    "command_deg": 10.0,
}

def _loop(loop):
    try:
        return TABLE2[loop]
    except KeyError:
        raise ValueError(f"Table 2 covers loops {tuple(TABLE2)}, got {loop!r}") from None


def table2_gain(loop: str, kind: str = "continuous", *, motor_states: bool = False) -> np.ndarray:
    """Table 2 gains exactly as printed (the paper's sign).

    Parameters
    ----------
    loop : {"mimo", "siso"}
    kind : {"continuous", "discrete"}
    motor_states : bool
        Keep the printed zero gains on the motor-current-rate states.
    """
    if kind not in ("continuous", "discrete"):
        raise ValueError(f"kind must be 'continuous' or 'discrete', got {kind!r}")
    G = np.array(_loop(loop)[f"G_{kind}"], dtype=float)
    if not motor_states:
        n_motor = 2 if loop == "mimo" else 1
        G = G[:, :-n_motor]
    return G


def table2_K(loop: str, kind: str = "continuous", *, motor_states: bool = False) -> np.ndarray:
    """Table 2 gains in this package's convention, ``v = -K x`` (``K = -G``)."""
    return PRINTED_SIGN * table2_gain(loop, kind, motor_states=motor_states)


def table2_eigenvalues(loop: str, which: str = "closed") -> np.ndarray:
    """Printed open- or closed-loop s-plane eigenvalues (motor dynamics omitted)."""
    if which not in ("open", "closed"):
        raise ValueError(f"which must be 'open' or 'closed', got {which!r}")
    return np.array(_loop(loop)[f"{which}_loop_eigenvalues"], dtype=complex)


def rounding_tolerance(printed, decimals: int = 2, rel: float = 0.002) -> np.ndarray:
    """Tolerance for comparing with a rounded printed value: ``half a unit in the
    last printed place + rel·|value|``.

    For Table 2's two-decimal discrete gains this is ``0.005 + 0.2 %·|value|``.
    """
    printed = np.asarray(printed, dtype=float)
    return 0.5 * 10.0 ** (-decimals) + rel * np.abs(printed)


#: Parameter values with which the computation reproduces every printed digit
#: of Table 2 (found in the Table 2 chapter): ``g = 32.2`` — implied by the
#: printed open-loop eigenvalue ``-gμ_D/I_G = -0.00008014`` — and a decoupler
#: motor constant of 0.3105 lbf·ft/A, which Table 1 prints rounded as 0.31.
RECONSTRUCTED_PLANT = {"g": 32.2, "K_D": 0.3105}

#: Relative tolerance for the four-decimal continuous gains (the issue's 0.5 %).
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
    from scipy.optimize import linear_sum_assignment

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


def printed_decimals(x: float) -> int:
    """Decimals of an eigenvalue as printed in Table 2: 4, or 8 for -0.00008014."""
    return 8 if x != 0 and abs(x) < 1e-4 else 4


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
    from .models import design_model
    from .synthesis import design

    out: dict = {}
    for loop, t in TABLE2.items():
        d = design(design_model(loop, params, motor=False), t["Q_diag"], t["R_diag"], t["dt"])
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


#: Differences between the printed paper and what its equations and numbers
#: require, with the test or computation that shows each.
ERRATA = [
    {"location": "Table 2, gains", "printed": "G with the signs shown",
     "should_read": "every sign reversed for v = -Gx of Eq. (43)",
     "evidence": "tests/test_synthesis.py::test_printed_sign_is_opposite_to_eq43"},
    {"location": "Table 2, first gain row", "printed": "entries in a scrambled order (OCR)",
     "should_read": "0.4931, -0.8570, -6.1516, -68.8725, 294.7756, 0, 0",
     "evidence": "tests/test_synthesis.py::test_table2_continuous_gains_within_half_percent"},
    {"location": "Table 1, K_D; Table 2", "printed": "K_D = 0.31 lbf·ft/A, g = 32.174 implied",
     "should_read": "Table 2 was computed with g = 32.2 and K_D ≈ 0.3105",
     "evidence": "tests/test_synthesis.py::test_reconstructed_plant_matches_every_printed_digit"},
    {"location": "Eq. (13)", "printed": "-k_D (1/I_G + 1/I_D) T_D",
     "should_read": "-(1/I_G + 1/I_D) T_D",
     "evidence": "tests/test_dynamics.py::test_errata_eq13_no_kD_on_TD"},
    {"location": "Eq. (17)", "printed": "k_GRH", "should_read": "k_GBH",
     "evidence": "tests/test_dynamics.py::test_relative_form_equals_eqs_6_to_10"},
    {"location": "Eq. (24)", "printed": "-(1/I_D + 1/I_G) δ̇",
     "should_read": "-μ_D (1/I_D + 1/I_G) δ̇",
     "evidence": "tests/test_dynamics.py::test_errata_eq24_mu_D_on_deltadot"},
    {"location": "Eqs. (26), (28)", "printed": "lines of the two equations interleaved",
     "should_read": "β̈ = -k_GBH(1/I_BH + 1/I_G)β + (μ_D/I_G)δ̇ + (μ_W/I_G)ψ̇ - (μ_W/I_G)θ̇ + (1/I_G)T_D + (1/I_G)T_W",
     "evidence": "tests/test_dynamics.py::test_eq26_deinterleaved_matches_derivation"},
    {"location": "Eq. (28)", "printed": "ψ̇ = ...", "should_read": "ψ̈ = ...",
     "evidence": "tests/test_dynamics.py::test_errata_eq28_is_psi_double_dot"},
    {"location": "Eq. (40), state vector", "printed": "[E_θ, θ̇, E_ψ, Ė_ψ, ψ̇, …]",
     "should_read": "[E_θ̇, θ̈, E_ψ, Ė_ψ, ψ̈, d/dt(i_W), d/dt(i_D)]",
     "evidence": "tests/test_models.py::test_eq40_entries"},
    {"location": "Eq. (40), Bᵀ", "printed": "1/L_Z", "should_read": "1/L_D",
     "evidence": "tests/test_models.py::test_eq40_entries"},
    {"location": "Sec. V, gain margin", "printed": "(-5, +20) dB from a minimum of -0.9 dB",
     "should_read": "Ref. 9's formula gives (-5.6, +20.1) dB from -0.9 dB",
     "evidence": "tests/test_robustness.py::test_lehtomaki_formulas"},
]


def _settling(ts, unit: str = " s") -> str:
    return "did not settle" if ts is None else f"{ts:.1f}{unit}"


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
                     f"settling {_settling(s['settling_time_s'], '')} vs {_settling(n['settling_time_s'])}",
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
