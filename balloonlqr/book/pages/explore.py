"""The Explore page's captions, figure places, rerun commands and curves file (notebook ``09_explore``).

Each figure is shown in the notebook as its caption (its text alternative, from the grid's results) and the
place where the book draws it when rendered (:func:`balloonlqr.book.explore_page.placeholder`).  The curves
file (:func:`curves`) holds what the page plots, with the ``balloonlqr run`` command that reproduces each
grid point.  ``fig6``, ``sv`` and ``maps`` are the grids of :mod:`balloonlqr.studies.explore`.
"""

from __future__ import annotations

import numpy as np

from ...studies import explore as grids
from .. import explore_page, report
from ..explore_figures import LOOP_TITLES

__all__ = ["FIGURES", "CURVE_DIGITS", "rerun_fig6", "rerun_sv", "rerun_map", "nominal_fig6", "fig6", "fig9",
           "stability_map", "envelope", "curves"]

#: The page's figures: id -> title.
FIGURES = {"fig6": "Fig. 6 explorer: the MIMO step", "fig9": "Figs. 9-10 explorer: return difference and Eq. (46)",
           "map": "Stability-map explorer", "envelope": "Pointing-envelope explorer"}

#: Significant digits of the curves file (the page's plotted values; the results file keeps its own).
CURVE_DIGITS = 5


# -- the commands that reproduce a grid point


def _vector(values) -> str:
    return "'[" + ", ".join(report.exact(v) for v in values) + "]'"


def _weights(P, loop: str, Q=None) -> str:
    """The ``-p <loop>_Q_diag … -p <loop>_R_diag …`` options of the weights a grid point was computed with."""
    q, r = P.weights[loop]
    return f"-p {loop}_Q_diag {_vector(q if Q is None else Q)} -p {loop}_R_diag {_vector(r)}"


def rerun_fig6(P, point: dict) -> str:
    """The command that reproduces one Fig. 6 grid point with the time-response chapter."""
    return (f"balloonlqr run time_responses {_weights(P, 'mimo', point['Q_diag'])} "
            f"-p command_entry {point['command_entry']} -p drive {point['drive']}")


def rerun_sv(P, cell: dict) -> str:
    """The command that reproduces one Figs. 9-10 cell with the singular-value chapter."""
    return (f"balloonlqr run singular_values {_weights(P, 'mimo')} -p n_omega {P.sv_n_omega} "
            f"-p loop_model {cell['loop_model']} -p friction_variation {report.exact(cell['friction'])} "
            f"-p motor_constant_variation {report.exact(cell['motor_constant'])}")


def rerun_map(P, loop: str, loop_model: str) -> str:
    """The command that gives one stability map's boxes (``mu.k_*``) and, with ``friction_variation`` and
    ``motor_constant_variation`` added, a MIMO point's ``perturbed_max_real_eigenvalue``; the decoupler-only
    loop's map is the chapter's figure (its results file keeps the MIMO loop's)."""
    fr, mk = P.stability_map_friction, P.stability_map_motor_constant
    model = f" -p loop_model {loop_model}" if loop == "mimo" else ""
    return (f"balloonlqr run singular_values {_weights(P, 'mimo')} {_weights(P, 'siso')}{model} "
            f"-p map_friction {_vector(fr[:2])[:-2]}, {int(fr[2])}]' "
            f"-p map_motor_constant {_vector(mk[:2])[:-2]}, {int(mk[2])}]'")


# -- the figures' captions and places


def _show(P, figure: str, caption: str) -> None:
    """Show a figure's caption (stamped with ``P.source``), then the place where the book draws it, labelled with
    the caption."""
    from IPython.display import HTML, display
    report.show(caption, P.source)
    display(HTML(explore_page.placeholder(figure, caption.replace("**", ""))))


def nominal_fig6(P, fig6_grid: dict, tr) -> dict:
    """The grid point of the paper's weights, with the time-response chapter's (``tr``) entry and drive if the
    grid has them (else its first)."""
    entries, drives = P.fig6_command_entries, P.fig6_drives
    entry = tr.command_entry if tr.command_entry in entries else entries[0]
    drive = tr.drive if tr.drive in drives else drives[0]
    return next(p for p in fig6_grid["points"] if p["scale_first"] == 1.0 and p["scale_second"] == 1.0
                and p["command_entry"] == entry and p["drive"] == drive)


def fig6(P, fig6_grid: dict, tr) -> None:
    """The Fig. 6 explorer: its grid, the range of the overshoot, the paper's point (``tr``: the time-response
    chapter's parameters)."""
    pts, (i, j) = fig6_grid["points"], fig6_grid["weights"]
    ov = [p["overshoot_deg"] for p in pts]
    nom = nominal_fig6(P, fig6_grid, tr)
    unsettled = sum(p["settling_time_s"] is None for p in pts)
    spread = nom["settling_time_2pct_spread_s"]
    moves = "" if spread is None else f" (it moves by {report.num(spread, 1)} s with the band from 1.9 % to 2.1 %)"
    _show(P, "fig6", f"**{FIGURES['fig6']}.** {len(pts)} runs precomputed: the weights on {grids.STATE_NAMES[i]} "
          f"and {grids.STATE_NAMES[j]} each scaled by {', '.join('×' + report.sig(s) for s in P.fig6_scales)}, "
          f"command entry {' | '.join(P.fig6_command_entries)}, drive {' | '.join(P.fig6_drives)}. Overshoot ranges "
          f"from {min(ov):.2f}° to {max(ov):.2f}° over the grid; at the paper's weights ({nom['command_entry']} "
          f"entry, {nom['drive']} drive) it is {nom['overshoot_deg']:.2f}°, the IAE {nom['iae_deg_s']:.1f}°·s and "
          f"the 2 % settling time {report.settling(nom['settling_time_s'])} s{moves}. {unsettled} of the runs do "
          f"not settle within {tr.mimo_duration_s:g} s.")


def fig9(P, sv: dict, svp) -> None:
    """The Figs. 9-10 explorer: its grid and how many cells pass Eq. (46) (``svp``: the singular-value chapter's
    parameters, for the frequency range)."""
    cells = sv["cells"]
    passed = sum(c["passed"] for c in cells)
    _show(P, "fig9", f"**{FIGURES['fig9']}.** {len(cells)} cells precomputed: loop model × friction change "
          f"{', '.join(f'{f:+.0%}' for f in P.sv_frictions)} × motor-constant change "
          f"{', '.join(f'{k:+.0%}' for k in P.sv_motor_constants)}, each on {P.sv_n_omega} frequencies from "
          f"{svp.omega_min:g} to {svp.omega_max:g} rad/s. Eq. (46) passes in {passed} of the {len(cells)} cells.")


def stability_map(P, maps: dict) -> None:
    """The stability-map explorer: its grid and each loop's μ, Eq. (46) and exact boxes."""
    parts = [f"{LOOP_TITLES[m['loop']]} (`{m['loop_model']}`): μ box ±{m['k_mu']:.3f}, Eq. (46) box "
             f"±{m['k_eq46']:.3f}, exact box ±{m['k_exact']:.3f}" for m in maps["loops"]]
    fr, mk = maps["friction"], maps["motor_constant"]
    _show(P, "map", f"**{FIGURES['map']}.** The largest real part of the perturbed closed loop's eigenvalues on "
          f"{len(fr)} × {len(mk)} friction and motor-constant changes ({fr[0]:+.0%} to {fr[-1]:+.0%}, "
          f"{mk[0]:+.0%} to {mk[-1]:+.0%}), for each loop, with its certified boxes: " + "; ".join(parts) + ".")


def envelope(P) -> None:
    """The place of the pointing-envelope explorer, whose data and text alternative come from the pointing
    chapters' results files when the book is rendered (:func:`balloonlqr.book.explore_figures.envelope`)."""
    _show(P, "envelope", f"**{FIGURES['envelope']}.**")


# -- the curves file


def curves(P, fig6_grid: dict, sv: dict, maps: dict) -> dict:
    """What the page plots, rounded to :data:`CURVE_DIGITS` significant digits (None where a curve is -∞ dB:
    σ_max(L_p) of the unchanged plant, whose L_p is 0), with every point's rerun command."""
    r = lambda a: [float(f"{x:.{CURVE_DIGITS}g}") if np.isfinite(x) else None                # noqa: E731
                   for x in np.asarray(a, dtype=float).ravel()]
    return {"fig6": {"t": r(fig6_grid["t"]), "angle_deg": [r(p["angle_deg"]) for p in fig6_grid["points"]],
                     "rerun": [rerun_fig6(P, p) for p in fig6_grid["points"]]},
            "sv": {"omega": r(sv["omega"]),
                   "curves": [{k: r(c[k]) for k in ("sv_min_return_difference_db", "sv_min_T_db", "sv_max_Lp_db")}
                              for c in sv["cells"]],
                   "rerun": [rerun_sv(P, c) for c in sv["cells"]]},
            "maps": {"max_real": [[r(row) for row in np.asarray(m["max_real"])] for m in maps["loops"]],
                     "rerun": [rerun_map(P, m["loop"], m["loop_model"]) for m in maps["loops"]]}}
