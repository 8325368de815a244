"""Notebook hygiene: clean sources, deterministic executed copies."""

import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SOURCES = sorted((REPO / "notebooks").glob("*.ipynb"))
EXECUTED = sorted((REPO / "book").glob("*.ipynb"))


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


def test_no_package_index_is_named():
    """The project relies on the installers' configured index: no host or index URL in any tracked file."""
    import subprocess

    files = subprocess.run(["git", "ls-files"], cwd=REPO, capture_output=True, text=True).stdout.split()
    needles = ["index" + "-url", "pypi" + ".org", "pythonhosted" + ".org", "extra-" + "index"]
    hits = [(f, n) for f in files if (REPO / f).is_file() and not f.endswith((".png", ".ipynb"))
            for n in needles if n in (REPO / f).read_text(encoding="utf-8", errors="replace")]
    assert hits == []
