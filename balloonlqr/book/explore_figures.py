"""The Bokeh figures of the Explore page, each with the precomputed values its controls switch between.

Each function returns ``(state, model)``: ``state`` goes to ``window.balloonlqrExplore[<figure>]`` (every
grid point's values, and ``selected``, the index of the point shown), ``model`` is the Bokeh layout whose
``Select`` controls run a ``CustomJS`` that looks the new setting up in ``state``.  The plotted data
sources are named (``fig6-source``, ``fig9-source``, ``map-source``, ``envelope-source``) so that a test
can read what is drawn.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LOOP_TITLES", "fig6", "fig9", "stability_map", "envelope"]

from ..studies.explore import STATE_NAMES
from . import report

_STABLE, _UNSTABLE = "#cfe3f3", "#f1c7c1"
#: The azimuth loops as the page names them.
LOOP_TITLES = {"mimo": "MIMO", "siso": "decoupler-only"}

#: A grid value as a control's option and in a command (:func:`balloonlqr.book.report.exact`): two values never
#: share an option, and the command line reads it back exactly.
_g = report.exact


def _layout(controls, plot, info):
    from bokeh.layouts import column, row
    return column(row(*controls), plot, info)


def _select(title: str, options, value: str, name: str, width: int = 170):
    from bokeh.models import Select
    return Select(title=title, options=list(options), value=value, name=name, width=width)


#: The widest a hover tooltip gets, in CSS pixels (and never more than the viewport less a margin).
TOOLTIP_WIDTH = 340


def _tooltip(rows) -> str:
    """A hover tooltip: one line per ``(label, field)``, then the point's rerun command (``@rerun``), wrapped at its
    spaces (and inside a word where one is too long) within :data:`TOOLTIP_WIDTH`, so the tooltip fits on the screen
    wherever the pointer is (issue 30, item 12)."""
    label = 'style="color: #1f6e9c; font-weight: 600"'
    lines = "".join(f"<div><span {label}>{name}</span> {field}</div>" for name, field in rows)
    return (f'<div style="max-width: min({TOOLTIP_WIDTH}px, calc(100vw - 40px)); white-space: normal; '
            f'line-height: 1.35">{lines}<div><span {label}>rerun</span> <code style="white-space: normal; overflow-wrap: anywhere; '
            'font-size: 0.9em">@rerun</code></div></div>')


def _spread(point: dict) -> str:
    """How far the 2 % settling time moves with the band from 1.9 % to 2.1 % (ill-conditioned when it grazes)."""
    s = point.get("settling_time_2pct_spread_s")
    return "" if s is None or s == 0 else f" (moves {report.num(s, 1)} s with the band 1.9–2.1 %)"


def fig6(explore: dict, curves: dict):
    """The Fig. 6 explorer: the step for a pair of weight scales, a command entry and a drive."""
    from bokeh.models import ColumnDataSource, CustomJS, Div
    from bokeh.plotting import figure
    f6, c = explore["fig6"], curves["fig6"]
    i, j = f6["weights"]
    pts = f6["points"]
    keys = ["|".join((_g(p["scale_first"]), _g(p["scale_second"]), p["command_entry"], p["drive"])) for p in pts]
    info = [f"<b>overshoot</b> {p['overshoot_deg']:.3f}° · <b>IAE</b> {p['iae_deg_s']:.2f}°·s · "
            f"<b>2 % settling</b> {report.settling(p['settling_time_s'], unit=' s')}{_spread(p)} · <b>5 % settling"
            f"</b> {report.settling(p['settling_time_5pct_s'], unit=' s')}<br><code>{c['rerun'][k]}</code>"
            for k, p in enumerate(pts)]
    entries = list(dict.fromkeys(p["command_entry"] for p in pts))
    drives = list(dict.fromkeys(p["drive"] for p in pts))
    k0 = keys.index(f"1|1|{entries[0]}|{drives[0]}")
    state = {"t": c["t"], "keys": keys, "angle": c["angle_deg"], "info": info, "selected": k0}
    src = ColumnDataSource({"t": c["t"], "y": c["angle_deg"][k0]}, name="fig6-source")
    ref = ColumnDataSource({"t": c["t"], "y": c["angle_deg"][k0]}, name="fig6-reference")
    p = figure(width=700, height=330, x_axis_label="t (s)", y_axis_label="azimuth ψ (deg)",
               title="MIMO step on the nonlinear plant (Fig. 6)", toolbar_location=None, name="fig6-plot")
    p.line("t", "y", source=ref, color="#888888", line_dash="dashed", legend_label="Table 2 weights (×1, ×1)")
    p.line("t", "y", source=src, color="#1f77b4", line_width=2, legend_label="selected")
    p.legend.location = "bottom_right"
    scales = [_g(s) for s in f6["scales"]]
    a = _select(f"weight on {STATE_NAMES[i]} ×", scales, "1", "fig6-scale-first")
    b = _select(f"weight on {STATE_NAMES[j]} ×", scales, "1", "fig6-scale-second")
    e = _select("command entry", entries, entries[0], "fig6-command-entry")
    d = _select("drive", drives, drives[0], "fig6-drive")
    div = Div(text=info[k0], name="fig6-info", width=700)
    cb = CustomJS(args=dict(src=src, ref=ref, div=div, a=a, b=b, e=e, d=d), code="""
        const S = window.balloonlqrExplore.fig6;
        const k = S.keys.indexOf([a.value, b.value, e.value, d.value].join('|'));
        const k0 = S.keys.indexOf(['1', '1', e.value, d.value].join('|'));
        src.data = {t: S.t, y: S.angle[k]};
        ref.data = {t: S.t, y: S.angle[k0]};
        div.text = S.info[k];
        S.selected = k;""")
    for s in (a, b, e, d):
        s.js_on_change("value", cb)
    return state, _layout((a, b, e, d), p, div)


def fig9(explore: dict, curves: dict):
    """The Figs. 9-10 explorer: σ_min(I + L), σ_min(T) and σ_max(L_p) with the Eq. (46) verdict of a cell."""
    from bokeh.models import ColumnDataSource, CustomJS, Div
    from bokeh.plotting import figure
    cells, c = explore["sv"]["cells"], curves["sv"]
    keys = ["|".join((x["loop_model"], _g(x["friction"]), _g(x["motor_constant"]))) for x in cells]
    info = [f"<b>Eq. (46) {'passes' if x['passed'] else 'fails'}</b>: {_gap(x)} · min σ(I + L) "
            f"{x['min_sv_db']:.2f} dB<br><code>{c['rerun'][k]}</code>" for k, x in enumerate(cells)]
    models = list(dict.fromkeys(x["loop_model"] for x in cells))
    frs = list(dict.fromkeys(_g(x["friction"]) for x in cells))
    mks = list(dict.fromkeys(_g(x["motor_constant"]) for x in cells))
    start = "motor" if "motor" in models else models[0]
    k0 = keys.index(f"{start}|{'1' if '1' in frs else frs[0]}|{'-0.5' if '-0.5' in mks else mks[0]}")
    cv = c["curves"]
    state = {"omega": c["omega"], "keys": keys, "curves": cv, "info": info, "selected": k0}
    src = ColumnDataSource({"w": c["omega"], "rd": cv[k0]["sv_min_return_difference_db"],
                            "T": cv[k0]["sv_min_T_db"], "Lp": cv[k0]["sv_max_Lp_db"]}, name="fig9-source")
    p = figure(width=700, height=330, x_axis_type="log", x_axis_label="ω (rad/s)", y_axis_label="dB",
               title="Fig. 9: σ_min(I + L); Fig. 10: σ_min(T) against σ_max(L_p)", toolbar_location=None,
               name="fig9-plot")
    p.line("w", "rd", source=src, color="#1f77b4", line_width=2, legend_label="σ_min(I + L)")
    p.line("w", "T", source=src, color="#2a7f3f", legend_label="σ_min(T), T = I + L⁻¹")
    p.line("w", "Lp", source=src, color="#b8312f", line_dash="dashed", legend_label="σ_max(L_p), Eq. (51)")
    p.legend.location = "top_left"
    m = _select("loop_model", models, start, "fig9-loop-model", width=230)
    f = _select("friction change", frs, keys[k0].split("|")[1], "fig9-friction")
    k = _select("motor-constant change", mks, keys[k0].split("|")[2], "fig9-motor-constant")
    div = Div(text=info[k0], name="fig9-info", width=700)
    cb = CustomJS(args=dict(src=src, div=div, m=m, f=f, k=k), code="""
        const S = window.balloonlqrExplore.fig9;
        const i = S.keys.indexOf([m.value, f.value, k.value].join('|'));
        const c = S.curves[i];
        src.data = {w: S.omega, rd: c.sv_min_return_difference_db, T: c.sv_min_T_db, Lp: c.sv_max_Lp_db};
        div.text = S.info[i];
        S.selected = i;""")
    for s in (m, f, k):
        s.js_on_change("value", cb)
    return state, _layout((m, f, k), p, div)


def _gap(cell: dict) -> str:
    """The smallest gap of Eq. (46), in words; infinite (stored as ``{"infinite": 1}``) for the unchanged plant."""
    if isinstance(cell["min_gap_db"], dict):
        return "L_p = 0 (the plant unchanged): the test holds at every frequency"
    return (f"smallest gap σ_min(T)/σ_max(L_p) = {cell['min_gap_db']:.2f} dB at {cell['omega_at_min_gap']:.3g} "
            "rad/s")


def _box(k: float) -> tuple[list, list]:
    return [-k, k, k, -k, -k], [-k, -k, k, k, -k]


def stability_map(explore: dict, curves: dict):
    """The stability-map explorer: the stable region of one loop, with its μ, Eq. (46) and exact boxes."""
    from bokeh.models import ColumnDataSource, CustomJS, Div, HoverTool
    from bokeh.plotting import figure
    maps, mr = explore["maps"], curves["maps"]["max_real"]
    fr, mk = np.asarray(maps["friction"]), np.asarray(maps["motor_constant"])
    F, K = (a.ravel().tolist() for a in np.meshgrid(fr, mk, indexing="ij"))
    labels = [f"{LOOP_TITLES[m['loop']]} ({m['loop_model']})" for m in maps["loops"]]
    reruns = curves["maps"]["rerun"]
    points = [[(f"{r} -p friction_variation {_g(f)} -p motor_constant_variation {_g(k)}"
                if m["loop"] == "mimo" else r) for f, k in zip(F, K)] for r, m in zip(reruns, maps["loops"])]
    values = [np.asarray(v).ravel().tolist() for v in mr]
    colours = [[_STABLE if x < 0 else _UNSTABLE for x in v] for v in values]
    boxes = [{"xs": [_box(m[key])[0] for key in ("k_mu", "k_eq46", "k_exact")],
              "ys": [_box(m[key])[1] for key in ("k_mu", "k_eq46", "k_exact")],
              "label": [f"μ box ±{m['k_mu']:.3f}", f"Eq. (46) box ±{m['k_eq46']:.3f}",
                        f"exact box ±{m['k_exact']:.3f}"]} for m in maps["loops"]]
    info = [f"{np.mean(np.asarray(v) < 0):.0%} of the {len(v)} points stable · μ box ±{m['k_mu']:.4f} · "
            f"Eq. (46) box ±{m['k_eq46']:.4f} · exact box ±{m['k_exact']:.4f}<br>the boxes"
            + (" (and, with the point's changes, its max Re λ: hover)" if m["loop"] == "mimo" else
               " (this loop's map is the chapter's figure; its results file keeps the MIMO loop's)")
            + f": <code>{r}</code>" for v, m, r in zip(values, maps["loops"], reruns)]
    k0 = next((n for n, m in enumerate(maps["loops"]) if m["loop"] == "mimo" and m["loop_model"] == "motor"), 0)
    state = {"labels": labels, "max_real": values, "colour": colours, "boxes": boxes, "info": info,
             "rerun": points, "selected": k0}
    wx, wy = float(np.diff(fr).min()), float(np.diff(mk).min())
    src = ColumnDataSource({"x": F, "y": K, "max_real": values[k0], "colour": colours[k0], "rerun": points[k0]},
                           name="map-source")
    bsrc = ColumnDataSource({**boxes[k0], "colour": ["#000000", "#2a7f3f", "#555555"]}, name="map-boxes")
    p = figure(width=640, height=420, x_axis_label="friction change δ_f", y_axis_label="motor-constant change δ_k",
               title="Stable region (blue) of the perturbed loop, and the certified boxes", toolbar_location=None,
               name="map-plot")
    p.rect("x", "y", wx, wy, source=src, fill_color="colour", line_color=None)
    p.multi_line("xs", "ys", source=bsrc, line_color="colour", line_width=2, legend_field="label")
    p.add_tools(HoverTool(tooltips=_tooltip([("δ_f", "@x{0.00}"), ("δ_k", "@y{0.00}"),
                                             ("max Re λ (1/s)", "@max_real")])))
    p.legend.location = "top_right"
    sel = _select("loop", labels, labels[k0], "map-loop", width=300)
    div = Div(text=info[k0], name="map-info", width=640)
    cb = CustomJS(args=dict(src=src, bsrc=bsrc, div=div, sel=sel), code="""
        const S = window.balloonlqrExplore.map;
        const i = S.labels.indexOf(sel.value);
        src.data = Object.assign({}, src.data, {max_real: S.max_real[i], colour: S.colour[i], rerun: S.rerun[i]});
        bsrc.data = Object.assign({}, S.boxes[i], {colour: bsrc.data.colour});
        div.text = S.info[i];
        S.selected = i;""")
    sel.js_on_change("value", cb)
    return state, _layout((sel,), p, div)


def _envelope_maps(pointing: dict) -> list[dict]:
    """Every envelope map of the pointing chapters: the two loops as designed, and each design of chapter 10."""
    env = pointing["06_pointing_accuracy"]["envelope"]
    out = [{"label": f"{loop} (pointing chapter)", "yield": env[f"{loop}_yield"],
            "peak": env.get(f"{loop}_peak_arcsec_median"), "rms": env.get(f"{loop}_rms_arcsec_median"),
            "amplitude": env["amplitude_deg"], "rate": env["balloon_rate_deg_s"],
            "rerun": "balloonlqr run pointing_accuracy -p envelope_amplitudes_deg '[{a}]' "
                     "-p envelope_rates_deg_s '[{r}]'"}
           for loop in ("mimo", "decoupler_only")]
    design = pointing["08_pointing_design"]
    axes = design["parameters"]["notebook"]
    for name, d in design["designs"].items():
        chatters = bool(d.get("friction_feedforward"))
        out.append({"label": f"{name} (pointing-design chapter)", "yield": d["envelope_cell_yield"],
                    "peak": None if chatters else d.get("envelope_peak_arcsec_median"),
                    "rms": None if chatters else d.get("envelope_rms_arcsec_median"),
                    "note": ("its medians are not recorded: with the friction feed-forward the holds chatter, and a "
                             "1e-12 change of the plant moves a cell's median by up to 25 %") if chatters else "",
                    "amplitude": axes["envelope_amplitudes_deg"], "rate": axes["envelope_rates_deg_s"],
                    "rerun": "balloonlqr run pointing_design -p envelope_amplitudes_deg '[{a}]' "
                             "-p envelope_rates_deg_s '[{r}]'"})
    return out


#: What the envelope explorer can colour the cells by: (label, column, log scale).
ENVELOPE_METRICS = (("yield of 0.1°", "yield", False), ("median peak error", "peak", True),
                    ("median rms error", "rms", True))


def _colours(values, lo: float, hi: float, log: bool) -> list:
    """Viridis colours of ``values`` on [lo, hi] (log-spaced with ``log``); grey where a value is missing."""
    from bokeh.palettes import Viridis256
    out = []
    for v in values:
        if v is None:
            out.append("#bbbbbb")
            continue
        x = (np.log10(v) - np.log10(lo)) / (np.log10(hi) - np.log10(lo)) if log else (v - lo) / (hi - lo)
        out.append(Viridis256[int(np.clip(round(x * 255), 0, 255))])
    return out


def envelope(pointing: dict):
    """The pointing-envelope explorer: each cell's yield of 0.1°, median rms and peak error, for a map."""
    from bokeh.models import ColumnDataSource, CustomJS, Div, HoverTool
    from bokeh.plotting import figure
    maps = _envelope_maps(pointing)
    cols = []
    for m in maps:
        a, r = np.asarray(m["amplitude"], dtype=float), np.asarray(m["rate"], dtype=float)
        A, R = (x.ravel() for x in np.meshgrid(np.arange(a.size), np.arange(r.size), indexing="ij"))
        cell = lambda key: (np.asarray(m[key], dtype=float).ravel().tolist()           # noqa: E731
                            if m[key] is not None else [None] * A.size)
        text = lambda key: ["not recorded" if v is None else report.sig(v, 2) for v in cell(key)]  # noqa: E731
        cols.append({"i": A.tolist(), "j": R.tolist(), "amplitude": a[A].tolist(), "rate": r[R].tolist(),
                     "yield": cell("yield"), "peak": cell("peak"), "rms": cell("rms"),
                     "peak_text": text("peak"), "rms_text": text("rms"),
                     "rerun": [m["rerun"].format(a=_g(a[x]), r=_g(r[y])) for x, y in zip(A, R)],
                     "note": [m.get("note", "")] * int(A.size)})
    ranges = {}
    for _, key, log in ENVELOPE_METRICS:
        vals = [v for c in cols for v in c[key] if v is not None]
        ranges[key] = (0.0, 1.0) if not log else (min(vals), max(vals)) if vals else (1.0, 10.0)
        for c in cols:
            c[f"colour_{key}"] = _colours(c[key], *ranges[key], log)
    for c in cols:
        c["colour"] = list(c["colour_yield"])
    if any(m["amplitude"] != maps[0]["amplitude"] or m["rate"] != maps[0]["rate"] for m in maps):
        raise ValueError("the pointing chapters' envelope maps have different axes (envelope_amplitudes_deg, "
                         "envelope_rates_deg_s): the envelope explorer draws them on one set of axes")
    labels = [m["label"] for m in maps]
    legends = {key: (f"colour: {label}, from {report.sig(ranges[key][0], 2)} (purple) to "
                     f"{report.sig(ranges[key][1], 2)} (yellow)"
                     + (" arcsec, log scale; 0.1° is 360 arcsec" if log else ""))
               for label, key, log in ENVELOPE_METRICS}
    state = {"labels": labels, "cells": cols, "metrics": [label for label, _, _ in ENVELOPE_METRICS],
             "columns": [key for _, key, _ in ENVELOPE_METRICS], "legends": legends, "selected": 0}
    src = ColumnDataSource(cols[0], name="envelope-source")
    a0, r0 = maps[0]["amplitude"], maps[0]["rate"]
    p = figure(width=640, height=420, x_axis_label="balloon rate Ω_B (deg/s)",
               y_axis_label="torsion amplitude a (deg)", toolbar_location=None,
               title="The hold in each cell (hover: the cell's numbers and its rerun command)", name="envelope-plot")
    p.rect("j", "i", 0.95, 0.95, source=src, fill_color="colour", line_color=None)
    p.xaxis.ticker, p.yaxis.ticker = list(range(len(r0))), list(range(len(a0)))
    p.xaxis.major_label_overrides = {k: _g(v) for k, v in enumerate(r0)}
    p.yaxis.major_label_overrides = {k: _g(v) for k, v in enumerate(a0)}
    p.add_tools(HoverTool(tooltips=_tooltip([("a (deg)", "@amplitude"), ("Ω_B (deg/s)", "@rate"), ("yield", "@yield"),
                                             ("median peak (arcsec)", "@peak_text"),
                                             ("median rms (arcsec)", "@rms_text")])))
    sel = _select("design or loop", labels, labels[0], "envelope-map", width=300)
    metric = _select("colour by", state["metrics"], state["metrics"][0], "envelope-metric", width=200)
    state["info"] = [_envelope_info(c) for c in cols]
    state["aria"] = ("Pointing-envelope explorer. " + " ".join(f"{m['label']}: {_envelope_info(c)}"
                                                               for m, c in zip(maps, cols))
                     + " Precomputed over this grid; values between grid points are not interpolated.")
    div = Div(text=f"{state['info'][0]}<br>{legends['yield']}", name="envelope-info", width=640)
    cb = CustomJS(args=dict(src=src, div=div, sel=sel, metric=metric), code="""
        const S = window.balloonlqrExplore.envelope;
        const i = S.labels.indexOf(sel.value);
        const key = S.columns[S.metrics.indexOf(metric.value)];
        src.data = Object.assign({}, S.cells[i], {colour: S.cells[i]['colour_' + key]});
        div.text = S.info[i] + '<br>' + S.legends[key];
        S.selected = i;""")
    sel.js_on_change("value", cb)
    metric.js_on_change("value", cb)
    return state, _layout((sel, metric), p, div)


def _envelope_info(col: dict) -> str:
    """A map's headline numbers: how many cells meet 0.1° with every seed, and with none."""
    y = np.asarray(col["yield"], dtype=float)
    note = f" ({col['note'][0]})" if col["note"] and col["note"][0] else ""
    return (f"{int((y == 1).sum())} of the {y.size} cells meet 0.1° with every seed; {int((y == 0).sum())} with "
            f"none{note}.")
