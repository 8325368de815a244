"""Notebook hygiene: clean sources, thin notebooks, parameters cells derived from ``Params``."""

import json
import subprocess
from pathlib import Path

import pytest

from balloonlqr import chapters

REPO = Path(__file__).resolve().parents[1]
SOURCES = sorted((REPO / "notebooks").glob("*.ipynb"))
EXECUTED = sorted((REPO / "book").glob("*.ipynb"))
#: Limits of issue 17, Sec. 4: lines of one code cell (the parameters cell exempt), and of all notebooks.
MAX_CELL_LINES, MAX_NOTEBOOK_LINES = 15, 700


def _code_cells(path):
    nb = json.loads(path.read_text(encoding="utf-8"))
    return [c for c in nb["cells"] if c["cell_type"] == "code"]


def _is_parameters(cell) -> bool:
    return "parameters" in cell["metadata"].get("tags", [])


def _lines(cell) -> int:
    """Code lines of a cell: the lines that are not blank."""
    return sum(1 for line in "".join(cell["source"]).splitlines() if line.strip())


def params_of(stem):
    """The chapter's ``Params`` (every chapter has its module)."""
    return chapters.params_class(stem)


def test_there_are_notebooks():
    assert SOURCES and EXECUTED
    assert [p.name for p in SOURCES] == [p.name for p in EXECUTED]


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_sources_have_no_outputs_and_one_parameters_cell(path):
    nb = json.loads(path.read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert all(not c.get("outputs") and c.get("execution_count") is None for c in code)
    tagged = [c for c in code if "parameters" in c["metadata"].get("tags", [])]
    assert len(tagged) == 1
    assert nb["metadata"]["kernelspec"]["name"] == "python3"
    # the reader sees the parameters; all other code is folded (hide-input) or removed (remove-input)
    for c in code:
        tags = set(c["metadata"].get("tags", []))
        assert len(tags & {"parameters", "hide-input", "remove-input"}) == 1, "".join(c["source"])[:80]


@pytest.mark.parametrize("path", EXECUTED, ids=lambda p: p.name)
def test_executed_copies_are_deterministic(path):
    text = path.read_text()
    for key in ('"start_time"', '"end_time"', '"duration"', '"iopub.execute_input"', '"papermill"'):
        assert key not in text, key
    nb = json.loads(text)
    meta = nb["metadata"]["balloonlqr"]
    assert meta["parameters"] == {}  # the book is built with the defaults
    assert meta["source"] == f"notebooks/{path.name}"
    assert (path.with_suffix(".json")).exists()
    assert not any("0x" in o.get("data", {}).get("text/plain", "")
                   for c in nb["cells"] if c["cell_type"] == "code" for o in c.get("outputs", []))


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.stem)
def test_the_parameters_cell_is_derived_from_params(path):
    """The notebook's parameters cell is ``Params.cell_source()``: the defaults live in the dataclass only."""
    P = params_of(path.stem)
    (cell,) = [c for c in _code_cells(path) if _is_parameters(c)]
    assert "".join(cell["source"]).rstrip("\n") == P.cell_source()


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.stem)
def test_no_code_cell_is_longer_than_15_lines(path):
    params_of(path.stem)
    long = {i: _lines(c) for i, c in enumerate(_code_cells(path)) if not _is_parameters(c) and _lines(c) > MAX_CELL_LINES}
    assert long == {}, f"code cells (by index) over {MAX_CELL_LINES} lines"


def test_the_notebooks_hold_at_most_700_code_lines():
    """All notebooks together, the parameters cells (generated from ``Params``) left out."""
    counts = {p.stem: sum(_lines(c) for c in _code_cells(p) if not _is_parameters(c)) for p in SOURCES}
    assert sum(counts.values()) <= MAX_NOTEBOOK_LINES, counts


@pytest.mark.parametrize("path", EXECUTED, ids=lambda p: p.stem)
def test_the_book_executes_the_current_sources(path):
    """Each committed notebook holds its source's cells: nbval re-executing ``book/`` runs today's chapters."""
    executed, source = _code_cells(path), _code_cells(REPO / "notebooks" / path.name)
    assert ["".join(c["source"]) for c in executed] == ["".join(c["source"]) for c in source]


def test_no_package_index_is_named():
    """The project relies on the installers' configured index: no host or index URL in any tracked file."""
    files = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True).stdout.split()
    needles = ["index" + "-url", "pypi" + ".org", "pythonhosted" + ".org", "extra-" + "index"]
    hits = [(f, n) for f in files if (REPO / f).is_file() and not f.endswith((".png", ".ipynb"))
            for n in needles if n in (REPO / f).read_text(encoding="utf-8", errors="replace")]
    assert hits == []


@pytest.mark.parametrize("path", EXECUTED, ids=lambda p: p.stem)
def test_no_cell_displays_a_raw_value(path):
    """A cell shows what the page formats (tables, figures, printed lines), never a raw Python value: its repr
    carries every digit, which the precision policy forbids (a cell ending in an expression displays it)."""
    raw = [i for i, c in enumerate(_code_cells(path)) for o in c.get("outputs", [])
           if o.get("output_type") == "execute_result"]
    assert raw == [], f"code cells (by index) that display their last expression: {raw}"
