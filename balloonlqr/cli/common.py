"""What every part of the command shares: where the chapters live, a notebook found by name, the two errors."""

from __future__ import annotations

from pathlib import Path

from ..book.location import BOOK_DIR, REPO  # light: no numerics

__all__ = ["REPO", "NOTEBOOK_DIR", "BOOK_DIR", "BUILD_DIR", "UsageError", "NotebookFailed", "notebooks",
           "resolve_notebook", "quoted", "shortened"]

NOTEBOOK_DIR = REPO / "notebooks"
BUILD_DIR = REPO / "_build"


class UsageError(Exception):
    """Bad command-line input: exit status 2, nothing written."""


class NotebookFailed(Exception):
    """A notebook raised during execution: exit status 1, nothing written."""


def notebooks() -> list[Path]:
    """The chapter notebooks in ``notebooks/``, in book order."""
    return sorted(NOTEBOOK_DIR.glob("[0-9][0-9]_*.ipynb"))


def resolve_notebook(name: str) -> Path:
    """Find a chapter's notebook by name (the numeric prefix is optional) or by path.

    ``lqr_synthesis`` and ``03_lqr_synthesis`` name
    ``notebooks/03_lqr_synthesis.ipynb``.  A name with a ``/`` or ending in
    ``.ipynb`` is a path: it must be an existing file, and one of the
    chapters' notebooks (``notebooks/*.ipynb``, however the path spells it).
    The command runs only the chapters, and never another file merely
    because its name matches one.

    Raises
    ------
    UsageError
        Listing the notebooks, when none has that name; naming the path, when
        it is not a chapter's notebook.
    """
    known = ", ".join(p.stem.split("_", 1)[1] for p in notebooks()) or "none"
    if "/" in name or name.endswith(".ipynb"):
        try:
            path = Path(name).resolve(strict=True)
        except (OSError, RuntimeError) as exc:
            why = "no such file" if isinstance(exc, FileNotFoundError) else (exc.strerror or str(exc))
            raise UsageError(f"notebook {quoted(name)}: {why}; name a chapter ({known}) or its file in "
                             f"{NOTEBOOK_DIR}") from None
        for nb in notebooks():
            if nb.resolve() == path:
                return nb
        raise UsageError(f"notebook {quoted(name)}: not one of the chapters' notebooks in {NOTEBOOK_DIR}; "
                         f"the chapters are: {known}")
    for path in notebooks():
        if name in (path.stem, path.stem.split("_", 1)[1]):
            return path
    raise UsageError(f"no notebook named {quoted(name)}; the notebooks are: {known}")


def quoted(text: str, limit: int = 120) -> str:
    """``repr(text)``, shortened in the middle beyond ``limit`` characters (for messages about long paths)."""
    return repr(text) if len(text) <= limit else repr(shortened(text, limit))


def shortened(text: str, limit: int = 120) -> str:
    """``text``, or beyond ``limit`` characters its two ends and its length."""
    if len(text) <= limit:
        return text
    return f"{text[:limit // 2]}…{text[-limit // 2:]} ({len(text)} characters)"
