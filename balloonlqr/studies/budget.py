"""The overshoot budget: how the step's overshoot grows from the design model's to the simulated loop's.

The design models of Eqs. (38)-(40) are regulators on rigid plants with
current-rate controls and continuous gains; the loop of the time-response
chapter is a sampled, voltage-driven, error-entry controller on the five-body
plant.  :func:`overshoot_budget` switches these factors one at a time
(:data:`BUDGET_STEPS`) and runs each level with
:func:`balloonlqr.sim.engine.simulate`; :func:`design_model_step` is the design
model's own step, and :func:`rigid_plant` the nonlinear plant made rigid.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla

from ..model import design_models
from ..model.params import BalloonParams
from ..sim.closed_loop import azimuth_loop, check_command_entry, check_drive, check_finite
from ..sim.discretize import check_sampling
from ..sim.engine import simulate
from ..sim.metrics import step_metrics

__all__ = ["design_model_step", "RIGID_SCALE", "BUDGET_STEPS", "scaled_suspension", "rigid_plant",
           "overshoot_budget"]

#: Per design loop: the indices of E and Ė in its state.
_DESIGN_ERROR_STATES = {"mimo": (2, 3), "siso": (0, 1), "elevation": (0, 1)}

#: Factor on k_BD, k_GBH and I_B that makes the nonlinear plant the rigid design model: to
#: < 1e-7 rad over the 300 s step (``tests/test_simulate.py``).  Not larger: beyond it the
#: suspension modes (ω ∝ √scale) grow so stiff that round-off in their propagators moves the
#: overshoot by more than 1e-8 deg under a 1e-12 plant perturbation, which the budget's
#: small steps would show (``tests/test_roundoff.py``).
RIGID_SCALE = 1e4

#: The steps of :func:`overshoot_budget`, in order: the factor each one switches.
BUDGET_STEPS = ("design model", "command entry", "motor drive", "sampling", "nonlinear plant")


def design_model_step(loop: str, params: BalloonParams, K, command_deg: float, t, *,
                      command_entry: str = "error", drive: str = "voltage") -> np.ndarray:
    """Step response of the *design model* (Eq. (40), (39) or (38)), continuous gains.

    The closed loop ``ẋ_d = (A - B K_f) x_d`` in the differentiated state
    space: with ``drive="voltage"`` the model keeps the motor states and its
    controls are the voltage rates (``K_f = [K, 0]``); with ``"current"`` it
    is the motor-free model of Table 2, whose controls are the current rates.

    A step ``ψ_C`` at t = 0 makes ``E_ψ`` jump by the command, so the response
    is the initial-condition response from ``E_ψ(0⁺) = ψ_C``.  With
    ``command_entry="error"`` the gain on ``Ė_ψ`` also sees the impulse
    ``ψ_C δ(t)`` of ``Ė_ψ``: the controls carry the impulse ``-K_Ėψ ψ_C δ(t)``,
    which adds ``-B K_Ėψ ψ_C`` to the initial state (the voltages, or the
    currents, jump by ``-K_Ėψ ψ_C``).  With ``"integral"`` (I-PD) there is no
    impulse and the response is the plain initial-condition response.

    This is the limit that the nonlinear loop must approach as the
    suspensions stiffen and the balloon's inertia grows (with the paper's
    back-emf assumption).

    Parameters
    ----------
    loop : {"mimo", "siso", "elevation"}
    params : BalloonParams
    K : array_like
        Design gain on the motor-free states (2×5, 1×3 or 1×3).
    command_deg : float
    t : array_like
        Evenly spaced times, s.
    command_entry : {"error", "integral"}
    drive : {"voltage", "current"}

    Returns
    -------
    ndarray
        The angle ψ(t) (or φ(t)), rad, at the times ``t``.
    """
    check_command_entry("command_entry", command_entry)
    check_drive("drive", drive)
    if loop not in _DESIGN_ERROR_STATES:
        raise ValueError(f"loop must be 'mimo', 'siso' or 'elevation', got {loop!r}")
    c = math.radians(check_finite("command_deg", command_deg))
    t = np.asarray(t, dtype=float)
    K = np.atleast_2d(np.asarray(K, dtype=float))
    m = design_models.design_model(loop, params, motor=drive == "voltage")
    Kf = np.hstack([K, np.zeros((K.shape[0], m.A.shape[0] - K.shape[1]))])
    i_E, i_Ed = _DESIGN_ERROR_STATES[loop]
    x0 = np.zeros(m.A.shape[0])
    x0[i_E] = c
    if command_entry == "error":
        x0 -= m.B @ Kf[:, i_Ed] * c
    Acl = m.A - m.B @ Kf
    dt = np.diff(t)
    if dt.size and not np.allclose(dt, dt[0]):
        raise ValueError("t must be evenly spaced")
    Phi = sla.expm(Acl * (dt[0] if dt.size else 0.0))
    X = np.empty((t.size, x0.size))
    X[0] = sla.expm(Acl * t[0]) @ x0
    for k in range(1, t.size):
        X[k] = Phi @ X[k - 1]
    return c - X[:, i_E]


def scaled_suspension(params: BalloonParams, scale: float) -> BalloonParams:
    """The plant with both suspension stiffnesses (k_BD, k_GBH) and the balloon's inertia I_B × ``scale``.

    Scaled up, the suspension modes stiffen (ω ∝ √scale) and the loop approaches the design
    model's rigid plant; scaled down, they slow towards the control bandwidth.
    """
    return params.replace(k_BD=params.k_BD * scale, k_GBH=params.k_GBH * scale, I_B=params.I_B * scale)


def rigid_plant(loop: str, params: BalloonParams) -> BalloonParams:
    """The plant of the design model: :func:`scaled_suspension` by :data:`RIGID_SCALE`.

    Run with ``relative_emf=False`` (the design models' ``ω_W = θ̇``), the
    nonlinear loop is then the design model.  For the decoupler-only loop the
    failed flywheel's bearing friction is removed too: Eq. (39) has no
    flywheel, and with μ_W = 0 the wheel is uncoupled.
    """
    q = scaled_suspension(params, RIGID_SCALE)
    return q.replace(mu_W=0.0) if loop == "siso" else q


def _levels(command_entry: str, drive: str, sampling: str) -> list[tuple]:
    """The budget's levels: the design model's settings, then one factor switched per step."""
    levels = [("integral", "current", "continuous", "rigid")]
    for i, value in enumerate((command_entry, drive, sampling, "nonlinear")):
        level = list(levels[-1])
        level[i] = value
        levels.append(tuple(level))
    return levels


def overshoot_budget(loop: str, params: BalloonParams, K_continuous, K_discrete, *, command_deg: float,
                     flywheel_rpm: float, t_final: float, dt: float, command_entry: str = "error",
                     drive: str = "voltage", sampling: str = "sampled") -> list[dict]:
    """How the step's overshoot grows from the design model's to the simulated loop's, one factor at a time.

    Starting from the design model's own step (the LQR regulator of Table 2:
    I-PD command entry, current drive, continuous gains, rigid plant, i.e. the
    initial-condition response of Eq. (40) or (39) without the motor
    dynamics), each step switches one factor to its value in the loop under
    study and keeps the others, in the order of :data:`BUDGET_STEPS`:

    1. ``command entry``: ``"integral"`` to ``command_entry``;
    2. ``motor drive``: ``"current"`` to ``drive`` (voltage drive: the motor
       dynamics of Eqs. (30)-(31) with Table 2's gains as voltage rates);
    3. ``sampling``: continuous gains to ``sampling`` (``"sampled"``: the
       discrete gains, zero-order hold every ``dt``);
    4. ``nonlinear plant``: the rigid plant (:func:`rigid_plant`, with the
       design models' back-emf) to the five-body plant ``params``.

    A factor already at the design model's value contributes nothing.

    Parameters
    ----------
    loop : {"mimo", "siso"}
    params : BalloonParams
    K_continuous, K_discrete : array_like
        The loop's continuous and discrete (ZOH) design gains.
    command_deg, flywheel_rpm, t_final, dt : float
        As for :func:`balloonlqr.sim.closed_loop.azimuth_loop` and
        :func:`balloonlqr.sim.engine.simulate` (the decoupler-only loop is run
        with its flywheel at ``flywheel_rpm``, 0 in the chapter).
    command_entry, drive, sampling : str
        The loop under study.

    Returns
    -------
    list of dict
        One row per level: ``step`` (from :data:`BUDGET_STEPS`), the
        ``command_entry``, ``drive``, ``sampling`` and ``plant`` (``"rigid"`` or
        ``"nonlinear"``) it runs, ``overshoot_deg``, ``change_deg`` (from the
        level before; 0 for the first), ``iae_deg_s`` and ``settling_time_s``.
    """
    check_command_entry("command_entry", command_entry)
    check_drive("drive", drive)
    check_sampling("sampling", sampling)
    rigid = rigid_plant(loop, params)
    rows = []
    for step, (entry, drv, smp, plant) in zip(BUDGET_STEPS, _levels(command_entry, drive, sampling)):
        lp = azimuth_loop(loop, rigid if plant == "rigid" else params,
                          K_discrete if smp == "sampled" else K_continuous, command_deg=command_deg,
                          flywheel_rpm=flywheel_rpm, relative_emf=plant == "nonlinear",
                          command_entry=entry, drive=drv)
        m = step_metrics(simulate(lp, t_final, dt, sampling=smp), command_deg)[0]
        rows.append({"step": step, "command_entry": entry, "drive": drv, "sampling": smp, "plant": plant,
                     "overshoot_deg": m["overshoot_deg"],
                     "change_deg": m["overshoot_deg"] - rows[-1]["overshoot_deg"] if rows else 0.0,
                     "iae_deg_s": m["iae_deg_s"], "settling_time_s": m["settling_time_s"]})
    return rows
