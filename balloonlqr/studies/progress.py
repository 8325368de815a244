"""Progress of the long loops (pointing runs, Monte Carlo chunks), shown by the command, never in a notebook.

A notebook's own output must not hold a progress bar: the book and nbval compare every output,
and a bar's timings differ from run to run.  So a long loop wraps its iterable in :func:`bar`,
which draws a tqdm bar only when ``$BALLOONLQR_PROGRESS`` names a file, and writes it there.
``balloonlqr run`` (unless ``--no-progress``) starts the kernel with that variable set to a file
of its temporary execution folder and copies what the bar writes to its own stderr, under the
per-cell bar.  ``balloonlqr book``, nbval and papermill by hand leave it unset: the loop runs
without a bar, and nothing else changes.
"""

from __future__ import annotations

import os
from typing import Iterable, TypeVar

__all__ = ["PROGRESS_ENV", "bar", "enabled"]

#: The environment variable naming the file that the bars are drawn into.
PROGRESS_ENV = "BALLOONLQR_PROGRESS"
#: Seconds between two redraws of a bar: often enough to see it move, rarely enough to cost nothing.
REDRAW_S = 0.5

T = TypeVar("T")
_stream = None


def enabled() -> bool:
    """Whether the bars are drawn (``$BALLOONLQR_PROGRESS`` names a file)."""
    return bool(os.environ.get(PROGRESS_ENV))


def _file():
    """The bars' file, opened once; ``None`` (no bar, one warning) when it cannot be opened.

    The bars are cosmetic: a variable that names a file nobody can write (a missing folder, set by
    hand) must not stop the computation.
    """
    global _stream
    name = os.environ[PROGRESS_ENV]
    if _stream is None or _stream.closed or _stream.name != name:
        try:
            _stream = open(name, "a", encoding="utf-8", buffering=1)
        except OSError as exc:
            import warnings

            warnings.warn(f"{PROGRESS_ENV} = {name!r}: {exc.strerror or exc}; the progress bars are not drawn",
                          stacklevel=3)
            os.environ.pop(PROGRESS_ENV)
            return None
    return _stream


def bar(iterable: Iterable[T], desc: str, total: int | None = None) -> Iterable[T]:
    """``iterable`` with a tqdm bar named ``desc`` when the command shows progress; else ``iterable`` itself.

    The bar sits on the line below the command's per-cell bar and disappears when the loop ends.

    Examples
    --------
    Without ``$BALLOONLQR_PROGRESS`` (a notebook run by the book, nbval or papermill) the loop
    is the iterable itself:

    >>> import os
    >>> _ = os.environ.pop(PROGRESS_ENV, None)
    >>> items = [1, 2, 3]
    >>> bar(items, "runs") is items
    True
    """
    stream = _file() if enabled() else None
    if stream is None:
        return iterable
    from tqdm import tqdm  # only when drawn

    return tqdm(iterable, desc=desc, total=total, file=stream, leave=False, position=1, mininterval=REDRAW_S,
                dynamic_ncols=False, ncols=100)
