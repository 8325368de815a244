"""The designs and step runs behind the summary chapter's claims, on one plant.

The criteria that judge them are :mod:`balloonlqr.studies.claims`'s; the setup (weights, sample
interval, command, wheel speed, command entry, drive, the off-nominal cases P and M) is
:mod:`balloonlqr.design.study`'s.  The summary chapter's notebook calls these, and its
``Params.validate`` calls them first to refuse a plant whose steps diverge.
"""

from __future__ import annotations

from ..design import study, synthesis
from ..model import design_models as models
from ..model.params import BalloonParams
from ..sim.closed_loop import azimuth_loop
from ..sim.engine import simulate
from ..sim.metrics import step_metrics
from .claims import sensitivity_runs

__all__ = ["AZIMUTH_LOOPS", "designs", "case_steps", "sensitivity"]

#: The two azimuth loops of Table 2: the MIMO one and the decoupler-only backup.
AZIMUTH_LOOPS = ("mimo", "siso")


def designs(params: BalloonParams) -> dict:
    """The Table 2 design of each azimuth loop on ``params``: LQR of Eq. (40)'s model with the motor
    dynamics omitted, and its ZOH discretisation at ``study.RUN["dt"]``.

    Returns
    -------
    dict
        ``"mimo"``, ``"siso"`` → :class:`~balloonlqr.design.synthesis.LQRDesign`.
    """
    return {loop: synthesis.design(models.design_model(loop, params, motor=False), *study.weights(loop),
                                   study.RUN["dt"]) for loop in AZIMUTH_LOOPS}


def case_steps(params: BalloonParams, designs: dict) -> dict:
    """The Sec. V step (Figs. 6 and 8) of each azimuth loop with its sampled gains, nominal and in the
    off-nominal cases of :func:`balloonlqr.design.study.cases`, on the nonlinear plant.

    Returns
    -------
    dict
        ``loop`` → ``case`` → the step metrics of :func:`balloonlqr.sim.metrics.step_metrics`.

    Raises
    ------
    balloonlqr.sim.engine.SimulationError
        If a step diverges on ``params``.
    """
    run, out = study.RUN, {}
    for loop in AZIMUTH_LOOPS:
        cases = study.cases(params, loop)
        mimo = loop == "mimo"
        lp = azimuth_loop(loop, list(cases.values()), designs[loop].K_discrete_zoh, command_deg=run["command_deg"],
                          flywheel_rpm=run["flywheel_rpm"] if mimo else 0.0, command_entry=run["command_entry"],
                          drive=run["drive"])
        res = simulate(lp, run["t_final"] if mimo else run["siso_t_final"], run["dt"])
        out[loop] = dict(zip(cases, step_metrics(res, run["command_deg"])))
    return out


def sensitivity(params: BalloonParams, designs: dict) -> tuple[dict, dict]:
    """The relative changes of the P cases, and Sec. V's sensitivity runs with them on both loops and
    both drives (:func:`balloonlqr.studies.claims.sensitivity_runs`).

    Returns
    -------
    changes : dict
        ``friction``, ``motor_constant`` (the MIMO P case), ``decoupler_constant`` (the decoupler-only one).
    runs : dict
        What :func:`~balloonlqr.studies.claims.sensitivity_runs` returns.
    """
    run, v = study.RUN, study.CASES["mimo"]["P"]
    changes = {"friction": v.friction, "motor_constant": v.motor_constant,
               "decoupler_constant": study.CASES["siso"]["P"].motor_constant}
    gains = {loop: designs[loop].K_discrete_zoh for loop in AZIMUTH_LOOPS}
    return changes, sensitivity_runs(params, gains, **changes, command_deg=run["command_deg"],
                                     flywheel_rpm=run["flywheel_rpm"], t_final=run["t_final"],
                                     siso_t_final=run["siso_t_final"], dt=run["dt"],
                                     command_entry=run["command_entry"])
