"""Chapter 03, LQR synthesis and Table 2 (Sec. III.B): the parameters and the results record.

The notebook designs the three loops itself (:func:`balloonlqr.design.synthesis.design`), compares
them with Table 2 (:mod:`balloonlqr.studies.claims`) and shows them
(:mod:`balloonlqr.book.pages.lqr_synthesis`); what is here is what it may change and what it saves.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import ClassVar

from ..book import results
from ..design import study, synthesis
from .base import WeightParams, check_plant, param, plant_params
from ..limits.bounds import DT_NOTE, check_design_models, check_sample_rule

__all__ = ["Params", "plant_params", "record", "save"]


@dataclass(frozen=True)
class Params(WeightParams):
    """The Table 2 chapter's parameters: the weights of the three loops, the interval, the plant."""

    stem: ClassVar[str] = "03_lqr_synthesis"
    dt: float = param(study.RUN["dt"], "sample interval of the discrete gains (Table 2)", unit="s",
                      check=partial(synthesis.check_dt, what="the sample interval of the discrete gains, s"),
                      limit=DT_NOTE)
    plant: dict = param({}, "overrides of Table 1 values by field name, e.g. {g: 32.2}", check=check_plant)

    def validate(self) -> None:
        params = plant_params(self)
        synthesis.check_loop_weights(params, self.weights, self.dt)
        check_sample_rule(params, self.weights, self.dt)
        check_design_models(params, self.plant, {"mimo": self.weights["mimo"]}, motor=(True,))


def record(P: Params, params, designs: dict, agreement: dict, motor_model, K_motor, E_motor) -> dict:
    """The results record of ``03_lqr_synthesis.json``.

    Parameters
    ----------
    P : Params
    params : BalloonParams
        The plant of the run (:func:`plant_params`).
    designs : dict
        ``{loop: LQRDesign}`` of :func:`balloonlqr.design.synthesis.design`, Table 2's motor-free models.
    agreement : dict
        ``{plant name: claims.agreement(...)}``.
    motor_model, K_motor, E_motor
        The 7-state model of Eq. (40), its gain and closed-loop eigenvalues (``synthesis.padded_lqr``).
    """
    out = {name: d.to_dict() for name, d in designs.items()}
    out["mimo_with_motor_states"] = {"states": list(motor_model.state_labels), "K_continuous": K_motor,
                                     "closed_loop_eigenvalues": synthesis.sort_eigenvalues(E_motor)}
    out["paper_agreement"] = agreement
    out["conventions"] = {"control_law": "v = -K x", "paper_gain_sign": "Table 2 prints G = -K"}
    out["parameters"] = {"notebook": P.record(), "plant": params.as_dict()}
    return out


def save(P: Params, out: dict, directory=".") -> None:
    """Write ``03_lqr_synthesis.json`` (the :func:`record`) into ``directory``."""
    path = results.save(P.stem, out, directory)
    print(f"wrote {path.name}: keys {', '.join(out)}")
