"""Issue 29, A: prose lives in Markdown, and no number a rerun can change is typed in it.

A number typed in a notebook's Markdown goes stale when a rerun changes it.  This test reads every
Markdown cell of ``notebooks/<stem>.ipynb`` and fails when a number typed there equals, at the
precision it is typed with, a result of the chapter's ``book/<stem>.json``: such a number must be
glued (``{glue:text}``) or shown by a cell.

What counts as a typed number: a decimal with at least two significant digits (``0.80``, ``65.0``,
``−0.92``), or an integer with at least three (``4763``); a number followed by ``%`` is also compared
with the results' fractions times 100.  What is left alone, because a rerun cannot change it: glued
values and inline code (commands), section, equation, table, figure and reference numbers, and the
values that the results file records as inputs (``parameters``) or as the paper's (any key naming
``paper``), with the paper's printed tables (:mod:`balloonlqr.model.paper`) and its Sec. V cases.
"""

import json
import math
import re
from pathlib import Path

import pytest

from balloonlqr.design import study
from balloonlqr.model import paper

REPO = Path(__file__).resolve().parents[1]
SOURCES = sorted((REPO / "notebooks").glob("*.ipynb"))

#: A number as the prose types it: an optional sign (ASCII or the typographic minus), digits with
#: thousands separators, an optional fraction; ``%`` after it is captured.
NUMBER = re.compile(r"(?<![\w.])([-−]?)(\d{1,3}(?:,\d{3})+|\d+)(?:\.(\d+))?(?![\w.]*\d)(\s?%)?")
#: What is not prose: glue roles and inline code, display and inline math, link targets, cross-references.
STRIP = [re.compile(p) for p in (r"\{glue:[a-z]+\}`[^`]*`", r"`[^`]*`", r"\(\s*[#\w./-]*\.(?:ipynb|json|md)[^)]*\)",
                                 r"\{(?:ref|numref|cite|download|doc)\}`[^`]*`")]
#: A number that names a place in the paper or the book, not a value.
REFERENCE = re.compile(r"(?:Eqs?\.|Equations?|Tables?|Figs?\.|Figures?|Sec(?:s|tions?)?\.?|Part|Chapter|issue|"
                       r"\(|Ref\.)\s*\(?$")


def _numbers(tree, out, *, skip=False):
    """Every finite number of a results tree with a flag: inside ``parameters`` or a ``paper`` key."""
    if isinstance(tree, dict):
        for k, v in tree.items():
            _numbers(v, out, skip=skip or k == "parameters" or "paper" in str(k).lower())
    elif isinstance(tree, (list, tuple)):
        for v in tree:
            _numbers(v, out, skip=skip)
    elif isinstance(tree, (int, float)) and not isinstance(tree, bool) and math.isfinite(tree):
        out.append((float(tree), skip))


def _paper_values():
    """The numbers of the paper's printed tables and claims (:mod:`balloonlqr.model.paper`), and its Sec. V
    P and M cases (:data:`balloonlqr.design.study.CASES`, as fractions and in per cent)."""
    out = []
    for name in dir(paper):
        if name.isupper():
            _numbers(getattr(paper, name), out)
    for cases in study.CASES.values():
        for case in cases.values():
            out += [(v, True) for x in (case.friction, case.motor_constant) for v in (x, 100 * x)]
    return {abs(v) for v, _ in out} | {-abs(v) for v, _ in out}


def _typed(markdown: str):
    """The numbers typed in a Markdown cell: ``(text, value, decimals, percent)``."""
    for pattern in STRIP:
        markdown = pattern.sub(" ", markdown)
    for m in NUMBER.finditer(markdown):
        sign, whole, frac, pct = m.groups()
        if REFERENCE.search(markdown[max(0, m.start() - 12):m.start()].rstrip()):
            continue
        digits = (whole.replace(",", "") + (frac or "")).lstrip("0")
        if (frac is None and len(digits) < 3) or (frac is not None and len(digits) < 2):
            continue
        value = float(whole.replace(",", "") + ("." + frac if frac else ""))
        yield m.group(0).strip(), (-value if sign else value), len(frac or ""), bool(pct)


def _matches(value: float, decimals: int, percent: bool, results) -> bool:
    for v in results:
        for scale in ((1.0, 100.0) if percent else (1.0,)):
            if round(v * scale, decimals) == value and v != 0:
                return True
    return False


def test_the_number_finder_reads_what_the_issue_quotes():
    found = [t for t, *_ in _typed("μ certifies 0.80–0.82 of the MIMO loops' 0.88–0.90, or −0.92 dB; "
                                   "65.0 and 70.1 rpm, a 1.9–2.1 % spread; Eq. (46) and Table 2, Fig. 10; "
                                   "{glue:text}`x:.2f` rad/s, `-p dt 0.25`")]
    assert found == ["0.80", "0.82", "0.88", "0.90", "−0.92", "65.0", "70.1", "1.9", "2.1 %"]


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.stem)
def test_no_markdown_cell_types_a_number_of_the_chapters_results(path):
    results_file = REPO / "book" / f"{path.stem}.json"
    values = []
    _numbers(json.loads(results_file.read_text(encoding="utf-8")), values)
    exempt = _paper_values() | {v for v, skip in values if skip}
    results = [v for v, skip in values if not skip and v not in exempt]
    nb = json.loads(path.read_text(encoding="utf-8"))
    typed = [(i, text) for i, cell in enumerate(nb["cells"]) if cell["cell_type"] == "markdown"
             for text, value, decimals, percent in _typed("".join(cell["source"]))
             if value not in exempt and _matches(value, decimals, percent, results)]
    assert typed == [], "numbers of the results typed in Markdown (cell index, text): glue them"
