"""The tables, figure and printed lines of chapter 03 (LQR synthesis, Table 2).

Each function formats results that the notebook computed and displays them stamped with the
run's provenance line (``P.source``); none of them designs anything.
"""

from __future__ import annotations

import numpy as np

from .. import plotting, report
from ...design import synthesis
from ...model import design_models as models, paper
from ... import lazy

plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["RESIDUAL_BOUND", "design_model_table", "gain_table", "eigenvalue_tables", "eigenvalue_figure",
           "sign_check", "agreement_table", "discretisation_table", "motor_tables", "scaling", "elevation_tables"]

#: Bound fixed in advance for the Riccati residuals, which are round-off.
RESIDUAL_BOUND = 1e-12


def _labels(d: synthesis.LQRDesign):
    return models.tex_labels(d.model.state_labels), models.tex_labels(d.model.input_labels)


def design_model_table(P, design_models: dict, pbh: dict, ranks: dict, column_norms) -> None:
    """The PBH test and rank(ctrb) of each design model ``{(loop, motor): model}``, then the spread of the
    column norms of the 7-state MIMO controllability matrix."""
    rows = [[models.LOOP_NAMES[loop], "with motor (as printed)" if motor else "motor omitted", s.nstates,
             report.sci(pbh[loop, motor].min_sigma), report.cnum(pbh[loop, motor].worst_eigenvalue, 4),
             "yes" if pbh[loop, motor].controllable else "**no**", f"{ranks[loop, motor]} of {s.nstates}"]
            for (loop, motor), s in design_models.items()]
    report.show(report.markdown_table(
        ["loop", "form", "states", "PBH min σ", "at λ", "controllable", "rank(ctrb)"], rows), P.source)
    print(f"7-state MIMO controllability matrix: column norms from {np.min(column_norms):.1e} "
          f"to {np.max(column_norms):.1e}")


def gain_table(P, comparison: list, d: synthesis.LQRDesign) -> None:
    """Table 2's printed gains beside ours (``comparison``: :func:`balloonlqr.studies.claims.compare_gains`)."""
    states, controls = _labels(d)
    report.show(report.gain_comparison_table(comparison, controls, states), P.source)


def eigenvalue_tables(P, open_loop: list, closed_loop: list) -> None:
    """Table 2's open- and closed-loop eigenvalues beside ours (:func:`~balloonlqr.studies.claims.compare_eigenvalues`)."""
    for which, rows in (("Open", open_loop), ("Closed", closed_loop)):
        report.show(f"**{which} loop**\n\n" + report.eigenvalue_comparison_table(rows), P.source)


def eigenvalue_figure(P, designs: dict) -> None:
    """The closed-loop eigenvalues of both azimuth loops with those Table 2 prints."""
    with plotting.style():
        fig, axes = plt.subplots(1, 2, figsize=(plotting.WIDTH, 3.4))
        for ax, loop, title in zip(axes, ("mimo", "siso"), ("MIMO azimuth", "decoupler-only azimuth")):
            plotting.eigenvalue_map(ax, designs[loop].closed_loop_eigenvalues, paper.table2_eigenvalues(loop))
            ax.set_title(f"{title}:\nclosed-loop eigenvalues")
        fig.tight_layout()
        plotting.show(fig, P.source)


def sign_check(loop: str, minus, plus) -> None:
    """The closed-loop eigenvalues with the printed G as ``v = -Gx`` (``minus``) and as ``v = +Gx`` (``plus``)."""
    for law, eig in (("v = -G x", minus), ("v = +G x", plus)):
        eig = np.sort_complex(eig)
        print(f"{models.LOOP_NAMES[loop]} {law}: max Re(eig) = {eig.real.max():+.4f}; eigenvalues "
              + ", ".join(report.cnum(e, 4) for e in eig))


def agreement_table(P, agreement: dict) -> None:
    """The largest differences from Table 2 for each set of plant parameters (:func:`~balloonlqr.studies.claims.agreement`)."""
    rows = [[name, report.pct(a["mimo"]["continuous_max_rel_error"]),
             report.pct(a["siso"]["continuous_max_rel_error"]), "yes" if a["discrete_all_within"] else "**no**",
             report.sci(a["max_eigenvalue_distance"], 2), "yes" if a["eigenvalues_all_within"] else "**no**"]
            for name, a in agreement.items()]
    report.show(report.markdown_table(
        ["parameters", "MIMO max rel. error", "decoupler-only max rel. error", "discrete gains within rounding",
         "max eigenvalue distance", "printed eigenvalues within tolerance"], rows), P.source)


def discretisation_table(P, designs: dict, by_interval: list) -> None:
    """max|K_lqrd − K_zoh| / max|K_zoh| per interval ``[(Δt, {loop: LQRDesign}), ...]``, below the Riccati accuracy
    ``10 κ(S) ε`` shown as that bound; then the Riccati residuals of ``designs`` at ``P.dt``."""
    rows = []
    for h, at_h in by_interval:
        row = [report.num(h, 1)]
        for loop, d in at_h.items():
            rel = np.max(np.abs(d.K_discrete_lqrd - d.K_discrete_zoh)) / np.max(np.abs(d.K_discrete_zoh))
            floor = report.accuracy_floor(np.linalg.cond(designs[loop].S_continuous))
            row.append(report.below(rel, floor) if rel < floor else report.sci(rel, 1))
        rows.append(row)
    report.show(report.markdown_table(["Δt (s)", "MIMO", "decoupler-only", "elevation"], rows), P.source)
    b = lambda x: report.below(x, RESIDUAL_BOUND)  # noqa: E731
    report.show("Relative difference max|K_lqrd − K_zoh| / max|K_zoh|. Riccati residuals at Δt = "
                f"{report.num(P.dt, 2)} s: "
                + "; ".join(f"{models.LOOP_NAMES[loop]}: CARE {b(d.care_residual)}, DARE (a) {b(d.dare_residual_zoh)}, "
                            f"DARE (b) {b(d.dare_residual_lqrd)}" for loop, d in designs.items()) + ".", P.source)


def motor_tables(P, model, K, E, mimo: synthesis.LQRDesign) -> None:
    """The 7-state MIMO gain, and its closed-loop eigenvalues beside the 5-state design's."""
    report.show(report.matrix_table(K, models.tex_labels(model.input_labels), models.tex_labels(model.state_labels),
                                    digits=4, corner="K (7 states)"), P.source)
    five = [*mimo.closed_loop_eigenvalues, None, None]
    rows = [[report.cnum(a, 4), report.cnum(b, 4) if b is not None else "—"]
            for a, b in zip(synthesis.sort_eigenvalues(E), five)]
    report.show(report.markdown_table(["closed-loop eigenvalues, 7 states", "Table 2 model, 5 states"], rows),
                P.source)


def scaling(name: str, model, S) -> None:
    """The spread of the nonzero open-loop time scales of ``model``, and cond(S) of its Riccati solution."""
    lam = np.abs(np.linalg.eigvals(model.A))
    lam = lam[lam > 1e-12]
    cond = f"cond(S) {report.condition_number(np.linalg.cond(S))}"
    if not lam.size:  # e.g. frictionless bearings (a friction coefficient's edge, 0): only integrators
        print(f"{name}: every open-loop eigenvalue is zero (no time scale to spread); {cond}")
        return
    print(f"{name}: nonzero open-loop |eigenvalues| from {lam.min():.3e} to {lam.max():.3e} rad/s "
          f"(ratio {lam.max() / lam.min():.2e}); {cond}")


def elevation_tables(P, el: synthesis.LQRDesign, el_modes: list) -> None:
    """The elevation gains, continuous and ZOH, and its closed-loop modes (:func:`~balloonlqr.model.design_models.modes`)."""
    states, controls = _labels(el)
    report.show(report.matrix_table(el.K_continuous, controls, states, digits=4, corner="K continuous"), P.source)
    report.show(report.matrix_table(el.K_discrete_zoh, controls, states, digits=4,
                                    corner=f"K discrete (ZOH), Δt = {P.dt} s"), P.source)
    rows = [[report.cnum(m["eigenvalue"], 4), report.num(m["wn"], 4), report.num(m["zeta"], 3)] for m in el_modes]
    report.show(report.markdown_table(["closed-loop eigenvalue", "ω_n (rad/s)", "ζ"], rows), P.source)
