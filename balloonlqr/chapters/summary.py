"""Chapter 00, the paper against this study: every quantitative claim of Secs. III–V judged."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..book import plotting, report, results
from ..studies import claims
from .base import ChapterParams, check_plant, param, plant_params

__all__ = ["Params", "Summary", "compute"]


@dataclass(frozen=True)
class Params(ChapterParams):
    """The summary chapter's parameters."""

    stem: ClassVar[str] = "00_summary"
    plant: dict = param({}, "overrides of Table 1 values by field name, e.g. {g: 32.2, K_D: 0.3105}",
                        check=check_plant)

    def validate(self) -> None:
        plant_params(self)


@dataclass
class Summary:
    """The judged claims of the summary chapter."""

    P: Params
    rows: list
    counts: dict

    @property
    def source(self) -> str:
        return plotting.provenance(self.P.stem, {"plant": self.P.plant})

    def show_table(self) -> None:
        """The claims table, with its caption, and the count line."""
        report.show(report.claims_table(self.rows), self.source)
        print(f"{len(self.rows)} claims: " + ", ".join(f"{v} {k}" for k, v in self.counts.items()))

    def record(self) -> dict:
        """The results record of ``00_summary.json``."""
        return {"claims": self.rows, "counts": self.counts,
                "parameters": {"notebook": self.P.record(), "plant": plant_params(self.P).as_dict()}}

    def save(self, directory=".") -> None:
        path = results.save(self.P.stem, self.record(), directory)
        print(f"wrote {path.name}")


def compute(P: Params) -> Summary:
    """Judge every claim (:func:`balloonlqr.studies.claims.summary`) on the chapter's plant."""
    rows = claims.summary(plant_params(P))
    return Summary(P, rows, claims.counts(rows))
