"""Chapter 08, the errata: its parameters and results record.

The notebook recomputes the evidence and writes its rows with :mod:`balloonlqr.book.pages.errata`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..book import results
from ..model import paper
from .base import ChapterParams, check_plant, param, plant_params

__all__ = ["Params", "EVIDENCE_KEYS", "record", "save"]

#: The columns of the recomputed evidence, as the results file names them.
EVIDENCE_KEYS = ("where", "computed", "value", "compare", "compare_value")


@dataclass(frozen=True)
class Params(ChapterParams):
    """The errata chapter's parameters."""

    stem: ClassVar[str] = "10_errata"
    plant: dict = param({}, "overrides of Table 1 values for the recomputed evidence, e.g. {g: 32.2}",
                        check=check_plant)

    def validate(self) -> None:
        """The plant exists (Table 1 with the overrides)."""
        plant_params(self)


def record(P: Params, rows: list[list]) -> dict:
    """The results record of ``10_errata.json``: the errata and the evidence ``rows``, recomputed."""
    return {"errata": paper.ERRATA,
            "recomputed": [results.shown(dict(zip(EVIDENCE_KEYS, r)), ("value", "compare_value")) for r in rows],
            "parameters": {"notebook": P.record(), "plant": plant_params(P).as_dict()}}


def save(P: Params, rec: dict, directory=".") -> None:
    """Write ``10_errata.json`` into ``directory``."""
    print(f"wrote {results.save(P.stem, rec, directory).name}: {len(rec['errata'])} errata")
