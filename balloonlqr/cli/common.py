"""What every part of the command shares: where the chapters live, a notebook found by name, the two errors."""

from __future__ import annotations

from pathlib import Path

__all__ = ["REPO", "NOTEBOOK_DIR", "BOOK_DIR", "BUILD_DIR", "UsageError", "NotebookFailed", "notebooks", "resolve_notebook"]

REPO = Path(__file__).resolve().parents[2]
NOTEBOOK_DIR = REPO / "notebooks"
BOOK_DIR = REPO / "book"
BUILD_DIR = REPO / "_build"


class UsageError(Exception):
    """Bad command-line input: exit status 2, nothing written."""


class NotebookFailed(Exception):
    """A notebook raised during execution: exit status 1, nothing written."""


def notebooks() -> list[Path]:
    """The chapter notebooks in ``notebooks/``, in book order."""
    return sorted(NOTEBOOK_DIR.glob("[0-9][0-9]_*.ipynb"))


def resolve_notebook(name: str) -> Path:
    """Find a notebook by name; the numeric prefix and ``.ipynb`` are optional.

    ``lqr_synthesis``, ``03_lqr_synthesis`` and ``03_lqr_synthesis.ipynb``
    all name ``notebooks/03_lqr_synthesis.ipynb``.

    Raises
    ------
    UsageError
        Listing the notebooks, when none has that name.
    """
    stem = Path(name).name
    if stem.endswith(".ipynb"):
        stem = stem[: -len(".ipynb")]
    for path in notebooks():
        if stem in (path.stem, path.stem.split("_", 1)[1]):
            return path
    known = ", ".join(p.stem.split("_", 1)[1] for p in notebooks()) or "none"
    raise UsageError(f"no notebook named {name!r}; the notebooks are: {known}")
