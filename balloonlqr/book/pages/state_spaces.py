"""The matrices and tables of chapter 02 (Sec. III.A, the state spaces), formatted from the notebook's results.

The dictionaries are keyed by ``(loop, motor)``: a loop of :data:`balloonlqr.model.design_models.LOOPS`
and whether the model keeps its motor states.  Each function displays its output stamped with
``source`` (``P.source``, the run's provenance).
"""

from __future__ import annotations

from ...model import design_models as models
from .. import report

__all__ = ["TITLES", "matrices", "controllability_table", "conditioning_table"]

#: The loops as this chapter's tables name them.
TITLES = {"elevation": "elevation", "siso": "decoupler-only azimuth", "mimo": "MIMO azimuth"}


def _form(motor: bool) -> str:
    return "with motor" if motor else "motor omitted"


def matrices(systems: dict, source: str) -> None:
    """A and B of each design model of Eqs. (38)-(40) as LaTeX, with its state and control vectors,
    elevation first.

    Parameters
    ----------
    systems : dict
        ``{(loop, motor): control.StateSpace}`` (:func:`balloonlqr.model.design_models.design_model`).
    source : str
        The provenance line.
    """
    for loop in ("elevation", "siso", "mimo"):
        for motor in (True, False):
            s = systems[(loop, motor)]
            x = ", ".join(label.strip("$") for label in models.tex_labels(s.state_labels))
            v = ", ".join(label.strip("$") for label in models.tex_labels(s.input_labels))
            report.show(
                f"**{TITLES[loop]}, Eq. ({models.EQUATIONS[loop]}), {'with' if motor else 'without'} "
                f"motor states:** $x = [{x}]^\\mathsf{{T}}$, $v = [{v}]^\\mathsf{{T}}$.\n\n"
                f"$$A = {report.latex_matrix(s.A)}$$\n\n$$B = {report.latex_matrix(s.B)}$$", source)


def controllability_table(pbh: dict, pbh_pd: dict, source: str) -> None:
    """The PBH test of each model with its integrator states, and without them.

    Parameters
    ----------
    pbh, pbh_pd : dict
        ``{(loop, motor): PBHResult}`` (:func:`balloonlqr.model.design_models.pbh_test`) of each model,
        and of the same model with its integrator states removed.
    source : str
        The provenance line.
    """
    rows = []
    for (loop, motor), r_full in pbh.items():
        for label, r in (("with integrators", r_full), ("without", pbh_pd[(loop, motor)])):
            at0 = [sig for lam, sig in zip(r.eigenvalues, r.sigma_min) if abs(lam) < 1e-12]
            rows.append([TITLES[loop], _form(motor), label, len(r.eigenvalues), report.sci(r.min_sigma),
                         report.sci(min(at0)) if at0 else "—", "yes" if r.controllable else "**no**"])
    report.show(report.markdown_table(
        ["loop", "form", "states", "n", "PBH min σ", "min σ at λ = 0", "controllable"], rows), source)


def conditioning_table(conditioning: dict, source: str) -> None:
    """The spread of each model's time scales, cond(ctrb), cond(S) of its Table 2 design and rank(ctrb);
    a condition number with the digits κε leaves (:func:`balloonlqr.book.report.condition_number`).

    Parameters
    ----------
    conditioning : dict
        ``{(loop, motor): {"eigenvalue_spread", "cond_ctrb", "cond_riccati", "rank_ctrb", "n"}}``.
    source : str
        The provenance line.
    """
    rows = [[TITLES[loop], _form(motor), report.sci(c["eigenvalue_spread"], 2),
             report.condition_number(c["cond_ctrb"]), report.condition_number(c["cond_riccati"]),
             f"{c['rank_ctrb']} of {c['n']}"] for (loop, motor), c in conditioning.items()]
    report.show(report.markdown_table(
        ["loop", "form", "max/min |λ| (nonzero)", "cond(ctrb)", "cond(S)", "rank(ctrb)"], rows), source)
