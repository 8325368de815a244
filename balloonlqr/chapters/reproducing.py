"""Chapter 09, reproducing this book: its parameter (the worked example's weights) and results record.

The notebook flies the example and formats it with :mod:`balloonlqr.book.pages.reproducing`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..book import results
from ..design import study, synthesis
from ..model import paper
from ..model.params import BalloonParams
from .base import ChapterParams, param

__all__ = ["Params", "EXAMPLE_KEYS", "record", "save"]

#: The columns of the example's table, as the results file names them.
EXAMPLE_KEYS = ("R", "overshoot_deg", "settling_time_s", "max_abs_u_D_V", "max_wheel_rpm")


@dataclass(frozen=True)
class Params(ChapterParams):
    """The reproducing chapter's parameters: the worked example's control weights."""

    stem: ClassVar[str] = "11_reproducing"
    example_mimo_R_diag: list[float] = param([1, 3], "the worked example's MIMO control weights (Table 2: "
                                             f"{paper.TABLE2['mimo']['R_diag']})")

    def validate(self) -> None:
        """The example's weights, on Table 2's Q, must give a continuous and a sampled MIMO design."""
        Q = paper.TABLE2["mimo"]["Q_diag"]
        model = synthesis.check_weights("mimo", Q, self.example_mimo_R_diag, BalloonParams(),
                                        q_name="mimo_Q_diag", r_name="example_mimo_R_diag")
        try:
            synthesis.design(model, Q, self.example_mimo_R_diag, study.RUN["dt"])
        except ValueError as exc:
            raise ValueError(f"example_mimo_R_diag = {self.example_mimo_R_diag!r}: no sampled design "
                             f"exists: {exc}") from None


def record(P: Params, rows: list[list[str]], environment: dict) -> dict:
    """The results record of ``11_reproducing.json``: the environment and the example's table ``rows``."""
    return {"environment": environment,
            "example": [results.shown(dict(zip(EXAMPLE_KEYS, r)), EXAMPLE_KEYS[1:]) for r in rows],
            "parameters": {"notebook": P.record(), "plant": BalloonParams().as_dict()}}


def save(P: Params, rec: dict, directory=".") -> None:
    """Write ``11_reproducing.json`` into ``directory``."""
    print(f"wrote {results.save(P.stem, rec, directory).name}")
