"""One pointing run assembled: the loop, its sensors, the bearings, the disturbances and the steady state.

:func:`setup` builds a :class:`Setup` from small builders, one per concern;
each returns one of the engine's inputs (:mod:`balloonlqr.sim.stickslip`):

* :func:`closed_loop`: the sampled LQR controller of the loop on the
  nonlinear plant (:mod:`balloonlqr.sim.closed_loop`), as the earlier
  chapters fly it;
* :func:`sensors`: what the controller reads (angle sensor, rate gyro, the
  MIMO loop's tachometer), with its noise and quantisation;
* :func:`friction_columns` and :func:`stuck_set_matrices`: where the
  bearings' dry friction acts, and the plant stepped exactly for every set
  of stuck bearings (the zero-order hold of :func:`balloonlqr.design.synthesis.zoh`);
* :func:`disturbances`: the flight train's twist and the wind, per substep;
* :func:`steady_state`: the state the run starts from and the amplifier
  outputs that hold it;
* :func:`controller` and :func:`amplifiers`: the control law in the
  measurements, the limits and the friction feed-forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ...design.synthesis import zoh
from ...model import dynamics
from ...model.dynamics import PHI, PHID, QD, QG, QW, UD, UW, VB, VD, VG, VW, IW, ID
from ...model.friction import stribeck
from ...model.params import BalloonParams
from ...sim import closed_loop as cl
from ...sim import stickslip as ss
from ...sim.discretize import check_multiple
from ...sim.stickslip_reference import ContinuousPlant
from .config import (ARCSEC, DESIGN_LOOP, LOOPS, RPM, SOURCES, PointingConfig, check_loop, check_scenario,
                     check_sources)

__all__ = ["Setup", "setup", "closed_loop", "sensors", "friction_columns", "stuck_set_matrices",
           "disturbances", "wind_mean_torque", "wind_torque_rms", "twist_wave", "bearing_angle", "bearing_angles",
           "steady_state", "controller", "amplifiers", "noise_streams", "BREAKAWAY_REFINEMENT"]

#: The parts in which the engine steps again a substep in which a stuck bearing breaks away (so that the
#: breakaway falls within 1/8 of a substep of its time, not at the next substep's start).  Chosen against the
#: event-based reference: with 1, a dither's breakaways (which follow its steps at the samples within a
#: winding's L/R, about one substep) put the engine 1.3e-3 to 2.5e-3 of the peak error from the reference,
#: outside the 1e-3 of the pointing study's criterion (``08_pointing_design``'s two-integrator check).
BREAKAWAY_REFINEMENT = 8


@dataclass(frozen=True)
class Setup:
    """One pointing run: what the engine steps (``model``), and what the event-based reference and the
    metrics read besides.

    Attributes
    ----------
    loop : {"mimo", "decoupler_only", "elevation"}
    scenario : {"hold", "slew"}
    sources : tuple of str
    model : balloonlqr.sim.stickslip.Model
        The engine's inputs, by concern.
    continuous : balloonlqr.sim.stickslip_reference.ContinuousPlant
        The plant before discretisation (for :func:`balloonlqr.sim.stickslip_reference.simulate_events`).
    bearings : tuple of balloonlqr.model.friction.Bearing
    states, inputs, measurements : tuple of str
        Names of the state, the amplifier outputs and the sensors.
    """

    loop: str
    scenario: str
    sources: tuple
    model: ss.Model
    continuous: ContinuousPlant
    bearings: tuple
    states: tuple = ()
    inputs: tuple = ()
    measurements: tuple = ()

    @property
    def dt(self) -> float:
        """Controller sample interval, s."""
        return self.model.controller.dt

    @property
    def nsamples(self) -> int:
        """Controller intervals of the run."""
        return self.model.plant.nsamples

    @property
    def command(self) -> float:
        """The commanded angle, rad."""
        return self.model.plant.command

    @property
    def controlled(self) -> tuple:
        """The amplifier inputs the controller drives."""
        return tuple(int(i) for i in self.model.controller.ctrl)

    @property
    def t(self) -> np.ndarray:
        """Sample times, s."""
        return np.arange(self.nsamples + 1) * self.dt


def noise_streams(seed: int, loop: str):
    """Independent generators for (sensors, wind, the bearings' ripple phases) of a loop, from the one seed."""
    base = np.random.SeedSequence(seed)
    key = LOOPS.index(loop)
    return [np.random.default_rng(np.random.SeedSequence(base.entropy, spawn_key=(key, j))) for j in range(3)]


def closed_loop(loop: str, p: BalloonParams, gain, *, command_deg: float, flywheel_rpm: float,
                command_entry: str) -> cl.ClosedLoop:
    """The loop's sampled controller on the nonlinear plant, voltage drive (the earlier chapters' loops)."""
    if loop == "elevation":
        return cl.elevation_loop(p, gain, command_deg=command_deg, command_entry=command_entry)
    return cl.azimuth_loop(DESIGN_LOOP[loop], p, gain, command_deg=command_deg,
                           flywheel_rpm=flywheel_rpm if loop == "mimo" else 0.0,
                           command_entry=command_entry, drive="voltage")


def sensors(loop: str, cfg: PointingConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple]:
    """``(C, σ, lsb, names)``: what each sensor reads in the state, its noise (rms) and quantisation step."""
    gyro, gyro_lsb = math.radians(cfg.gyro_noise_deg_s), math.radians(cfg.gyro_lsb_deg_s)
    if loop == "elevation":
        C = np.zeros((2, 3))
        C[0, PHI], C[1, PHID] = 1.0, 1.0
        return (C, np.array([cfg.elevation_noise_arcsec * ARCSEC, gyro]),
                np.array([cfg.elevation_lsb_arcsec * ARCSEC, gyro_lsb]),
                ("elevation encoder φ", "elevation rate gyro φ̇"))
    if loop == "mimo":
        C = np.zeros((3, 12))
        C[0, VW], C[0, VG] = 1.0, -1.0                   # tachometer: θ̇ - ψ̇
        C[1, QG] = 1.0                                   # azimuth sensor: ψ
        C[2, VG] = 1.0                                   # rate gyro: ψ̇
        return (C, np.array([cfg.tach_noise_rpm * RPM, cfg.azimuth_noise_arcsec * ARCSEC, gyro]),
                np.array([cfg.tach_lsb_rpm * RPM, cfg.azimuth_lsb_arcsec * ARCSEC, gyro_lsb]),
                ("flywheel tachometer θ̇ − ψ̇", "azimuth sensor ψ", "azimuth rate gyro ψ̇"))
    C = np.zeros((2, 12))
    C[0, QG], C[1, VG] = 1.0, 1.0
    return (C, np.array([cfg.azimuth_noise_arcsec * ARCSEC, gyro]),
            np.array([cfg.azimuth_lsb_arcsec * ARCSEC, gyro_lsb]), ("azimuth sensor ψ", "azimuth rate gyro ψ̇"))


def friction_columns(p: BalloonParams, loop: str) -> tuple[np.ndarray, np.ndarray]:
    """E (n × nb): where a bearing's dry-friction torque acts, and Sv (nb × n): its relative rate.

    The torque has the role of the viscous term of Eqs. (3), (4) and (21):
    ``T_DG = μ_D (q̇_G - q̇_D) + τ_D`` acts + on D and − on G,
    ``T_GW = μ_W (q̇_W - q̇_G) + τ_W`` + on G and − on W, and the elevation
    bearing's ``μ_E φ̇ + τ_E`` opposes φ̇.
    """
    g = p.g
    if loop == "elevation":
        E = np.zeros((3, 1))
        E[PHID, 0] = -g / p.I_E
        Sv = np.zeros((1, 3))
        Sv[0, PHID] = 1.0
        return E, Sv
    IG = p.I_G_body
    E = np.zeros((12, 2))
    E[VD, 0], E[VG, 0] = g / p.I_D, -g / IG
    E[VG, 1], E[VW, 1] = g / IG, -g / p.I_W
    Sv = np.zeros((2, 12))
    Sv[0, VG], Sv[0, VD] = 1.0, -1.0
    Sv[1, VW], Sv[1, VG] = 1.0, -1.0
    return E, Sv


def bearing_angles(loop: str) -> np.ndarray:
    """Sa (nb × n): each bearing's relative angle in the state, whose rate is its relative rate of
    :func:`friction_columns`: ``q_G - q_D`` and ``q_W - q_G`` (azimuth), φ (elevation)."""
    if loop == "elevation":
        return bearing_angle(loop)[None]
    Sa = np.zeros((2, 12))
    Sa[0] = bearing_angle(loop)
    Sa[1, QW], Sa[1, QG] = 1.0, -1.0
    return Sa


def stuck_set_matrices(A, Bin, E, Sv, h: float):
    """Φ_c, Γ_c, the constraint-torque maps Lx_c, Lw_c and the impulses Π_c for every stuck set c.

    With the bearings of c stuck, ``ẋ = P_c (A x + B_in w)``, ``P_c = I - E_c (S_c E_c)⁻¹ S_c``, stepped
    over h by the zero-order hold (:func:`balloonlqr.design.synthesis.zoh`); the constraint torques are
    ``λ = -(S_c E_c)⁻¹ S_c (A x + B_in w)``.
    """
    n, nw = Bin.shape
    nb = Sv.shape[0]
    nc = 1 << nb
    Phi, Gam = np.empty((nc, n, n)), np.empty((nc, n, nw))
    Lx, Lw = np.zeros((nc, nb, n)), np.zeros((nc, nb, nw))
    Pimp = np.empty((nc, n, n))
    for c in range(nc):
        idx = [b for b in range(nb) if c >> b & 1]
        P = np.eye(n)
        if idx:
            Ec, Sc = E[:, idx], Sv[idx]
            M = np.linalg.solve(Sc @ Ec, Sc)                  # (S_c E_c)⁻¹ S_c
            P = np.eye(n) - Ec @ M
            Lx[c, idx] = -M @ A
            Lw[c, idx] = -M @ Bin
        Pimp[c] = P
        Phi[c], Gam[c] = zoh(P @ A, P @ Bin, h)
    return Phi, Gam, Lx, Lw, Pimp


def race_impulse(E, Sv, bias) -> np.ndarray:
    """``Pbias_c`` (nc × n): the constant part of the impulse that sets each stuck bearing's rate
    ``v_b = S_b x + bias_b`` to 0, ``-E_c (S_c E_c)⁻¹ bias_c`` (zeros for ordinary bearings)."""
    nb, n = Sv.shape[0], E.shape[0]
    out = np.zeros((1 << nb, n))
    for c in range(1, 1 << nb):
        idx = [b for b in range(nb) if c >> b & 1]
        if np.any(np.asarray(bias)[idx]):
            out[c] = -E[:, idx] @ np.linalg.solve(Sv[idx] @ E[:, idx], np.asarray(bias, dtype=float)[idx])
    return out


def disturbances(cfg: PointingConfig, on: set, rng_wind, *, nsamples: int, substeps: int, dt: float,
                 p: BalloonParams | None = None):
    """The azimuth disturbances per substep, ``d = [torsion twist τ_T (rad), wind torque (lbf·ft)]``.

    The prescribed twist ``a sin(2π t / P)`` at each substep's middle (none with ``torsion_model: mode``,
    whose twist is the initial state's); the wind an exact AR(1) of the first-order Gauss-Markov torque
    per sample, held, of rms :func:`wind_torque_rms` (with ``balloon_rate_model: gauss_markov`` it also
    carries the steady torque ``(I_B / g) Ω_B / τ_B`` that turns the damped balloon at its rate).  Returns
    ``(d, wind per sample, (a, 2π/P))``.
    """
    h = dt / substeps
    nsub = nsamples * substeps
    d = np.zeros((nsub, 2))
    prescribed = "flight_train_torsion" in on and cfg.torsion_model == "prescribed"
    a_T = math.radians(cfg.torsion_amplitude_deg) if prescribed else 0.0
    w_T = 2 * math.pi / cfg.torsion_period_s
    wind = np.zeros(nsamples)
    if a_T:
        d[:, 0] = a_T * twist_wave(w_T, nsub, h)
    if "wind" in on:
        rms = wind_torque_rms(cfg, p)
        phi = math.exp(-dt / cfg.wind_correlation_s)
        white = rng_wind.standard_normal(nsamples)
        wind[0] = rms * white[0]
        scale = rms * math.sqrt(1 - phi * phi)
        for k in range(1, nsamples):
            wind[k] = phi * wind[k - 1] + scale * white[k]
        mean = wind_mean_torque(cfg, on, p)
        if mean:
            wind += mean
        d[:, 1] = np.repeat(wind, substeps)
    return d, wind, (a_T, w_T)


def wind_mean_torque(cfg: PointingConfig, on: set, p: BalloonParams | None) -> float:
    """The steady torque that turns the damped (Gauss-Markov) balloon at its rate, ``(I_B / g) Ω_B / τ_B``,
    lbf·ft; 0 without the wind, the balloon's rotation or the damping."""
    if "wind" not in on or "balloon_rotation" not in on or cfg.balloon_rate_model != "gauss_markov":
        return 0.0
    return (p.I_B / p.g) * math.radians(cfg.balloon_rate_deg_s) / cfg.balloon_rate_correlation_s


def wind_torque_rms(cfg: PointingConfig, p: BalloonParams | None) -> float:
    """The wind torque's rms, lbf·ft: ``wind_torque_rms`` (random walk), or the one that gives the damped
    balloon's rate the standard deviation ``σ_Ω = balloon_rate_sigma_deg_s`` (Gauss-Markov).

    A first-order lag of time constant τ_B driven by a Gauss-Markov torque of correlation time τ_w has
    variance ``(σ_T g / I_B)² τ_B² τ_w / (τ_B + τ_w)``; solved for σ_T.

    Examples
    --------
    >>> from balloonlqr.model.params import BalloonParams
    >>> round(wind_torque_rms(PointingConfig(), BalloonParams()), 2)
    17.36
    >>> wind_torque_rms(PointingConfig(balloon_rate_model="random_walk"), None)
    20.0
    """
    if cfg.balloon_rate_model == "random_walk":
        return cfg.wind_torque_rms
    tb, tw = cfg.balloon_rate_correlation_s, cfg.wind_correlation_s
    return math.radians(cfg.balloon_rate_sigma_deg_s) * (p.I_B / p.g) / math.sqrt(tb * tb * tw / (tb + tw))


def twist_wave(w_T: float, nsub: int, h: float) -> np.ndarray:
    """``sin(ω_T t)`` at the middle of each of ``nsub`` substeps of length ``h``: the imposed twist per unit amplitude."""
    return np.sin(w_T * ((np.arange(nsub) + 0.5) * h))


def steady_state(loop: str, p: BalloonParams, lp, cfg: PointingConfig, on: set, Sv, bearings, *,
                 twist_rate: float, flywheel_rpm: float, twist0: float = 0.0,
                 bias=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(x0, stuck0, u0)``: the steady state the run starts from, and the amplifier outputs that hold it.

    The balloon turns at its rate, the decoupler body follows the twist, the
    MIMO wheel spins at ``flywheel_rpm``; a bearing with zero relative rate
    starts stuck, the others slip on their Stribeck curve, and the motors
    supply the friction so that every acceleration is zero (but for the
    suspension's torque of an initial twist ``twist0``, rad: the released mode).
    """
    A, B = lp.A[0], lp.B[0]
    x0 = np.zeros(A.shape[0])
    if loop != "elevation":
        Om_B = math.radians(cfg.balloon_rate_deg_s) if "balloon_rotation" in on else 0.0
        x0[VB] = Om_B
        x0[VD] = Om_B + twist_rate                            # the decoupler body follows the twist
        x0[QD] = twist0                                       # the suspension released from a twist
        if loop == "mimo":
            x0[VW] = flywheel_rpm * RPM
    stiction = "stiction" in on
    v_rel = Sv @ x0 + (0.0 if bias is None else np.asarray(bias))       # a driven race's rate added
    stuck0 = np.array([stiction and v == 0.0 for v in v_rel])
    tau0 = np.array([0.0 if (not stiction or s) else float(stribeck(v, b.coulomb, b.breakaway, b.stribeck_velocity))
                     for v, s, b in zip(v_rel, stuck0, bearings)])
    if loop != "elevation":
        x0[IW] = (p.mu_W * v_rel[1] + tau0[1]) / p.K_W if loop == "mimo" else 0.0
        x0[ID] = -(p.mu_D * v_rel[0] + tau0[0]) / p.K_D
    u0 = np.zeros(B.shape[1])
    for j, i in enumerate(lp.currents):
        u0[j] = -(A[i] @ x0) / B[i, j]
    if loop == "decoupler_only":
        u0[UW] = 0.0                                          # the failed flywheel's amplifier
    return x0, stuck0, u0


def amplifiers(loop: str, p: BalloonParams, lp, cfg: PointingConfig, on: set) -> ss.Amplifiers:
    """The amplifiers' voltage and current limits, and each motor's back-emf ``e_b = emf · x``
    (``L di/dt = u - R i - e_b``, Eqs. (30)-(31))."""
    A, B = lp.A[0], lp.B[0]
    emf = np.zeros((B.shape[1], A.shape[0]))
    for j, i in enumerate(lp.currents):
        row = A[i].copy()
        row[i] = 0.0
        emf[j] = -row / B[i, j]
    if loop == "elevation":
        limits = [(cfg.current_limit_E_A, p.R_E)]
    else:
        limits = [(cfg.current_limit_W_A, p.R_W), (cfg.current_limit_D_A, p.R_D)]
    return ss.Amplifiers("saturation" in on, np.full(len(limits), float(cfg.voltage_limit_V)),
                         np.array([lim[0] for lim in limits], dtype=float),
                         np.array([lim[1] for lim in limits], dtype=float), emf)


def bearing_angle(loop: str) -> np.ndarray:
    """The row of the state that the decoupler (elevation) bearing's shaft encoder reads: ``q_G - q_D`` (φ).

    Its rate is the bearing's relative rate of :func:`friction_columns` (``Sv[0]``).
    """
    if loop == "elevation":
        row = np.zeros(3)
        row[PHI] = 1.0
        return row
    row = np.zeros(12)
    row[QG], row[QD] = 1.0, -1.0
    return row


def controller(loop: str, p: BalloonParams, lp, C, u0, cfg: PointingConfig, on: set, Sv, *, dt: float,
               friction_feedforward: float, x0=None, dither_amplitude_A: float = 0.0,
               dither_frequency_hz: float = 0.0) -> ss.Controller:
    """The law ``u = u0 - K_i ξ - K_p p`` in the measurements, anti-windup, delay and friction feed-forward.

    The integrated and proportional signals are read from the sensors:
    ``Ce x = (Ce C⁺) (C x)``.  The feed-forward (BLAST's pivot law, in its
    simplest form) adds to the decoupler (elevation) amplifier the voltage
    whose current cancels the fraction ``friction_feedforward`` of the
    bearing's kinetic friction (1: the estimate is right; 0.5: it is half
    the true torque), by the sign of the bearing's rate as measured: the
    bearing's shaft encoder (``encoder_bits`` over a turn) differenced over
    ``dt``.  Its reading a sample before the start is that of the steady state.

    The dither adds ``R I_d sin(2π f t_k)`` to the decoupler's (elevation's) command at each sample
    ``t_k``, before the limits: the voltage whose current, through the winding's resistance alone, has
    the amplitude ``I_d = dither_amplitude_A`` (the winding's time constant L/R and the back-emf are
    neglected in choosing it; the plant's motor model keeps both).
    """
    C_pinv = np.linalg.pinv(C)
    Ce_y, Cp_y = lp.Ce @ C_pinv, lp.Cp @ C_pinv
    assert np.allclose(Ce_y @ C, lp.Ce, atol=1e-14) and np.allclose(Cp_y @ C, lp.Cp, atol=1e-14)
    Ki, Kp = lp.Ki[0], lp.Kp[0]
    m, n = lp.B.shape[2], lp.A.shape[1]
    ff_row, ff_volts, ff_prev0 = np.zeros((m, n)), np.zeros(m), np.zeros(m)
    x0 = np.zeros(n) if x0 is None else x0
    lsb = 2 * math.pi / 2**cfg.encoder_bits if cfg.encoder_bits else 0.0
    if friction_feedforward:
        j = UD if loop != "elevation" else 0
        angle = bearing_angle(loop)
        ff_row[j] = angle
        ff_volts[j] = (-p.R_D * cfg.coulomb_D / p.K_D if loop != "elevation" else p.R_E * cfg.coulomb_E / p.K_E) \
            * friction_feedforward
        before = angle @ x0 - dt * (Sv[0] @ x0)
        ff_prev0[j] = lsb * round(before / lsb) if lsb else before
    dither = np.zeros(m)
    if dither_amplitude_A:
        dither[UD if loop != "elevation" else 0] = (p.R_D if loop != "elevation" else p.R_E) * dither_amplitude_A
    f = np.ascontiguousarray
    return ss.Controller(float(dt), np.array(lp.controlled, dtype=np.int64), f(u0, dtype=float), f(Ki), f(Kp),
                         f(Ce_y), f(lp.ce, dtype=float), f(Cp_y), f(lp.cp, dtype=float), f(lp.p0, dtype=float),
                         "saturation" in on and cfg.antiwindup,
                         f((dt / cfg.antiwindup_tracking_s) * np.linalg.pinv(Ki)), "delay" in on, ff_row, ff_volts,
                         math.radians(cfg.feedforward_deadband_deg_s), lsb, ff_prev0, dither,
                         2 * math.pi * float(dither_frequency_hz))


def _springs(loop: str, p: BalloonParams, A):
    """``(F, Springs, Bd)``: the spring residual's input map, the springs, and the disturbances' input map."""
    if loop == "elevation":
        return np.zeros((3, 0)), ss.Springs(np.zeros(0), np.zeros((0, 3)), np.zeros((0, 0))), np.zeros((3, 0))
    offset = np.zeros((2, 2))
    offset[0, 0] = 1.0                                        # the torsion twists the upper suspension
    Bd = np.zeros((12, 2))
    Bd[:, 0] = -A[:, QD]                                      # T_BD = k_BD (q_D - q_B - τ_T)
    Bd[VB, 1] = p.g / p.I_B
    return (dynamics.spring_residual_map(p), ss.Springs(np.array([p.k_BD, p.k_GBH]), dynamics.twist_matrix(),
                                                        offset), Bd)


def _check_refinement(name: str, value) -> None:
    """A breakaway refinement: a whole number from 1 to 1000."""
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 1000:
        raise ValueError(f"{name} = {value!r}: must be a whole number from 1 to 1000")


def setup(loop: str, params: BalloonParams, gain, *, sources: Sequence[str] = SOURCES,
          config: PointingConfig | None = None, scenario: str = "hold", duration_s: float = 3600.0,
          seed: int = 0, dt: float = 0.1, substeps: int = 40, command_deg: float = 10.0,
          flywheel_rpm: float = 60.0, command_entry: str = "error", noise_scale: float = 1.0,
          friction_feedforward: float = 0.0, race_rate_deg_s: float = 0.0, dither_amplitude_A: float = 0.0,
          dither_frequency_hz: float = 0.0, breakaway_refinement: int = BREAKAWAY_REFINEMENT) -> Setup:
    """Build one run: plant, controller, sensors and disturbances.

    Parameters
    ----------
    loop : {"mimo", "decoupler_only", "elevation"}
    params : BalloonParams
    gain : array_like
        The discrete design gain of the loop (Table 2's layout).
    sources : sequence of str
        The error sources switched on (:data:`SOURCES`); ``[]`` is the ideal loop.
    config : PointingConfig
        Their magnitudes (defaults: :class:`PointingConfig`).
    scenario : {"hold", "slew"}
        ``"hold"``: the command is the initial angle; ``"slew"``: a step of
        ``command_deg`` at t = 0 (Fig. 6), then a hold.
    duration_s, dt : float
        Length of the run and controller sample interval, s.
    seed : int
        Seed of all the noise (:class:`numpy.random.SeedSequence`).
    substeps : int
        Engine substeps per sample interval.
    breakaway_refinement : int
        A substep in which a stuck bearing breaks away is stepped again in this many parts
        (:data:`BREAKAWAY_REFINEMENT`; 1: the breakaway waits for the next substep's start).
    command_deg : float
        The slew's step, deg.
    flywheel_rpm : float
        The MIMO loop's flywheel speed, commanded and initial (the failed
        flywheel of ``decoupler_only`` starts at rest, as in Fig. 8).
    command_entry : {"error", "integral"}
        As in :func:`balloonlqr.sim.closed_loop.azimuth_loop`.
    noise_scale : float
        Factor on every sensor's noise (for the noise-level study).
    friction_feedforward : float
        0 (off), or the fraction of the kinetic friction T_C of the decoupler
        (elevation) bearing that the amplifier feeds forward by the sign of the
        bearing's measured rate (a shaft encoder).
    race_rate_deg_s : float
        0 (an ordinary decoupler bearing), or the rate at which a race between
        the decoupler body and the gondola is driven relative to the body, deg/s
        (azimuth loops): the gondola's bearing then turns at its relative rate
        plus this, and does not reverse while the rate exceeds the twist's
        swing (``balloonlqr.studies.pointing_design``).  Not with the feed-forward,
        whose encoder reads the body, not the race.
    dither_amplitude_A, dither_frequency_hz : float
        0 (no dither), or a sine added to the decoupler's (elevation's) command at
        every sample, of this current amplitude (A, through the winding's
        resistance) and frequency (Hz, below the sampling's Nyquist frequency).
    """
    check_loop("loop", loop)
    check_scenario("scenario", scenario)
    src = check_sources("sources", sources)
    if not duration_s > 0:
        raise ValueError(f"duration_s = {duration_s!r}: must be > 0, a whole number of sample intervals")
    nsamples = check_multiple("duration_s", duration_s, dt)
    _check_refinement("breakaway_refinement", breakaway_refinement)
    if race_rate_deg_s and (loop == "elevation" or friction_feedforward):
        raise ValueError(f"race_rate_deg_s = {race_rate_deg_s!r}: a driven race is an azimuth decoupler's, "
                         "and not with the friction feed-forward (its encoder reads the body, not the race)")
    if dither_amplitude_A or dither_frequency_hz:
        for name, v in (("dither_amplitude_A", dither_amplitude_A), ("dither_frequency_hz", dither_frequency_hz)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"{name} = {v!r}: must be a finite number > 0 (both, or neither, for a dither)")
        if not dither_frequency_hz < 0.5 / dt:
            raise ValueError(f"dither_frequency_hz = {dither_frequency_hz!r}: must be below the sampling's Nyquist "
                             f"frequency, {0.5 / dt:g} Hz (the dither is added at the samples)")
    lp = closed_loop(loop, params, gain, command_deg=command_deg if scenario == "slew" else 0.0,
                     flywheel_rpm=flywheel_rpm, command_entry=command_entry)
    return _assemble(loop, scenario, src, params, lp, config or PointingConfig(), seed=seed, dt=dt,
                     nsamples=nsamples, substeps=substeps, flywheel_rpm=flywheel_rpm, noise_scale=noise_scale,
                     friction_feedforward=friction_feedforward, race_rate_deg_s=race_rate_deg_s,
                     dither_amplitude_A=dither_amplitude_A, dither_frequency_hz=dither_frequency_hz,
                     breakaway_refinement=breakaway_refinement)


def _assemble(loop, scenario, src, p, lp, cfg, *, seed, dt, nsamples, substeps, flywheel_rpm, noise_scale,
              friction_feedforward, race_rate_deg_s=0.0, dither_amplitude_A=0.0, dither_frequency_hz=0.0,
              breakaway_refinement=BREAKAWAY_REFINEMENT) -> Setup:
    """The :class:`Setup` of a checked run, from the builders."""
    on = set(src)
    rng_sensor, rng_wind, rng_phase = noise_streams(seed, loop)
    A, B = lp.A[0], lp.B[0]
    C, sigma, lsb, names = sensors(loop, cfg)
    E, Sv = friction_columns(p, loop)
    F, springs, Bd = _springs(loop, p, A)
    if loop == "elevation":
        d, wind = np.zeros((nsamples * substeps, 0)), np.zeros(nsamples)
        a_T, w_T = 0.0, 2 * math.pi / cfg.torsion_period_s
    else:
        d, wind, (a_T, w_T) = disturbances(cfg, on, rng_wind, nsamples=nsamples, substeps=substeps, dt=dt, p=p)
        if "wind" in on and cfg.balloon_rate_model == "gauss_markov":
            A = A.copy()
            A[VB, VB] -= 1.0 / cfg.balloon_rate_correlation_s      # the balloon's aerodynamic damping
    twist0 = (math.radians(cfg.torsion_amplitude_deg) if loop != "elevation" and "flight_train_torsion" in on
              and cfg.torsion_model == "mode" else 0.0)
    Bin = np.concatenate([B, E, F, Bd], axis=1)             # w = [u, τ, r, d]
    Phi, Gam, Lx, Lw, Pimp = stuck_set_matrices(A, Bin, E, Sv, dt / substeps)
    M = int(breakaway_refinement)
    PhiM, GamM = stuck_set_matrices(A, Bin, E, Sv, dt / substeps / M)[:2] if M > 1 else (Phi, Gam)
    bearings = cfg.bearings(loop)
    bias = np.zeros(Sv.shape[0])
    bias[0] = -math.radians(race_rate_deg_s)          # v = q̇_G - (q̇_D + race rate)
    x0, stuck0, u0 = steady_state(loop, p, lp, cfg, on, Sv, bearings, twist_rate=a_T * w_T,
                                  flywheel_rpm=flywheel_rpm, twist0=twist0, bias=bias)
    white = rng_sensor.standard_normal((nsamples, C.shape[0]))
    noise = white * (sigma * noise_scale) if "sensor_noise" in on else np.zeros((nsamples, C.shape[0]))
    friction = ss.Friction("stiction" in on, Sv, np.array([b.coulomb for b in bearings], dtype=float),
                           np.array([b.breakaway for b in bearings], dtype=float),
                           np.array([b.stribeck_velocity for b in bearings], dtype=float), stuck0, Lx, Lw, Pimp,
                           bias, bias * np.array([p.mu_D, p.mu_W] if loop != "elevation" else [p.mu_E]),
                           race_impulse(E, Sv, bias), bearing_angles(loop),
                           np.full(Sv.shape[0], float(cfg.friction_ripple) if "stiction" in on else 0.0),
                           np.full(Sv.shape[0], float(cfg.friction_ripple_harmonic)),
                           rng_phase.uniform(0.0, 2 * math.pi, Sv.shape[0]))
    plant = ss.Plant(Phi, Gam, x0, int(PHI if loop == "elevation" else QG), float(lp.command), nsamples,
                     int(substeps), PhiM, GamM, M)
    model = ss.Model(plant, friction, springs,
                     controller(loop, p, lp, C, u0, cfg, on, Sv, dt=dt, friction_feedforward=friction_feedforward,
                                x0=x0, dither_amplitude_A=dither_amplitude_A, dither_frequency_hz=dither_frequency_hz),
                     amplifiers(loop, p, lp, cfg, on),
                     ss.Sensors(C, noise, lsb if "quantization" in on else np.zeros_like(lsb)), ss.Disturbances(d))
    return Setup(loop, scenario, src, ss.contiguous(model), ContinuousPlant(A, Bin, E, a_T, w_T, wind), bearings,
                 lp.states, lp.inputs, names)
