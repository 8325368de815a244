"""Chapter 02, the state spaces of Sec. III.A: Eqs. (38)-(40) as built, controllability, scaling."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..book import plotting, report, results
from ..design import study, synthesis
from ..model import design_models as models
from ..model.params import BalloonParams
from .base import ChapterParams, check_plant, param, plant_params
from .bounds import check_design_models

__all__ = ["Params", "StateSpaces", "compute"]

#: The loops as this chapter's tables name them.
TITLES = {"elevation": "elevation", "siso": "decoupler-only azimuth", "mimo": "MIMO azimuth"}


@dataclass(frozen=True)
class Params(ChapterParams):
    """The state-space chapter's parameters."""

    stem: ClassVar[str] = "02_state_spaces"
    plant: dict = param({}, "overrides of Table 1 values by field name, e.g. {g: 32.2}", check=check_plant)

    def validate(self) -> None:
        """The plant exists, and each design model has the LQR design of Table 2's weights that the
        conditioning table solves (a plant far from Table 1's can lose it: R_D × 1000)."""
        check_design_models(plant_params(self), self.plant, {loop: study.weights(loop) for loop in models.LOOPS})


def _key(loop: str, motor: bool) -> str:
    return f"{loop}_{'motor' if motor else 'nomotor'}"


def _form(motor: bool) -> str:
    return "with motor" if motor else "motor omitted"


@dataclass
class StateSpaces:
    """The design models of the three loops, with and without motor states (:func:`compute`)."""

    P: Params
    params: BalloonParams
    systems: dict

    def show(self, markdown: str) -> None:
        """Display Markdown with the chapter's provenance line."""
        report.show(markdown, plotting.provenance(self.P.stem, {"plant": self.P.plant}))

    def show_matrices(self) -> None:
        """A and B of each model, as LaTeX, with its state and control vectors."""
        for loop in ("elevation", "siso", "mimo"):
            for motor in (True, False):
                s = self.systems[(loop, motor)]
                x = ", ".join(label.strip("$") for label in models.tex_labels(s.state_labels))
                v = ", ".join(label.strip("$") for label in models.tex_labels(s.input_labels))
                self.show(
                    f"**{TITLES[loop]}, Eq. ({models.EQUATIONS[loop]}), {'with' if motor else 'without'} "
                    f"motor states:** $x = [{x}]^\\mathsf{{T}}$, $v = [{v}]^\\mathsf{{T}}$\n\n"
                    f"$$A = {report.latex_matrix(s.A)}$$\n\n$$B = {report.latex_matrix(s.B)}$$")

    def show_controllability(self) -> None:
        """The PBH test of each model, with and without its integrator states."""
        rows = []
        for (loop, motor), s in self.systems.items():
            keep = [i for i, name in enumerate(s.state_labels) if name not in models.INTEGRATOR_STATES[loop]]
            for label, A, B in (("with integrators", s.A, s.B), ("without", s.A[np.ix_(keep, keep)], s.B[keep])):
                r = models.pbh_test(A, B)
                at0 = [sig for lam, sig in zip(r.eigenvalues, r.sigma_min) if abs(lam) < 1e-12]
                rows.append([TITLES[loop], _form(motor), label, A.shape[0], report.sci(r.min_sigma),
                             report.sci(min(at0)) if at0 else "—", "yes" if r.controllable else "**no**"])
        self.show(report.markdown_table(
            ["loop", "form", "states", "n", "PBH min σ", "min σ at λ = 0", "controllable"], rows))

    def conditioning(self) -> dict:
        """Per model: the spread of its time scales, cond(ctrb), cond(S) of the Table 2 design, rank(ctrb)."""
        record = {}
        for (loop, motor), s in self.systems.items():
            lam = np.abs(np.linalg.eigvals(s.A))
            lam = lam[lam > 1e-12]
            _, S, _ = synthesis.padded_lqr(s, *study.weights(loop))
            record[_key(loop, motor)] = {
                "eigenvalue_spread": float(lam.max() / lam.min()),
                "cond_ctrb": np.linalg.cond(models.ctrb_matrix(s)),
                "cond_riccati": np.linalg.cond(S),
                "rank_ctrb": models.ctrb_rank(s),
                "n": s.nstates,
            }
        return record

    def show_conditioning(self) -> None:
        """The table of :meth:`conditioning`, condition numbers with the digits κε leaves."""
        rows = [[TITLES[loop], _form(motor), report.sci(c["eigenvalue_spread"], 2),
                 report.condition_number(c["cond_ctrb"]), report.condition_number(c["cond_riccati"]),
                 f"{c['rank_ctrb']} of {c['n']}"]
                for (loop, motor), c in zip(self.systems, self.conditioning().values())]
        self.show(report.markdown_table(
            ["loop", "form", "max/min |λ| (nonzero)", "cond(ctrb)", "cond(S)", "rank(ctrb)"], rows))

    def record(self) -> dict:
        """The results record of ``02_state_spaces.json``."""
        pbh = {}
        for (loop, motor), s in self.systems.items():
            p = models.pbh_test(s)
            pbh[_key(loop, motor)] = {"min_sigma": p.min_sigma, "controllable": p.controllable}
        conditioning = {k: {**c, "cond_ctrb": report.condition_value(c["cond_ctrb"]),
                            "cond_riccati": report.condition_value(c["cond_riccati"])}
                        for k, c in self.conditioning().items()}
        matrices = {_key(loop, motor): {"A": s.A, "B": s.B, "states": list(s.state_labels),
                                        "controls": list(s.input_labels)}
                    for (loop, motor), s in self.systems.items()}
        return {"pbh": pbh, "conditioning": conditioning, "matrices": matrices,
                "parameters": {"notebook": self.P.record(), "plant": self.params.as_dict()}}

    def save(self, directory=".") -> None:
        """Write ``02_state_spaces.json`` into ``directory``."""
        path = results.save(self.P.stem, self.record(), directory)
        print(f"wrote {path.name}")


def compute(P: Params) -> StateSpaces:
    """The six design models (three loops, with and without motor states) on the chapter's plant."""
    params = plant_params(P)
    systems = {(loop, motor): models.design_model(loop, params, motor=motor)
               for loop in models.LOOPS for motor in (True, False)}
    return StateSpaces(P, params, systems)
