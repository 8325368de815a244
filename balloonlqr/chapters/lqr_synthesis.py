"""Chapter 03, LQR synthesis and Table 2 (Sec. III.B): the gains and eigenvalues of the three loops."""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import ClassVar

import numpy as np

from ..book import plotting, report, results
from ..design import study, synthesis
from ..model import design_models as models, paper
from ..model.params import BalloonParams
from ..studies import claims
from .base import WeightParams, check_plant, param, plant_params
from .bounds import DT_NOTE, check_design_models, check_sample_rule
from .. import lazy

plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["Params", "Synthesis", "compute"]


#: The sample intervals of the table that sets the two discretisations side by side (besides ``dt``), s.
DISCRETISATION_INTERVALS = (1.0, 3.0, 10.0)

#: Bound fixed in advance for the Riccati residuals, which are round-off.
RESIDUAL_BOUND = 1e-12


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

    @property
    def source(self) -> str:
        """The provenance line of the chapter's tables and figure."""
        return plotting.provenance(self.stem, {k: getattr(self, k) for k in ("mimo_R_diag", "siso_R_diag", "dt",
                                                                             "plant")})


def _labels(d: synthesis.LQRDesign):
    return models.tex_labels(d.model.state_labels), models.tex_labels(d.model.input_labels)


@dataclass
class Synthesis:
    """The designs of the chapter (:func:`compute`) and what it shows of them."""

    P: Params
    params: BalloonParams
    designs: dict
    agreement: dict
    motor_design: tuple       # (model, K, S, E) of the 7-state MIMO design

    def show(self, markdown: str) -> None:
        """Display Markdown with the chapter's provenance line."""
        report.show(markdown, self.P.source)

    def show_design_models(self) -> None:
        """The PBH test and rank(ctrb) of every design model, and the column norms of the 7-state ctrb."""
        rows = []
        for loop in models.LOOPS:
            for motor in (True, False):
                s = models.design_model(loop, self.params, motor=motor)
                pbh = models.pbh_test(s)
                rows.append([loop, "with motor (as printed)" if motor else "motor omitted", s.nstates,
                             report.sci(pbh.min_sigma), report.cnum(pbh.worst_eigenvalue, 4),
                             "yes" if pbh.controllable else "**no**", f"{models.ctrb_rank(s)} of {s.nstates}"])
        self.show(report.markdown_table(
            ["loop", "form", "states", "PBH min σ", "at λ", "controllable", "rank(ctrb)"], rows))
        norms = np.linalg.norm(models.ctrb_matrix(models.design_model("mimo", self.params, motor=True)), axis=0)
        print(f"7-state MIMO controllability matrix: column norms from {norms.min():.1e} to {norms.max():.1e}")

    def show_gains(self, loop: str, kind: str) -> None:
        """Table 2's printed gains of ``loop`` beside ours (``kind``: continuous or discrete)."""
        d = self.designs[loop]
        states, controls = _labels(d)
        K = d.K_continuous if kind == "continuous" else d.K_discrete_zoh
        self.show(report.gain_comparison_table(claims.compare_gains(loop, kind, K), controls, states))

    def show_eigenvalues(self, loop: str) -> None:
        """Table 2's open- and closed-loop eigenvalues of ``loop`` beside ours."""
        d = self.designs[loop]
        for which, E in (("open", d.open_loop_eigenvalues), ("closed", d.closed_loop_eigenvalues)):
            self.show(f"**{which.capitalize()} loop**\n\n"
                      + report.eigenvalue_comparison_table(claims.compare_eigenvalues(loop, which, E)))

    def show_decoupler_only(self) -> None:
        """Gains and eigenvalues of the decoupler-only loop, and its integral gain against √(Q₁₁/R)."""
        self.show_gains("siso", "continuous")
        self.show_gains("siso", "discrete")
        self.show_eigenvalues("siso")
        d = self.designs["siso"]
        print(f"sqrt(Q11/R) = {np.sqrt(d.Q[0, 0] / d.R[0, 0]):.6f}, |K1| = {abs(d.K_continuous[0, 0]):.6f}")

    def eigenvalue_figure(self) -> None:
        """The closed-loop eigenvalues of both azimuth loops with the printed ones."""
        with plotting.style():
            fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.8))
            for ax, loop, title in zip(axes, ("mimo", "siso"), ("MIMO azimuth", "decoupler-only azimuth")):
                plotting.eigenvalue_map(ax, self.designs[loop].closed_loop_eigenvalues,
                                        paper.table2_eigenvalues(loop))
                ax.set_title(f"{title}: closed-loop eigenvalues")
            fig.tight_layout()
            plotting.show(fig, self.P.source)

    def print_sign_check(self) -> None:
        """The printed G as ``v = -Gx`` (Eq. (43)) and as ``v = +Gx``: only the second is stable."""
        for loop in ("mimo", "siso"):
            A, B = self.designs[loop].model.A, self.designs[loop].model.B
            G = paper.table2_gain(loop, "continuous")
            for sign, law in ((-1, "v = -G x"), (+1, "v = +G x")):
                eig = np.sort_complex(np.linalg.eigvals(A + sign * B @ G))
                print(f"{loop:5s} {law}: max Re(eig) = {eig.real.max():+.4f}; eigenvalues "
                      + ", ".join(report.cnum(e, 4) for e in eig))

    def show_agreement(self) -> None:
        """The largest differences from Table 2 for this run's plant, g = 32.2, and g = 32.2 with K_D = 0.3105."""
        a0 = self.agreement["this run's plant parameters"]
        report.glue("t2_max_rel_error_pct",
                    100 * max(a0["mimo"]["continuous_max_rel_error"], a0["siso"]["continuous_max_rel_error"]))
        report.glue("t2_siso_open_loop", -self.params.g * self.params.mu_D / self.params.I_G)
        rows = [[name, report.pct(a["mimo"]["continuous_max_rel_error"]),
                 report.pct(a["siso"]["continuous_max_rel_error"]), "yes" if a["discrete_all_within"] else "**no**",
                 report.sci(a["max_eigenvalue_distance"], 2), "yes" if a["eigenvalues_all_within"] else "**no**"]
                for name, a in self.agreement.items()]
        self.show(report.markdown_table(
            ["parameters", "MIMO max rel. error", "decoupler-only max rel. error", "discrete gains within rounding",
             "max eigenvalue distance", "printed eigenvalues within tolerance"], rows))

    def show_discretisation(self) -> None:
        """max|K_lqrd − K_zoh| / max|K_zoh| at several intervals, and the Riccati residuals at ``dt``."""
        rows = []
        for h in (self.P.dt, *DISCRETISATION_INTERVALS):
            row = [report.num(h, 1)]
            for loop, base in self.designs.items():
                d = base if h == self.P.dt else synthesis.design(base.model, base.Q, base.R, h)
                rel = np.max(np.abs(d.K_discrete_lqrd - d.K_discrete_zoh)) / np.max(np.abs(d.K_discrete_zoh))
                floor = report.accuracy_floor(np.linalg.cond(base.S_continuous))
                row.append(report.below(rel, floor) if rel < floor else report.sci(rel, 1))
            rows.append(row)
        self.show(report.markdown_table(["Δt (s)", "MIMO", "decoupler-only", "elevation"], rows))
        b = partial(report.below, bound=RESIDUAL_BOUND)
        self.show("Relative difference max|K_lqrd − K_zoh| / max|K_zoh|. Riccati residuals at Δt = "
                  f"{report.num(self.P.dt, 2)} s: "
                  + ", ".join(f"{loop}: CARE {b(d.care_residual)}, DARE (a) {b(d.dare_residual_zoh)}, "
                              f"DARE (b) {b(d.dare_residual_lqrd)}" for loop, d in self.designs.items()))

    def show_motor_states(self) -> None:
        """The MIMO design repeated on the 7-state model of Eq. (40): its gain and eigenvalues."""
        m7, K7, _, E7 = self.motor_design
        poles = (self.params.R_W / self.params.L_W, self.params.R_D / self.params.L_D)
        report.glue("t2_motor_pole_min", min(poles))
        report.glue("t2_motor_pole_max", max(poles))
        self.show(report.matrix_table(K7, models.tex_labels(m7.input_labels), models.tex_labels(m7.state_labels),
                                      digits=4, corner="K (7 states)"))
        five = [*self.designs["mimo"].closed_loop_eigenvalues, None, None]
        rows = [[report.cnum(a, 4), report.cnum(b, 4) if b is not None else "—"]
                for a, b in zip(synthesis.sort_eigenvalues(E7), five)]
        self.show(report.markdown_table(["closed-loop eigenvalues, 7 states", "Table 2 model, 5 states"], rows))

    def print_scaling(self) -> None:
        """The spread of the open-loop time scales and cond(S), with and without the motor states."""
        m7, _, S7, _ = self.motor_design
        mimo = self.designs["mimo"]
        for name, s, S in (("7-state MIMO", m7, S7), ("5-state MIMO", mimo.model, mimo.S_continuous)):
            lam = np.abs(np.linalg.eigvals(s.A))
            lam = lam[lam > 1e-12]
            print(f"{name}: nonzero open-loop |eigenvalues| from {lam.min():.3e} to {lam.max():.3e} rad/s "
                  f"(ratio {lam.max() / lam.min():.2e}); cond(S) {report.condition_number(np.linalg.cond(S))}")

    def show_elevation(self) -> None:
        """The elevation design (weights chosen here): gains, modes, and the glued numbers of the text."""
        el = self.designs["elevation"]
        states, controls = _labels(el)
        self.show(report.matrix_table(el.K_continuous, controls, states, digits=4, corner="K continuous"))
        self.show(report.matrix_table(el.K_discrete_zoh, controls, states, digits=4,
                                      corner=f"K discrete (ZOH), Δt = {self.P.dt} s"))
        el_modes = models.modes(el.closed_loop_eigenvalues)
        rows = [[report.cnum(m["eigenvalue"], 4), report.num(m["wn"], 4), report.num(m["zeta"], 3)]
                for m in el_modes]
        self.show(report.markdown_table(["closed-loop eigenvalue", "ω_n (rad/s)", "ζ"], rows))
        report.glue("el_integral_pole", -np.sqrt(el.Q[0, 0] / el.Q[1, 1]))
        report.glue("el_zeta", min(m["zeta"] for m in el_modes))
        p = self.params
        print(f"control effectiveness gK_E/I_E over gK_D/I_G: {(p.K_E / p.I_E) / (p.K_D / p.I_G):.0f}")
        fastest = {loop: max(m["wn"] for m in models.modes(d.closed_loop_eigenvalues))
                   for loop, d in self.designs.items()}
        print("fastest closed-loop |eigenvalue| (rad/s): " + ", ".join(f"{k} {v:.4f}" for k, v in fastest.items()))

    def record(self) -> dict:
        """The results record of ``03_lqr_synthesis.json``."""
        m7, K7, _, E7 = self.motor_design
        out = {name: d.to_dict() for name, d in self.designs.items()}
        out["mimo_with_motor_states"] = {"states": list(m7.state_labels), "K_continuous": K7,
                                         "closed_loop_eigenvalues": synthesis.sort_eigenvalues(E7)}
        out["paper_agreement"] = self.agreement
        out["conventions"] = {"control_law": "v = -K x", "paper_gain_sign": "Table 2 prints G = -K"}
        out["parameters"] = {"notebook": self.P.record(), "plant": self.params.as_dict()}
        return out

    def save(self, directory=".") -> None:
        """Write ``03_lqr_synthesis.json`` into ``directory``."""
        out = self.record()
        path = results.save(self.P.stem, out, directory)
        print(f"wrote {path.name}: keys {', '.join(out)}")


def compute(P: Params) -> Synthesis:
    """The continuous and discrete designs of the three loops, the agreement with Table 2 for three
    plants, and the MIMO design on the 7-state model."""
    params = plant_params(P)
    designs = synthesis.design_loops(params, P.weights, P.dt)
    candidates = {"this run's plant parameters": params,
                  "Table 1 with g = 32.2": BalloonParams().replace(g=32.2),
                  "g = 32.2, K_D = 0.3105": BalloonParams().replace(**paper.RECONSTRUCTED_PLANT)}
    agreement = {name: claims.agreement(p) for name, p in candidates.items()}
    m7 = models.design_model("mimo", params, motor=True)
    K7, S7, E7 = synthesis.padded_lqr(m7, designs["mimo"].Q, designs["mimo"].R)
    return Synthesis(P, params, designs, agreement, (m7, K7, S7, E7))
