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

__all__ = ["RC", "style", "eigenvalue_map"]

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


