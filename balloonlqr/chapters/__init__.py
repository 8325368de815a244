"""One module per chapter: its ``Params`` (with its checks) and its results record.

A notebook shows its computation as calls into ``model``, ``design``, ``sim`` and ``studies``; it
takes its parameters and writes its results file through its chapter module, and formats its
tables and figures with :mod:`balloonlqr.book.pages`.  :data:`MODULES` maps each notebook
stem to its module; :func:`params_class` imports one on demand (the CLI stays light for
``--help``).
"""

from __future__ import annotations

import importlib

from ..book.location import results_folder

__all__ = ["MODULES", "chapter", "params_class", "listing", "results_folder"]

#: notebook stem -> chapter module (in ``balloonlqr.chapters``)
MODULES = {
    "00_summary": "summary",
    "01_dynamics": "dynamics",
    "02_state_spaces": "state_spaces",
    "03_lqr_synthesis": "lqr_synthesis",
    "04_singular_values": "singular_values",
    "05_time_responses": "time_responses",
    "06_pointing_accuracy": "pointing_accuracy",
    "07_monte_carlo": "monte_carlo",
    "08_pointing_design": "pointing_design",
    "09_explore": "explore",
    "10_errata": "errata",
    "11_reproducing": "reproducing",
}


def chapter(stem: str):
    """The chapter module of notebook ``stem`` (e.g. ``"03_lqr_synthesis"``)."""
    try:
        name = MODULES[stem]
    except KeyError:
        raise KeyError(f"no chapter {stem!r}; the chapters are {', '.join(MODULES)}") from None
    return importlib.import_module(f"{__name__}.{name}")


def params_class(stem: str):
    """The ``Params`` dataclass of notebook ``stem``."""
    return chapter(stem).Params


def listing(lookup=params_class) -> str:
    """Every chapter with its parameters and defaults, as ``balloonlqr list`` prints them.

    ``lookup(stem)`` gives a chapter's ``Params`` (default: :func:`params_class`).
    """
    parts = []
    for stem in MODULES:
        parts.append(f"{stem.split('_', 1)[1]}  (notebooks/{stem}.ipynb)")
        parts.append(lookup(stem).describe())
    return "\n".join(parts)
