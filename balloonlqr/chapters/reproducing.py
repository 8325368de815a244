"""Chapter 09, reproducing this book: the parameters of every chapter, a worked example, the environment."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar


from ..book import bookpages, plotting, report, results
from ..design import study, synthesis
from ..model import design_models as models, paper
from ..model.params import BalloonParams
from ..sim import closed_loop, engine, metrics
from . import listing
from .base import ChapterParams, param
from .. import lazy

plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["Params", "Reproducing", "compute"]

@dataclass(frozen=True)
class Params(ChapterParams):
    """The reproducing chapter's parameters: the worked example's control weights."""

    stem: ClassVar[str] = "09_reproducing"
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


@dataclass
class Reproducing:
    """The worked example (:func:`compute`) and the environment record."""

    P: Params
    params: BalloonParams
    curves: dict
    t: object
    rows: list
    environment: dict

    @property
    def source(self) -> str:
        """The provenance line of the chapter's figure and tables."""
        return plotting.provenance(self.P.stem, {"example_mimo_R_diag": self.P.example_mimo_R_diag})

    def print_listing(self) -> None:
        """What ``balloonlqr list`` prints (:func:`listing`)."""
        print("$ balloonlqr list")
        print(listing())

    def show_example(self) -> None:
        """Fig. 6 with Table 2's and the example's control weights, and their step metrics."""
        with plotting.style():
            fig, ax = plt.subplots()
            plotting.response_plot(ax, self.t, self.curves, ylabel="azimuth ψ (deg)",
                                   title="Fig. 6 with new MIMO control weights")
            plotting.show(fig, self.source)
        report.show(report.markdown_table(
            ["R", "overshoot (deg)", "settling (s)", "max |u_D| (V)", "max wheel (rpm)"], self.rows), self.source)

    def show_environment(self) -> None:
        """The Python version, the lock file's hash and the package versions."""
        env = self.environment
        print(f"Python {env['python']}; environment.lock SHA-256 {env['environment_lock_sha256']}")
        report.show(report.markdown_table(["package", "version"], [[k, v] for k, v in env["versions"].items()]),
                    self.source)

    def record(self) -> dict:
        """The results record of ``09_reproducing.json``."""
        keys = ("R", "overshoot_deg", "settling_time_s", "max_abs_u_D_V", "max_wheel_rpm")
        return {"environment": self.environment,
                "example": [results.shown(dict(zip(keys, r)), keys[1:]) for r in self.rows],
                "parameters": {"notebook": self.P.record(), "plant": self.params.as_dict()}}

    def save(self, directory=".") -> None:
        """Write ``09_reproducing.json`` into ``directory``."""
        path = results.save(self.P.stem, self.record(), directory)
        print(f"wrote {path.name}")


def compute(P: Params) -> Reproducing:
    """The MIMO step of Fig. 6 with Table 2's control weights and with the example's (Table 1 plant)."""
    p = BalloonParams()
    Q, R_table2 = study.weights("mimo")
    run = study.RUN
    curves, rows, t = {}, [], None
    for R in (R_table2, P.example_mimo_R_diag):
        d = synthesis.design(models.design_model("mimo", p, motor=False), Q, R, run["dt"])
        r = engine.simulate(closed_loop.azimuth_loop("mimo", p, d.K_discrete_zoh), run["t_final"], run["dt"])
        m = metrics.step_metrics(r, run["command_deg"])[0]
        label = "diag(" + ", ".join(f"{x:g}" for x in R) + ")"
        curves[f"R = {label}"] = r.angle_deg[0]
        rows.append([label, report.num(m["overshoot_deg"], 3), report.settling(m["settling_time_s"]),
                     report.num(m["max_abs_drive"]["u_D"], 2), report.num(m["max_flywheel_rpm"], 2)])
        t = r.t
    return Reproducing(P, p, curves, t, rows, bookpages.environment_record())
