"""Chapter 02, the state spaces of Sec. III.A: its parameters and its results record."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..book import report, results
from ..design import study
from ..model import design_models as models
from .base import ChapterParams, check_plant, param, plant_params
from ..limits.bounds import check_design_models

__all__ = ["Params", "record", "save"]


@dataclass(frozen=True)
class Params(ChapterParams):
    """The state-space chapter's parameters."""

    stem: ClassVar[str] = "02_state_spaces"
    plant: dict = param({}, "overrides of Table 1 values by field name, e.g. {g: 32.2}", check=check_plant)

    def validate(self) -> None:
        """The plant exists, and each design model has the LQR design of Table 2's weights that the
        conditioning table solves (a plant far from Table 1's can lose it: R_D × 1000)."""
        check_design_models(plant_params(self), self.plant, {loop: study.weights(loop) for loop in models.LOOPS})


def record(P: Params, params, systems: dict, pbh: dict, conditioning: dict) -> dict:
    """The results record of ``02_state_spaces.json``.

    ``systems``, ``pbh`` and ``conditioning`` are keyed by ``(loop, motor)``: the design models of
    Eqs. (38)-(40), their PBH tests, and their conditioning (condition numbers recorded with the
    digits κε leaves, :func:`balloonlqr.book.report.condition_value`).
    """
    key = {(loop, motor): f"{loop}_{'motor' if motor else 'nomotor'}" for loop, motor in systems}
    conditioning = {key[k]: {**c, "cond_ctrb": report.condition_value(c["cond_ctrb"]),
                             "cond_riccati": report.condition_value(c["cond_riccati"])} for k, c in conditioning.items()}
    return {"pbh": {key[k]: {"min_sigma": p.min_sigma, "controllable": p.controllable} for k, p in pbh.items()},
            "conditioning": conditioning,
            "matrices": {key[k]: {"A": s.A, "B": s.B, "states": list(s.state_labels), "controls": list(s.input_labels)}
                         for k, s in systems.items()},
            "parameters": {"notebook": P.record(), "plant": params.as_dict()}}


def save(P: Params, rec: dict, directory=".") -> None:
    """Write ``rec`` as ``02_state_spaces.json`` into ``directory``."""
    print(f"wrote {results.save(P.stem, rec, directory).name}")
