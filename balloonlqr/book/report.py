"""Fixed-precision text and Markdown tables for the notebooks: the precision policy.

Notebook outputs are compared digit by digit by nbval, on whatever machine
runs the tests, so every number shown in the book goes through these
formatters, and shows only digits that round-off cannot move:

* **A well-conditioned value** (a gain, an eigenvalue, an overshoot, a
  margin) is shown with at most :data:`MAX_SIGNIFICANT` = 6 significant
  digits, or fewer where the chapter needs fewer.  :func:`num` caps its
  decimals accordingly; :func:`sig` gives significant digits directly.
* **A quantity that is itself round-off** (a conservation drift, a Jacobian
  or transformation error at machine precision, a Riccati residual, the
  lqrd−ZOH gap where it is below the Riccati solutions' accuracy) is shown as
  a bound stated in advance, never as raw digits: :func:`below` prints
  ``< 1e-12``, and prints the value itself only when the bound is broken,
  which nbval then reports.
* **A condition number** κ is known only to a relative accuracy of about
  κ·ε (ε = 2.2e-16): :func:`condition_number` shows up to three significant
  digits, fewer as κ·ε grows, and ``> 1/ε`` from 1/ε on, where the matrix
  is numerically singular and the computed κ is itself round-off.
* **A glued value** (a number quoted in the prose through myst-nb's glue)
  is stored already rounded to the digits it is displayed with
  (:func:`glue`), since nbval compares the stored text too.
* ``-0`` is never shown, and NaN is an em dash.

The round-off check of the test suite (``tests/test_roundoff.py``) reruns
every chapter with every plant value changed by a relative 1e-12, which moves
results by far more than another CPU's round-off would, and requires every
displayed output to stay identical.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from ..model.paper import printed_decimals

__all__ = [
    "provenance_line",
    "MAX_SIGNIFICANT", "EPS", "round_sig", "sig", "below", "accuracy_floor", "condition_number",
    "condition_value", "glue", "exact",
    "num", "signed_pct", "settling", "sci", "cnum", "pct", "markdown_table", "matrix_table", "latex_matrix",
    "gain_comparison_table", "eigenvalue_comparison_table", "claims_table", "show",
]


#: The most significant digits the book shows of any computed value.
MAX_SIGNIFICANT = 6
#: Machine epsilon of IEEE double precision.
EPS = float(np.finfo(float).eps)


def round_sig(x, digits: int = MAX_SIGNIFICANT) -> float:
    """``x`` rounded to ``digits`` significant digits (as a float; 0 stays 0)."""
    x = float(x)
    if x == 0.0 or not np.isfinite(x):
        return x
    r = float(f"{x:.{digits - 1}e}")
    return 0.0 if r == 0.0 else r


def sig(x, digits: int = MAX_SIGNIFICANT) -> str:
    """A real number with ``digits`` significant digits (``%g`` style); NaN as an em dash."""
    x = float(x)
    if np.isnan(x):
        return "—"
    s = f"{round_sig(x, digits):.{digits}g}"
    return s.lstrip("-") if float(s) == 0.0 else s


def exact(x) -> str:
    """A number as a command line reads it back exactly: the shortest text that round-trips (``repr``), without
    a trailing ``.0``.

    Examples
    --------
    >>> exact(1000.0), exact(-0.99), exact(1 / 3)
    ('1000', '-0.99', '0.3333333333333333')
    """
    r = repr(float(x))
    return r[:-2] if r.endswith(".0") else r


def _power_of_ten(bound: float) -> str:
    e = np.log10(bound)
    if not (np.isfinite(e) and abs(e - round(e)) < 1e-9):
        raise ValueError(f"a bound must be a power of ten, got {bound!r}")
    return f"1e{int(round(e))}"


def below(x, bound: float) -> str:
    """A round-off-sized quantity shown as the bound it satisfies.

    Parameters
    ----------
    x : float
        The quantity (its magnitude is compared).
    bound : float
        A power of ten, chosen in advance from what the computation can
        achieve (not from ``x``).

    Returns
    -------
    str
        ``"< 1e-12"`` when ``|x| < bound``; otherwise the value itself with
        two significant digits and the broken bound, e.g.
        ``"3.1e-11 (not < 1e-12)"``, so that a real change is seen.
    """
    text = _power_of_ten(bound)
    if abs(float(x)) < bound:
        return f"< {text}"
    return f"{sci(x, 1)} (not < {text})"


def _condition_digits(kappa: float) -> int:
    """Significant digits of a computed condition number κ that round-off leaves: 3 down to 1."""
    return int(np.clip(np.floor(-np.log10(kappa * EPS)) - 2, 1, 3))


def condition_value(kappa: float):
    """A condition number for the results JSON: rounded as :func:`condition_number` shows it.

    Returns ``{"above": 1/ε}`` from 1/ε on (the computed value is then round-off; see
    :mod:`balloonlqr.book.results`).
    """
    kappa = float(kappa)
    if not np.isfinite(kappa) or kappa * EPS >= 1.0:
        return {"above": round_sig(1.0 / EPS, 3)}
    return round_sig(kappa, _condition_digits(kappa))


def condition_number(kappa: float) -> str:
    """A condition number κ with the digits that survive round-off, κ·ε relative.

    Three significant digits while κ·ε ≤ 1e-5, two up to 1e-4, one beyond, and
    ``"> 1/ε"`` from κ = 1/ε ≈ 4.5e15 on.
    """
    kappa = float(kappa)
    if not np.isfinite(kappa) or kappa * EPS >= 1.0:
        return "> 1/ε"
    return sci(kappa, _condition_digits(kappa) - 1)


def accuracy_floor(kappa: float) -> float:
    """The relative accuracy of a solution with condition number κ: ``10 κ ε``, up to a power of ten.

    Used as the bound below which a difference of two such solutions is
    shown as round-off (see :func:`below`).
    """
    return float(10.0 ** np.ceil(np.log10(10.0 * max(float(kappa), 1.0) * EPS)))


def glue(name: str, value, digits: int = MAX_SIGNIFICANT) -> None:
    """Glue a number for the prose (myst-nb), stored rounded to ``digits`` significant digits.

    The prose formats it further (``{glue:text}`name:.2f```); what is stored,
    and compared by nbval, carries no digit that round-off can move.
    """
    from myst_nb import glue as _glue

    _glue(name, round_sig(value, digits), display=False)


def num(x, digits: int = 4) -> str:
    """A real number with ``digits`` decimals, at most :data:`MAX_SIGNIFICANT` significant digits.

    Decimals are dropped from the right where the integer part already uses
    some of the six digits (``num(294.77561, 4)`` is ``294.776``).  NaN is
    an em dash.
    """
    x = float(x)
    if np.isnan(x):
        return "—"
    if np.isfinite(x) and x != 0.0:
        integer_digits = int(np.floor(np.log10(abs(x)))) + 1
        digits = max(0, min(digits, MAX_SIGNIFICANT - integer_digits))
    s = f"{x:.{digits}f}"
    if float(s) == 0.0:
        s = s.lstrip("-")
    return s


def signed_pct(x, decimals: int = 0) -> str:
    """A relative change as a signed percentage with a true minus sign: ``+26 %``, ``−50 %``, ``+0.5 %``.

    ``None`` (a change from zero, which has no relative size) is shown as "from 0".
    """
    if x is None:
        return "from 0"
    x = 100.0 * float(x)
    return f"{'+' if x >= 0 else '−'}{abs(x):.{decimals}f} %"


def settling(ts, digits: int = 1, unit: str = "") -> str:
    """A settling time in seconds followed by ``unit``, or "did not settle" for ``None``.

    ``None`` is what :func:`balloonlqr.sim.metrics.step_metrics` gives for a run
    that never entered its settling band.
    """
    return "did not settle" if ts is None else num(ts, digits) + unit


def sci(x, digits: int = 3) -> str:
    """A real number in scientific notation with ``digits`` decimals (``digits + 1`` significant)."""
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


def _cell(text: object) -> str:
    """One table cell: a bar inside it (``max |u_W|``) is escaped, so that it cannot end the cell."""
    return str(text).replace("\\|", "|").replace("|", "\\|").replace("\n", " ")


def markdown_table(headers: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A GitHub/MyST Markdown table from already-formatted cells.

    Bars inside headers and cells (absolute values, norms) are escaped as
    ``\\|``, and line breaks become spaces, so every row stays one row.
    """
    lines = ["| " + " | ".join(_cell(h) for h in headers) + " |", "|" + "---|" * len(headers)]
    for r in rows:
        lines.append("| " + " | ".join(_cell(c) for c in r) + " |")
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
    """Markdown table of :func:`balloonlqr.studies.claims.compare_gains` rows."""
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
    """Markdown table of :func:`balloonlqr.studies.claims.compare_eigenvalues` rows."""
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


def claims_table(rows) -> str:
    """Markdown table of :func:`balloonlqr.studies.claims.summary` rows; verdicts other than "matched" in bold."""
    return markdown_table(
        ["Sec.", "claim", "paper", "this study", "verdict"],
        ([r["section"], r["claim"], r["paper"], r["ours"],
          r["verdict"] if r["verdict"].startswith("matched") else f"**{r['verdict']}**"] for r in rows))


def show(markdown: str, source: str | None = None) -> None:
    """Display Markdown in a notebook (its text is what nbval compares).

    With ``source`` (see :func:`provenance_line`), a caption line naming the
    notebook and parameters that produced the table follows it.
    """
    from IPython.display import Markdown, display

    if source:
        markdown = f"{markdown}\n\n*{source}*"
    display(Markdown(markdown))


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def decade(x, split: float | None = None) -> str:
    """The decade that holds x > 0, ``10³–10⁴``: for chaotic quantities, whose digits round-off moves.

    With ``split`` inside the decade (a requirement), the half of it on x's side: the span shown never
    straddles the requirement.

    >>> decade(4780.0), decade(600.0, split=360.0), decade(60.0, split=360.0), decade(200.0, split=360.0)
    ('10³–10⁴', '360–10³', '10¹–10²', '10²–360')
    """
    x = float(x)
    if not (np.isfinite(x) and x > 0):
        return "—" if np.isnan(x) else str(x)
    k = int(np.floor(np.log10(x)))
    lo, hi = f"10{str(k).translate(_SUPERSCRIPT)}", f"10{str(k + 1).translate(_SUPERSCRIPT)}"
    if split is not None and 10.0**k < split < 10.0**(k + 1):
        return f"{lo}–{split:g}" if x < split else f"{split:g}–{hi}"
    return f"{lo}–{hi}"


#: At most this many changed parameters are named on a figure or table; the rest are counted.
PROVENANCE_MAX_NAMED = 8


def provenance_line(stem: str, changed: Mapping[str, Any]) -> str:
    """``balloonlqr · notebooks/<stem>.ipynb · name=value, ...``: every changed parameter (see
    :attr:`balloonlqr.chapters.base.ChapterParams.source`), a mapping's entries as ``name.key=value``, past
    :data:`PROVENANCE_MAX_NAMED` the count of the rest; ``defaults`` when nothing changed."""
    items = []
    for name, value in changed.items():
        if isinstance(value, Mapping) and value:
            items += [f"{name}.{k}={_item(v)}" for k, v in value.items()]
        else:
            items.append(f"{name}={_item(value)}")
    if len(items) > PROVENANCE_MAX_NAMED:
        items = items[:PROVENANCE_MAX_NAMED] + [f"and {len(items) - PROVENANCE_MAX_NAMED} more"]
    return f"balloonlqr · notebooks/{stem}.ipynb · " + (", ".join(items) if items else "defaults")


def _item(value) -> str:
    return repr(value) if isinstance(value, str) else str(value)
