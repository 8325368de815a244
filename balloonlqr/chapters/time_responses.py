"""Chapter 05, time responses (Sec. V, Figs. 6-8): the steps of the three loops on the nonlinear plant.

The notebook runs the steps itself (:func:`balloonlqr.sim.closed_loop.azimuth_loop`,
:func:`balloonlqr.sim.engine.simulate`, :mod:`balloonlqr.studies.budget`,
:mod:`balloonlqr.studies.claims`) and shows them with :mod:`balloonlqr.book.pages.time_responses`.
This module holds what the chapter needs beyond that study: its :class:`Params` with their checks,
the gain a sampling uses, and the results record (:func:`record`, :func:`save`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..book import results
from ..design import study, synthesis
from ..model import dynamics
from ..model.design_models import LOOP_NAMES
from ..model.params import BalloonParams
from ..sim import closed_loop, discretize, engine
from ..sim.closed_loop import azimuth_loop
from ..limits import costs
from .base import ASSUMED_FIELDS, WeightParams, assumed_plant, check_plant, param, plant_params
from ..limits.bounds import COMMAND_NOTE, DT_NOTE, Size, Sizes, check_command, check_sample_rule

__all__ = ["Params", "gain", "record", "save", "ELEVATION_T_FINAL", "ASSUMED_FIELDS"]

#: Length of the elevation run, s.
ELEVATION_T_FINAL = 30.0

_RUN, _CASES = study.RUN, study.CASES

#: The run lengths and their bounds (:func:`balloonlqr.limits.costs.time_responses`); dt sets their cost too.
SIZES = Sizes(costs.time_responses, (Size("mimo_duration_s", "s"), Size("siso_duration_s", "s")), costs=("dt",))


def _variation(parameter: str):
    """The validator of a relative change of a motor parameter: :meth:`BalloonParams.varied`'s own check."""
    def check(name, value):
        try:
            BalloonParams().varied(**{parameter: value})
        except ValueError as exc:
            raise ValueError(f"{name} = {value!r}: {exc}") from None
    return check


def _length(what: str):
    return lambda name, value: dynamics.check_t_final(name, value, what)


@dataclass(frozen=True)
class Params(WeightParams):
    """The time-response chapter's parameters."""

    stem: ClassVar[str] = "05_time_responses"
    renamed: ClassVar[dict] = {"mode": "sampling", "t_final": "mimo_duration_s", "siso_t_final": "siso_duration_s"}
    command_deg: float = param(_RUN["command_deg"], "azimuth step command (Sec. V)", unit="deg",
                               check=check_command, limit=COMMAND_NOTE)
    flywheel_rpm: float = param(_RUN["flywheel_rpm"], "flywheel speed, commanded and initial, absolute (Sec. V)",
                                unit="rpm", check=closed_loop.check_finite)
    mimo_duration_s: float = param(_RUN["t_final"], "length of the MIMO runs", unit="s",
                           check=_length("the length of the MIMO runs, s"), limit=SIZES.note("mimo_duration_s"))
    siso_duration_s: float = param(_RUN["siso_t_final"], "length of the decoupler-only runs", unit="s",
                                check=_length("the length of the decoupler-only runs, s"),
                                limit=SIZES.note("siso_duration_s"))
    dt: float = param(_RUN["dt"], "controller sample interval (Table 2)", unit="s",
                      check=lambda name, value: synthesis.check_dt(name, value, "the controller sample interval, s"),
                      limit=DT_NOTE)
    sampling: str = param("sampled", '"sampled" (ZOH outputs, discrete gains) or "continuous" (continuous gains)',
                          check=discretize.check_sampling, choices=discretize.SAMPLINGS)
    command_entry: str = param(_RUN["command_entry"], '"error" (the step enters the P term too) or "integral" '
                               "(integrators only, I-PD)", check=closed_loop.check_command_entry,
                               choices=closed_loop.COMMAND_ENTRIES)
    drive: str = param(_RUN["drive"], "\"voltage\" (Table 2's gains as voltage rates) or \"current\" (ideal "
                       "current amplifiers)", check=closed_loop.check_drive, choices=closed_loop.DRIVES)
    P_friction: float = param(_CASES["mimo"]["P"].friction, "P case: relative change of the friction "
                              "coefficients (MIMO)", check=_variation("friction"))
    P_motor_constant: float = param(_CASES["mimo"]["P"].motor_constant, "P case: relative change of the motor "
                                    "constants (MIMO)", check=_variation("motor_constant"))
    P_siso_decoupler_constant: float = param(_CASES["siso"]["P"].motor_constant, "P case of the decoupler-only "
                                             "loop: decoupler motor constant only", check=_variation("motor_constant"))
    M_friction: float = param(_CASES["mimo"]["M"].friction, "M case: relative change of the friction coefficients",
                              check=_variation("friction"))
    M_motor_constant: float = param(_CASES["mimo"]["M"].motor_constant, "M case: relative change of the motor "
                                    "constants", check=_variation("motor_constant"))
    back_emf_varies: bool = param(False, "whether the back-emf constants change with the motor constants")
    I_B: float = assumed_plant("I_B")
    I_D: float = assumed_plant("I_D")
    I_BH: float = assumed_plant("I_BH")
    k_BD: float = assumed_plant("k_BD")
    k_GBH: float = assumed_plant("k_GBH")
    plant: dict = param({}, "further overrides of Table 1 values by field name", check=check_plant)

    def run_length(self, loop: str) -> float:
        """The length of the steps of ``loop``, s."""
        return {"mimo": self.mimo_duration_s, "siso": self.siso_duration_s, "elevation": ELEVATION_T_FINAL}[loop]

    def loop_rpm(self, loop: str) -> float:
        """The flywheel's speed in the steps of ``loop``: at rest in the decoupler-only runs (failed wheel)."""
        return self.flywheel_rpm if loop == "mimo" else 0.0

    def validate(self) -> None:
        """The run lengths are within their bounds and hold whole sample intervals, the designs exist at a
        sample interval the closed loops allow, and the nominal steps settle."""
        SIZES.check(self)
        params = plant_params(self, ASSUMED_FIELDS)
        for name in ("mimo_duration_s", "siso_duration_s"):
            discretize.check_multiple(name, getattr(self, name), self.dt)
        if not discretize.divides(self.dt, ELEVATION_T_FINAL):
            raise ValueError(f"dt = {self.dt!r}: the sample interval must divide the elevation run's "
                             f"{ELEVATION_T_FINAL:g} s")
        synthesis.check_loop_weights(params, self.weights, self.dt)
        check_sample_rule(params, self.weights, self.dt)
        designs = synthesis.design_loops(params, {k: self.weights[k] for k in ("mimo", "siso")}, self.dt)
        for loop, name in (("mimo", "mimo_duration_s"), ("siso", "siso_duration_s")):
            def step(command_deg, loop=loop):
                return azimuth_loop(loop, params, gain(designs[loop], self.sampling), command_deg=command_deg,
                                    flywheel_rpm=self.loop_rpm(loop), command_entry=self.command_entry,
                                    drive=self.drive)
            engine.check_settles(name, step(self.command_deg), self.run_length(loop), self.dt, self.command_deg,
                                 sampling=self.sampling, what=f"the nominal {LOOP_NAMES[loop]} step",
                                 command_name="command_deg", reference=step(Params.command_deg),
                                 reference_deg=Params.command_deg,
                                 hint=", and the chapter's Sec. V claims compare settling times; use a longer run "
                                      f"(the paper's: {getattr(Params, name):g} s)")

    def variations(self) -> dict:
        """This chapter's P and M cases per azimuth loop (defaults: :data:`balloonlqr.design.study.CASES`)."""
        M = study.Variation(self.M_friction, self.M_motor_constant)
        return {"mimo": {"P": study.Variation(self.P_friction, self.P_motor_constant), "M": M},
                "siso": {"P": study.Variation(motor_constant=self.P_siso_decoupler_constant, motors="D"), "M": M}}


def gain(design: synthesis.LQRDesign, sampling: str) -> np.ndarray:
    """The gain a run of ``sampling`` uses: the discrete ZOH gain when sampled, else the continuous one.

    Parameters
    ----------
    design : LQRDesign
        A loop's design (:func:`balloonlqr.design.synthesis.design_loops`).
    sampling : str
        ``"sampled"`` or ``"continuous"`` (:data:`balloonlqr.sim.discretize.SAMPLINGS`).
    """
    return design.K_discrete_zoh if sampling == "sampled" else design.K_continuous


def _record(m: dict) -> dict:
    """A step-metrics dict as the results file holds it: the peak outputs keep their key ``max_abs_voltage``."""
    return {("max_abs_voltage" if k == "max_abs_drive" else k): v for k, v in m.items()}


def record(P: Params, params: BalloonParams, metrics: dict, *, elevation: dict, sec5: list, budget: dict,
           damping: dict, overspeed: dict) -> dict:
    """The results record of ``05_time_responses.json``.

    Parameters
    ----------
    P : Params
        The chapter's parameters.
    params : BalloonParams
        The plant of the runs (Table 1 with the chapter's assumed values).
    metrics : dict
        ``{command entry: {loop: {case: step metrics}}}``, the chapter's command entry first.
    elevation : dict
        The step metrics of the elevation run.
    sec5 : list
        The judged Sec. V claims, each with its ``evidence``.
    budget : dict
        ``{loop: rows}`` of :func:`balloonlqr.studies.budget.overshoot_budget`.
    damping : dict
        The back-emf damping of each motor (:func:`balloonlqr.model.dynamics.back_emf_damping`).
    overspeed : dict
        :func:`balloonlqr.studies.claims.fig7_overspeed`: the flywheel's range per command entry and case.
    """
    entry, other = metrics
    out = {loop: {case: _record(m) for case, m in ms.items()} for loop, ms in metrics[entry].items()}
    out["elevation"] = {"nominal": _record(elevation)}
    out["claims"] = {c["claim"]: c["holds"] for c in sec5}
    out.update(sampling=P.sampling, command_entry=entry, drive=P.drive)
    out["other_command_entry"] = {"command_entry": other, **{
        loop: {case: _record(m) for case, m in ms.items()} for loop, ms in metrics[other].items()}}
    out["overshoot_budget"] = budget
    out["back_emf_damping"] = damping
    out["fig7_flywheel_rpm_range"] = {e: {c: list(v) for c, v in r.items()} for e, r in overspeed.items()}
    out["claim_evidence"] = {c["claim"]: c["evidence"] for c in sec5}
    out["parameters"] = {"notebook": P.record(), "plant": params.as_dict()}
    return out


def save(P: Params, out: dict, directory=".") -> None:
    """Write the results file ``out`` (:func:`record`) and name its headline numbers."""
    path = results.save(P.stem, out, directory)
    print(f"wrote {path.name}: MIMO overshoot {out['mimo']['nominal']['overshoot_deg']:.3f} deg, "
          f"decoupler-only {out['siso']['nominal']['overshoot_deg']:.3f} deg")
