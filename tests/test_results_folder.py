"""Issue 18, friction "papermill directly": a notebook run by hand writes its results beside its output, never
into the repository.

The folder of the results file is the notebook's ``results_dir`` (the last line of every parameters
cell; :func:`balloonlqr.book.location.results_folder`): the folder given, else the output notebook's
folder when papermill injects its path (``--inject-output-path``), else the working directory.  Where that
implicit folder is the book's or a tracked folder of the repository (Run All in JupyterLab, papermill by
hand from the root), the results go to the ignored ``runs/notebooks/``; a ``results_dir`` given
explicitly is refused there, in the notebook's first cell, before the chapter computes anything.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from balloonlqr.book.location import BOOK_DIR, JUPYTER_RUNS, REPO, RESULTS_DIR_LINE, results_folder
from balloonlqr.chapters import MODULES, params_class

#: A guard against a hung subprocess, never a verdict.
HANG_GUARD_S = 3600
#: The chapter run by hand (one of the shortest).
BY_HAND = "02_state_spaces"


def test_the_folder_given_then_papermills_output_then_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert results_folder({}) == tmp_path
    assert results_folder({"PAPERMILL_OUTPUT_PATH": str(tmp_path / "sub" / "out.ipynb")}) == tmp_path / "sub"
    assert results_folder({"results_dir": str(tmp_path / "r"), "PAPERMILL_OUTPUT_PATH": "/elsewhere/o.ipynb"}) \
        == tmp_path / "r"


@pytest.mark.parametrize("namespace, cwd, message", [
    ({"results_dir": str(REPO)}, None, "results_dir = '{repo}': the folder given, {repo}, is a folder of the "
                                       "repository that holds tracked files. Give another folder, or leave "
                                       "results_dir = None (the results then go to runs/notebooks/), or run the "
                                       "chapter with balloonlqr run"),
    ({"results_dir": str(BOOK_DIR)}, None, "is the book's folder, which holds the reference results"),
    ({"results_dir": ""}, None, "results_dir = '': must be a folder's path, or None"),
    ({"results_dir": 3}, None, "results_dir = 3: must be a folder's path, or None"),
])
def test_the_repository_and_bad_values_are_refused(namespace, cwd, message, monkeypatch, tmp_path):
    monkeypatch.chdir(cwd or tmp_path)
    with pytest.raises(ValueError) as exc:
        results_folder(namespace)
    assert message.format(repo=REPO) in str(exc.value)


@pytest.mark.parametrize("namespace, cwd", [
    ({}, REPO),                                                   # papermill by hand from the root
    ({}, REPO / "notebooks"),                                     # Run All in JupyterLab
    ({"PAPERMILL_OUTPUT_PATH": "notebooks/out.ipynb"}, REPO),    # papermill --inject-output-path into notebooks/
    ({"PAPERMILL_OUTPUT_PATH": str(BOOK_DIR / "x.ipynb")}, None),
])
def test_an_implicit_folder_of_the_repository_becomes_the_ignored_runs_folder(namespace, cwd, monkeypatch, tmp_path):
    monkeypatch.chdir(cwd or tmp_path)
    assert results_folder(namespace) == JUPYTER_RUNS
    assert subprocess.run(["git", "check-ignore", "-q", str(JUPYTER_RUNS / "03_lqr_synthesis.json")],
                          cwd=REPO).returncode == 0


@pytest.mark.parametrize("stem", list(MODULES))
def test_every_parameters_cell_ends_with_results_dir(stem):
    assert params_class(stem).cell_source().endswith("\n" + RESULTS_DIR_LINE)
    assert "results_dir" not in params_class(stem).names()     # never a chapter parameter, never recorded


def _status() -> str:
    return subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=REPO, capture_output=True,
                          text=True, check=True).stdout


def _papermill(*args):
    return subprocess.run([sys.executable, "-m", "papermill", f"notebooks/{BY_HAND}.ipynb", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=HANG_GUARD_S)


def test_papermill_by_hand_writes_beside_the_output_or_refuses_and_leaves_the_repository_alone(tmp_path):
    before = _status()
    r = _papermill(str(tmp_path / "out.ipynb"), "--inject-output-path")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"{BY_HAND}.json", "out.ipynb"]
    assert json.loads((tmp_path / f"{BY_HAND}.json").read_text())["parameters"]["notebook"] == \
        params_class(BY_HAND)().record()
    # as the issue ran it, `papermill notebooks/X.ipynb out.ipynb` from the repository's root (and Run All in
    # JupyterLab, whose working directory is notebooks/): the results go to runs/notebooks/, which git ignores;
    # papermill's own output notebook is ignored too (/*.ipynb)
    out = REPO / f"out-{os.getpid()}.ipynb"
    result = JUPYTER_RUNS / f"{BY_HAND}.json"
    kept = result.read_bytes() if result.exists() else None
    try:
        r = _papermill(out.name)
        assert r.returncode == 0, r.stderr
        assert json.loads(result.read_text())["parameters"]["notebook"] == params_class(BY_HAND)().record()
        assert not (REPO / f"{BY_HAND}.json").exists()
        assert _status() == before        # nothing landed in the repository that git sees
    finally:
        out.unlink(missing_ok=True)
        if kept is None:
            result.unlink(missing_ok=True)
        else:
            result.write_bytes(kept)
