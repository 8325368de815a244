"""Fixed-precision text and Markdown tables for the notebooks.

Notebook outputs are compared digit by digit by nbval, so every number shown
in the book goes through these formatters: fixed precision, no ``-0``.
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np

__all__ = [
    "num", "settling", "sci", "cnum", "pct", "markdown_table", "matrix_table", "latex_matrix",
    "gain_comparison_table", "eigenvalue_comparison_table", "show",
]


def num(x, digits: int = 4) -> str:
    """A real number with ``digits`` decimals; NaN as an em dash."""
    x = float(x)
    if np.isnan(x):
        return "—"
    s = f"{x:.{digits}f}"
    if float(s) == 0.0:
        s = s.lstrip("-")
    return s


def settling(ts, digits: int = 1, unit: str = "") -> str:
    """A settling time in seconds followed by ``unit``, or "did not settle" for ``None``.

    ``None`` is what :func:`balloonlqr.simulate.step_metrics` gives for a run
    that never entered its settling band.
    """
    return "did not settle" if ts is None else num(ts, digits) + unit


def sci(x, digits: int = 3) -> str:
    """A real number in scientific notation with ``digits`` decimals."""
    s = f"{float(x):.{digits}e}"
    return s.lstrip("-") if float(s) == 0.0 else s


def cnum(z, digits: int = 4) -> str:
    """A complex number as ``a ± bi`` with fixed decimals (real if b rounds to 0)."""
    z = complex(z)
    re, im = num(z.real, digits), num(abs(z.imag), digits)
    if float(im) == 0.0:
        return re
    return f"{re} {'+' if z.imag > 0 else '−'} {im}i"


def pct(x, digits: int = 3) -> str:
    """A fraction as a percentage with fixed decimals."""
    return num(100.0 * float(x), digits) + " %"


def markdown_table(headers: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A GitHub/MyST Markdown table from already-formatted cells."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for r in rows:
        lines.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(lines)


def matrix_table(M, row_labels: Sequence[str], col_labels: Sequence[str], digits: int = 4,
                 corner: str = "") -> str:
    """A labelled Markdown table of a real matrix."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    return markdown_table(
        [corner, *col_labels],
        ([lab, *(num(v, digits) for v in row)] for lab, row in zip(row_labels, M)),
    )


def latex_matrix(M, digits: int = 5) -> str:
    """A ``bmatrix`` of a real matrix with ``digits`` significant figures.

    Entries below 0.01 or from 1e5 up in magnitude are written as powers of ten.
    """
    M = np.atleast_2d(np.asarray(M, dtype=float))

    def cell(v):
        if v == 0:
            return "0"
        if 1e-2 <= abs(v) < 1e5:
            return f"{v:.{digits}g}"
        m, e = f"{v:.{digits - 1}e}".split("e")
        return rf"{m}\times10^{{{int(e)}}}"

    body = r" \\ ".join(" & ".join(cell(v) for v in row) for row in M)
    return r"\begin{bmatrix} " + body + r" \end{bmatrix}"


def gain_comparison_table(rows, row_labels: Sequence[str], col_labels: Sequence[str],
                          digits: int = 4) -> str:
    """Markdown table of :func:`balloonlqr.paper.compare_gains` rows."""
    return markdown_table(
        ["control", "state", "paper (printed G)", "computed, −K", "relative error", "tolerance", "within"],
        (
            [row_labels[r["row"]], col_labels[r["col"]], num(r["printed"], digits),
             num(r["computed"], digits), pct(r["rel_error"]), num(r["tolerance"], 4),
             "yes" if r["within"] else "**no**"]
            for r in rows
        ),
    )


def eigenvalue_comparison_table(rows, digits: int = 5) -> str:
    """Markdown table of :func:`balloonlqr.paper.compare_eigenvalues` rows."""
    from .paper import printed_decimals

    return markdown_table(
        ["paper", "computed", "distance", "tolerance", "within"],
        (
            [cnum(r["printed"], printed_decimals(r["printed"].real)),
             cnum(r["computed"], max(digits, printed_decimals(r["printed"].real))),
             sci(r["abs_error"], 2), sci(r["tolerance"], 1),
             "yes" if r["within"] else "**no**"]
            for r in rows
        ),
    )


def show(markdown: str, source: str | None = None) -> None:
    """Display Markdown in a notebook (its text is what nbval compares).

    With ``source`` (see :func:`balloonlqr.plotting.provenance`), a caption line naming the
    notebook and parameters that produced the table follows it.
    """
    from IPython.display import Markdown, display

    if source:
        markdown = f"{markdown}\n\n*{source}*"
    display(Markdown(markdown))
