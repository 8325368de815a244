"""Chapter 00, the paper against this study: its parameters, checks and results record.

The notebook computes every claim's evidence with :mod:`balloonlqr.studies.claim_runs` and
:mod:`balloonlqr.studies.claims`, and writes the rows with :mod:`balloonlqr.book.pages.summary`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..book import results
from ..book.pages.summary import tally
from ..design import study
from ..model import design_models as models
from ..sim.engine import SimulationError
from ..studies import claim_runs
from .base import ChapterParams, check_plant, param, plant_params
from ..limits.bounds import check_design_models

__all__ = ["Params", "record", "save"]


@dataclass(frozen=True)
class Params(ChapterParams):
    """The summary chapter's parameters."""

    stem: ClassVar[str] = "00_summary"
    plant: dict = param({}, "overrides of Table 1 values by field name, e.g. {g: 32.2, K_D: 0.3105}",
                        check=check_plant)

    def validate(self) -> None:
        """The plant exists, its design models have Table 2's designs, and the claims' steps do not diverge."""
        params = plant_params(self)
        check_design_models(params, self.plant, {loop: study.weights(loop) for loop in models.LOOPS})
        designs = claim_runs.designs(params)
        try:
            claim_runs.case_steps(params, designs)
        except SimulationError as exc:
            raise ValueError(f"plant = {self.plant!r}: the steps of Sec. V's claims (nominal, P, M) "
                             f"diverge on this plant: {exc}") from None
        try:
            claim_runs.sensitivity(params, designs)
        except SimulationError as exc:
            raise ValueError(f"plant = {self.plant!r}: the steps of Sec. V's sensitivity claims (both drives, the "
                             f"friction and motor-constant changes) diverge on this plant: {exc}") from None


def _claim(row: dict) -> dict:
    """A claim for the results file: a value that shows numbers holds them (:func:`balloonlqr.book.results.shown`);
    a list of them keeps its text as printed beside it (``paper_text``, ``ours_text``: the digits shown)."""
    out = results.shown(row, ("paper", "ours"))
    for k in ("paper", "ours"):
        if isinstance(out[k], list):
            out[f"{k}_text"] = row[k]
    return out


def record(P: Params, rows: list[dict]) -> dict:
    """The results record of ``00_summary.json``: every claim row and the verdict counts (:func:`tally`)."""
    return {"claims": [_claim(r) for r in rows], "counts": tally(rows),
            "parameters": {"notebook": P.record(), "plant": plant_params(P).as_dict()}}


def save(P: Params, rec: dict, directory=".") -> None:
    """Write ``00_summary.json`` into ``directory``."""
    print(f"wrote {results.save(P.stem, rec, directory).name}")
