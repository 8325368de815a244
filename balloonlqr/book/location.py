"""Where results may be written: the repository's folders, and the folder of a notebook's results file.

Light on purpose (no numerics): the command checks ``--out`` with :func:`protected` before
anything heavy is imported, and a notebook checks its ``results_dir`` with
:func:`results_folder` in its first cell, before the chapter computes.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path
from typing import Any, Mapping

__all__ = ["REPO", "BOOK_DIR", "RESULTS_DIR_LINE", "JUPYTER_RUNS", "protected", "results_folder"]

#: The repository's root (the folder that holds ``balloonlqr/``).
REPO = Path(__file__).resolve().parents[2]
#: The book's own folder: the executed notebooks and the reference results that ``verify`` reads.
BOOK_DIR = REPO / "book"

#: Where a notebook run by hand inside the repository writes its results (ignored by git: ``runs/``).
JUPYTER_RUNS = REPO / "runs" / "notebooks"

#: The last line of every chapter's parameters cell (not a chapter parameter: never recorded).
RESULTS_DIR_LINE = ("results_dir = None  # folder of the results file; None: beside the output notebook when "
                    "papermill gives its path (--inject-output-path), else the working directory")


def protected(path: Path) -> str | None:
    """Why ``path`` (resolved) must not receive a run's files, or ``None``.

    The book's folder is protected, and so is every folder of the repository in which git
    tracks files (the root included): a run there would overwrite the reference results or
    the sources.  Without git (a copy without its history), every folder of the repository
    but the ignored outputs ``runs/`` and ``_build/`` counts as tracked.
    """
    repo, book = REPO.resolve(), BOOK_DIR.resolve()
    if path == book or book in path.parents:
        return "is the book's folder, which holds the reference results that verify compares against"
    if path != repo and repo not in path.parents:
        return None
    rel = path.relative_to(repo)
    try:
        tracked = subprocess.run(["git", "-C", str(repo), "ls-files", "--", str(rel) if rel.parts else "."],
                                 capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        tracked = not rel.parts or rel.parts[0] not in ("runs", "_build")
    return "is a folder of the repository that holds tracked files" if tracked else None


def results_folder(namespace: Mapping[str, Any]) -> Path:
    """The folder of a chapter's results file, from a notebook's ``globals()``; checked before the chapter runs.

    ``results_dir`` (the last line of the parameters cell) names it.  When it is ``None``, the
    folder is that of the output notebook if papermill injected its path
    (``PAPERMILL_OUTPUT_PATH``: ``papermill --inject-output-path``), else the working
    directory; ``balloonlqr run`` executes in a temporary working directory and moves the
    files into ``--out`` itself.  Where that implicit folder is the book's or one that git
    tracks files in (:func:`protected`: a notebook opened in JupyterLab from ``notebooks/``, or
    papermill run by hand from the repository's root), the results go to :data:`JUPYTER_RUNS`
    instead, a folder git ignores, so that Run All just works and never writes into the
    repository.  A ``results_dir`` given explicitly is never redirected: a protected one is refused.

    Raises
    ------
    ValueError
        ``results_dir = ...: why``, naming the folder it resolved to.
    """
    results_dir = namespace.get("results_dir")
    output = namespace.get("PAPERMILL_OUTPUT_PATH")
    if results_dir is not None:
        if not isinstance(results_dir, (str, os.PathLike)) or not os.fspath(results_dir).strip():
            raise ValueError(f"results_dir = {results_dir!r}: must be a folder's path, or None")
        folder, how = Path(results_dir), "the folder given"
    elif output:
        folder, how = Path(output).parent, "the output notebook's folder"
    else:
        folder, how = Path.cwd(), "the working directory"
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"results_dir = {results_dir!r}: {how}, {folder}, is not a folder")
    why = protected(folder.resolve())
    if why and results_dir is None:
        JUPYTER_RUNS.mkdir(parents=True, exist_ok=True)
        return JUPYTER_RUNS
    if why:
        raise ValueError(
            f"results_dir = {results_dir!r}: {how}, {folder.resolve()}, {why}. Give another folder, or leave "
            f"results_dir = None (the results then go to {JUPYTER_RUNS.relative_to(REPO)}/), or run the chapter "
            f"with balloonlqr run")
    return folder
