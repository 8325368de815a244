"""Closed-loop simulation: the mechanized LQR controllers of Figs. 3-5 on the nonlinear plant.

The controllers
---------------
The LQR gains act on the differentiated design state (Eqs. (38)-(40)); the
controller that is built is the integral of that law, ``u - u0 = -K ∫x_d dt``
(Sec. III.A), which gives motor *voltages*.  For the MIMO loop
``x_d = [E_θ̇, θ̈, E_ψ, Ė_ψ, ψ̈]`` integrates to
``[∫E_θ̇, θ̇ - θ̇₀, ∫E_ψ, E_ψ - E_ψ₀, ψ̇ - ψ̇₀]``: PI on wheel speed and PID on
azimuth, with rate feedback (Fig. 4).  The decoupler-only (Fig. 5) and
elevation (Fig. 3) loops are PID in the same way.  ``u0`` holds the initial
steady state, so a run starts without a transient; the integrators start at 0.

Two choices that the surviving text leaves open are arguments of the loop
builders (Figs. 3-5, which would show them, are lost):

``command_entry``
    ``"error"``: the proportional term acts on the error ``E_ψ = ψ_C - ψ``, as
    integrating the law on the printed error states gives, so the step of
    ψ_C kicks the voltages; ``"integral"``: the command enters only through
    the integrator state ``ξ̇ = ψ_C - ψ`` and the proportional term acts on
    ``-ψ`` (the I-PD form), so the step response is the design regulator's
    response to an initial error.  The derivative term acts on ``ψ̇`` in both.
``drive``
    ``"voltage"``: the integrated law gives the motor voltages and the
    windings of Eqs. (30)-(31) stand between them and the torques, as Table
    2's row labels u̇ say; ``"current"``: ideal current amplifiers, the
    integrated law gives the motor currents directly, as the motor-free
    design models of Table 2 (whose controls are current rates) assume.  The
    winding and its back-emf then play no part.

Two forms are provided:

``mode="continuous"``
    the integrators and gains act continuously (continuous gains);
``mode="sampled"``
    every Δt the controller reads the plant, updates its integrators
    (rectangle rule) and sets the voltages, which a zero-order hold keeps
    until the next sample (discrete gains), as in the paper's simulations.

The engine
----------
The plant is ``ẋ = Ax + Bu + F r(x)``: linear except for the sine springs,
whose small residual ``r = k ⊙ (sin s - s)`` is all that is not linear.  Each
step treats the linear part exactly, with matrix exponentials computed once
per plant, and the residual with the fourth-order Lawson (integrating-factor)
Runge-Kutta scheme.  The stiff motor circuits (L/R ≈ 2-3 ms) therefore cost
nothing, and a 0.1 s controller interval needs only a few steps.  Many plants
(arrays of parameters) run in one call: every operation is batched over them.

The engine folds the controller into matrices (:func:`_controller_matrix`);
:func:`simulate_reference` checks it against ``scipy.integrate.solve_ivp``
on the nonlinear right-hand side with the control law written out again from
the design gain (:func:`reference_controller`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from ..model import dynamics, design_models as models
from ..model.dynamics import ID, IE, IW, PHI, PHID, QG, UD, UW, VG, VW
from ..model.params import BalloonParams

__all__ = [
    "COMMAND_ENTRIES",
    "DRIVES",
    "SETTLING_BANDS",
    "SETTLING_BAND_SPREAD",
    "SimulationError",
    "ClosedLoop",
    "azimuth_loop",
    "elevation_loop",
    "SimResult",
    "simulate",
    "reference_controller",
    "simulate_reference",
    "settling_time",
    "step_metrics",
    "design_model_step",
    "RIGID_SCALE",
    "BUDGET_STEPS",
    "rigid_plant",
    "overshoot_budget",
]


#: Where the step command enters the mechanized controller (see the module docstring).
COMMAND_ENTRIES = ("error", "integral")
#: What the amplifiers deliver: motor voltages, or (ideal current amplifiers) motor currents.
DRIVES = ("voltage", "current")
#: Settling bands of :func:`step_metrics`, fractions of the step: the usual 2 % and a coarser 5 %.
SETTLING_BANDS = (0.02, 0.05)
#: Relative change of the 2 % band over which :func:`step_metrics` measures the settling time's
#: sensitivity to the band: 1.9 % to 2.1 %.
SETTLING_BAND_SPREAD = 0.05


class SimulationError(RuntimeError):
    """The simulated state became non-finite or diverged; the message gives the time reached."""


@dataclass(frozen=True)
class ClosedLoop:
    """A batch of plants, each with the mechanized PID-structured LQR controller of Figs. 3-5, to simulate.

    All arrays carry a leading batch axis of length N (the number of plants).
    The controller is stored twice: as the design gain ``K`` with its
    commands (what :func:`reference_controller` reads), and as the affine
    maps from plant state to integrated and proportional signals that the
    engine of :func:`simulate` folds into its matrices.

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


def _choice(name, value, choices):
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r}")
    return value


def _current_drive(A, B, currents):
    """The plant driven by ideal current amplifiers: its inputs are the motor currents.

    The winding equations (31) drop out: each current's column of A becomes
    the input column of its motor (the torque of Eq. (30) per ampere), and
    its row and column of A are cleared, so the current state no longer
    acts (:func:`simulate` records the commanded currents in it).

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


def _finite(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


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
        Flywheel speed, commanded and initial (MIMO).  For the decoupler-only
        loop the flywheel has failed: it starts at this speed (0 by default
        in the chapter) and its amplifier output is held at zero (volts, or
        amperes with ``drive="current"``).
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
    """
    if loop not in ("mimo", "siso"):
        raise ValueError(f"azimuth loop must be 'mimo' or 'siso', got {loop!r}")
    _choice("command_entry", command_entry, COMMAND_ENTRIES)
    _choice("drive", drive, DRIVES)
    cmd = math.radians(_finite("command_deg", command_deg))
    rpm = _finite("flywheel_rpm", flywheel_rpm)
    plist = _as_param_list(params)
    N, n, m = len(plist), len(dynamics.AZ_STATES), len(dynamics.AZ_INPUTS)
    A = np.empty((N, n, n))
    B = np.empty((N, n, m))
    F = np.empty((N, n, 2))
    k = np.empty((N, 2))
    x0 = np.empty((N, n))
    u0 = np.empty((N, m))
    for j, p in enumerate(plist):
        A[j], B[j] = dynamics.azimuth_linear(p, relative_emf=relative_emf)
        F[j] = dynamics.spring_residual_map(p)
        k[j] = (p.k_BD, p.k_GBH)
        x0[j], u0[j] = dynamics.azimuth_equilibrium(p, rpm, relative_emf=relative_emf)
    currents = (IW, ID)
    if drive == "current":
        A, B = _current_drive(A, B, currents)
        u0 = x0[:, list(currents)].copy()              # the currents that hold the steady state
    Om = rpm * 2 * np.pi / 60
    c_p = cmd if command_entry == "error" else 0.0     # the command in the proportional signal E_ψ
    if loop == "mimo":
        K_batch = _gain(K, 2, 5, "MIMO", N)
        Ce = np.zeros((2, n))
        Ce[0, VW], Ce[1, QG] = -1, -1                 # E_θ̇ = θ̇_C - θ̇,  E_ψ = ψ_C - ψ
        ce = np.array([Om, cmd])
        Cp = np.zeros((3, n))
        Cp[0, VW], Cp[1, QG], Cp[2, VG] = 1, -1, 1     # θ̇, E_ψ (or -ψ), ψ̇
        cp = np.array([0.0, c_p, 0.0])
        p0 = np.array([Om, 0.0, 0.0])                  # before the step: E_ψ = 0
        Ki, Kp = K_batch[:, :, [0, 2]], K_batch[:, :, [1, 3, 4]]   # on [∫E_θ̇, ∫E_ψ], [θ̇, E_ψ, ψ̇]
        controlled = (UW, UD)
    else:
        K_batch = _gain(K, 1, 3, "decoupler-only", N)
        u0[:, UW] = 0.0                                # failed flywheel: amplifier output at zero
        if drive == "voltage":
            # with 0 V the spinning wheel's back-emf drives the current, Eq. (31) at rest
            x0[:, IW] = -(np.array([p.Kb_W for p in plist]) * x0[:, VW]) / np.array([p.R_W for p in plist])
        else:
            x0[:, IW] = 0.0
        Ce = np.zeros((1, n))
        Ce[0, QG] = -1
        ce = np.array([cmd])
        Cp = np.zeros((2, n))
        Cp[0, QG], Cp[1, VG] = -1, 1                   # E_ψ (or -ψ), ψ̇
        cp = np.array([c_p, 0.0])
        p0 = np.array([0.0, 0.0])
        Ki, Kp = K_batch[:, :, [0]], K_batch[:, :, [1, 2]]           # on [∫E_ψ], [E_ψ, ψ̇]
        controlled = (UD,)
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
    """
    _choice("command_entry", command_entry, COMMAND_ENTRIES)
    _choice("drive", drive, DRIVES)
    cmd = math.radians(_finite("command_deg", command_deg))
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


@dataclass
class SimResult:
    """A simulated run.

    Attributes
    ----------
    t : ndarray (nt,)
        Sample times, s.
    x : ndarray (N, nt, n)
        Plant state at the sample times.
    u : ndarray (N, nt, m)
        Amplifier outputs applied from each sample time on (held, in sampled
        mode): voltages, or currents with ``loop.drive == "current"``.
    loop : ClosedLoop
    mode : str
    dt : float
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    loop: ClosedLoop
    mode: str
    dt: float

    def state(self, name: str) -> np.ndarray:
        """One state by name, (N, nt)."""
        return self.x[:, :, self.loop.states.index(name)]

    @property
    def angle_deg(self) -> np.ndarray:
        """Azimuth ψ (or elevation φ), degrees, (N, nt)."""
        return np.degrees(self.x[:, :, QG if self.loop.name != "elevation" else PHI])

    @property
    def flywheel_rpm(self) -> np.ndarray:
        """Flywheel speed θ̇, rpm, (N, nt) (azimuth loops)."""
        return self.x[:, :, VW] * 60 / (2 * np.pi)


def _check_times(t_final, dt, substeps):
    t_final = _finite("t_final", t_final)
    dt = _finite("dt", dt)
    if t_final <= 0:
        raise ValueError(f"t_final must be > 0, got {t_final!r}")
    if dt <= 0:
        raise ValueError(f"sample interval dt must be > 0, got {dt!r}")
    n = t_final / dt
    if abs(n - round(n)) > 1e-9 * max(1.0, n):
        raise ValueError(f"the sample interval dt = {dt!r} must divide t_final = {t_final!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
    return t_final, dt, int(round(n))


def _mv(M, v):
    return (M @ v[..., None])[..., 0]


@dataclass(frozen=True)
class _Augmented:
    """The augmented state ``s = (z, [ξ,] 1)`` of a run and the generator of its propagated part z.

    In sampled mode ``z = (x, u)`` (plant state and held voltages) and ``s =
    (x, u, ξ, 1)``: the integrators jump at the samples only.  In continuous
    mode the whole ``s = z = (x, ξ, 1)`` is propagated.

    Attributes
    ----------
    n, nz, ns : int
        Sizes of the plant state, of z and of s.
    u : slice or None
        Where the held voltages sit in s (sampled mode).
    xi : slice
        Where the integrators sit in s.
    L : ndarray (N, nz, nz)
        ``ż = L z + F r(z)``.
    G : ndarray (N, m, ns)
        The control law, ``u = G s``.
    """

    n: int
    nz: int
    ns: int
    u: slice | None
    xi: slice
    L: np.ndarray
    G: np.ndarray


def _controller_matrix(lp: ClosedLoop, ns: int, xi: slice) -> np.ndarray:
    """G with ``u = G s`` for the augmented state ``s`` of size ns, integrators at ``xi``.

    The control law ``u = u0 - Ki ξ - Kp (Cp x + cp - p0)`` as a matrix; the
    plant state is ``s[:n]`` and the constant 1 is ``s[-1]``.
    """
    N, n, m = lp.B.shape
    G = np.zeros((N, m, ns))
    G[:, :, -1] = lp.u0
    ctrl = list(lp.controlled)
    G[:, ctrl, :n] -= lp.Kp @ lp.Cp
    G[:, ctrl, xi] -= lp.Ki
    G[:, ctrl, -1] -= _mv(lp.Kp, np.broadcast_to(lp.cp - lp.p0, (N, len(lp.cp))))
    return G


def _augmented(lp: ClosedLoop, mode: str) -> _Augmented:
    """Set up the augmented state of a run in ``mode``: its layout, generator and control matrix."""
    N, n, m = lp.B.shape
    ni = lp.Ce.shape[0]
    if mode == "sampled":
        ns, nz, u, xi = n + m + ni + 1, n + m, slice(n, n + m), slice(n + m, n + m + ni)
        L = np.zeros((N, nz, nz))
        L[:, :n, :n] = lp.A
        L[:, :n, n:] = lp.B
    else:
        ns, u, xi = n + ni + 1, None, slice(n, n + ni)
        nz = ns
        Bc = lp.B[:, :, list(lp.controlled)]
        L = np.zeros((N, nz, nz))
        L[:, :n, :n] = lp.A - Bc @ lp.Kp @ lp.Cp
        L[:, :n, xi] = -Bc @ lp.Ki
        L[:, :n, -1] = _mv(lp.B, lp.u0) - _mv(Bc, _mv(lp.Kp, np.broadcast_to(lp.cp - lp.p0, (N, len(lp.cp)))))
        L[:, xi, :n] = lp.Ce
        L[:, xi, -1] = lp.ce
    return _Augmented(n, nz, ns, u, xi, L, _controller_matrix(lp, ns, xi))


def _step_map(lp: ClosedLoop, aug: _Augmented, E, pre, sample: bool, dt: float) -> tuple:
    """The linear part of one step, ``s_next = M s`` (residual aside), and ``Zs`` with ``z = Zs s``.

    ``pre`` is applied to s at the start of the step (at a sample: set the
    held voltages from x and ξ); at a sample the integrators then advance by
    the rectangle rule, ``ξ += Δt (Ce x + ce)``, with x at the sample.
    """
    N, ns, nz = lp.n_plants, aug.ns, aug.nz
    Jz = np.zeros((nz, ns))
    Jz[:nz, :nz] = np.eye(nz)
    Zs = Jz @ pre                                     # z from s
    M = np.zeros((N, ns, ns))
    M[:, :nz, :] = E @ Zs
    if aug.u is not None:
        M[:, aug.xi, :] = pre[:, aug.xi, :]
        if sample:
            M[:, aug.xi, :aug.n] += dt * lp.Ce
            M[:, aug.xi, -1] += dt * lp.ce
        M[:, -1, :] = 0.0
        M[:, -1, -1] = 1.0
    return M, Zs


def _step_matrices(lp: ClosedLoop, aug: _Augmented, dt: float, h: float) -> dict:
    """The matrices of one Lawson RK4 step of length h, for a step that starts at a sample and one that does not.

    ``E = e^{Lh}`` and ``E₂ = e^{Lh/2}`` are computed once.  For a linear
    plant a step is ``s_next = M s``, and the value is ``(M,)``.  With the
    springs' residual ``r(w) = k ⊙ (sin w - w)`` of the twists ``w = S z`` it
    is ``(Big, T, M2, M3, M4)``: the stages' twists are ``T s`` plus the
    ``M2``, ``M3``, ``M4`` maps of the previous stage's residual, and
    ``s_next = Big [s, r1, r2 + r3, r4]``.
    """
    N, n, ns, nz = lp.n_plants, aug.n, aug.ns, aug.nz
    E = sla.expm(aug.L * h)
    E2 = sla.expm(aug.L * (h / 2))
    identity = np.broadcast_to(np.eye(ns), (N, ns, ns))
    pre_hold = identity.copy()
    if aug.u is not None:
        pre_sample = identity.copy()
        pre_sample[:, aug.u, :] = aug.G               # set the held voltages from x and ξ
    else:
        pre_sample = pre_hold
    steps = {}
    for kind, pre in (("sample", pre_sample), ("hold", pre_hold)):
        M, Zs = _step_map(lp, aug, E, pre, kind == "sample", dt)
        if lp.F is None:
            steps[kind] = (M,)
            continue
        Fz = np.zeros((N, nz, 2))
        Fz[:, :n] = lp.F
        FE, FE2 = E @ Fz, E2 @ Fz
        S = np.zeros((2, nz))
        S[:, :n] = dynamics.twist_matrix()            # twists q_D - q_B, q_BH - q_G
        T = np.concatenate([S @ E2 @ Zs, S @ E @ Zs, S @ Zs], axis=1)      # (N, 6, ns)
        R = np.zeros((N, ns, 6))
        R[:, :nz, 0:2] = (h / 6) * FE
        R[:, :nz, 2:4] = (h / 3) * FE2
        R[:, :nz, 4:6] = (h / 6) * Fz
        Big = np.concatenate([M, R], axis=2)
        M2 = (h / 2) * (S @ FE2)
        M3 = (h / 2) * (S @ Fz)
        steps[kind] = (Big, T, M2, M3, 2 * M2)
    return steps


def _initial_state(lp: ClosedLoop, aug: _Augmented) -> np.ndarray:
    """s at t = 0: the initial plant state, the voltages u0, integrators at 0, and the constant 1."""
    s = np.zeros((lp.n_plants, aug.ns))
    s[:, :aug.n] = lp.x0
    if aug.u is not None:
        s[:, aug.u] = lp.u0
    s[:, -1] = 1.0
    return s


def _step_through(steps: dict, s: np.ndarray, k, nsamples: int, substeps: int) -> np.ndarray:
    """Step s from t = 0 over ``nsamples`` intervals of ``substeps`` steps each; s at every sample.

    ``steps`` is from :func:`_step_matrices`, ``s`` (N, ns) from
    :func:`_initial_state`, and ``k`` (N, 2) the spring constants of the
    residual, or None for a linear plant.  The first step of every interval
    uses the ``"sample"`` matrices, the others the ``"hold"`` ones.

    Returns
    -------
    ndarray (N, nsamples + 1, ns)
    """
    nonlinear = k is not None
    single = s.shape[0] == 1
    if single:                                       # 1-D arrays: least overhead per step
        s = s[0]
        steps = {key: tuple(a[0] for a in val) for key, val in steps.items()}
        k = None if k is None else k[0]
        mv = lambda M, v: M @ v                      # noqa: E731
    else:
        mv = _mv
    S_rec = np.empty((nsamples + 1, *s.shape))
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(nsamples * substeps):
            if i % substeps == 0:
                S_rec[i // substeps] = s
            mats = steps["sample" if i % substeps == 0 else "hold"]
            if nonlinear:
                Big, T, M2, M3, M4 = mats
                q = mv(T, s)
                a, b, c = q[..., 0:2], q[..., 2:4], q[..., 4:6]
                r1 = k * (np.sin(c) - c)
                w = a + mv(M2, r1)
                r2 = k * (np.sin(w) - w)
                w = a + mv(M3, r2)
                r3 = k * (np.sin(w) - w)
                w = b + mv(M4, r3)
                r4 = k * (np.sin(w) - w)
                s = mv(Big, np.concatenate([s, r1, r2 + r3, r4], axis=-1))
            else:
                s = mv(mats[0], s)
        S_rec[nsamples] = s
    if single:
        S_rec = S_rec[:, None, :]
    return np.moveaxis(S_rec, 0, 1)


def _check_bounded(X: np.ndarray, limit: float, dt: float) -> None:
    """Raise :class:`SimulationError` at the first sample where a plant state is non-finite or beyond ``limit``."""
    bad = ~np.isfinite(X) | (np.abs(X) > limit)              # (N, nt, n)
    rows = np.nonzero(bad.any(axis=(0, 2)))[0]
    if rows.size == 0:
        return
    i = int(rows[0])
    j = int(np.nonzero(bad[:, i].any(axis=1))[0][0])
    what = "became non-finite" if not np.all(np.isfinite(X[j, i])) else f"diverged (|x| > {limit:.3g})"
    raise SimulationError(f"the state of plant {j} {what} at t = {i * dt:.6g} s")


def simulate(lp: ClosedLoop, t_final: float, dt: float, *, mode: str = "sampled", substeps: int = 1,
             divergence_limit: float = 1e8) -> SimResult:
    """Run a closed loop from its initial state, with the step command applied at t = 0.

    Parameters
    ----------
    lp : ClosedLoop
        From :func:`azimuth_loop` or :func:`elevation_loop`.
    t_final : float
        Duration, s (> 0).
    dt : float
        Controller sample interval (``mode="sampled"``) or output interval
        (``"continuous"``), s (> 0, dividing ``t_final``).
    mode : {"sampled", "continuous"}
    substeps : int
        Integration steps per interval (the linear part is exact whatever
        the step; the steps only resolve the spring nonlinearity).
    divergence_limit : float
        Largest |state| accepted before the run is declared diverged.

    Returns
    -------
    SimResult

    Raises
    ------
    ValueError
        For invalid arguments.
    SimulationError
        If the state becomes non-finite or exceeds ``divergence_limit``,
        naming the simulated time reached.

    Notes
    -----
    Every step maps the augmented state ``s`` (plant state, held voltages in
    sampled mode, integrators, and a constant 1) to the next by one Lawson
    RK4 step of ``ż = Lz + F r(z)``: ``E = e^{Lh}`` and ``E₂ = e^{Lh/2}`` are
    computed once, and the controller's arithmetic at a sample is folded into
    the same matrices.  The residual depends only on the two suspension
    twists, so the four stages work on 2-vectors, and the step ends with one
    matrix-vector product.  Setup: :func:`_augmented`; step matrices:
    :func:`_step_matrices`; stepping: :func:`_step_through`.
    """
    if mode not in ("sampled", "continuous"):
        raise ValueError(f"mode must be 'sampled' or 'continuous', got {mode!r}")
    t_final, dt, nsamples = _check_times(t_final, dt, substeps)
    if not (isinstance(divergence_limit, (int, float)) and divergence_limit > 0):
        raise ValueError(f"divergence_limit must be > 0, got {divergence_limit!r}")
    aug = _augmented(lp, mode)
    steps = _step_matrices(lp, aug, dt, dt / substeps)
    S_rec = _step_through(steps, _initial_state(lp, aug), lp.k, nsamples, substeps)   # (N, nt, ns)
    X = S_rec[:, :, :aug.n]
    _check_bounded(X, divergence_limit, dt)
    U = np.einsum("nms,nts->ntm", aug.G, S_rec)
    if lp.drive == "current":                      # the currents are the commanded ones
        X[:, :, list(lp.currents)] = U
    t = np.arange(nsamples + 1) * dt
    return SimResult(t, np.ascontiguousarray(X), U, lp, mode, dt)


def reference_controller(lp: ClosedLoop) -> tuple[Callable, Callable]:
    """The mechanized controller of one plant, written out from its design gain.

    ``u - u0 = -K ∫x_d dt`` (Sec. III.A, Figs. 3-5), with ``∫x_d`` formed
    from the named plant states and the integrator states ξ:

    * MIMO (Fig. 4): ``ξ̇ = [θ̇_C - θ̇, ψ_C - ψ]`` and
      ``∫x_d = [ξ₁, θ̇ - θ̇(0), ξ₂, E_ψ - E_ψ(0⁻), ψ̇ - ψ̇(0)]``;
    * decoupler-only (Fig. 5): ``ξ̇ = ψ_C - ψ``,
      ``∫x_d = [ξ, E_ψ - E_ψ(0⁻), ψ̇ - ψ̇(0)]``, the flywheel held at ``u0``;
    * elevation (Fig. 3): the same with φ.

    ``E(0⁻)`` is the error before the step, with the command still at 0.
    With ``command_entry="integral"`` (I-PD) the entry ``E - E(0⁻)`` is
    ``-(ψ - ψ(0))`` (or with φ) instead: the command enters through ξ only.
    The output is a voltage or, with ``drive="current"``, a current.

    This is independent of the matrices that :func:`simulate` folds the
    controller into, so that :func:`simulate_reference` checks them.

    Returns
    -------
    law : callable
        ``law(x, xi) -> u``, the voltages.
    rates : callable
        ``rates(x) -> ξ̇``, the integrated errors.

    Raises
    ------
    ValueError
        If the loop holds more than one plant.
    """
    if lp.n_plants != 1:
        raise ValueError(f"reference_controller takes a loop of one plant, got {lp.n_plants}")
    K, u0, x0, c = lp.K[0], lp.u0[0], lp.x0[0], lp.command
    angle = PHI if lp.name == "elevation" else QG

    def proportional(x):
        """The integral of Ė: ``E - E(0⁻)`` (error entry) or ``-(angle - angle(0))`` (I-PD)."""
        if lp.command_entry == "error":
            return (c - x[angle]) - (0.0 - x0[angle])
        return -(x[angle] - x0[angle])

    if lp.name == "elevation":
        def rates(x):
            return np.array([c - x[PHI]])

        def design_integral(x, xi):
            return np.array([xi[0], proportional(x), x[PHID] - x0[PHID]])
    elif lp.name == "siso":
        def rates(x):
            return np.array([c - x[QG]])

        def design_integral(x, xi):
            return np.array([xi[0], proportional(x), x[VG] - x0[VG]])
    else:
        wc = lp.flywheel_command

        def rates(x):
            return np.array([wc - x[VW], c - x[QG]])

        def design_integral(x, xi):
            return np.array([xi[0], x[VW] - x0[VW], xi[1], proportional(x), x[VG] - x0[VG]])
    driven = [UD] if lp.name == "siso" else slice(None)

    def law(x, xi):
        u = u0.copy()
        u[driven] = u0[driven] - K @ design_integral(x, xi)
        return u

    return law, rates


def simulate_reference(lp: ClosedLoop, params: BalloonParams, t_final: float, dt: float, *,
                       rtol: float = 1e-10, atol: float = 1e-12, relative_emf: bool = True,
                       method: str = "Radau") -> SimResult:
    """The sampled loop (one plant) integrated by ``scipy.integrate.solve_ivp``, interval by interval.

    A slow, independent reference for checking :func:`simulate`: it calls the
    nonlinear right-hand side :func:`balloonlqr.model.dynamics.azimuth_rhs` (or
    :func:`~balloonlqr.model.dynamics.elevation_rhs`) directly, with the controller
    of :func:`reference_controller` applied at the samples: the voltages are
    set from x and ξ, then ξ advances by ``Δt ξ̇`` (rectangle rule).  With
    ``lp.drive == "current"`` the amplifier outputs are the motor torques'
    currents, Eq. (30), fed to the mechanics of Eqs. (6)-(10) (or (21)), and
    the recorded currents are the commanded ones.

    Raises
    ------
    ValueError
        If the loop holds more than one plant, or for invalid times.
    SimulationError
        If the solver fails, naming the time.
    """
    if lp.n_plants != 1:
        raise ValueError("simulate_reference runs one plant")
    t_final, dt, nsteps = _check_times(t_final, dt, 1)
    n, m = lp.B.shape[1:]
    current = lp.drive == "current"
    if lp.name == "elevation":
        A_el, _ = dynamics.elevation_linear(params)
        if current:
            A_el[:, 2] = A_el[2, :] = 0.0

            def rhs(t, x, u):     # Eq. (21) with the commanded current
                p = params
                return np.array([x[1], p.g * (-p.mu_E * x[1] + p.K_E * u[0]) / p.I_E, 0.0])
        else:
            rhs = lambda t, x, u: dynamics.elevation_rhs(params, x, u)  # noqa: E731
        jac = lambda t, x, u: A_el  # noqa: E731
    else:
        A_az, _ = dynamics.azimuth_linear(params, relative_emf=relative_emf)
        if current:
            A_az[:, [IW, ID]] = 0.0
            A_az[[IW, ID], :] = 0.0
        F = dynamics.spring_residual_map(params)
        kk = np.array([params.k_BD, params.k_GBH])
        S = dynamics.twist_matrix()

        def rhs(t, x, u):
            if not current:
                return dynamics.azimuth_rhs(params, x, u, relative_emf=relative_emf)
            qdd = dynamics.absolute_accelerations(params, x[:5], x[5:10], params.K_D * u[UD], params.K_W * u[UW])
            return np.concatenate([x[5:10], qdd, [0.0, 0.0]])

        def jac(t, x, u):  # exact: the linear part plus the springs' cos terms
            tw = S @ x
            return A_az + F @ ((kk * (np.cos(tw) - 1.0))[:, None] * S)
    law, rates = reference_controller(lp)
    x = lp.x0[0].copy()
    xi = np.zeros_like(rates(x))
    X = np.empty((1, nsteps + 1, n))
    U = np.empty((1, nsteps + 1, m))
    currents = list(lp.currents)
    for step in range(nsteps + 1):
        u = law(x, xi)
        if current:
            x[currents] = u
        X[0, step] = x
        xi = xi + dt * rates(x)
        U[0, step] = u
        if step == nsteps:
            break
        sol = solve_ivp(rhs, (step * dt, (step + 1) * dt), x, method=method, args=(u,),
                        rtol=rtol, atol=atol, jac=jac if method in ("Radau", "BDF", "LSODA") else None)
        if not sol.success:
            raise SimulationError(f"reference solver failed at t = {step * dt:.6g} s: {sol.message}")
        x = sol.y[:, -1]
    return SimResult(np.arange(nsteps + 1) * dt, X, U, lp, "sampled", dt)


def settling_time(t, error, band: float):
    """The last time outside a band: the first sample from which ``|error| <= band`` for good.

    Parameters
    ----------
    t, error : array_like (nt,)
        Sample times and the error at them (any unit; ``band`` in the same).
    band : float
        Half-width of the band (> 0).

    Returns
    -------
    float or None
        0 when the error never leaves the band, None when the last sample is
        still outside it (the run never settled within its length).
    """
    outside = np.nonzero(np.abs(np.asarray(error, dtype=float)) > band)[0]
    if outside.size == 0:
        return 0.0
    if outside[-1] == len(error) - 1:
        return None
    return float(np.asarray(t, dtype=float)[outside[-1] + 1])


def _integral(t, y):
    """Trapezoid-rule integral of samples y at times t."""
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def step_metrics(res: SimResult, command_deg: float) -> list[dict]:
    """Step-response figures of merit, one dict per plant.

    * ``overshoot_deg``: peak beyond the command (>= 0); ``undershoot_deg``:
      the largest excursion back across the command after it is first
      crossed (>= 0);
    * ``settling_time_s``: last time outside a ±2 % band of the step;
      ``settling_time_5pct_s``: the same for ±5 % (:data:`SETTLING_BANDS`);
      ``settling_time_2pct_spread_s``: how far the 2 % settling time moves
      when the band is changed by ±:data:`SETTLING_BAND_SPREAD` of itself
      (1.9 % to 2.1 %), the largest minus the smallest of the three times.  A
      large spread marks a settling time decided by an excursion that grazes
      the band's edge, which a comparison must not rest on;
    * ``iae_deg_s``, ``itae_deg_s2``: the integrals of the absolute angle
      error, ``∫|e| dt`` and ``∫t|e| dt`` over the run (trapezoid rule on
      the sample grid), measures that change continuously with the response;
    * ``final_error_deg``, ``max_abs_voltage`` per motor (the amplifier
      output: amperes with ``drive="current"``), and for the azimuth loops
      ``min_flywheel_rpm``, ``max_flywheel_rpm`` and ``final_flywheel_rpm``.

    A run whose last sample is still outside a band never settled within
    its length: its settling time is ``None`` (``null`` in the results
    JSON, "did not settle" in the tables, see :func:`balloonlqr.book.report.settling`),
    and so is the spread if any of its three times is.

    Raises
    ------
    ValueError
        If ``command_deg`` is not a finite, nonzero angle: the band and the
        overshoot are measured relative to the step.
    """
    command_deg = _finite("command_deg", command_deg)
    if command_deg == 0.0:
        raise ValueError("command_deg must be nonzero: the ±2 % settling band and the overshoot "
                         "are relative to the step")
    ang = res.angle_deg
    out = []
    step = abs(command_deg)
    b2, b5 = SETTLING_BANDS
    sign = np.sign(command_deg) or 1.0
    for j in range(ang.shape[0]):
        err = ang[j] - command_deg
        ts = settling_time(res.t, err, b2 * step)
        spread = [settling_time(res.t, err, b * step) for b in (b2 * (1 - SETTLING_BAND_SPREAD),
                                                                 b2 * (1 + SETTLING_BAND_SPREAD))]
        crossed = np.nonzero(sign * err >= 0)[0]
        after = -sign * err[crossed[0]:] if crossed.size else np.zeros(1)
        d = {
            "overshoot_deg": float(max(0.0, np.max(sign * err))),
            "undershoot_deg": float(max(0.0, np.max(after))),
            "settling_time_s": ts,
            "settling_time_5pct_s": settling_time(res.t, err, b5 * step),
            "settling_time_2pct_spread_s": (None if ts is None or None in spread
                                            else round(max(ts, *spread) - min(ts, *spread), 9)),
            "iae_deg_s": _integral(res.t, np.abs(err)),
            "itae_deg_s2": _integral(res.t, res.t * np.abs(err)),
            "final_error_deg": float(err[-1]),
            "max_abs_voltage": {name: float(np.max(np.abs(res.u[j, :, i])))
                                for i, name in enumerate(res.loop.inputs)},
        }
        if res.loop.name != "elevation":
            rpm = res.flywheel_rpm[j]
            d.update(min_flywheel_rpm=float(rpm.min()), max_flywheel_rpm=float(rpm.max()),
                     final_flywheel_rpm=float(rpm[-1]))
        out.append(d)
    return out


#: Per design loop: the model builder's name, and the indices of E and Ė in its state.
_DESIGN_ERROR_STATES = {"mimo": (2, 3), "siso": (0, 1), "elevation": (0, 1)}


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
    _choice("command_entry", command_entry, COMMAND_ENTRIES)
    _choice("drive", drive, DRIVES)
    if loop not in _DESIGN_ERROR_STATES:
        raise ValueError(f"loop must be 'mimo', 'siso' or 'elevation', got {loop!r}")
    c = math.radians(_finite("command_deg", command_deg))
    t = np.asarray(t, dtype=float)
    K = np.atleast_2d(np.asarray(K, dtype=float))
    m = models.design_model(loop, params, motor=drive == "voltage")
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


#: Factor on k_BD, k_GBH and I_B that makes the nonlinear plant the rigid design model: to
#: < 1e-7 rad over the 300 s step (``tests/test_simulate.py``).  Not larger: beyond it the
#: suspension modes (ω ∝ √scale) grow so stiff that round-off in their propagators moves the
#: overshoot by more than 1e-8 deg under a 1e-12 plant perturbation, which the budget's
#: small steps would show (``tests/test_roundoff.py``).
RIGID_SCALE = 1e4

#: The steps of :func:`overshoot_budget`, in order: the factor each one switches.
BUDGET_STEPS = ("design model", "command entry", "motor drive", "sampling", "nonlinear plant")


def rigid_plant(loop: str, params: BalloonParams) -> BalloonParams:
    """The plant of the design model: suspensions and balloon inertia × :data:`RIGID_SCALE`.

    Run with ``relative_emf=False`` (the design models' ``ω_W = θ̇``), the
    nonlinear loop is then the design model.  For the decoupler-only loop the
    failed flywheel's bearing friction is removed too: Eq. (39) has no
    flywheel, and with μ_W = 0 the wheel is uncoupled.
    """
    q = params.replace(k_BD=params.k_BD * RIGID_SCALE, k_GBH=params.k_GBH * RIGID_SCALE,
                       I_B=params.I_B * RIGID_SCALE)
    return q.replace(mu_W=0.0) if loop == "siso" else q


def overshoot_budget(loop: str, params: BalloonParams, K_continuous, K_discrete, *, command_deg: float,
                     flywheel_rpm: float, t_final: float, dt: float, command_entry: str = "error",
                     drive: str = "voltage", mode: str = "sampled") -> list[dict]:
    """How the step's overshoot grows from the design model's to the simulated loop's, one factor at a time.

    Starting from the design model's own step (the LQR regulator of Table 2:
    I-PD command entry, current drive, continuous gains, rigid plant, i.e. the
    initial-condition response of Eq. (40) or (39) without the motor
    dynamics), each step switches one factor to its value in the loop under
    study and keeps the others, in the order of :data:`BUDGET_STEPS`:

    1. ``command entry``: ``"integral"`` to ``command_entry``;
    2. ``motor drive``: ``"current"`` to ``drive`` (voltage drive: the motor
       dynamics of Eqs. (30)-(31) with Table 2's gains as voltage rates);
    3. ``sampling``: continuous gains to ``mode`` (``"sampled"``: the discrete
       gains, zero-order hold every ``dt``);
    4. ``nonlinear plant``: the rigid plant (:func:`rigid_plant`, with the
       design models' back-emf) to the five-body plant ``params``.

    A factor already at the design model's value contributes nothing.  Every
    level is a run of :func:`simulate`.

    Parameters
    ----------
    loop : {"mimo", "siso"}
    params : BalloonParams
    K_continuous, K_discrete : array_like
        The loop's continuous and discrete (ZOH) design gains.
    command_deg, flywheel_rpm, t_final, dt : float
        As for :func:`azimuth_loop` and :func:`simulate` (the decoupler-only
        loop is run with its flywheel at ``flywheel_rpm``, 0 in the chapter).
    command_entry, drive, mode : str
        The loop under study.

    Returns
    -------
    list of dict
        One row per level: ``step`` (from :data:`BUDGET_STEPS`), the
        ``command_entry``, ``drive``, ``mode`` and ``plant`` (``"rigid"`` or
        ``"nonlinear"``) it runs, ``overshoot_deg``, ``change_deg`` (from the
        level before; 0 for the first), ``iae_deg_s`` and ``settling_time_s``.
    """
    _choice("command_entry", command_entry, COMMAND_ENTRIES)
    _choice("drive", drive, DRIVES)
    _choice("mode", mode, ("sampled", "continuous"))
    levels = [("integral", "current", "continuous", "rigid")]
    for i, value in enumerate((command_entry, drive, mode, "nonlinear")):
        level = list(levels[-1])
        level[i] = value
        levels.append(tuple(level))
    rigid = rigid_plant(loop, params)
    rows = []
    for step, (entry, drv, md, plant) in zip(BUDGET_STEPS, levels):
        lp = azimuth_loop(loop, rigid if plant == "rigid" else params,
                          K_discrete if md == "sampled" else K_continuous, command_deg=command_deg,
                          flywheel_rpm=flywheel_rpm, relative_emf=plant == "nonlinear",
                          command_entry=entry, drive=drv)
        m = step_metrics(simulate(lp, t_final, dt, mode=md), command_deg)[0]
        rows.append({"step": step, "command_entry": entry, "drive": drv, "mode": md, "plant": plant,
                     "overshoot_deg": m["overshoot_deg"],
                     "change_deg": m["overshoot_deg"] - rows[-1]["overshoot_deg"] if rows else 0.0,
                     "iae_deg_s": m["iae_deg_s"], "settling_time_s": m["settling_time_s"]})
    return rows
