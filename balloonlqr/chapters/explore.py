"""The Explore page (beyond the paper; issue 20): the grids' parameters and the two files it writes.

The notebook computes each grid with :mod:`balloonlqr.studies.explore` around the source chapters' default
runs and shows each figure's text alternative with :mod:`balloonlqr.book.pages.explore`.  It writes
``09_explore.json`` (every grid point's figures of merit, compared by ``verify``) and
``09_explore_curves.json.gz`` beside it (the curves the page plots); the page is drawn when the book is
rendered (:mod:`balloonlqr.book.explore_page`).
"""

from __future__ import annotations

import gzip
import json
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from ..book import results
from ..design import stability
from ..sim import closed_loop
from ..studies.explore import checks
from .base import ParameterError, WeightParams, param
from ..limits.bounds import check_count

__all__ = ["Params", "CURVES_SUFFIX", "record", "save"]

#: Suffix of the curves file written beside the results JSON (gzipped JSON, so that ``verify``, which reads every
#: ``*.json`` of a folder as a results file, leaves it alone; written with no time stamp, so byte for byte the same).
CURVES_SUFFIX = "_curves.json.gz"


@dataclass(frozen=True)
class Params(WeightParams):
    """The Explore page's grids."""

    stem: ClassVar[str] = "09_explore"
    fig6_scales: list[float] = param([0.25, 0.5, 1.0, 2.0, 4.0], "factors of each of the two largest MIMO state "
                                     "weights (Fig. 6 explorer)", check=checks.grid_scales)
    fig6_command_entries: list[str] = param(list(closed_loop.COMMAND_ENTRIES), "command entries of the Fig. 6 "
                                            "explorer", check=checks.subset(closed_loop.COMMAND_ENTRIES))
    fig6_drives: list[str] = param(list(closed_loop.DRIVES), "drives of the Fig. 6 explorer",
                                   check=checks.subset(closed_loop.DRIVES))
    fig6_every: int = param(10, "keep every n-th sample of the Fig. 6 curves", check=check_count(1, 100))
    sv_frictions: list[float] = param([-1.0, 0.0, 1.0], "friction changes of the Figs. 9-10 explorer (Sec. V: P "
                                      "+100 %, M -100 %)", check=checks.variations("friction"))
    sv_motor_constants: list[float] = param([-0.5, 0.0, 0.5], "motor-constant changes of the Figs. 9-10 explorer "
                                            "(P -50 %, M +50 %)", check=checks.variations("motor_constant"))
    sv_n_omega: int = param(400, "frequencies of the Figs. 9-10 explorer, log-spaced over the singular-value "
                            "chapter's range", check=check_count(50, 4000))
    stability_map_friction: list[float] = param([-1.0, 4.0, 26], "friction changes of the stability-map explorer: "
                                                "[start, stop, points]")
    stability_map_motor_constant: list[float] = param([-0.99, 2.01, 31], "motor-constant changes of the "
                                                      "stability-map explorer: [start, stop, points]")

    def validate(self) -> None:
        """The stability-map axes are grids the singular-value chapter accepts, of 3 to 101 points each."""
        stability.variation_grid(self.stability_map_friction, self.stability_map_motor_constant)
        for name in ("stability_map_friction", "stability_map_motor_constant"):
            n = getattr(self, name)[2]
            if not 3 <= n <= 101:
                raise ParameterError(f"{name}[2] = {n!r}: must be from 3 to 101 points")


def record(P: Params, fig6: dict, sv: dict, maps: dict, tr_plant, sv_plant) -> dict:
    """The results record of ``09_explore.json``: every grid point's figures, no curves, and the stable
    fraction of each stability map (``fig6``, ``sv`` and ``maps`` as :mod:`balloonlqr.studies.explore` gives
    them; ``tr_plant`` and ``sv_plant`` the time-response and singular-value chapters' plants)."""
    points = [{k: v for k, v in p.items() if k != "angle_deg"} for p in fig6["points"]]
    cells = [{k: v for k, v in c.items() if not k.startswith("sv_")} for c in sv["cells"]]
    loops = [{**{k: v for k, v in m.items() if k != "max_real"},
              "stable_fraction": float(np.mean(np.asarray(m["max_real"]) < 0))} for m in maps["loops"]]
    return {"fig6": {"weights": fig6["weights"], "scales": fig6["scales"], "points": points},
            "sv": {"n_omega": P.sv_n_omega, "cells": cells},
            "maps": {"friction": maps["friction"], "motor_constant": maps["motor_constant"], "loops": loops},
            "curves_file": f"{P.stem}{CURVES_SUFFIX}",
            "parameters": {"notebook": P.record(), "plant": tr_plant.as_dict(),
                           "singular_values_plant": sv_plant.as_dict()}}


def save(P: Params, rec: dict, curves: dict, directory=".") -> None:
    """Write ``09_explore.json`` and, beside it, the curves file (:func:`balloonlqr.book.pages.explore.curves`)."""
    name = f"{P.stem}{CURVES_SUFFIX}"
    data = gzip.compress((json.dumps(curves, separators=(",", ":"), allow_nan=False) + "\n").encode(), mtime=0)
    results.atomic_write(Path(directory) / name, lambda tmp: Path(tmp).write_bytes(data))
    path = results.save(P.stem, rec, directory)
    print(f"wrote {path.name} and {name}")
