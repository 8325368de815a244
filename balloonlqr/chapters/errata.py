"""Chapter 08, the errata: every slip of the printed paper, with its evidence recomputed."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..book import plotting, report, results
from ..design import robustness
from ..model import design_models as models, dynamics, paper, paper_variables
from ..model.params import BalloonParams
from ..studies import claims
from .base import ChapterParams, check_plant, param, plant_params

__all__ = ["Params", "Errata", "compute", "recomputed_evidence"]

#: The columns of the recomputed evidence, as the results file names them.
EVIDENCE_KEYS = ("where", "computed", "value", "compare", "compare_value")


@dataclass(frozen=True)
class Params(ChapterParams):
    """The errata chapter's parameters."""

    stem: ClassVar[str] = "08_errata"
    plant: dict = param({}, "overrides of Table 1 values for the recomputed evidence, e.g. {g: 32.2}",
                        check=check_plant)

    def validate(self) -> None:
        plant_params(self)


def _max_gain_error(agreement: dict) -> float:
    return max(agreement["mimo"]["continuous_max_rel_error"], agreement["siso"]["continuous_max_rel_error"])


def recomputed_evidence(params: BalloonParams) -> list[list[str]]:
    """The key numbers behind the errata, recomputed on ``params``: one row per erratum checked.

    Each row: where, what is computed, its value, what it is compared with, that value.
    """
    m = models.design_model("mimo", params, motor=False)
    G = paper.table2_gain("mimo")
    a0 = claims.agreement(params)
    a1 = claims.agreement(BalloonParams().replace(**paper.RECONSTRUCTED_PLANT))
    dTD = np.array(paper_variables.relative_accelerations(params, 0, 0, 0, 0, 0, 1.0, 0.0))[1]   # Eq. (13)
    T = paper_variables.paper_coordinates()
    jac = T @ dynamics.azimuth_linear(params)[0] @ np.linalg.inv(T)                       # Eq. (24)
    margins = robustness.lehtomaki_margins(10 ** (paper.SEC5["min_sv_return_difference_db"] / 20))
    return [
        ["Table 2, sign", "max Re λ(A − BG) with the printed G",
         report.num(np.linalg.eigvals(m.A - m.B @ G).real.max(), 4), "max Re λ(A + BG)",
         report.num(np.linalg.eigvals(m.A + m.B @ G).real.max(), 4)],
        ["Table 1 K_D, g", "max rel. gain error, these parameters", report.pct(_max_gain_error(a0)),
         "with g = 32.2, K_D = 0.3105", report.pct(_max_gain_error(a1))],
        ["Eq. (13)", "coefficient of T_D, derived", report.sci(dTD, 4), "as printed (with k_D = K_D)",
         report.sci(dTD * params.K_D, 4)],
        ["Eq. (24)", "coefficient of δ̇, Jacobian", report.sci(jac[3, 3], 4), "as printed (no μ_D)",
         report.sci(-params.g * (1 / params.I_D + 1 / params.I_G_body), 4)],
        ["Sec. V", "lower gain margin from −0.9 dB (Ref. 9)", f"{margins.gain_margin_db[0]:.2f} dB", "as printed",
         "−5 dB"],
    ]


@dataclass
class Errata:
    """The errata table and the recomputed evidence (:func:`compute`)."""

    P: Params
    params: BalloonParams
    rows: list

    def show(self, markdown: str) -> None:
        """Display Markdown with the chapter's provenance line."""
        report.show(markdown, plotting.provenance(self.P.stem, {"plant": self.P.plant}))

    def show_errata(self) -> None:
        """Every erratum of :data:`balloonlqr.model.paper.ERRATA`, with the test that checks it."""
        self.show(report.markdown_table(
            ["where", "printed", "should read", "evidence (test)"],
            [[e["location"], e["printed"], e["should_read"], f"`{e['evidence']}`"] for e in paper.ERRATA]))

    def show_evidence(self) -> None:
        """The table of :func:`recomputed_evidence`."""
        self.show(report.markdown_table(["where", "computed", "value", "compare", "value"], self.rows))

    def record(self) -> dict:
        """The results record of ``08_errata.json``."""
        return {"errata": paper.ERRATA, "recomputed": [results.shown(dict(zip(EVIDENCE_KEYS, r)), ("value", "compare_value"))
                                                      for r in self.rows],
                "parameters": {"notebook": self.P.record(), "plant": self.params.as_dict()}}

    def save(self, directory=".") -> None:
        """Write ``08_errata.json`` into ``directory``."""
        path = results.save(self.P.stem, self.record(), directory)
        print(f"wrote {path.name}: {len(paper.ERRATA)} errata")


def compute(P: Params) -> Errata:
    """The recomputed evidence on the chapter's plant."""
    params = plant_params(P)
    return Errata(P, params, recomputed_evidence(params))
