"""The tables, figures and printed lines of chapter 04 (singular-value robustness, Figs. 9–10).

Each function formats results that the notebook computed and displays them stamped with the
run's provenance line (``P.source``); the glued numbers of the prose are glued here where they are
read off a table.
"""

from __future__ import annotations

import numpy as np

from .. import plotting, report
from ...design import loops, robustness as rb
from ...model.design_models import LOOP_NAMES
from ... import lazy

plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["margin_table", "rounding_tables", "quoted_margins", "units_chain_table", "variation_table",
           "m_case_edge", "siso_tests", "disk_table", "certified_table", "review_table", "fig9", "fig10",
           "map_figures"]

#: The certified boxes of the map figures: legend name, key of the boxes, line style.
_BOX_STYLES = (("k_exact", "k_exact", "-"), ("k_μ", "k_mu", "--"), ("k_Eq. (46)", "k_eq46", ":"))


def _model(name: str) -> str:
    """A loop model (a value of the ``loop_model`` parameter, ``design_gains_on_motor``) in code formatting."""
    return f"`{name}`" if name in loops.LOOP_MODELS else name


def _margin_row(name: str, r: dict) -> list:
    """A row of a margins table: min σ(I + L), where, and the margins of Ref. 9 (∞ when s = 1 as ω → ∞)."""
    m = r["margins"]
    at_infinity = m.gain_margin_db[1] == np.inf
    return [_model(name), report.num(rb.db(r["min_sv"]), 2), "→ ∞" if at_infinity else report.num(r["omega_at_min"], 3),
            report.num(m.gain_margin_db[0], 2), "∞" if at_infinity else report.num(m.gain_margin_db[1], 2),
            report.num(m.phase_margin_deg, 2)]


def _pair(x) -> str:
    """A gain-margin interval ``low, high`` in dB to 2 decimals."""
    return f"{report.num(x[0], 2)}, {report.num(x[1], 2)}"


def _gap(t) -> str:
    return f"{report.num(t.min_gap_db, 2)} dB at {report.num(t.omega_at_min_gap, 4)}"


def margin_table(P, loop: str, analyses: dict) -> None:
    """min σ(I + L) and the margins it guarantees for every model of ``loop`` (MIMO: beside the paper's)."""
    sigma = "I+L" if loop == "mimo" else "1+L"
    headers = [f"{LOOP_NAMES[loop]} loop", f"min σ({sigma}) (dB)", "at ω (rad/s)", "lower GM (dB)",
               "upper GM (dB)", "PM (deg)"]
    rows = [["paper, Sec. V", "-0.9", "—", "-5", "+20", "±53"]] if loop == "mimo" else []
    rows += [_margin_row(m, r) for m, r in analyses.items()]
    report.show(report.markdown_table(headers, rows), P.source)
    if loop == "mimo":
        for m, r in analyses.items():
            report.glue(f"sv_min_db_{m}", rb.db(r["min_sv"]))


def rounding_tables(P, rounding: dict) -> None:
    """Each MIMO model's minimum and margins against the paper's at its rounding
    (``{model: claims.compare_margins(...)}``)."""
    for name, rows in rounding.items():
        report.show(f"**{_model(name)}**\n\n" + report.markdown_table(
            ["quantity", "paper", "computed", "rounded", "matched"],
            [[x["quantity"], report.num(x["printed"], 1), report.num(x["computed"], 3),
              report.num(x["rounded"], 1), "yes" if x["matched"] else "**no**"] for x in rows]), P.source)


def quoted_margins(quoted: rb.Margins) -> None:
    """The margins of Ref. 9 for the paper's own -0.9 dB, printed."""
    low, high = quoted.gain_margin_db
    print(f"margins implied by the quoted -0.9 dB: s = {quoted.s:.4f}, gain margin ({low:.2f}, +{high:.2f}) "
          f"dB, phase margin ±{quoted.phase_margin_deg:.2f} deg")


def units_chain_table(P, chain: list) -> None:
    """The input-units chain (:func:`~balloonlqr.design.loops.input_units_chain`); each row's minimum glued
    as ``sv_chain_<row>_db``, and the shifts of the change of units and of the L/R lag."""
    report.show(report.markdown_table(
        ["MIMO loop variant", "what changes", "min σ(I+L) (dB)", "at ω (rad/s)", "max Re λ(A_cl)"],
        [[_model(r["variant"]), r["description"], report.num(r["min_sv_db"], 3), report.num(r["omega_at_min"], 3),
          report.sig(r["max_real_closed_loop"], 4)] for r in chain]), P.source)
    for i, r in enumerate(chain):
        report.glue(f"sv_chain_{i}_db", r["min_sv_db"])
    report.glue("sv_units_shift_db", chain[1]["min_sv_db"] - chain[0]["min_sv_db"])
    report.glue("sv_lag_shift_db", chain[2]["min_sv_db"] - chain[1]["min_sv_db"])


def variation_table(P, variation_tests: dict) -> None:
    """The smallest Eq. (46) gap of each MIMO model for each variation case."""
    report.show(report.markdown_table(
        ["variation", *map(_model, loops.LOOP_MODELS)],
        [[name, *(_gap(t) for t in tests.values())] for name, tests in variation_tests.items()]), P.source)


def m_case_edge(P, edge, gaps, eigenvalues) -> None:
    """The M case's Eq. (46) gap on the motor-free loop at and below the grid, and its closed-loop eigenvalues."""
    report.show(report.markdown_table(["ω (rad/s)", "Eq. (46) gap, M case, design loop (dB)"],
                                      [[report.sci(w, 0), report.num(g, 2)] for w, g in zip(edge, gaps)]), P.source)
    eig = sorted(eigenvalues, key=lambda z: (z.real, z.imag))
    print("closed-loop eigenvalues, M case, design loop:", ", ".join(report.cnum(z, 4) for z in eig))


def siso_tests(P, siso: dict) -> None:
    """The Eq. (46) test of the decoupler-only P case on every model."""
    report.show(report.markdown_table(
        ["decoupler-only loop", "Eq. (46) test", "smallest gap"],
        [[_model(m), "passed" if r["test"].passed else "**failed**", _gap(r["test"]) + " rad/s"] for m, r in siso.items()]),
        P.source)


def disk_table(P, analyses: dict, disks: dict) -> None:
    """σ-based against balanced disk margins, MIMO and decoupler-only (the ``loop_model``)."""
    rows = []
    for loop in ("mimo", "siso"):
        r, disk = analyses[loop][P.loop_model], disks[(loop, P.loop_model)]
        gm, pm = r["margins"].gain_margin_db, r["margins"].phase_margin_deg
        rows.append([LOOP_NAMES[loop], f"({_pair(gm)})".replace("inf", "∞"), report.num(pm, 2),
                     f"({_pair(disk['gain_margin_db'])})", report.num(disk["phase_margin_deg"], 2)])
    report.show(report.markdown_table(
        ["loop", "σ-based GM (dB)", "σ-based PM (deg)", "disk GM (dB)", "disk PM (deg)"], rows), P.source)


def certified_table(P, boxes: dict, disks: dict, real_only: float, k_real_only: float) -> None:
    """μ, the exact boxes and the Eq. (46) box of every loop ``{(loop, model): certified_boxes(...)}``, with the
    purely real μ bound of the decoupler-only loop; the MIMO loops' ranges of k_μ and k_exact glued."""
    rows = [[LOOP_NAMES[loop], _model(model), report.sig(b["peak_upper_bound"], 4), report.sig(b["omega_at_peak"], 3),
             *(report.num(b[k], 4) for k in ("k_mu", "k_exact_independent", "k_exact", "k_eq46")),
             f"±{report.num(disks[loop, model]['gain_margin_db'][1], 2)}",
             report.num(disks[loop, model]["phase_margin_deg"], 2)]
            for (loop, model), b in boxes.items()]
    rows.append(["decoupler-only", f"{_model(P.loop_model)}, purely real (ε = 0)", report.sig(real_only, 4), "—",
                 report.num(k_real_only, 4), "", "", "", "", ""])
    report.show(report.markdown_table(
        ["loop", "model", "μ peak", "at ω (rad/s)", "k_μ", "k_exact, indep.", "k_exact", "k_Eq. (46)",
         "disk GM (dB)", "disk PM (deg)"], rows), P.source)
    for k in ("k_mu", "k_exact"):
        values = [b[k] for (loop, _), b in boxes.items() if loop == "mimo"]
        report.glue(f"sv_{k}_min", min(values))
        report.glue(f"sv_{k}_max", max(values))


def review_table(P, review: dict) -> None:
    """Eigenvalues against Eq. (46) at points ``{(loop, model): [(δ_f, δ_k, max Re λ, gap dB), ...]}``."""
    rows = [[LOOP_NAMES[loop], _model(model), f"({report.num(f, 2)}, {report.num(k, 2)})", report.sig(lam, 4),
             "stable" if lam < 0 else "**unstable**", f"{report.num(g, 2)} dB: " + ("passes" if g > 0 else "fails")]
            for (loop, model), points in review.items() for f, k, lam, g in points]
    report.show(report.markdown_table(
        ["loop", "model", "(δ_f, δ_k)", "max Re λ(A_cl)", "closed loop", "Eq. (46)"], rows), P.source)


def fig9(P, omega, sv, mimo: dict, s_min: float, w_min: float) -> None:
    """Fig. 9: the singular values ``sv`` of I + L of the chosen MIMO loop, the smallest of the other models."""
    model = P.loop_model
    with plotting.style():
        fig, ax = plt.subplots(figsize=(plotting.WIDTH, 4.2))
        plotting.singular_value_plot(ax, omega, sv, label=f"σ(I + L), {model}", mark_min=True)
        for name, r in mimo.items():
            if name != model:
                plotting.singular_value_plot(ax, omega, r["sv_return_difference"], label=f"σ_min, {name}",
                                             which="min", ls="--", lw=1.1)
        ax.axhline(0.0, color="0.4", lw=0.8)
        ax.set_ylim(-4, 30)
        ax.set_title(f"Fig. 9: MIMO return difference (loop_model = {model})")
        ax.legend(loc="upper right")
        plotting.show(fig, P.source)
    print(f"{model}: min σ(I + L) = {rb.db(s_min):.3f} dB at {w_min:.4f} rad/s")


def fig10(P, omega, sv_T, sv_Lp, test: rb.RobustnessTest) -> None:
    """Fig. 10: σ_min(T) against σ_max(L_p) of Eq. (51), and the Eq. (46) verdict."""
    with plotting.style():
        fig, ax = plt.subplots(figsize=(plotting.WIDTH, 4.2))
        plotting.singular_value_plot(ax, omega, sv_T, label="σ_min(T), T = I + L⁻¹", which="min")
        plotting.singular_value_plot(ax, omega, sv_Lp, label="σ_max(L_p), Eq. (51)", which="max", ls="--")
        ax.set_title(f"Fig. 10: friction {P.friction_variation:+.0%}, motor constants "
                     f"{P.motor_constant_variation:+.0%} ({P.loop_model})")
        ax.legend(loc="upper left")
        plotting.show(fig, P.source)
    print(f"Eq. (46) test {'passed' if test.passed else 'FAILED'}: smallest gap σ_min(T)/σ_max(L_p) = "
          f"{test.min_gap_db:.3f} dB at {test.omega_at_min_gap:.4f} rad/s")


def map_figures(P, friction, motor_constant, maps: dict, eq46: dict, boxes: dict, review_points) -> None:
    """One figure per loop: the stable region (``maps``), the Eq. (46) tests (``eq46``, on every
    ``eq46_map_stride``-th point) and the certified boxes."""
    stride = slice(None, None, P.eq46_map_stride)
    F, K = np.meshgrid(friction, motor_constant, indexing="ij")
    Fe, Ke = np.meshgrid(friction[stride], motor_constant[stride], indexing="ij")
    for (loop, model), b in boxes.items():
        with plotting.style():
            fig, ax = plt.subplots(figsize=(6.4, 4.4))
            stable = (maps[loop, model] < 0).astype(float)
            ax.contourf(F, K, stable, levels=[0.5, 1.5], colors=["#cfe3f3"])
            ax.contour(F, K, stable, levels=[0.5], colors=["#3b75af"], linewidths=1.0)
            ok = eq46[loop, model] > 0
            ax.plot(Fe[ok], Ke[ok], "o", color="#2a7f3f", ms=4, label="Eq. (46) passes")
            ax.plot(Fe[~ok], Ke[~ok], "o", mfc="none", color="0.5", ms=4, label="Eq. (46) fails")
            for name, key, ls in _BOX_STYLES:
                k = b[key]
                ax.plot([-k, k, k, -k, -k], [-k, -k, k, k, -k], ls, color="k", lw=1.2,
                        label=f"{name} = {report.num(k, 4)}")
            ax.plot(*zip(*review_points), "x", color="#b8312f", ms=7, label="review points")
            ax.set_xlabel("friction variation δ_f")
            ax.set_ylabel("motor-constant variation δ_k")
            ax.set_title(f"{LOOP_NAMES[loop]} loop, {model}: stable region (shaded), Eq. (46) and μ")
            ax.legend(loc="upper right", fontsize=8)
            plotting.show(fig, P.source)
