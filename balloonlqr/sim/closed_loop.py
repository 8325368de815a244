"""The loop builders: the mechanized LQR controllers of Figs. 3-5 around the plants to simulate.

The LQR gains act on the differentiated design state (Eqs. (38)-(40)); the
controller that is built is the integral of that law, ``u - u0 = -K ∫x_d dt``
(Sec. III.A), which gives the amplifier commands.  For the MIMO loop
``x_d = [E_θ̇, θ̈, E_ψ, Ė_ψ, ψ̈]`` integrates to
``[∫E_θ̇, θ̇ - θ̇₀, ∫E_ψ, E_ψ - E_ψ₀, ψ̇ - ψ̇₀]``: PI on wheel speed and PID on
azimuth, with rate feedback (Fig. 4).  The decoupler-only (Fig. 5) and
elevation (Fig. 3) loops are PID in the same way.  ``u0`` holds the initial
steady state, so a run starts without a transient; the integrators start at 0.

Two choices that the surviving text leaves open are arguments of the loop
builders (Figs. 3-5, which would show them, are lost):

``command_entry`` (:data:`COMMAND_ENTRIES`)
    ``"error"``: the proportional term acts on the error ``E_ψ = ψ_C - ψ``, as
    integrating the law on the printed error states gives, so the step of
    ψ_C kicks the outputs; ``"integral"``: the command enters only through
    the integrator state ``ξ̇ = ψ_C - ψ`` and the proportional term acts on
    ``-ψ`` (the I-PD form), so the step response is the design regulator's
    response to an initial error.  The derivative term acts on ``ψ̇`` in both.
``drive`` (:data:`DRIVES`)
    ``"voltage"``: the integrated law gives the motor voltages and the
    windings of Eqs. (30)-(31) stand between them and the torques, as Table
    2's row labels u̇ say; ``"current"``: ideal current amplifiers, the
    integrated law gives the motor currents directly, as the motor-free
    design models of Table 2 (whose controls are current rates) assume.  The
    winding and its back-emf then play no part.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..model import dynamics
from ..model.dynamics import ID, IE, IW, PHI, PHID, QG, UD, UW, VG, VW
from ..model.params import BalloonParams

__all__ = [
    "COMMAND_ENTRIES",
    "DRIVES",
    "AZIMUTH_LOOPS",
    "check_choice",
    "check_command_entry",
    "check_drive",
    "check_finite",
    "drive_unit",
    "ClosedLoop",
    "azimuth_loop",
    "elevation_loop",
]

#: Where the step command enters the mechanized controller (see the module docstring).
COMMAND_ENTRIES = ("error", "integral")
#: What the amplifiers deliver: motor voltages, or (ideal current amplifiers) motor currents.
DRIVES = ("voltage", "current")
#: The azimuth loops: MIMO (Fig. 4) and decoupler-only (Fig. 5).
AZIMUTH_LOOPS = ("mimo", "siso")


def check_choice(name: str, value, meanings: Mapping[str, str]) -> str:
    """``value`` must be one of the keys of ``meanings`` (each choice with what it means, for the message).

    Examples
    --------
    >>> check_choice("drive", "torque", {"voltage": "motor voltages", "current": "motor currents"})
    Traceback (most recent call last):
    ...
    ValueError: drive = 'torque': must be 'voltage' (motor voltages) or 'current' (motor currents)
    """
    if not isinstance(value, str) or value not in meanings:
        raise ValueError(f"{name} = {value!r}: must be " + " or ".join(f"{k!r} ({v})" for k, v in meanings.items()))
    return value


def check_command_entry(name: str, value) -> str:
    """``value`` must be one of :data:`COMMAND_ENTRIES`.

    Examples
    --------
    >>> check_command_entry("command_entry", "integral")
    'integral'
    >>> check_command_entry("command_entry", "P")
    Traceback (most recent call last):
    ...
    ValueError: command_entry = 'P': must be 'error' (the step enters the proportional term too) or 'integral' (through the integrators only, I-PD)
    """
    return check_choice(name, value, {"error": "the step enters the proportional term too",
                                      "integral": "through the integrators only, I-PD"})


def check_drive(name: str, value) -> str:
    """``value`` must be one of :data:`DRIVES`.

    Examples
    --------
    >>> check_drive("drive", "current")
    'current'
    """
    return check_choice(name, value, {"voltage": "the gains drive motor voltages",
                                      "current": "ideal current amplifiers"})


def check_finite(name: str, value) -> float:
    """``value`` as a float; refused unless it is a finite number.

    Examples
    --------
    >>> check_finite("flywheel_rpm", 60)
    60.0
    >>> check_finite("flywheel_rpm", float("inf"))
    Traceback (most recent call last):
    ...
    ValueError: flywheel_rpm = inf: must be a finite number
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value):
        raise ValueError(f"{name} = {value!r}: must be a finite number")
    return float(value)


def drive_unit(drive: str) -> str:
    """The unit of the amplifier outputs: ``"V"`` for the voltage drive, ``"A"`` for the current drive.

    Examples
    --------
    >>> drive_unit("current")
    'A'
    """
    return "A" if check_drive("drive", drive) == "current" else "V"


@dataclass(frozen=True)
class ClosedLoop:
    """A batch of plants, each with the mechanized PID-structured LQR controller of Figs. 3-5, to simulate.

    All arrays carry a leading batch axis of length N (the number of plants).
    The controller is stored twice: as the design gain ``K`` with its
    commands (what :func:`balloonlqr.sim.reference.reference_controller`
    reads), and as the affine maps from plant state to integrated and
    proportional signals that :mod:`balloonlqr.sim.discretize` folds into its
    matrices.

    Attributes
    ----------
    name : {"mimo", "siso", "elevation"}
    A, B : ndarray (N, n, n), (N, n, m)
        Linear part of the plant.
    F : ndarray (N, n, 2) or None
        Map of the spring residual (azimuth) or None (elevation).
    k : ndarray (N, 2) or None
        Spring constants for the residual.
    x0 : ndarray (N, n)
        Initial state.
    u0 : ndarray (N, m)
        Amplifier outputs (voltages, or currents) that hold the initial state.
    controlled : tuple of int
        Plant inputs the controller drives; the others stay at ``u0``.
    K : ndarray (N, len(controlled), nd)
        Design gain, ``u̇ = -K x_d`` on the differentiated design state.
    command : float
        The step command ψ_C (azimuth) or φ_C (elevation), rad.
    flywheel_command : float
        Commanded flywheel speed θ̇_C, rad/s (used by the MIMO loop only).
    Ce, ce : ndarray
        Integrated errors: ``ξ̇ = Ce x + ce`` (ce holds the commands).
    Cp, cp, p0 : ndarray
        Proportional signals ``p = Cp x + cp`` and their value before the step.
    Ki, Kp : ndarray
        Gains on ``ξ`` and on ``p - p0``: ``u = u0 - Ki ξ - Kp (p - p0)``.
    states, inputs : tuple of str
    command_entry : {"error", "integral"}
        Where the command enters (see :data:`COMMAND_ENTRIES`).
    drive : {"voltage", "current"}
        What the controller's output ``u`` is: motor voltages (V), or with
        ideal current amplifiers motor currents (A).  With ``"current"``, A and
        B already hold the current-driven plant (:func:`_current_drive`).
    currents : tuple of int
        The motor-current state of each plant input.

    Examples
    --------
    >>> lp = elevation_loop(None, [[-0.3, -1.3, 1.4]], command_deg=10.0)
    >>> lp.name, lp.n_plants, lp.inputs, lp.states
    ('elevation', 1, ('u_E',), ('phi', 'phid', 'i_E'))
    """

    name: str
    A: np.ndarray
    B: np.ndarray
    F: np.ndarray | None
    k: np.ndarray | None
    x0: np.ndarray
    u0: np.ndarray
    controlled: tuple
    K: np.ndarray
    command: float
    flywheel_command: float
    Ce: np.ndarray
    ce: np.ndarray
    Cp: np.ndarray
    cp: np.ndarray
    p0: np.ndarray
    Ki: np.ndarray
    Kp: np.ndarray
    states: tuple
    inputs: tuple
    command_entry: str = "error"
    drive: str = "voltage"
    currents: tuple = ()

    @property
    def n_plants(self) -> int:
        """The number of plants N of the batch."""
        return self.A.shape[0]


def _as_param_list(params) -> list[BalloonParams]:
    if isinstance(params, BalloonParams):
        return [params]
    if params is None:
        return [BalloonParams()]
    plist = list(params)
    if not plist or not all(isinstance(p, BalloonParams) for p in plist):
        raise TypeError("params must be a BalloonParams or a non-empty sequence of them")
    return plist


def _gain(K, m, nd, loop, N):
    """The design gain as a batch (N, m, nd), checked."""
    K = np.asarray(K, dtype=float)
    if K.ndim == 2:
        K = K[None]
    if K.ndim != 3 or K.shape[1:] != (m, nd):
        raise ValueError(f"the {loop} gain K must be {m}x{nd} (or N x {m} x {nd}), got shape {K.shape}")
    if K.shape[0] not in (1, N):
        raise ValueError(f"the {loop} gain K must be one {m}x{nd} gain or one per plant ({N} x {m} x {nd}), "
                         f"got shape {K.shape}")
    if not np.all(np.isfinite(K)):
        raise ValueError(f"the {loop} gain K must be finite")
    return np.broadcast_to(K, (N, m, nd))


def _choices(command_entry, drive):
    """The controller's two choices checked (:func:`check_command_entry`, :func:`check_drive`)."""
    check_command_entry("command_entry", command_entry)
    check_drive("drive", drive)


def _current_drive(A, B, currents):
    """The plant driven by ideal current amplifiers: its inputs are the motor currents.

    The winding equations (31) drop out: each current's column of A becomes
    the input column of its motor (the torque of Eq. (30) per ampere), and
    its row and column of A are cleared, so the current state no longer
    acts (:func:`balloonlqr.sim.engine.simulate` records the commanded currents in it).

    Parameters
    ----------
    A, B : ndarray (N, n, n), (N, n, m)
    currents : sequence of int
        The current state of each input.
    """
    A, Bi = A.copy(), np.zeros_like(B)
    for j, i in enumerate(currents):
        Bi[:, :, j] = A[:, :, i]
        A[:, :, i] = 0.0
        A[:, i, :] = 0.0
        Bi[:, i, j] = 0.0
    return A, Bi


def _azimuth_plants(plist, rpm, relative_emf):
    """The linear parts, spring maps and steady states of the azimuth plants, Eqs. (6)-(10), (30)-(31)."""
    N, n, m = len(plist), len(dynamics.AZ_STATES), len(dynamics.AZ_INPUTS)
    A, B = np.empty((N, n, n)), np.empty((N, n, m))
    F, k = np.empty((N, n, 2)), np.empty((N, 2))
    x0, u0 = np.empty((N, n)), np.empty((N, m))
    for j, p in enumerate(plist):
        A[j], B[j] = dynamics.azimuth_linear(p, relative_emf=relative_emf)
        F[j] = dynamics.spring_residual_map(p)
        k[j] = (p.k_BD, p.k_GBH)
        x0[j], u0[j] = dynamics.azimuth_equilibrium(p, rpm, relative_emf=relative_emf)
    return A, B, F, k, x0, u0


def _mimo_controller(K, N, n, cmd, Om, c_p):
    """Fig. 4: ``ξ̇ = [θ̇_C - θ̇, ψ_C - ψ]``, ``p = [θ̇, E_ψ (or -ψ), ψ̇]``; gains on [∫E_θ̇, ∫E_ψ] and p."""
    K_batch = _gain(K, 2, 5, "MIMO", N)
    Ce = np.zeros((2, n))
    Ce[0, VW], Ce[1, QG] = -1, -1                 # E_θ̇ = θ̇_C - θ̇,  E_ψ = ψ_C - ψ
    Cp = np.zeros((3, n))
    Cp[0, VW], Cp[1, QG], Cp[2, VG] = 1, -1, 1     # θ̇, E_ψ (or -ψ), ψ̇
    return (K_batch, Ce, np.array([Om, cmd]), Cp, np.array([0.0, c_p, 0.0]),
            np.array([Om, 0.0, 0.0]),              # before the step: E_ψ = 0
            K_batch[:, :, [0, 2]], K_batch[:, :, [1, 3, 4]], (UW, UD))


def _siso_controller(K, N, n, cmd, c_p):
    """Fig. 5: ``ξ̇ = ψ_C - ψ``, ``p = [E_ψ (or -ψ), ψ̇]``; gains on ∫E_ψ and p, the decoupler only."""
    K_batch = _gain(K, 1, 3, "decoupler-only", N)
    Ce = np.zeros((1, n))
    Ce[0, QG] = -1
    Cp = np.zeros((2, n))
    Cp[0, QG], Cp[1, VG] = -1, 1                   # E_ψ (or -ψ), ψ̇
    return (K_batch, Ce, np.array([cmd]), Cp, np.array([c_p, 0.0]), np.array([0.0, 0.0]),
            K_batch[:, :, [0]], K_batch[:, :, [1, 2]], (UD,))


def azimuth_loop(loop: str, params, K, *, command_deg: float = 10.0, flywheel_rpm: float = 60.0,
                 relative_emf: bool = True, command_entry: str = "error",
                 drive: str = "voltage") -> ClosedLoop:
    """The azimuth plant with the MIMO (Fig. 4) or decoupler-only (Fig. 5) controller.

    Parameters
    ----------
    loop : {"mimo", "siso"}
    params : BalloonParams or sequence of BalloonParams
        One plant, or many (a batch).
    K : array_like
        Design gain, ``v = -K x_d``: 2×5 on ``[E_θ̇, θ̈, E_ψ, Ė_ψ, ψ̈]`` (MIMO) or
        1×3 on ``[E_ψ, Ė_ψ, ψ̈]`` (SISO); or one per plant, (N, m, n).
    command_deg : float
        Azimuth step command ψ_C, applied at t = 0, degrees.
    flywheel_rpm : float
        Flywheel speed, commanded and initial (MIMO), absolute.  For the
        decoupler-only loop the flywheel has failed: it starts at this speed
        (0 in the chapter) and its amplifier output is held at zero (volts,
        or amperes with ``drive="current"``).
    relative_emf : bool
        See :func:`balloonlqr.model.dynamics.azimuth_rhs` (no effect with ``drive="current"``).
    command_entry : {"error", "integral"}
        ``"error"``: the gain on ``Ė_ψ`` acts on ``E_ψ - E_ψ(0⁻)``, so the
        step kicks the output; ``"integral"``: it acts on ``-(ψ - ψ(0))``
        and the command enters through ``ξ̇ = ψ_C - ψ`` only (I-PD).
    drive : {"voltage", "current"}
        The controller's output is the motor voltages, or (ideal current
        amplifiers) the motor currents, see :func:`_current_drive`.

    Returns
    -------
    ClosedLoop

    Examples
    --------
    >>> lp = azimuth_loop("siso", None, [[1.0, 2.0, 0.5]], flywheel_rpm=0.0, drive="current")
    >>> lp.controlled, lp.inputs, float(lp.u0[0, 0])    # the failed wheel's current held at 0
    ((1,), ('u_W', 'u_D'), 0.0)
    """
    if loop not in AZIMUTH_LOOPS:
        raise ValueError(f"azimuth loop must be 'mimo' or 'siso', got {loop!r}")
    _choices(command_entry, drive)
    cmd = math.radians(check_finite("command_deg", command_deg))
    rpm = check_finite("flywheel_rpm", flywheel_rpm)
    plist = _as_param_list(params)
    A, B, F, k, x0, u0 = _azimuth_plants(plist, rpm, relative_emf)
    N, n = x0.shape
    currents = (IW, ID)
    if drive == "current":
        A, B = _current_drive(A, B, currents)
        u0 = x0[:, list(currents)].copy()              # the currents that hold the steady state
    Om = rpm * 2 * np.pi / 60
    c_p = cmd if command_entry == "error" else 0.0     # the command in the proportional signal E_ψ
    if loop == "mimo":
        ctrl = _mimo_controller(K, N, n, cmd, Om, c_p)
    else:
        ctrl = _siso_controller(K, N, n, cmd, c_p)
        u0[:, UW] = 0.0                                # failed flywheel: amplifier output at zero
        if drive == "voltage":
            # with 0 V the spinning wheel's back-emf drives the current, Eq. (31) at rest
            x0[:, IW] = -(np.array([p.Kb_W for p in plist]) * x0[:, VW]) / np.array([p.R_W for p in plist])
        else:
            x0[:, IW] = 0.0
    K_batch, Ce, ce, Cp, cp, p0, Ki, Kp, controlled = ctrl
    return ClosedLoop(loop, A, B, F, k, x0, u0, controlled, K_batch.copy(), cmd, Om, Ce, ce, Cp, cp, p0,
                      Ki.copy(), Kp.copy(), dynamics.AZ_STATES, dynamics.AZ_INPUTS,   # C order
                      command_entry, drive, currents)


def elevation_loop(params, K, *, command_deg: float = 10.0, command_entry: str = "error",
                   drive: str = "voltage") -> ClosedLoop:
    """The elevation axis, Eqs. (20)-(21), (30)-(31), with the controller of Fig. 3.

    Parameters
    ----------
    params : BalloonParams or sequence of BalloonParams
    K : array_like
        Design gain, 1×3 on ``[E_φ, Ė_φ, φ̈]`` (or one per plant).
    command_deg : float
        Elevation step command φ_C, degrees; the plant starts at rest at φ = 0.
    command_entry, drive : str
        As for :func:`azimuth_loop`.

    Returns
    -------
    ClosedLoop

    Examples
    --------
    >>> lp = elevation_loop(None, [[-0.3, -1.3, 1.4]], command_deg=10.0, command_entry="integral")
    >>> lp.cp.tolist()                      # I-PD: no command in the proportional signal
    [0.0, 0.0]
    """
    _choices(command_entry, drive)
    cmd = math.radians(check_finite("command_deg", command_deg))
    plist = _as_param_list(params)
    N, n = len(plist), len(dynamics.EL_STATES)
    A = np.empty((N, n, n))
    B = np.empty((N, n, 1))
    for j, p in enumerate(plist):
        A[j], B[j] = dynamics.elevation_linear(p)
    if drive == "current":
        A, B = _current_drive(A, B, (IE,))
    K_batch = _gain(K, 1, 3, "elevation", N)
    Ce = np.zeros((1, n))
    Ce[0, PHI] = -1.0                                   # E_φ = φ_C - φ
    Cp = np.zeros((2, n))
    Cp[0, PHI], Cp[1, PHID] = -1.0, 1.0                 # E_φ (or -φ), φ̇
    c_p = cmd if command_entry == "error" else 0.0
    return ClosedLoop("elevation", A, B, None, None, np.zeros((N, n)), np.zeros((N, 1)), (0,),
                      K_batch.copy(), cmd, 0.0, Ce, np.array([cmd]), Cp, np.array([c_p, 0.0]), np.zeros(2),
                      K_batch[:, :, [0]].copy(), K_batch[:, :, [1, 2]].copy(), dynamics.EL_STATES, ("u_E",),
                      command_entry, drive, (IE,))
