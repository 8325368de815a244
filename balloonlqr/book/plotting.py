"""One figure style for the whole book.

Every figure is drawn inside :func:`style` so that fonts, sizes, grids and
line colours agree across chapters.  Axes carry the paper's units (degrees,
rpm, seconds, rad/s).
"""

from __future__ import annotations

import contextlib
import re

import numpy as np

from .. import lazy

mpl = lazy.module("matplotlib")  # executed at first use (balloonlqr.lazy)
plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["RC", "style", "eigenvalue_map", "singular_value_plot", "response_plot", "show", "stamp", "check_layout",
           "display_scale", "figure_title", "WIDTH", "MIN_FONT_PT", "LayoutWarning",
           "pointing_hold_figure", "pointing_drive_figure", "budget_figure", "windup_figure", "envelope_figure"]

#: Matplotlib settings shared by every figure.  ``svg.hashsalt`` and a fixed
#: figure DPI keep saved images byte-identical between builds.
RC = {
    "figure.figsize": (6.4, 4.0),
    "figure.dpi": 100,
    "savefig.dpi": 100,
    "font.size": 10,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
    "lines.linewidth": 1.6,
    "axes.prop_cycle": mpl.cycler(
        color=["#1f4e79", "#c0392b", "#2e8b57", "#8e44ad", "#d68910", "#566573"]
    ),
    "svg.hashsalt": "balloonlqr",
}


@contextlib.contextmanager
def style():
    """Context manager applying :data:`RC`."""
    with mpl.rc_context(RC):
        yield


def eigenvalue_map(ax, computed, printed=None, *, label="computed", printed_label="paper (Table 2)"):
    """Plot s-plane eigenvalues: computed as crosses, printed as open circles.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    computed : array_like of complex
    printed : array_like of complex, optional
    """
    computed = np.asarray(computed, dtype=complex)
    ax.plot(computed.real, computed.imag, "x", ms=8, mew=1.8, label=label)
    if printed is not None:
        printed = np.asarray(printed, dtype=complex)
        ax.plot(printed.real, printed.imag, "o", mfc="none", ms=11, mew=1.2, label=printed_label)
    ax.axvline(0.0, color="0.5", lw=0.8)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel("real part (rad/s)")
    ax.set_ylabel("imaginary part (rad/s)")
    ax.legend(loc="best")
    return ax




def singular_value_plot(ax, omega, sv, *, label, which="all", mark_min=False, **kw):
    """Singular values in dB against frequency (rad/s, log scale).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    omega : array_like
        Frequencies, rad/s.
    sv : ndarray (nω, m)
        Singular values, descending.
    label : str
    which : {"all", "min", "max"}
        Plot every singular value, or only the smallest or the largest.
    mark_min : bool
        Mark the minimum of the smallest singular value.
    """
    sv = np.asarray(sv)
    cols = {"all": range(sv.shape[1]), "min": [sv.shape[1] - 1], "max": [0]}[which]
    line = None
    for i, c in enumerate(cols):
        (line,) = ax.semilogx(omega, 20 * np.log10(sv[:, c]), label=label if i == 0 else None,
                              color=None if line is None else line.get_color(), **kw)
    if mark_min:
        k = int(np.argmin(sv[:, -1]))
        smin_db = 20 * np.log10(sv[k, -1])
        ax.plot(omega[k], smin_db, "v", color=line.get_color(), ms=8)
        ax.annotate(f"min {smin_db:.2f} dB at {omega[k]:.3f} rad/s", (omega[k], smin_db),
                    textcoords="offset points", xytext=(10, 12), fontsize=9)
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel("singular value (dB)")
    return ax


def response_plot(ax, t, curves, *, ylabel, title=None, styles=("-", "--", ":", "-.")):
    """Time responses, one labelled curve per entry of ``curves`` (label -> values).

    Time in seconds on the x axis, the quantity in the paper's units on the y axis.
    """
    for i, (label, y) in enumerate(curves.items()):
        ax.plot(t, y, styles[i % len(styles)], label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.legend(loc="best")
    return ax


def response_panels(t, panels: dict, *, ylabel: str, title: str, level=None, figsize=None):
    """Side-by-side responses: one axis per entry of ``panels`` (panel title -> curves), shared y.

    ``level`` draws a grey line (the command) on every panel.  Returns the figure.
    """
    fig, axes = plt.subplots(1, len(panels), figsize=figsize or (WIDTH, 3.6), sharey=True)
    for ax, (name, curves) in zip(np.atleast_1d(axes), panels.items()):
        response_plot(ax, t, curves, ylabel=ylabel, title=name)
        if level is not None:
            ax.axhline(level, color="0.5", lw=0.8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


class LayoutWarning(UserWarning):
    """A figure whose texts overlap or are too small (:func:`check_layout`)."""


def show(fig, source: str):
    """Stamp ``source`` (see :func:`balloonlqr.book.report.provenance_line`) in a strip of its own at the foot of
    ``fig`` (:func:`stamp`), check the layout (:func:`check_layout`) and display it.

    A figure that does not lay out is still shown, with a :class:`LayoutWarning` in the cell's output: a rerun
    at unusual parameters must not fail over crowded labels.  The book's own figures carry no such warning
    (``tests/test_figure_layout.py`` reads every executed chapter, and nbval compares every output).
    """
    import warnings

    fit_ticks(fig)
    stamp(fig, source)
    try:
        check_layout(fig)
    except ValueError as exc:
        warnings.warn(str(exc), LayoutWarning, stacklevel=2)
    plt.show()


# -- the layout: the provenance strip, the smallest text, no overlaps (issue 30, item 13) -----------------------

#: The book's text column at a 1280 px viewport, px: a wider figure is shown scaled down to it.
COLUMN_PX = 688.0
#: The widest figure shown at its own size, inches (at :data:`RC`'s 100 dpi): the figures are made this wide.
WIDTH = COLUMN_PX / 100.0
#: The smallest text a figure may show, in points at the page's display width.
MIN_FONT_PT = 8.0
#: The provenance stamp's size, points at the page's display width, and its colour.
STAMP_FONT_PT = 8.0
_STAMP_PAD_PT = 3.0
#: What :func:`check_layout` forgives of :data:`MIN_FONT_PT`: the inline backend's tight bounding box may come
#: out a pixel or two wider than the figure (8 pt at 688/690 is 7.98 pt).
_SIZE_TOL_PT = 0.05


def display_scale(fig, renderer=None) -> float:
    """The factor the book shows ``fig`` at: min(1, :data:`COLUMN_PX` / its saved width in px).

    The saved width is the figure's, or its tight bounding box's (Jupyter's inline backend saves with
    ``bbox_inches="tight"``, pad 0.1 in) when that is wider."""
    width_in = fig.get_figwidth()
    if renderer is not None:
        width_in = max(width_in, fig.get_tightbbox(renderer).width + 0.2)
    return min(1.0, COLUMN_PX / (mpl.rcParams["savefig.dpi"] * width_in))


def fit_ticks(fig, *, tries: int = 4) -> None:
    """Thin the x ticks of every linear axes of ``fig`` whose tick labels touch each other or leave the figure, and
    drop the minor tick labels of a log axis that crowd.

    A run at the edge of its documented ranges (a 1 ms run, a 60.4 s hold plotted in hours) gives long tick
    labels ("0.00025") that Matplotlib's default locator still places as densely as short ones; halving the
    number of ticks until they fit keeps every figure laid out at any data range.  A figure whose ticks
    already fit is left as it is."""
    from matplotlib.ticker import AutoLocator, MaxNLocator, NullFormatter

    renderer = fig.canvas.get_renderer()
    stale = True                   # the figure is drawn again only after a change: one draw for a figure that fits

    def draw():
        nonlocal stale
        if stale:
            fig.canvas.draw()
            stale = False

    for ax in fig.axes:
        axis = ax.xaxis
        if axis.get_scale() == "log":             # crowded minor labels (4×10², 6×10²) go; the decades stay
            draw()
            minor = sorted((t.get_window_extent(renderer) for t in axis.get_minorticklabels()
                            if t.get_visible() and t.get_text().strip()), key=lambda b: b.x0)
            major = [t.get_window_extent(renderer) for t in axis.get_majorticklabels()
                     if t.get_visible() and t.get_text().strip()]
            boxes = sorted(minor + major, key=lambda b: b.x0)
            if minor and any(a.x1 > b.x0 for a, b in zip(boxes, boxes[1:])):
                axis.set_minor_formatter(NullFormatter())
                stale = True
            continue
        if axis.get_scale() != "linear" or not isinstance(axis.get_major_locator(), (AutoLocator, MaxNLocator)):
            continue
        for _ in range(tries):
            draw()
            lo, hi = sorted(ax.get_xlim())
            labels = [t for t, v in zip(axis.get_ticklabels(), axis.get_ticklocs())
                      if t.get_visible() and t.get_text().strip() and lo <= v <= hi]
            boxes = sorted((t.get_window_extent(renderer) for t in labels), key=lambda b: b.x0)
            crowded = (any(a.x1 > b.x0 for a, b in zip(boxes, boxes[1:]))
                       or any(b.x0 < 0 or b.x1 > fig.bbox.x1 for b in boxes))
            if not crowded or len(boxes) <= 2:
                break
            axis.set_major_locator(MaxNLocator(nbins=max(1, len(boxes) // 2), steps=[1, 2, 2.5, 5, 10]))
            stale = True


def stamp(fig, source: str):
    """Write ``source`` below everything ``fig`` holds: grow the figure by a strip of the stamp's height and move
    every axes and figure text up by it, so that the stamp overlaps nothing.  The stamp wraps at its separators
    (`` · ``, ``, ``) to the figure's width.  Returns the stamp's text artist."""
    import matplotlib.text as mtext

    renderer = fig.canvas.get_renderer()
    size = STAMP_FONT_PT / display_scale(fig)
    width_px = fig.bbox.width - 2 * size * fig.dpi / 72
    lines = _wrap(source, lambda s: mtext.Text(0, 0, s, fontsize=size, figure=fig).get_window_extent(renderer).width,
                  width_px)
    w, h = fig.get_size_inches()
    strip = (len(lines) * size * 1.25 + 2 * _STAMP_PAD_PT) / 72       # inches
    fig.set_size_inches(w, h + strip)
    up = lambda y: (y * h + strip) / (h + strip)                          # figure fraction, old -> new
    for ax in fig.axes:
        if ax.get_axes_locator() is None:
            x0, y0, aw, ah = ax.get_position(original=True).bounds
            ax.set_position([x0, up(y0), aw, ah * h / (h + strip)], which="both")
    for t in fig.texts:
        if t.get_transform() == fig.transFigure:
            x, y = t.get_position()
            t.set_y(up(y))
    return fig.text(size / 72 / w, _STAMP_PAD_PT / 72 / (h + strip), "\n".join(lines), fontsize=size, color="0.4",
                    ha="left", va="bottom", linespacing=1.25)


def _wrap(text: str, width, limit: float) -> list[str]:
    """``text`` in lines no wider than ``limit`` (``width(line)``), broken after `` · `` or ``, ``."""
    pieces = re.split(r"(?<= · )|(?<=, )", text)
    lines = [""]
    for piece in pieces:
        if lines[-1] and width(lines[-1] + piece) > limit:
            lines[-1] = lines[-1].rstrip()
            lines.append("")
        lines[-1] += piece
    return lines


def _drawn_texts(fig):
    """Draw ``fig`` and return the text artists the draw showed: visible and not empty (a tick's label outside the
    view limits is not drawn, and is left out)."""
    import matplotlib.text as mtext

    drawn, draw = [], mtext.Text.draw

    def record(self, renderer):
        drawn.append(self)
        return draw(self, renderer)

    mtext.Text.draw = record
    try:
        fig.canvas.draw()
    finally:
        mtext.Text.draw = draw
    unique = {id(t): t for t in drawn if t.get_visible() and t.get_text().strip()}
    return list(unique.values())


def figure_title(fig) -> str:
    """A figure's name for messages: its suptitle, else its axes' titles, else its axes labels."""
    sup = fig.get_suptitle()
    if sup:
        return sup
    titles = [t for ax in fig.axes for t in (ax.get_title("left"), ax.get_title(), ax.get_title("right")) if t]
    if titles:
        return " | ".join(titles)
    labels = [t for ax in fig.axes for t in (ax.get_ylabel(), ax.get_xlabel()) if t]
    return "untitled figure" + (f" ({' / '.join(labels[:2])})" if labels else "")


def check_layout(fig, *, min_pt: float = MIN_FONT_PT) -> None:
    """Refuse ``fig`` with a :class:`ValueError` naming its title if any two drawn texts overlap (tick labels,
    axis labels, titles, legend entries, annotations, the stamp; texts of one legend may touch each other) or a
    text is shown smaller than ``min_pt`` points on the page (its size times :func:`display_scale`).

    Rotated texts are compared by their bounding boxes, which is conservative."""
    texts = _drawn_texts(fig)
    renderer = fig.canvas.get_renderer()
    scale = display_scale(fig, renderer)
    problems, small = [], {}
    for t in texts:
        if t.get_fontsize() * scale < min_pt - _SIZE_TOL_PT:
            small.setdefault(t.get_fontsize(), []).append(t)
    for size, ts in sorted(small.items()):
        which = _short(ts[0]) + (f" and {len(ts) - 1} more texts" if len(ts) > 1 else "")
        problems.append(f"{which} shown at {size * scale:.1f} pt (font {size:g} pt in a figure shown at {scale:.2f} "
                        f"of its size), under {min_pt:g} pt")
    legend_of = {id(x): id(leg) for leg in _legends(fig) for x in [*leg.get_texts(), leg.get_title()]}
    boxes = np.array([t.get_window_extent(renderer).extents for t in texts]).reshape(-1, 4)
    tol = 0.5                                                                # px: touching is not overlapping
    for i in range(len(texts)):
        a = boxes[i]
        hit = ((np.minimum(a[2], boxes[:, 2]) - np.maximum(a[0], boxes[:, 0]) > tol)
               & (np.minimum(a[3], boxes[:, 3]) - np.maximum(a[1], boxes[:, 1]) > tol))
        for j in np.flatnonzero(hit[i + 1:]) + i + 1:
            li, lj = legend_of.get(id(texts[i])), legend_of.get(id(texts[j]))
            if li is None or li != lj:
                problems.append(f"{_short(texts[i])} overlaps {_short(texts[j])}")
    if problems:
        more = f"; and {len(problems) - 6} more" if len(problems) > 6 else ""
        raise ValueError(f"figure {figure_title(fig)!r} does not lay out: " + "; ".join(problems[:6]) + more)


def _legends(fig):
    return [*fig.legends, *(ax.get_legend() for ax in fig.axes if ax.get_legend() is not None)]


def _short(t) -> str:
    s = " ".join(t.get_text().split())
    return repr(s if len(s) <= 40 else s[:37] + "...")


def pointing_hold_figure(runs: dict, *, requirement_arcsec: float, window_s: float):
    """Pointing error against time and its histogram, one row per mode (``runs``: mode -> pointing.Run)."""
    fig, axes = plt.subplots(len(runs), 2, figsize=(WIDTH, 2.3 * len(runs) + 0.4), squeeze=False,
                             gridspec_kw={"width_ratios": [3, 1]})
    for row, (mode, r) in zip(axes, runs.items()):
        e = r.error_arcsec
        row[0].plot(r.t, e, lw=0.7)
        for s in (-1, 1):
            row[0].axhline(s * requirement_arcsec, color="C1", lw=0.8, ls="--")
        row[0].axvspan(0, window_s, color="0.9", lw=0)
        row[0].set_ylabel(f"{mode}\nerror (arcsec)")
        win = r.t >= window_s
        row[1].hist(e[win], bins=60, color="C0", orientation="horizontal")
        row[1].axhline(requirement_arcsec, color="C1", lw=0.8, ls="--")
        row[1].axhline(-requirement_arcsec, color="C1", lw=0.8, ls="--")
        row[1].set_xlabel("samples")
    axes[-1, 0].set_xlabel("time (s)")
    axes[0, 0].set_title("pointing error (dashed: ±0.1°; grey: left out of the statistics)")
    fig.tight_layout()
    return fig


def pointing_drive_figure(runs: dict, *, voltage_limit: float):
    """Flywheel speed (MIMO) and amplifier voltages of the hold runs, samples at a limit marked."""
    fig, axes = plt.subplots(1, 2, figsize=(WIDTH, 3.4))
    if "mimo" in runs:
        r = runs["mimo"]
        axes[0].plot(r.t, r.flywheel_rpm_rel, lw=0.8)
        axes[0].set_ylabel("flywheel speed, MIMO (rpm)")
    axes[0].set_xlabel("time (s)")
    for j, (mode, r) in enumerate(runs.items()):
        ctrl = list(r.controlled)
        for c in ctrl:
            axes[1].plot(r.t[:-1], r.u[:, c], lw=0.6, color=f"C{j}",
                         label=f"{mode} {r.setup.inputs[c]}" if len(ctrl) > 1 else f"{mode}")
        sat = r.saturated
        if sat.any():
            axes[1].plot(r.t[:-1][sat], r.u[sat][:, ctrl[0]], "x", ms=3, color="C3")
    for s in (-1, 1):
        axes[1].axhline(s * voltage_limit, color="0.5", lw=0.8, ls=":")
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("amplifier output (V)")
    axes[1].legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def budget_figure(rows: list, *, requirement_arcsec: float):
    """Bars of the rms error of each budget line (``rows``: (label, {mode: rms or None})), log scale."""
    modes = list(rows[0][1])
    fig, ax = plt.subplots(figsize=(WIDTH, 0.14 * len(modes) * len(rows) + 1.3))
    height = 0.8 / len(modes)
    y = np.arange(len(rows))
    for j, mode in enumerate(modes):                     # horizontal bars: the labels read level, the first on top
        vals = [r[1][mode] for r in rows]
        v = np.array([np.nan if a is None else max(a, 1e-3) for a in vals])
        ax.barh(y + (j - (len(modes) - 1) / 2) * height, v, height, label=mode, color=f"C{j}")
    ax.axvline(requirement_arcsec, color="C1", lw=0.8, ls="--", label="0.1°")
    ax.set_xscale("log")
    ax.set_yticks(y, [r[0] for r in rows], fontsize=9)
    ax.invert_yaxis()
    ax.grid(False, axis="y")
    ax.set_xlabel("rms error over the hold (arcsec)")
    ax.legend(fontsize=9, ncol=len(modes) + 1, loc="lower left", bbox_to_anchor=(0.0, 1.0),  # above the bars,
              borderaxespad=0.3, columnspacing=1.2, handlelength=1.5)                     # hiding none
    fig.tight_layout()
    return fig


def windup_figure(runs: dict, *, command_deg: float):
    """The slew with anti-windup on and off (``runs``: bool -> pointing.Run): azimuth, and the wheel's
    amplifier output before and after its limit."""
    fig, axes = plt.subplots(1, 2, figsize=(WIDTH, 3.4))
    for aw, r in runs.items():
        lab = f"anti-windup {'on' if aw else 'off'}"
        axes[0].plot(r.t, command_deg - r.error_arcsec / 3600, lw=1, label=lab)
        axes[1].plot(r.t[:-1], r.u_unlimited[:, 0], lw=0.8, label=f"u_W unlimited, {lab}")
        axes[1].plot(r.t[:-1], r.u[:, 0], lw=0.8, ls="--", label=f"u_W applied, {lab}")
    axes[0].set_xlim(0, 200)
    axes[1].set_xlim(0, 60)
    _azimuth_panels(fig, axes, command_deg, "flywheel amplifier (V)")
    return fig


def _azimuth_panels(fig, axes, command_deg: float, right_label: str) -> None:
    """Finish a pair of time panels: the azimuth with its command on the left, ``right_label`` on the right."""
    axes[0].axhline(command_deg, color="0.5", lw=0.8)
    axes[0].set_ylabel("azimuth ψ (deg)")
    axes[1].set_ylabel(right_label)
    for ax in axes:
        ax.set_xlabel("time (s)")
        ax.legend(fontsize=8)
    fig.tight_layout()


def ecdf_figure(panels: list):
    """Empirical CDFs, one panel per metric: ``panels`` of (label, values, limit or None, log x)."""
    n = len(panels)
    cols = 2
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(WIDTH, 2.4 * rows + 0.2), squeeze=False, sharey=True)
    for ax, (label, values, limit, logx) in zip(axes.flat, panels):
        v = np.sort(np.asarray(values, dtype=float)[np.isfinite(values)])
        ax.step(v, np.arange(1, v.size + 1) / max(v.size, 1), where="post", lw=1)
        if limit is not None:
            ax.axvline(limit, color="C1", lw=0.8, ls="--", label="specification")
            ax.legend(fontsize=8, loc="lower right")
        if logx:
            ax.set_xscale("log")
        ax.set_xlabel(label, fontsize=9)
        if ax.get_subplotspec().is_first_col():
            ax.set_ylabel("fraction of samples ≤ x", fontsize=9)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    return fig


def certification_figure(variation, gap_db, stable, design_stable, *, k_mu: float, k_exact: float):
    """The Eq. (46) margin of every sample against its largest friction / motor-constant change, with
    the μ-certified and the exact boxes; samples marked by stability (sampled loop, design model)."""
    fig, ax = plt.subplots(figsize=(WIDTH, 4.2))
    variation, gap_db = np.asarray(variation, dtype=float), np.asarray(gap_db, dtype=float)
    stable, design_stable = np.asarray(stable, dtype=bool), np.asarray(design_stable, dtype=bool)
    both = stable & design_stable
    ax.scatter(variation[both], gap_db[both], s=3, alpha=0.4, color="C0", label="stable")
    for mask, color, label in ((~stable & design_stable, "C1", "unstable sampled loop, stable design model"),
                               (~design_stable, "C3", "unstable design model")):
        if mask.any():
            ax.scatter(variation[mask], gap_db[mask], s=10, color=color, label=label)
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.axvline(k_mu, color="C2", lw=1, ls="--", label=f"μ-certified box ±{k_mu:.3f}")
    ax.axvline(k_exact, color="C4", lw=1, ls=":", label=f"exact box ±{k_exact:.3f}")
    ax.set_xlabel("largest |relative change| of the friction coefficients and motor constants")
    ax.set_ylabel("Eq. (46) margin (dB); > 0 certifies")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def rerun_figure(t, curves: dict, rpm: dict, *, command_deg: float):
    """A rerun of chosen samples: azimuth and flywheel speed against time (``curves``, ``rpm``: label -> array)."""
    fig, axes = plt.subplots(1, 2, figsize=(WIDTH, 3.4))
    for label, y in curves.items():
        axes[0].plot(t, y, lw=1, label=label)
    for label, y in rpm.items():
        axes[1].plot(t, y, lw=1, label=label)
    _azimuth_panels(fig, axes, command_deg, "flywheel speed (rpm)")
    return fig


def sobol_figure(sens: dict):
    """Total Sobol indices per parameter, one panel per metric (``sens``: from montecarlo.sensitivity), at the
    base the doubling reached; a metric that jumps is marked as not ranked."""
    metrics = [(m, r) for m, r in sens["metrics"].items() if r is not None]
    names = list(metrics[0][1]["indices"]) if metrics else []
    cols = min(3, max(len(metrics), 1))                  # at most three panels a row, at the column's width
    rows = -(-max(len(metrics), 1) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(WIDTH, rows * (0.16 * len(names) + 0.9) + 0.2), sharey=True,
                             sharex=True, squeeze=False)
    y = np.arange(len(names))
    for ax, (metric, res) in zip(axes.flat, metrics):
        st = [res["indices"][n]["ST"] for n in names]
        ci = [res["indices"][n]["ST_conf"] for n in names]
        s1 = [res["indices"][n]["S1"] for n in names]
        ax.barh(y, st, xerr=ci, color="C0", alpha=0.7, label="S_T")
        ax.plot(s1, y, "k|", ms=8, label="S_1")
        ax.set_title(f"{metric}\n(jumps: not additive)" if res.get("jumps") else metric, fontsize=9)
        ax.set_xlim(0, 1)
        ax.set_xticks([0, 0.5, 1], ["0", "0.5", "1"])
        ax.tick_params(labelbottom=True)
        ax.grid(alpha=0.3, axis="x")
    axes[0][0].set_yticks(y, names)
    axes[0][0].invert_yaxis()
    for ax in axes.flat:
        ax.tick_params(axis="y", labelsize=9)
    spare = list(axes.flat)[len(metrics):]
    for ax in spare:
        ax.axis("off")
    handles, labels = axes[0][0].get_legend_handles_labels()
    (spare[0] if spare else axes[0][0]).legend(handles, labels, fontsize=9, loc="center" if spare else "best")
    fig.tight_layout()
    return fig


def envelope_figure(panels: list, *, x, y, xlabel: str, ylabel: str, lines: dict):
    """Yield maps side by side: one panel per loop, the yield of 0.1° in each cell, with reference lines.

    Parameters
    ----------
    panels : list of (title, yield array (len(y), len(x)))
    x, y : sequence of float
        The cells' values on the horizontal and vertical axes (the cells are drawn at equal spacing,
        labelled with these values).
    lines : dict or list of dict
        ``{label: (xs, ys)}`` drawn on every panel in the axes' value coordinates (a list: one dict per panel).
    """
    n = len(panels)
    cols = min(n, 2)                                                      # two maps a row at the column's width
    rows = -(-n // cols)
    fig = plt.figure(figsize=(WIDTH, 2.9 * rows + 0.3))
    grid = fig.add_gridspec(rows, cols + 1, width_ratios=[1.0] * cols + [0.06])  # the colour bar in a column
    first = fig.add_subplot(grid[0, 0])                                           # of its own
    flat = [first] + [fig.add_subplot(grid[i // cols, i % cols], sharey=first, sharex=first) for i in range(1, n)]
    axes = [flat]
    xi, yi = np.arange(len(x)), np.arange(len(y))
    per_panel = lines if isinstance(lines, list) else [lines] * n
    for i, (ax, (title, yld)) in enumerate(zip(axes[0], panels)):
        im = ax.pcolormesh(xi, yi, np.asarray(yld, dtype=float), vmin=0.0, vmax=1.0, cmap="RdYlGn", shading="nearest")
        for (label, (lx, ly)), ls in zip(per_panel[i].items(), ("--", ":", "-.")):  # value -> cell coordinates
            ax.plot(np.interp(lx, x, xi), np.interp(ly, y, yi), color="k", ls=ls, lw=1.6, label=label)
        ax.set_xticks(xi, [f"{v:g}" for v in x])
        ax.set_yticks(yi, [f"{v:g}" for v in y])
        if i + cols >= n:                                                 # the lowest map of its column
            ax.set_xlabel(xlabel)
        else:
            ax.tick_params(labelbottom=False)
        if i % cols == 0:
            ax.set_ylabel(ylabel)
        else:
            ax.tick_params(labelleft=False)
        ax.set_title(title)
        ax.grid(False)
        ax.set_xlim(-0.5, len(x) - 0.5)
        ax.set_ylim(-0.5, len(y) - 0.5)
    axes[0][-1].legend(loc="upper right", fontsize=8, frameon=True, framealpha=0.85, edgecolor="none")
    fig.colorbar(im, cax=fig.add_subplot(grid[:, cols]), label="yield of 0.1° over the seeds")
    fig.tight_layout()
    return fig


def series_figure(panels: list, *, xlabel: str):
    """Panels of time series side by side: ``panels`` is a list of ``(title, ylabel, curves, hlines, log)``.

    ``curves`` is a list of ``(label, t, y)``, drawn in the line styles of :func:`response_plot`;
    ``hlines`` is ``{label: level}``, drawn dotted grey; ``log`` puts the y axis on a log scale.
    """
    fig, axes = plt.subplots(1, len(panels), figsize=(WIDTH, 3.4), squeeze=False)
    for ax, (title, ylabel, curves, hlines, log) in zip(axes[0], panels):
        for (label, t, y), ls in zip(curves, ("-", "--", ":", "-.")):
            ax.plot(t, y, ls=ls, lw=1.2, label=label)
        for (label, level), ls in zip(hlines.items(), (":", "-.")):
            ax.axhline(level, color="0.4", ls=ls, lw=1.0, label=label)
        if log:
            ax.set_yscale("log")
        ax.set_title(title)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
