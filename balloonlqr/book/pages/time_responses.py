"""The tables, figures and result-dependent clauses of chapter 05, time responses (Sec. V, Figs. 6-8).

Every function takes the chapter's ``Params`` ``P`` (for its provenance line :attr:`P.source`, its
command, sampling, command entry and drive) and results the notebook computed, and displays them;
none runs a simulation.
"""

from __future__ import annotations

import numpy as np

from .. import plotting, report
from ... import lazy
from ...model import design_models, paper
from ...sim import closed_loop, metrics
from ...studies import budget, claims

plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["damping", "gain_tables", "metric_table", "step_figure", "flywheel_figure", "budget_table",
           "drive_figure", "sec5_evidence", "claims_table", "back_emf_table", "sampling_lines", "stiffness",
           "elevation_figure"]

LOOP_NAMES = design_models.LOOP_NAMES
#: The suspension scales whose MIMO steps the stiffness figure draws.
STIFFNESS_CURVES = (0.01, 1.0, 100.0)
#: The 2 % settling band's spread, in percent of the step: 1.9 and 2.1 (:func:`balloonlqr.sim.metrics.band_spread`).
BAND_SPREAD_PCT = tuple(100 * metrics.SETTLING_BANDS[0] * (1 + s * metrics.SETTLING_BAND_SPREAD) for s in (-1, 1))


def _show(P, markdown: str) -> None:
    report.show(markdown, P.source)


def damping(damping: dict, params) -> None:
    """Print the back-emf damping ``K K_b/R`` of each motor against its bearing friction; glue the flywheel's."""
    d, p = damping, params
    report.glue("tr_damp_W", d["W"])
    report.glue("tr_damp_ratio_W", d["W"] / p.mu_W)
    print("back-emf damping K·K_b/R with voltage drive: "
          f"flywheel {d['W']:.3f} lbf·ft·s against its bearing friction μ_W = {p.mu_W:g} "
          f"({d['W'] / p.mu_W:.1f}×); decoupler {d['D']:.3f} against "
          f"μ_D = {p.mu_D:g} ({d['D'] / p.mu_D:.1f}×)")


def gain_tables(P, designs: dict, gains: dict) -> None:
    """The gains of the azimuth loops that the runs use (``gains``: loop -> K), labelled by ``designs``' states."""
    for loop, controls in (("mimo", ["u_W", "u_D"]), ("siso", ["u_D"])):
        d = designs[loop]
        _show(P, report.matrix_table(gains[loop], controls,
                                     design_models.tex_labels(d.model.state_labels),
                                     corner=f"{LOOP_NAMES[loop]} K ({P.sampling})"))


def metric_table(P, mets: dict, loop: str) -> str:
    """The step metrics of ``loop`` (``mets``: command entry -> loop -> case -> metrics), by case and entry."""
    unit, (lo, hi) = closed_loop.drive_unit(P.drive), BAND_SPREAD_PCT
    rows = []
    for entry in mets:
        for case, m in mets[entry][loop].items():
            row = [f"{case}, {entry}", report.num(m["overshoot_deg"], 3), report.num(m["undershoot_deg"], 4),
                   report.settling(m["settling_time_s"]), report.settling(m["settling_time_2pct_spread_s"]),
                   report.settling(m["settling_time_5pct_s"]), report.num(m["iae_deg_s"], 1),
                   report.num(m["final_error_deg"], 5)]
            if loop == "mimo":
                row += [report.num(m[k], d) for k, d in (("min_flywheel_rpm", 2), ("max_flywheel_rpm", 2),
                                                          ("final_flywheel_rpm", 3))]
            rows.append(row + [report.num(v, 2) for v in m["max_abs_drive"].values()])
    head = ["case, command entry", "overshoot (deg)", "undershoot (deg)", "2 % settling (s)",
            f"its spread, {lo:g}–{hi:g} % (s)", "5 % settling (s)", "IAE (deg·s)", "final error (deg)"]
    if loop == "mimo":
        head += ["min wheel (rpm)", "max wheel (rpm)", "final wheel (rpm)"]
    head += [f"max |u_W| ({unit})", f"max |u_D| ({unit})"]
    return report.markdown_table(head, rows)


def _panels(runs: dict, cases: dict, loop: str, signal: str) -> dict:
    return {f"command entry: {e}": {case: getattr(runs[e][loop], signal)[j] for j, case in enumerate(cases[loop])}
            for e in runs}


def step_figure(P, runs: dict, cases: dict, mets: dict, loop: str) -> None:
    """Fig. 6 (MIMO) or Fig. 8 (decoupler-only): both command entries side by side, then the metrics table."""
    fig_no = {"mimo": 6, "siso": 8}[loop]
    with plotting.style():
        fig = plotting.response_panels(
            runs[P.command_entry][loop].t, _panels(runs, cases, loop, "angle_deg"), ylabel="azimuth ψ (deg)",
            title=f"Fig. {fig_no}: {LOOP_NAMES[loop]} azimuth, {P.command_deg:g} deg step", level=P.command_deg)
        plotting.show(fig, P.source)
    _show(P, metric_table(P, mets, loop))


def flywheel_figure(P, runs: dict, cases: dict, mets: dict, overspeed: dict) -> None:
    """Fig. 7: the flywheel speed during the MIMO step, its surviving axis labels dotted; the ranges printed."""
    labels = paper.SEC5["fig7_speed_axis_rpm"]
    with plotting.style():
        fig = plotting.response_panels(runs[P.command_entry]["mimo"].t, _panels(runs, cases, "mimo", "flywheel_rpm"),
                                       ylabel="flywheel speed (rpm)", title="Fig. 7: flywheel speed, MIMO step")
        for ax in fig.axes:
            for level in labels:
                ax.axhline(level, color="0.6", lw=0.8, ls=":")
        plotting.show(fig, P.source)
    m = mets[P.command_entry]["mimo"]
    for name, value in (("tr_max_rpm_nominal", m["nominal"]["max_flywheel_rpm"]), ("tr_max_rpm_P", m["P"]["max_flywheel_rpm"]),
                        ("tr_min_rpm_nominal", m["nominal"]["min_flywheel_rpm"]), ("tr_flywheel_rpm", P.flywheel_rpm),
                        ("tr_fig7_axis_low", labels[0]), ("tr_fig7_axis_high", labels[1])):
        report.glue(name, value)
    for e, r in overspeed.items():
        print(f"command entry {e}: flywheel from {r['nominal'][0]:.2f} to {r['nominal'][1]:.2f} rpm "
              f"(P: {r['P'][0]:.2f} to {r['P'][1]:.2f} rpm)")
    print("final speeds: " + "; ".join(f"{c} {v['final_flywheel_rpm']:.3f} rpm" for c, v in m.items()))


def budget_table(P, budgets: dict) -> None:
    """The overshoot budget of both azimuth loops (``budgets``: loop -> rows), and the MIMO loop's shares."""
    rows = []
    for a, b in zip(budgets["mimo"], budgets["siso"]):
        row = [a["step"], f"{a['command_entry']} entry, {a['drive']} drive, {a['sampling']}, {a['plant']} plant"]
        for x in (a, b):
            row += [report.num(x["overshoot_deg"], 3),
                    "" if x["step"] == budget.BUDGET_STEPS[0] else f"{x['change_deg']:+.3f}",
                    report.num(x["iae_deg_s"], 1)]
        rows.append(row)
    _show(P, report.markdown_table(
        ["step", "level", "MIMO overshoot (deg)", "change (deg)", "MIMO IAE (deg·s)",
         "decoupler-only overshoot (deg)", "change (deg)", "decoupler-only IAE (deg·s)"], rows))
    report.glue("tr_dt", P.dt)
    print(f"rigid plant: k_BD, k_GBH and I_B × {budget.RIGID_SCALE:.0e}")
    mimo = budgets["mimo"]
    extra = mimo[-1]["overshoot_deg"] - mimo[0]["overshoot_deg"]
    print("MIMO: share of the extra overshoot " + ", ".join(f"{r['step']} {r['change_deg'] / extra:.0%}"
                                                             for r in mimo[1:]) if extra > 0 else
          "MIMO: no extra overshoot")


def drive_figure(P, runs: dict, cases: dict) -> None:
    """The amplifier outputs and motor currents of the chapter's steps, and the peak currents printed."""
    runs, unit = runs[P.command_entry], closed_loop.drive_unit(P.drive)
    with plotting.style():
        fig, axes = plt.subplots(2, 2, figsize=(plotting.WIDTH, 5.6), sharex="col")
        for col, loop in enumerate(("mimo", "siso")):
            r = runs[loop]
            for j, case in enumerate(cases[loop]):
                for i, (u, cur, ls) in enumerate((("u_W", "i_W", "-"), ("u_D", "i_D", "--"))):
                    if loop == "mimo" or u == "u_D":
                        axes[0, col].plot(r.t, r.u[:, :, i][j], ls, color=f"C{j}", label=f"{u} {case}")
                        axes[1, col].plot(r.t, r.state(cur)[j], ls, color=f"C{j}", label=f"{cur} {case}")
            axes[0, col].set_title(LOOP_NAMES[loop])
            axes[0, col].set_ylabel(f"amplifier output ({unit})")
            axes[1, col].set_ylabel("current (A)")
            axes[1, col].set_xlabel("time (s)")
        for ax in axes.ravel():
            ax.legend(fontsize=8, ncol=2)
        fig.tight_layout()
        plotting.show(fig, P.source)
    for loop, r in runs.items():
        print(f"{LOOP_NAMES[loop]}: peak |current| " + ", ".join(
            f"{case}: i_W {metrics.peak(r.state('i_W')[j]):.3f} A, i_D {metrics.peak(r.state('i_D')[j]):.3f} A"
            for j, case in enumerate(cases[loop])))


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


def claims_table(P, sec5: list) -> None:
    """The Sec. V claims, the numbers that decide them, and the verdicts."""
    _show(P, report.markdown_table(["claim (Sec. V)", "here", "holds"],
                                   [[c["claim"], c["evidence"], "yes" if c["holds"] else "**no**"] for c in sec5]))


def back_emf_table(P, rows: list) -> None:
    """The MIMO P and M steps with the back-emf constants fixed and varied (``rows``: (case, varies, metrics))."""
    _show(P, report.markdown_table(
        ["case", "back-emf varies", "overshoot (deg)", "IAE (deg·s)", "max wheel (rpm)",
         f"max |u_W| ({closed_loop.drive_unit(P.drive)})"],
        [[label, "yes" if varies else "no", report.num(m["overshoot_deg"], 3), report.num(m["iae_deg_s"], 1),
          report.num(m["max_flywheel_rpm"], 2), report.num(m["max_abs_drive"]["u_W"], 2)]
         for label, varies, m in rows]))


def sampling_lines(P, by_sampling: dict, gap: float) -> None:
    """Print the nominal MIMO step of each sampling (``by_sampling``: sampling -> metrics) and their largest gap."""
    band, (lo, hi) = metrics.SETTLING_BANDS[0] * abs(P.command_deg), BAND_SPREAD_PCT
    report.glue("tr_band_low", lo)
    report.glue("tr_band_high", hi)
    for name, m in by_sampling.items():
        print(f"{name}: overshoot {m['overshoot_deg']:.3f} deg, undershoot {m['undershoot_deg']:.4f} deg "
              f"(2 % band: {band:.2f} deg); settling 2 % {report.settling(m['settling_time_s'], unit=' s')} "
              f"(spread over {lo:g}–{hi:g} %: {report.settling(m['settling_time_2pct_spread_s'], unit=' s')}), 5 % "
              f"{report.settling(m['settling_time_5pct_s'], unit=' s')}; IAE {m['iae_deg_s']:.1f} deg·s")
    print(f"max |Δψ| between the two runs: {gap:.4f} deg")


def stiffness(P, t, rows: list, reference) -> None:
    """The MIMO steps with the suspensions and balloon inertia scaled against the design model (Eq. (40)).

    ``rows``: (scale, SimResult, step metrics, max |ψ - ψ_design| in rad); ``reference``: the design
    model's ψ, rad (:func:`balloonlqr.studies.budget.design_model_step`). A table, then the figure.
    """
    _show(P, report.markdown_table(
        ["scale of k_BD, k_GBH, I_B", "overshoot (deg)", "settling (s)", "max |ψ - ψ_design| (rad)"],
        [[report.num(scale, 2), report.num(m["overshoot_deg"], 3), report.settling(m["settling_time_s"]),
          report.sci(gap, 2)] for scale, _, m, gap in rows]))
    curves = {f"k, I_B × {scale:g}": r.angle_deg[0] for scale, r, _, _ in rows if scale in STIFFNESS_CURVES}
    curves["design model, Eq. (40)"] = np.degrees(reference)
    with plotting.style():
        fig, ax = plt.subplots()
        plotting.response_plot(ax, t, curves, ylabel="azimuth ψ (deg)",
                               title="MIMO step against the design model (continuous)")
        plotting.show(fig, P.source)


def elevation_figure(P, run, m: dict) -> None:
    """The elevation step (Fig. 3's loop), and its overshoot, settling time and peaks printed."""
    with plotting.style():
        fig, ax = plt.subplots()
        plotting.response_plot(ax, run.t, {"elevation φ": run.angle_deg[0]}, ylabel="elevation φ (deg)",
                               title=f"elevation, {P.command_deg:g} deg step")
        ax.axhline(P.command_deg, color="0.5", lw=0.8)
        plotting.show(fig, P.source)
    print(f"elevation: overshoot {m['overshoot_deg']:.3f} deg, settling "
          f"{report.settling(m['settling_time_s'], unit=' s')}, max |u_E| {m['max_abs_drive']['u_E']:.3f} "
          f"{closed_loop.drive_unit(P.drive)}, peak current {metrics.peak(run.state('i_E')[0]):.4f} A")
