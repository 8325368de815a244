"""One figure style for the whole book.

Every figure is drawn inside :func:`style` so that fonts, sizes, grids and
line colours agree across chapters.  Axes carry the paper's units (degrees,
rpm, seconds, rad/s).
"""

from __future__ import annotations

import contextlib

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np

__all__ = ["RC", "style", "eigenvalue_map", "singular_value_plot", "response_plot", "provenance", "show"]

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
