"""Chapter 01, the dynamics of Sec. II: the model's errata, assumed values, modes and self-checks."""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import ClassVar

import numpy as np

from ..book import plotting, report, results
from ..design import study, synthesis
from ..model import consistency, design_models, dynamics, paper
from ..model.params import ASSUMED, BalloonParams, assumed_parameter_derivation, parameter_table
from . import costs
from .base import ASSUMED_FIELDS, ChapterParams, assumed_plant, check_plant, param, plant_params
from .bounds import Size, Sizes
from .. import lazy

plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["Params", "Dynamics", "compute"]

#: The chapter's own Table 1 fields: the five values the paper does not give.

#: The stiffening scales of the rigid-limit table and its frequencies, rad/s.  Beyond 1e3 the
#: solve of jωI - A loses more digits than the error it measures.
RIGID_SCALES = (1.0, 1e1, 1e2, 1e3)
RIGID_OMEGAS = (1e-3, 1e-1, 1.0)

#: Bounds fixed in advance for the round-off-sized errors: central differences (h², ε/h), the
#: exact change of coordinates, round-off over a run (momentum) and DOP853's rtol 1e-12 (energy).
JACOBIAN_BOUND, COORDINATE_BOUND = 1e-8, 1e-14
DRIFT_BOUNDS = {"momentum, no friction": 1e-12, "energy, no friction": 1e-10, "momentum, with friction": 1e-12}


#: The run lengths and their bounds (:func:`balloonlqr.chapters.costs.dynamics`).
SIZES = Sizes(costs.dynamics, (Size("conservation_duration_s", "s"), Size("friction_duration_s", "s")))


@dataclass(frozen=True)
class Params(ChapterParams):
    """The dynamics chapter's parameters."""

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

    @property
    def source(self) -> str:
        """The provenance line of the chapter's tables and figure."""
        return plotting.provenance(self.stem, {k: getattr(self, k) for k in
                                               ("I_B", "k_BD", "k_GBH", "conservation_duration_s")})


@dataclass
class Dynamics:
    """What the dynamics chapter shows: computed by :func:`compute`."""

    P: Params
    params: BalloonParams
    modes: list
    mimo_bandwidth: float
    linearisation: dict
    rigid_limit: dict
    runs: dict

    def show(self, markdown: str) -> None:
        """Display Markdown with the chapter's provenance line."""
        report.show(markdown, self.P.source)

    @staticmethod
    def equation_errata() -> list:
        """The errata rows of Sec. II's equations (:data:`balloonlqr.model.paper.ERRATA`)."""
        return [e for e in paper.ERRATA if e["location"].startswith("Eq")]

    def show_errata(self) -> None:
        """The errata of the equations of Sec. II, with the tests that show them."""
        rows = [[e["location"], e["printed"], e["should_read"], f"`{e['evidence']}`"]
                for e in self.equation_errata()]
        self.show(report.markdown_table(["where", "printed", "should read", "evidence"], rows))

    def show_assumed(self) -> None:
        """The estimates of the five assumed values, and the values this run uses."""
        units = {row["name"]: row["unit"] for row in parameter_table(self.params)}
        rows = [[r["name"], r["formula"], report.num(r["value"], 2),
                 report.num(getattr(self.params, r["name"]), 2), units[r["name"]]]
                for r in assumed_parameter_derivation()]
        self.show(report.markdown_table(["parameter", "estimate", "value", "used here", "unit"], rows))
        print("inputs of the estimates: " + ", ".join(f"{k} = {v:g}" for k, v in ASSUMED.items()))

    def show_modes(self) -> None:
        """The torsional modes (glued: the MIMO bandwidth and the Nyquist frequency)."""
        report.glue("dyn_mimo_bandwidth", self.mimo_bandwidth)
        report.glue("dyn_nyquist", np.pi / study.RUN["dt"])
        names = ("gondola-hopper twist", "decoupler-balloon twist")
        rows = [[name, report.num(m["wn"], 4), report.num(2 * np.pi / m["wn"], 3), report.sci(m["zeta"], 2)]
                for name, m in zip(names, self.modes)]
        self.show(report.markdown_table(["mode", "ω_n (rad/s)", "period (s)", "ζ"], rows))
        lam = np.linalg.eigvals(dynamics.azimuth_linear(self.params)[0])
        print("fastest open-loop eigenvalues (motor circuits): "
              + ", ".join(report.cnum(v, 2) for v in sorted(lam, key=lambda v: v.real)[:2]))

    def show_linearisation(self) -> None:
        """The Jacobian and change-of-coordinates errors, as the bounds they meet."""
        rows = [[k, report.below(a, JACOBIAN_BOUND), report.below(b, COORDINATE_BOUND)]
                for k, (a, b) in self.linearisation.items()]
        self.show(report.markdown_table(
            ["back-emf speed", "max |J − A| / max |A|", "max |T A T⁻¹ − A₍₂₂₋₂₉₎| / max |A|"], rows))

    def show_rigid_limit(self) -> None:
        """The rigid-limit errors against Eq. (40) at each stiffening scale."""
        rows = [[report.sci(scale, 0), *(report.sci(e, 1) for e in errs), report.sci(max(errs) * scale, 1)]
                for scale, errs in self.rigid_limit.items()]
        headers = ["k_BD, k_GBH, I_B scaled by", *(f"ω = {w:g} rad/s" for w in RIGID_OMEGAS), "largest × scale"]
        self.show(report.markdown_table(headers, rows))

    @property
    def drift(self) -> dict:
        """The relative drifts of the conserved quantities."""
        r = self.runs
        drift = {"momentum, no friction": consistency.relative_drift(r["H_c"]),
                 "energy, no friction": consistency.relative_drift(r["E_c"]),
                 "momentum, with friction": consistency.relative_drift(r["H_f"])}
        return drift

    def show_conservation(self) -> None:
        """The conservation figure and the drifts."""
        r = self.runs
        with plotting.style():
            fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
            for t, v, label in ((r["t_c"], r["H_c"], "momentum, no friction"),
                                (r["t_c"], r["E_c"], "energy, no friction"),
                                (r["t_f"], r["H_f"], "momentum, friction")):
                ax1.semilogy(t[1:], np.abs(v[1:] / v[0] - 1) + 1e-17, label=label)
            ax1.set(xlabel="time (s)", ylabel="relative drift", title="conservation")
            ax1.legend(loc="upper left")
            ax2.plot(r["t_f"], r["E_f"], label="energy, friction")
            ax2.set(xlabel="time (s)", ylabel="energy (lbf ft)", title="dissipation by bearing friction")
            ax2.legend()
            fig.tight_layout()
            plotting.show(fig, self.P.source)
        E_f = r["E_f"]
        print("relative drift " + "; ".join(f"{k}: {report.below(v, DRIFT_BOUNDS[k])}" for k, v in self.drift.items())
              + f"; energy with friction monotone: {consistency.energy_monotone(E_f)}, "
                f"fell by {1 - E_f[-1] / E_f[0]:.3%}")

    def record(self) -> dict:
        """The results record of ``01_dynamics.json``."""
        return {
            "torsional_modes": self.modes,
            "linearisation_errors": {
                k: {"jacobian": results.below(a, JACOBIAN_BOUND), "paper_variables": results.below(b, COORDINATE_BOUND)}
                for k, (a, b) in self.linearisation.items()},
            "rigid_limit_relative_errors": {f"{k:g}": [report.round_sig(e, 2) for e in v]
                                            for k, v in self.rigid_limit.items()},
            "conservation_drift": {k: results.below(v, DRIFT_BOUNDS[k]) for k, v in self.drift.items()},
            "energy_monotone_with_friction": consistency.energy_monotone(self.runs["E_f"]),
            "assumed_parameters": assumed_parameter_derivation(),
            "assumed_inputs": ASSUMED,
            "errata": self.equation_errata(),
            "parameters": {"notebook": self.P.record(), "plant": self.params.as_dict()},
        }

    def save(self, directory=".") -> None:
        """Write ``01_dynamics.json`` into ``directory``."""
        path = results.save(self.P.stem, self.record(), directory)
        print(f"wrote {path.name}")


def free_runs(params: BalloonParams, conservation_duration_s: float, friction_duration_s: float) -> dict:
    """The two free-motion runs from :data:`~balloonlqr.model.consistency.FREE_MOTION_START`: momentum and energy.

    ``*_c``: without friction, ``conservation_duration_s`` long; ``*_f``: with it.
    """
    y0 = np.array(consistency.FREE_MOTION_START)
    free = params.replace(mu_D=0.0, mu_W=0.0)
    t_c, x_c = dynamics.free_motion(free, y0, conservation_duration_s)
    t_f, x_f = dynamics.free_motion(params, y0, friction_duration_s)
    return {"t_c": t_c, "H_c": dynamics.angular_momentum(free, x_c), "E_c": dynamics.kinetic_and_spring_energy(free, x_c),
            "t_f": t_f, "H_f": dynamics.angular_momentum(params, x_f),
            "E_f": dynamics.kinetic_and_spring_energy(params, x_f)}


def compute(P: Params) -> Dynamics:
    """Everything the chapter shows, on the chapter's plant."""
    params = plant_params(P, ASSUMED_FIELDS)
    mimo = synthesis.design(design_models.design_model("mimo", params, motor=False), *study.weights("mimo"),
                            study.RUN["dt"])
    linearisation = {f"ω_W {'relative' if rel else 'absolute'}":
                     (consistency.jacobian_error(params, relative_emf=rel),
                      consistency.coordinate_error(params, relative_emf=rel)) for rel in (True, False)}
    rigid = {scale: consistency.rigid_limit_errors(params, scale, RIGID_OMEGAS) for scale in RIGID_SCALES}
    return Dynamics(P, params, dynamics.torsional_modes(params), np.abs(mimo.closed_loop_eigenvalues).max(),
                    linearisation, rigid, free_runs(params, P.conservation_duration_s, P.friction_duration_s))
