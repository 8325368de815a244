"""One figure style for the whole book.

Every figure is drawn inside :func:`style` so that fonts, sizes, grids and
line colours agree across chapters.  Axes carry the paper's units (degrees,
rpm, seconds, rad/s).
"""

from __future__ import annotations

import contextlib

import numpy as np

from .. import lazy

mpl = lazy.module("matplotlib")  # executed at first use (balloonlqr.lazy)
plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["RC", "style", "eigenvalue_map", "singular_value_plot", "response_plot", "provenance", "show",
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


def response_panels(t, panels: dict, *, ylabel: str, title: str, level=None, figsize=(10, 4)):
    """Side-by-side responses: one axis per entry of ``panels`` (panel title -> curves), shared y.

    ``level`` draws a grey line (the command) on every panel.  Returns the figure.
    """
    fig, axes = plt.subplots(1, len(panels), figsize=figsize, sharey=True)
    for ax, (name, curves) in zip(np.atleast_1d(axes), panels.items()):
        response_plot(ax, t, curves, ylabel=ylabel, title=name)
        if level is not None:
            ax.axhline(level, color="0.5", lw=0.8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def provenance(notebook: str, parameters: dict) -> str:
    """The line that names where a figure comes from: the notebook and its parameter values."""
    items = ", ".join(f"{k}={v!r}" if isinstance(v, str) else f"{k}={v}" for k, v in parameters.items())
    return f"balloonlqr · notebooks/{notebook}.ipynb" + (f" · {items}" if items else "")


def show(fig, source: str):
    """Stamp ``source`` (see :func:`provenance`) at the foot of ``fig`` and display it."""
    fig.text(0.01, 0.005, source, fontsize=6.5, color="0.45", ha="left", va="bottom")
    fig.subplots_adjust(bottom=max(fig.subplotpars.bottom, 0.14))
    plt.show()


def pointing_hold_figure(runs: dict, *, requirement_arcsec: float, window_s: float):
    """Pointing error against time and its histogram, one row per mode (``runs``: mode -> pointing.Run)."""
    fig, axes = plt.subplots(len(runs), 2, figsize=(10, 2.6 * len(runs)), squeeze=False,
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
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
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
    axes[1].legend(loc="best", fontsize=7)
    fig.tight_layout()
    return fig


def budget_figure(rows: list, *, requirement_arcsec: float):
    """Bars of the rms error of each budget line (``rows``: (label, {mode: rms or None})), log scale."""
    modes = list(rows[0][1])
    fig, ax = plt.subplots(figsize=(10, 4.2))
    width = 0.8 / len(modes)
    x = np.arange(len(rows))
    for j, mode in enumerate(modes):
        vals = [r[1][mode] for r in rows]
        v = np.array([np.nan if a is None else max(a, 1e-3) for a in vals])
        ax.bar(x + (j - (len(modes) - 1) / 2) * width, v, width, label=mode, color=f"C{j}")
    ax.axhline(requirement_arcsec, color="C1", lw=0.8, ls="--", label="0.1°")
    ax.set_yscale("log")
    ax.set_xticks(x, [r[0] for r in rows], rotation=40, ha="right", fontsize=8)
    ax.set_ylabel("rms error over the hold (arcsec)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def windup_figure(runs: dict, *, command_deg: float):
    """The slew with anti-windup on and off (``runs``: bool -> pointing.Run): azimuth, and the wheel's
    amplifier output before and after its limit."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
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
        ax.legend(fontsize=7)
    fig.tight_layout()


def ecdf_figure(panels: list):
    """Empirical CDFs, one panel per metric: ``panels`` of (label, values, limit or None, log x)."""
    n = len(panels)
    cols = 3
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(10, 3.0 * rows), squeeze=False)
    for ax, (label, values, limit, logx) in zip(axes.flat, panels):
        v = np.sort(np.asarray(values, dtype=float)[np.isfinite(values)])
        ax.step(v, np.arange(1, v.size + 1) / max(v.size, 1), where="post", lw=1)
        if limit is not None:
            ax.axvline(limit, color="C1", lw=0.8, ls="--", label="specification")
            ax.legend(fontsize=7, loc="lower right")
        if logx:
            ax.set_xscale("log")
        ax.set_xlabel(label, fontsize=8)
        ax.set_ylabel("fraction of samples ≤ x", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    return fig


def certification_figure(variation, gap_db, stable, design_stable, *, k_mu: float, k_exact: float):
    """The Eq. (46) margin of every sample against its largest friction / motor-constant change, with
    the μ-certified and the exact boxes; samples marked by stability (sampled loop, design model)."""
    fig, ax = plt.subplots(figsize=(10, 4))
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
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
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
    fig, axes = plt.subplots(1, len(metrics), figsize=(2.3 * max(len(metrics), 1) + 1.2, 3.8), sharey=True,
                             squeeze=False)
    names = list(metrics[0][1]["indices"]) if metrics else []
    y = np.arange(len(names))
    for ax, (metric, res) in zip(axes[0], metrics):
        st = [res["indices"][n]["ST"] for n in names]
        ci = [res["indices"][n]["ST_conf"] for n in names]
        s1 = [res["indices"][n]["S1"] for n in names]
        ax.barh(y, st, xerr=ci, color="C0", alpha=0.7, label="S_T")
        ax.plot(s1, y, "k|", ms=8, label="S_1")
        ax.set_title(f"{metric}\n(jumps: not additive)" if res.get("jumps") else metric, fontsize=8)
        ax.set_xlim(0, 1)
        ax.grid(alpha=0.3, axis="x")
    axes[0][0].set_yticks(y, names, fontsize=7)
    axes[0][0].invert_yaxis()
    axes[0][0].legend(fontsize=7)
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
    lines : dict
        ``{label: (xs, ys)}`` drawn on every panel in the axes' value coordinates.
    """
    n = len(panels)
    fig = plt.figure(figsize=(5.2 * n + 0.6, 4.0))
    grid = fig.add_gridspec(1, n + 1, width_ratios=[1.0] * n + [0.05])   # the colour bar in a column of its own,
    first = fig.add_subplot(grid[0, 0])                                   # so that a later subplots_adjust keeps it
    axes = [[first] + [fig.add_subplot(grid[0, i], sharey=first) for i in range(1, n)]]
    xi, yi = np.arange(len(x)), np.arange(len(y))
    for ax, (title, yld) in zip(axes[0], panels):
        im = ax.pcolormesh(xi, yi, np.asarray(yld, dtype=float), vmin=0.0, vmax=1.0, cmap="RdYlGn", shading="nearest")
        for (label, (lx, ly)), ls in zip(lines.items(), ("--", ":", "-.")):  # value -> cell coordinates
            ax.plot(np.interp(lx, x, xi), np.interp(ly, y, yi), color="k", ls=ls, lw=1.6, label=label)
        ax.set_xticks(xi, [f"{v:g}" for v in x])
        ax.set_yticks(yi, [f"{v:g}" for v in y])
        ax.set_xlabel(xlabel)
        ax.set_title(title)
        ax.grid(False)
        ax.set_xlim(-0.5, len(x) - 0.5)
        ax.set_ylim(-0.5, len(y) - 0.5)
    axes[0][0].set_ylabel(ylabel)
    axes[0][-1].legend(loc="upper right", fontsize=8)
    for ax in axes[0][1:]:
        ax.tick_params(labelleft=False)
    fig.colorbar(im, cax=fig.add_subplot(grid[0, n]), label="yield of 0.1° over the seeds")
    return fig


def series_figure(panels: list, *, xlabel: str):
    """Panels of time series side by side: ``panels`` is a list of ``(title, ylabel, curves, hlines, log)``.

    ``curves`` is a list of ``(label, t, y)``, drawn in the line styles of :func:`response_plot`;
    ``hlines`` is ``{label: level}``, drawn dotted grey; ``log`` puts the y axis on a log scale.
    """
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 3.6), squeeze=False)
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
    return fig
