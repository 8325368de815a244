"""Chapter 01, the dynamics of Sec. II: its parameters, the bounds of its self-checks, its results record."""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import ClassVar

from ..book import report, results
from ..model import dynamics
from ..model.params import ASSUMED
from ..limits import costs
from .base import ASSUMED_FIELDS, ChapterParams, assumed_plant, check_plant, param, plant_params
from ..limits.bounds import Size, Sizes

__all__ = ["Params", "record", "save", "JACOBIAN_BOUND", "COORDINATE_BOUND", "DRIFT_BOUNDS", "ASSUMED_FIELDS"]

#: Bounds fixed in advance for the round-off-sized errors: central differences (h², ε/h), the
#: exact change of coordinates, round-off over a run (momentum) and DOP853's rtol 1e-12 (energy).
JACOBIAN_BOUND, COORDINATE_BOUND = 1e-8, 1e-14
DRIFT_BOUNDS = {"momentum, no friction": 1e-12, "energy, no friction": 1e-10, "momentum, with friction": 1e-12}

#: The run lengths and their bounds (:func:`balloonlqr.limits.costs.dynamics`).
SIZES = Sizes(costs.dynamics, (Size("conservation_duration_s", "s"), Size("friction_duration_s", "s")))


@dataclass(frozen=True)
class Params(ChapterParams):
    """The dynamics chapter's parameters: the five values Table 1 lacks, the two run lengths, the plant."""

    stem: ClassVar[str] = "01_dynamics"
    renamed: ClassVar[dict] = {"conservation_t_final": "conservation_duration_s", "friction_t_final": "friction_duration_s"}
    I_B: float = assumed_plant("I_B")
    I_D: float = assumed_plant("I_D")
    I_BH: float = assumed_plant("I_BH")
    k_BD: float = assumed_plant("k_BD")
    k_GBH: float = assumed_plant("k_GBH")
    conservation_duration_s: float = param(
        1000.0, "length of the frictionless free-motion run", unit="s",
        check=partial(dynamics.check_t_final, what="the length of the frictionless run, s"),
        limit=SIZES.note("conservation_duration_s"))
    friction_duration_s: float = param(
        300.0, "length of the free-motion run with friction", unit="s",
        check=partial(dynamics.check_t_final, what="the length of the run with friction, s"),
        limit=SIZES.note("friction_duration_s"))
    plant: dict = param({}, "further overrides of Table 1 values by field name", check=check_plant)

    def validate(self) -> None:
        SIZES.check(self)
        plant_params(self, ASSUMED_FIELDS)


def record(P: Params, params, *, modes, linearisation, rigid_limit, drift, energy_monotone, assumed,
           errata) -> dict:
    """The results record of ``01_dynamics.json``.

    Parameters
    ----------
    modes, linearisation, rigid_limit, drift, energy_monotone, assumed, errata
        The torsional modes; ``{back-emf form: (Jacobian error, coordinate error)}`` of Eqs. (22)-(29);
        ``{scale: errors against Eq. (40)}``; the drifts keyed as :data:`DRIFT_BOUNDS`; whether the energy
        with friction never rose; the estimates of the assumed values; the errata of Sec. II's equations.
    """
    return {
        "torsional_modes": modes,
        "linearisation_errors": {
            k: {"jacobian": results.below(a, JACOBIAN_BOUND), "paper_variables": results.below(b, COORDINATE_BOUND)}
            for k, (a, b) in linearisation.items()},
        "rigid_limit_relative_errors": {f"{k:g}": [report.round_sig(e, 2) for e in v] for k, v in rigid_limit.items()},
        "conservation_drift": {k: results.below(v, DRIFT_BOUNDS[k]) for k, v in drift.items()},
        "energy_monotone_with_friction": energy_monotone,
        "assumed_parameters": assumed,
        "assumed_inputs": ASSUMED,
        "errata": errata,
        "parameters": {"notebook": P.record(), "plant": params.as_dict()},
    }


def save(P: Params, rec: dict, directory=".") -> None:
    """Write ``rec`` as ``01_dynamics.json`` into ``directory``."""
    print(f"wrote {results.save(P.stem, rec, directory).name}")
