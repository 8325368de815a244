"""The Explore page: four figures of the source chapters, precomputed over stated grids for a reader to
switch between in the browser, offline.

* the Fig. 6 step over scales of the two largest Table 2 weights, command entries and drives (the
  time-response chapter's run, batched: :func:`balloonlqr.studies.explore.fig6_grid`);
* Figs. 9 and 10 with the Eq. (46) verdict for each MIMO loop model and Sec. V variation (the
  singular-value chapter's analysis on a grid of ``sv_n_omega`` frequencies);
* the stability maps with their Eq. (46), μ and exact boxes, loop by loop;
* the pointing envelopes, read from the pointing chapters' results files when the page is rendered.

The chapter writes ``11_explore.json`` (every grid point's figures of merit, compared by ``verify``) and
``11_explore_curves.json.gz`` beside it (the curves the page plots).  The page itself is drawn when the book
is rendered (:mod:`balloonlqr.book.explore_page`): the notebook shows each figure's text alternative and
the place where the figure goes.
"""

from __future__ import annotations

import gzip
import json
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from ..book import explore_page, report, results
from ..book.explore_figures import LOOP_TITLES
from ..design import robustness as rb, stability
from ..sim import closed_loop
from ..studies import explore
from . import singular_values, time_responses
from ..model.params import BalloonParams
from .base import ParameterError, WeightParams, param, plant_params
from .bounds import check_count

__all__ = ["Params", "Explore", "compute", "CURVES_SUFFIX", "FIGURES", "rerun_fig6", "rerun_sv", "rerun_map"]

#: Suffix of the curves file written beside the results JSON (gzipped JSON, so that ``verify``, which reads every
#: ``*.json`` of a folder as a results file, leaves it alone; written with no time stamp, so byte for byte the same).
CURVES_SUFFIX = "_curves.json.gz"

#: The page's figures: id -> title.
FIGURES = {"fig6": "Fig. 6 explorer: the MIMO step", "fig9": "Figs. 9-10 explorer: return difference and Eq. (46)",
           "map": "Stability-map explorer", "envelope": "Pointing-envelope explorer"}

#: Significant digits of the curves file (the page's plotted values; the results file keeps its own).
CURVE_DIGITS = 5


def _subset(choices):
    """A validator of a list of distinct values among ``choices``."""
    def check(name, value):
        v = list(value) if isinstance(value, (list, tuple)) else None
        if not v or any(x not in choices for x in v) or len(set(v)) != len(v):
            raise ValueError(f"{name} = {value!r}: must be a list of distinct values among {list(choices)}")
        return v
    return check


def _variations(parameter: str):
    """A validator of 1 to 9 distinct relative changes of ``parameter`` (``"friction"`` or ``"motor_constant"``),
    among them 0, each one that :meth:`BalloonParams.varied` accepts (the singular-value chapter's check)."""
    one = BalloonParams()

    def check(name, value):
        v = list(value) if isinstance(value, (list, tuple)) else None
        if not v or len(v) > 9 or 0.0 not in v or len(set(v)) != len(v):
            raise ValueError(f"{name} = {value!r}: must be 1 to 9 distinct relative changes, among them 0 (nominal)")
        for x in v:
            try:
                one.varied(**{parameter: x})
            except ValueError as exc:
                raise ValueError(f"{name} = {value!r}: {x!r}: {exc}") from None
        return v
    return check


def _scales(name, value):
    """Two to nine scales (:func:`balloonlqr.studies.explore.check_scales`): the Fig. 6 grid is their square."""
    v = explore.check_scales(name, value)
    if len(v) > 9:
        raise ValueError(f"{name} = {value!r}: at most 9 scales (the grid is their square)")
    return v


@dataclass(frozen=True)
class Params(WeightParams):
    """The Explore page's grids."""

    stem: ClassVar[str] = "11_explore"
    fig6_scales: list[float] = param([0.25, 0.5, 1.0, 2.0, 4.0], "factors of each of the two largest MIMO state "
                                     "weights (Fig. 6 explorer)", check=_scales)
    fig6_command_entries: list[str] = param(list(closed_loop.COMMAND_ENTRIES), "command entries of the Fig. 6 "
                                            "explorer", check=_subset(closed_loop.COMMAND_ENTRIES))
    fig6_drives: list[str] = param(list(closed_loop.DRIVES), "drives of the Fig. 6 explorer",
                                   check=_subset(closed_loop.DRIVES))
    fig6_every: int = param(10, "keep every n-th sample of the Fig. 6 curves", check=check_count(1, 100))
    sv_frictions: list[float] = param([-1.0, 0.0, 1.0], "friction changes of the Figs. 9-10 explorer (Sec. V: P "
                                      "+100 %, M -100 %)", check=_variations("friction"))
    sv_motor_constants: list[float] = param([-0.5, 0.0, 0.5], "motor-constant changes of the Figs. 9-10 explorer "
                                            "(P -50 %, M +50 %)", check=_variations("motor_constant"))
    sv_n_omega: int = param(400, "frequencies of the Figs. 9-10 explorer, log-spaced over the singular-value "
                            "chapter's range", check=check_count(50, 4000))
    stability_map_friction: list[float] = param([-1.0, 4.0, 26], "friction changes of the stability-map explorer: "
                                                "[start, stop, points]")
    stability_map_motor_constant: list[float] = param([-0.99, 2.01, 31], "motor-constant changes of the "
                                                      "stability-map explorer: [start, stop, points]")

    def validate(self) -> None:
        """The stability-map axes are grids the singular-value chapter accepts, of 3 to 101 points each."""
        stability.variation_grid(self.stability_map_friction, self.stability_map_motor_constant)
        for name in ("stability_map_friction", "stability_map_motor_constant"):
            n = getattr(self, name)[2]
            if not 3 <= n <= 101:
                raise ParameterError(f"{name}[2] = {n!r}: must be from 3 to 101 points")


def _vector(values) -> str:
    return "'[" + ", ".join(report.exact(v) for v in values) + "]'"


def _weights(P: Params, loop: str, Q=None) -> str:
    """The ``-p <loop>_Q_diag … -p <loop>_R_diag …`` options of the weights a grid point was computed with."""
    q, r = P.weights[loop]
    return f"-p {loop}_Q_diag {_vector(q if Q is None else Q)} -p {loop}_R_diag {_vector(r)}"


def rerun_fig6(P: Params, point: dict) -> str:
    """The command that reproduces one Fig. 6 grid point with the time-response chapter."""
    return (f"balloonlqr run time_responses {_weights(P, 'mimo', point['Q_diag'])} "
            f"-p command_entry {point['command_entry']} -p drive {point['drive']}")


def rerun_sv(P: Params, cell: dict) -> str:
    """The command that reproduces one Figs. 9-10 cell with the singular-value chapter."""
    return (f"balloonlqr run singular_values {_weights(P, 'mimo')} -p n_omega {P.sv_n_omega} "
            f"-p loop_model {cell['loop_model']} -p friction_variation {report.exact(cell['friction'])} "
            f"-p motor_constant_variation {report.exact(cell['motor_constant'])}")


def rerun_map(P: Params, loop: str, loop_model: str) -> str:
    """The command that gives one stability map's boxes (``mu.k_*``) and, with ``friction_variation`` and
    ``motor_constant_variation`` added, a MIMO point's ``perturbed_max_real_eigenvalue``; the decoupler-only
    loop's map is the chapter's figure (its results file keeps the MIMO loop's)."""
    fr, mk = P.stability_map_friction, P.stability_map_motor_constant
    model = f" -p loop_model {loop_model}" if loop == "mimo" else ""
    return (f"balloonlqr run singular_values {_weights(P, 'mimo')} {_weights(P, 'siso')}{model} "
            f"-p map_friction {_vector(fr[:2])[:-2]}, {int(fr[2])}]' "
            f"-p map_motor_constant {_vector(mk[:2])[:-2]}, {int(mk[2])}]'")


@dataclass
class Explore:
    """The grids of the page (:func:`compute`)."""

    P: Params
    fig6: dict
    sv: dict
    maps: dict
    tr: time_responses.Params
    svp: singular_values.Params
    tr_plant: object
    sv_plant: object

    def nominal_fig6(self) -> dict:
        """The grid point of the paper's weights, with the time-response chapter's entry and drive if the grid
        has them (else its first)."""
        entries, drives = self.P.fig6_command_entries, self.P.fig6_drives
        entry = self.tr.command_entry if self.tr.command_entry in entries else entries[0]
        drive = self.tr.drive if self.tr.drive in drives else drives[0]
        return next(p for p in self.fig6["points"] if p["scale_first"] == 1.0 and p["scale_second"] == 1.0
                    and p["command_entry"] == entry and p["drive"] == drive)

    # -- the text alternatives the notebook shows

    def fig6_text(self) -> str:
        """The Fig. 6 explorer's caption: its grid, the range of the overshoot, the paper's point."""
        pts, (i, j) = self.fig6["points"], self.fig6["weights"]
        ov = [p["overshoot_deg"] for p in pts]
        nom = self.nominal_fig6()
        unsettled = sum(p["settling_time_s"] is None for p in pts)
        spread = nom["settling_time_2pct_spread_s"]
        moves = "" if spread is None else f" (it moves by {report.num(spread, 1)} s with the band from 1.9 % to 2.1 %)"
        return (f"**{FIGURES['fig6']}.** {len(pts)} runs precomputed: the weights on "
                f"{explore.STATE_NAMES[i]} and {explore.STATE_NAMES[j]} each scaled by "
                f"{', '.join('×' + report.sig(s) for s in self.P.fig6_scales)}, command entry "
                f"{' | '.join(self.P.fig6_command_entries)}, drive {' | '.join(self.P.fig6_drives)}. Overshoot ranges "
                f"from {min(ov):.2f}° to {max(ov):.2f}° over the grid; at the paper's weights ({nom['command_entry']} "
                f"entry, {nom['drive']} drive) it is {nom['overshoot_deg']:.2f}°, the IAE {nom['iae_deg_s']:.1f}°·s "
                f"and the 2 % settling time {report.settling(nom['settling_time_s'])} s{moves}. {unsettled} of the "
                f"runs do not settle within {self.tr.mimo_duration_s:g} s. " + _NOT_INTERPOLATED)

    def sv_text(self) -> str:
        """The Figs. 9-10 explorer's caption: its grid and how many cells pass Eq. (46)."""
        cells = self.sv["cells"]
        passed = sum(c["passed"] for c in cells)
        return (f"**{FIGURES['fig9']}.** {len(cells)} cells precomputed: loop model × friction change "
                f"{', '.join(f'{f:+.0%}' for f in self.P.sv_frictions)} × motor-constant change "
                f"{', '.join(f'{k:+.0%}' for k in self.P.sv_motor_constants)}, each on {self.P.sv_n_omega} "
                f"frequencies from {self.svp.omega_min:g} to {self.svp.omega_max:g} rad/s. Eq. (46) passes in "
                f"{passed} of the {len(cells)} cells. " + _NOT_INTERPOLATED)

    def map_text(self) -> str:
        """The stability-map explorer's caption: its grid and each loop's three boxes."""
        parts = [f"{LOOP_TITLES[m['loop']]} ({m['loop_model']}): μ box ±{m['k_mu']:.3f}, Eq. (46) box "
                 f"±{m['k_eq46']:.3f}, exact box ±{m['k_exact']:.3f}" for m in self.maps["loops"]]
        fr, mk = self.maps["friction"], self.maps["motor_constant"]
        return (f"**{FIGURES['map']}.** The largest real part of the perturbed closed loop's eigenvalues on "
                f"{len(fr)} × {len(mk)} friction and motor-constant changes ({fr[0]:+.0%} to {fr[-1]:+.0%}, "
                f"{mk[0]:+.0%} to {mk[-1]:+.0%}), for each loop, with its certified boxes: " + "; ".join(parts)
                + ". " + _NOT_INTERPOLATED)

    def show(self, figure: str) -> None:
        """A figure's text alternative, then the place where the book draws it (:mod:`balloonlqr.book.explore_page`)."""
        text = {"fig6": self.fig6_text, "fig9": self.sv_text, "map": self.map_text, "envelope": _envelope_text}[figure]()
        report.show(text)
        display_html(explore_page.placeholder(figure, text.replace("**", "")))

    # -- the files

    def record(self) -> dict:
        """The results record of ``11_explore.json``: every grid point's figures, no curves."""
        fig6 = [{k: v for k, v in p.items() if k != "angle_deg"} for p in self.fig6["points"]]
        cells = [{k: v for k, v in c.items() if not k.startswith("sv_")} for c in self.sv["cells"]]
        maps = [{**{k: v for k, v in m.items() if k != "max_real"},
                 "stable_fraction": float(np.mean(np.asarray(m["max_real"]) < 0))} for m in self.maps["loops"]]
        return {"fig6": {"weights": self.fig6["weights"], "scales": self.fig6["scales"], "points": fig6},
                "sv": {"n_omega": self.P.sv_n_omega, "cells": cells},
                "maps": {"friction": self.maps["friction"], "motor_constant": self.maps["motor_constant"],
                         "loops": maps},
                "curves_file": f"{self.P.stem}{CURVES_SUFFIX}",
                "parameters": {"notebook": self.P.record(), "plant": self.tr_plant.as_dict(),
                               "singular_values_plant": self.sv_plant.as_dict()}}

    def curves(self) -> dict:
        """What the page plots, rounded to :data:`CURVE_DIGITS` significant digits (None where a curve is
        -∞ dB: σ_max(L_p) of the unchanged plant, whose L_p is 0)."""
        r = lambda a: [float(f"{x:.{CURVE_DIGITS}g}") if np.isfinite(x) else None            # noqa: E731
                       for x in np.asarray(a, dtype=float).ravel()]
        return {"fig6": {"t": r(self.fig6["t"]), "angle_deg": [r(p["angle_deg"]) for p in self.fig6["points"]],
                         "rerun": [rerun_fig6(self.P, p) for p in self.fig6["points"]]},
                "sv": {"omega": r(self.sv["omega"]),
                       "curves": [{k: r(c[k]) for k in ("sv_min_return_difference_db", "sv_min_T_db", "sv_max_Lp_db")}
                                  for c in self.sv["cells"]],
                       "rerun": [rerun_sv(self.P, c) for c in self.sv["cells"]]},
                "maps": {"max_real": [[r(row) for row in np.asarray(m["max_real"])] for m in self.maps["loops"]],
                         "rerun": [rerun_map(self.P, m["loop"], m["loop_model"]) for m in self.maps["loops"]]}}

    def save(self, directory=".") -> None:
        """Write ``11_explore.json`` and the curves file beside it."""
        name = f"{self.P.stem}{CURVES_SUFFIX}"
        data = gzip.compress((json.dumps(self.curves(), separators=(",", ":"), allow_nan=False) + "\n").encode(),
                             mtime=0)
        results.atomic_write(Path(directory) / name, lambda tmp: Path(tmp).write_bytes(data))
        path = results.save(self.P.stem, self.record(), directory)
        print(f"wrote {path.name} and {name}")


def display_html(html: str) -> None:
    """Show raw HTML in the notebook (the figure's container and scripts)."""
    from IPython.display import HTML, display
    display(HTML(html))


def _envelope_text() -> str:
    return (f"**{FIGURES['envelope']}.** The yield of 0.1° in each cell of the envelope maps of the two pointing "
            "chapters, with each cell's median rms and peak error over its seeds, read from their results files "
            "(06_pointing_accuracy.json, 10_pointing_design.json) when the book is rendered; the figure's label and "
            "caption then give each map's headline numbers. " + _NOT_INTERPOLATED)


_NOT_INTERPOLATED = ("Precomputed over this grid; values between grid points are not interpolated. The page "
                     "shows the command that reproduces each point.")


def compute(P: Params) -> Explore:
    """Every grid of the page, with the source chapters' default runs around the varied parameters."""
    tr, svp = time_responses.Params(), singular_values.Params()
    params = plant_params(tr, time_responses.ASSUMED_FIELDS)
    Q, R = P.weights["mimo"]
    fig6 = explore.fig6_grid(params, Q, R, scales=P.fig6_scales, entries=P.fig6_command_entries,
                             drives=P.fig6_drives, command_deg=tr.command_deg, flywheel_rpm=tr.flywheel_rpm,
                             t_final=tr.mimo_duration_s, dt=tr.dt, sampling=tr.sampling, every=P.fig6_every)
    sv_params = plant_params(svp)
    omega = rb.frequency_grid(svp.omega_min, svp.omega_max, P.sv_n_omega)
    sv = explore.return_difference_grid(sv_params, Q, R, frictions=P.sv_frictions,
                                        motor_constants=P.sv_motor_constants, omega=omega)
    fr, mk = stability.variation_grid(P.stability_map_friction, P.stability_map_motor_constant)
    loops_models = [("mimo", m) for m in ("design", "motor", "design_gains_on_motor")] + [("siso", svp.loop_model)]
    maps = explore.stability_maps(sv_params, P.weights, loops_models, friction=fr, motor_constant=mk,
                                  omega=rb.frequency_grid(svp.omega_min, svp.omega_max, svp.n_omega),
                                  mu_omega=stability.per_decade_grid(svp.omega_min, svp.omega_max,
                                                                     svp.mu_points_per_decade),
                                  complex_fraction=svp.mu_complex_fraction)
    return Explore(P, fig6, sv, maps, tr, svp, params, sv_params)
