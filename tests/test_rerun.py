"""Issue 29: the rerun loop — notebooks that show the study, a run you can read, and compare.

* every chapter notebook that computes (01-07 and the pointing design) imports from the study's
  rooms (``balloonlqr.model``, ``.design``, ``.sim``, ``.studies``) and calls what it imports in a
  code cell; the rendered pages of 03, 04 and 05 show the LQR call, the singular-value call and the
  simulation call;
* ``balloonlqr/chapters/`` keeps only what a chapter needs beyond the study (at most 2,500 lines);
* ``balloonlqr run lqr_synthesis -p mimo_R_diag '[1, 20]' --out D`` writes ``D/<stem>.html`` with
  its figures embedded, prints the chapter's headline changes with arrows, and stamps its tables
  and figures with ``mimo_R_diag``; ``balloonlqr compare D`` prints the same headline changes.
"""

import ast
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from balloonlqr import chapters

REPO = Path(__file__).resolve().parents[1]
#: A guard against a hung subprocess, never a verdict.
HANG_GUARD_S = 3600
ROOMS = ("balloonlqr.model", "balloonlqr.design", "balloonlqr.sim", "balloonlqr.studies")
#: The chapters whose notebooks compute (the others gather, list or explain).
COMPUTING = [s for s in chapters.MODULES if chapters.MODULES[s] in (
    "dynamics", "state_spaces", "lqr_synthesis", "singular_values", "time_responses", "pointing_accuracy",
    "monte_carlo", "pointing_design")]
#: Per page: the call its code must show (a regular expression on the code cells' source).
CORE_CALLS = {"lqr_synthesis": r"\b(?:control\.)?d?lqr\(", "singular_values": r"\bsingular_values?\w*\(",
              "time_responses": r"\bsimulate\("}


def _code(stem: str, where: str = "book") -> str:
    nb = json.loads((REPO / where / f"{stem}.ipynb").read_text(encoding="utf-8"))
    return "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code"
                     and "injected-parameters" not in c["metadata"].get("tags", []))


@pytest.mark.parametrize("stem", COMPUTING)
def test_the_notebook_calls_the_study_rooms_in_visible_cells(stem):
    tree = ast.parse(_code(stem, "notebooks"))
    imported = {alias.asname or alias.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
                and (node.module or "").startswith(ROOMS) for alias in node.names}
    imported |= {alias.asname or alias.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
                 for alias in node.names if alias.name.startswith(ROOMS)}
    called = {node.func.value.id if isinstance(node.func, ast.Attribute) and isinstance(node.func.value, ast.Name)
              else getattr(node.func, "id", None) for node in ast.walk(tree) if isinstance(node, ast.Call)}
    assert imported & called, f"{stem}: nothing imported from {ROOMS} is called ({sorted(imported)})"


@pytest.mark.parametrize("name, call", CORE_CALLS.items())
def test_the_rendered_page_shows_its_core_call(name, call):
    (stem,) = [s for s, m in chapters.MODULES.items() if m == name]
    assert re.search(call, _code(stem)), f"{stem}'s code shows no {call}"


def test_the_chapters_package_keeps_at_most_2500_lines():
    lines = sum(len(p.read_text(encoding="utf-8").splitlines()) for p in (REPO / "balloonlqr" / "chapters").glob("*.py"))
    assert lines <= 2500, lines


@pytest.fixture(scope="module")
def rerun(lqr_rerun):
    """``balloonlqr run lqr_synthesis -p mimo_R_diag '[1, 20]' --out D`` (conftest's :func:`lqr_rerun`)."""
    return lqr_rerun


def _headline_changes(text: str) -> list[str]:
    return [line.strip() for line in text.splitlines()
            if "→" in line and line.startswith("  ") and not line.strip().startswith("03_")]


def test_a_run_writes_its_page_as_html_with_the_figures_embedded(rerun):
    out, _ = rerun
    stem = next(s for s, m in chapters.MODULES.items() if m == "lqr_synthesis")
    html = (out / f"{stem}.html").read_text(encoding="utf-8")
    assert "data:image/png;base64," in html and "<summary>Show code</summary>" in html
    assert not re.search(r"<(?:script|link|img)[^>]+(?:src|href)=[\"']https?://", html)   # reads offline


def test_a_run_prints_its_headline_changes_and_compare_prints_the_same(rerun):
    out, stdout = rerun
    changes = _headline_changes(stdout)
    assert len(changes) >= 3, stdout
    r = subprocess.run([sys.executable, "-m", "balloonlqr", "compare", str(out)], cwd=REPO, capture_output=True,
                       text=True, timeout=HANG_GUARD_S)
    assert r.returncode == 0, r.stderr
    assert _headline_changes(r.stdout)[:len(changes)] == changes
    assert "parameters.notebook.mimo_R_diag[1]: 10 → 20" in r.stdout


def test_a_runs_tables_and_figures_name_the_changed_parameter(rerun):
    out, _ = rerun
    stem = next(s for s, m in chapters.MODULES.items() if m == "lqr_synthesis")
    nb = json.loads((out / f"{stem}.ipynb").read_text(encoding="utf-8"))
    stamps = [text for c in nb["cells"] if c["cell_type"] == "code" for o in c.get("outputs", [])
              for text in ["".join(o.get("data", {}).get("text/markdown", ""))] if "balloonlqr · notebooks/" in text]
    assert stamps and all("mimo_R_diag=[1, 20]" in s for s in stamps)
    book = json.loads((REPO / "book" / f"{stem}.ipynb").read_text(encoding="utf-8"))
    assert "· defaults*" in json.dumps(book, ensure_ascii=False)     # the book's own tables say "defaults"
