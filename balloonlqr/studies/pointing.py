"""Pointing accuracy with the nonlinearities the paper leaves out (its Sec. VI question).

The sampled LQR controllers of Figs. 3-5 (the discrete gains of Table 2,
mechanized as in :mod:`balloonlqr.sim.simulate`) fly the nonlinear plant of
Sec. II with every error source of :data:`SOURCES` that is switched on:

``stiction``
    dry friction with a Stribeck curve in the decoupler, flywheel and
    elevation bearings (:mod:`balloonlqr.model.friction`);
``saturation``
    amplifier voltage limits and current limits, with back-calculation
    anti-windup of the integrators (switchable);
``sensor_noise``, ``quantization``
    white noise and quantisation of the angle sensors, the rate gyros and the
    flywheel tachometer;
``delay``
    one sample of computation delay: the output computed at a sample is
    applied at the next;
``balloon_rotation``
    the balloon turning steadily (EBEX 2013: a turn every 10-30 min);
``wind``
    a random torque on the balloon, a first-order Gauss-Markov process;
``flight_train_torsion``
    the flight train's torsional oscillation (EBEX 2013: periods of 58-79 s,
    tens of degrees), as a prescribed twist of the suspension above the
    decoupler.

The last three act on the azimuth axis only: the paper's elevation axis
(Eqs. (20)-(21)) is driven by nothing but its motor.

The controller reads only what it measures: the angle sensor (E_ψ or E_φ),
a rate gyro (ψ̇ or φ̇) and, for the MIMO loop, the flywheel tachometer (θ̇
relative to the gondola, to which the gyro rate is added).  The mechanized
law ``u = u0 - Ki ξ - Kp (p - p0)`` needs no other state, so nothing is
estimated or differentiated.

Scenarios: ``hold`` (point at a fixed target from the steady state) and
``slew`` (the Fig. 6 step, then a hold).  Randomness comes from one seed
through :class:`numpy.random.SeedSequence`, with one stream per mode and
kind of noise, so a run with one source has the same noise as the run with
all of them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import scipy.linalg as sla
from scipy.integrate import solve_ivp

from ..model import dynamics
from ..sim import simulate as sm
from ..model.dynamics import ID, IE, IW, PHI, PHID, QB, QD, QG, UD, UW, VB, VD, VG, VW
from ..model.friction import Bearing, kinetic, stribeck
from ..model.params import BalloonParams
from ..sim.sdengine import run_kernel

__all__ = [
    "SOURCES",
    "AZIMUTH_SOURCES",
    "MODES",
    "SCENARIOS",
    "HOLD_WINDOW_S",
    "REQUIREMENT_ARCSEC",
    "PointingConfig",
    "Setup",
    "Run",
    "setup",
    "run",
    "run_many",
    "hold_metrics",
    "slew_metrics",
    "error_budget",
    "rss",
    "simulate_events",
    "torsion_period_locked",
    "k_BD_for_period",
]

#: The error sources, in the order of the issue that asked for them.
SOURCES = ("stiction", "saturation", "sensor_noise", "quantization", "delay", "balloon_rotation", "wind",
           "flight_train_torsion")
#: Sources that act on the azimuth axis only (the elevation model of Eqs. (20)-(21) has no path for them).
AZIMUTH_SOURCES = ("balloon_rotation", "wind", "flight_train_torsion")
#: The three loops: flywheel + decoupler, decoupler only (flywheel failed, as in Fig. 8), elevation.
MODES = ("mimo", "decoupler_only", "elevation")
SCENARIOS = ("hold", "slew")
#: The hold statistics leave out the first minute.
HOLD_WINDOW_S = 60.0
#: The paper's goal, 0.1 deg (Sec. VI), in arcsec.
REQUIREMENT_ARCSEC = 360.0
ARCSEC = math.pi / (180 * 3600)
RPM = 2 * math.pi / 60
_LOOP = {"mimo": "mimo", "decoupler_only": "siso", "elevation": "elevation"}


@dataclass(frozen=True)
class PointingConfig:
    """The magnitudes of every error source, and how the hardware is assumed to be.

    The paper gives none of these; each default is reasoned in the pointing
    chapter, and every one is a parameter of it.

    Attributes
    ----------
    coulomb_D, coulomb_W, coulomb_E : float
        Kinetic dry-friction torque of the decoupler, flywheel and elevation
        bearings, lbf·ft (``T_C ≈ f W r``: rolling friction coefficient f ≈
        0.001 times the load W times the bearing radius r).
    static_ratio : float
        ``T_S / T_C`` of every bearing.
    stribeck_deg_s : float
        Stribeck velocity, deg/s.
    voltage_limit_V : float
        Amplifier output limit, ±V (all three motors).
    current_limit_D_A, current_limit_W_A, current_limit_E_A : float
        Amplifier current limits, ±A, acting as a voltage window around the
        back-emf (``|u - e_b| ≤ R I_max``).
    antiwindup : bool
        Back-calculation of the integrators when an output is limited.
    antiwindup_tracking_s : float
        Its tracking time T_t: per sample the integrators move the unlimited
        output ``Δt/T_t`` of the way to the limited one.
    azimuth_noise_arcsec, elevation_noise_arcsec : float
        Angle sensors' white noise, rms per 10 Hz sample.
    gyro_noise_deg_s : float
        Rate gyros' white noise, rms per sample, deg/s.
    tach_noise_rpm : float
        Tachometer's white noise, rms per sample, rpm.
    azimuth_lsb_arcsec, elevation_lsb_arcsec, gyro_lsb_deg_s, tach_lsb_rpm : float
        Quantisation steps of the same sensors.
    balloon_rate_deg_s : float
        The balloon's steady turn rate, deg/s.
    wind_torque_rms : float
        Rms of the wind torque on the balloon, lbf·ft.
    wind_correlation_s : float
        Its correlation time τ_w: one-sided spectrum ``4 σ² τ_w / (1 + (2π f τ_w)²)``.
    torsion_amplitude_deg, torsion_period_s : float
        Amplitude and period of the flight train's torsional oscillation.
    feedforward_deadband_deg_s : float
        Rate below which the friction feed-forward (an option of
        :func:`setup`, not a source) treats the bearing as stuck: the
        resolution of the rate read from the bearing's shaft encoder.
    """

    coulomb_D: float = 0.5
    coulomb_W: float = 0.01
    coulomb_E: float = 0.2
    static_ratio: float = 1.5
    stribeck_deg_s: float = 0.05
    voltage_limit_V: float = 24.0
    current_limit_D_A: float = 5.0
    current_limit_W_A: float = 5.0
    current_limit_E_A: float = 5.0
    antiwindup: bool = True
    antiwindup_tracking_s: float = 1.0
    azimuth_noise_arcsec: float = 20.0
    elevation_noise_arcsec: float = 5.0
    gyro_noise_deg_s: float = 0.004
    tach_noise_rpm: float = 0.05
    azimuth_lsb_arcsec: float = 1296000 / 2**16
    elevation_lsb_arcsec: float = 1296000 / 2**16
    gyro_lsb_deg_s: float = 10 / 2**12
    tach_lsb_rpm: float = 0.01
    balloon_rate_deg_s: float = 0.4
    wind_torque_rms: float = 20.0
    wind_correlation_s: float = 60.0
    torsion_amplitude_deg: float = 20.0
    torsion_period_s: float = 68.0
    feedforward_deadband_deg_s: float = 0.001

    def replace(self, **changes) -> "PointingConfig":
        """A copy with some fields changed."""
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise ValueError(f"unknown pointing parameter(s) {', '.join(map(repr, unknown))}")
        return dataclasses.replace(self, **changes)

    def bearings(self, mode: str) -> list[Bearing]:
        """The bearings of a mode, in the engine's order."""
        v_S = math.radians(self.stribeck_deg_s)
        if mode == "elevation":
            return [Bearing("elevation", self.coulomb_E, self.static_ratio, v_S)]
        return [Bearing("decoupler", self.coulomb_D, self.static_ratio, v_S),
                Bearing("flywheel", self.coulomb_W, self.static_ratio, v_S)]


def _sources(sources) -> tuple[str, ...]:
    if isinstance(sources, str):
        raise ValueError(f"sources must be a list of names, got the string {sources!r}")
    out = tuple(sources)
    unknown = [s for s in out if s not in SOURCES]
    if unknown:
        raise ValueError(f"sources: unknown source(s) {', '.join(map(repr, unknown))}; "
                         f"the sources are {', '.join(SOURCES)}")
    if len(set(out)) != len(out):
        raise ValueError(f"sources: {list(out)!r} names a source twice")
    return out


@dataclass
class Setup:
    """Everything the engine needs for one run (built by :func:`setup`)."""

    mode: str
    scenario: str
    sources: tuple
    dt: float
    n_sub: int
    nsamples: int
    command: float
    angle: int
    A: np.ndarray
    Bin: np.ndarray
    E: np.ndarray
    Sv: np.ndarray
    bearings: list
    arrays: dict = field(repr=False)
    u0: np.ndarray = field(repr=False)
    wind: np.ndarray = field(repr=False)
    torsion: tuple = (0.0, 1.0)
    states: tuple = ()
    inputs: tuple = ()
    measurements: tuple = ()

    @property
    def t(self) -> np.ndarray:
        """Sample times, s."""
        return np.arange(self.nsamples + 1) * self.dt


@dataclass
class Run:
    """A simulated pointing run.

    Attributes
    ----------
    t : ndarray (nt,)
    error_arcsec : ndarray (nt,)
        True pointing error (command − angle) at the samples, arcsec.
    x : ndarray (nt, n)
        Plant state at the samples.
    u : ndarray (nt - 1, m)
        Amplifier outputs applied over each interval (V).
    u_unlimited : ndarray (nt - 1, mc)
        The controller's outputs before the limits.
    saturated : ndarray (nt - 1,) of bool
    stick_events : ndarray (nb,)
        How many times each bearing stuck.
    setup : Setup
    """

    t: np.ndarray
    error_arcsec: np.ndarray
    x: np.ndarray
    u: np.ndarray
    u_unlimited: np.ndarray
    saturated: np.ndarray
    stick_events: np.ndarray
    setup: Setup

    @property
    def flywheel_rpm(self) -> np.ndarray:
        """Flywheel speed relative to the gondola, rpm (azimuth modes)."""
        return (self.x[:, VW] - self.x[:, VG]) / RPM


def _friction_columns(p: BalloonParams, mode: str):
    """E (n × nb): where a bearing's dry-friction torque acts, and Sv (nb × n): its relative rate.

    The torque has the role of the viscous term of Eqs. (3), (4) and (21):
    ``T_DG = μ_D (q̇_G - q̇_D) + τ_D`` acts + on D and − on G,
    ``T_GW = μ_W (q̇_W - q̇_G) + τ_W`` + on G and − on W, and the elevation
    bearing's ``μ_E φ̇ + τ_E`` opposes φ̇.
    """
    g = p.g
    if mode == "elevation":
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


def _mode_matrices(A, Bin, E, Sv, h):
    """Φ_c, Γ_c, the constraint-torque maps Lx_c, Lw_c and the impulses Π_c for every stuck set c."""
    n, nw = Bin.shape
    nb = Sv.shape[0]
    nc = 1 << nb
    Phi = np.empty((nc, n, n))
    Gam = np.empty((nc, n, nw))
    Lx = np.zeros((nc, nb, n))
    Lw = np.zeros((nc, nb, nw))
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
        blk = np.zeros((n + nw, n + nw))
        blk[:n, :n] = P @ A
        blk[:n, n:] = P @ Bin
        ex = sla.expm(blk * h)
        Phi[c], Gam[c] = ex[:n, :n], ex[:n, n:]
    return Phi, Gam, Lx, Lw, Pimp


def _streams(seed: int, mode: str):
    """Independent generators for (sensors, wind) of a mode, from the one seed."""
    base = np.random.SeedSequence(seed)
    key = MODES.index(mode)
    return [np.random.default_rng(np.random.SeedSequence(base.entropy, spawn_key=(key, j))) for j in range(2)]


def torsion_period_locked(p: BalloonParams) -> float:
    """Period of the flight train's torsion with the decoupler locked, s: ``2π √((I_D + I_G) / (g k_BD))``.

    This is the pendulum EBEX 2013 measured (58-79 s): the whole gondola
    twisting the flight train.  With the decoupler free, the gondola is
    isolated and only the light decoupler body swings (the 1.9 s mode of the
    dynamics chapter).
    """
    return 2 * math.pi * math.sqrt((p.I_D + p.I_G) / (p.g * p.k_BD))


def k_BD_for_period(p: BalloonParams, period_s: float) -> float:
    """The k_BD (lbf·ft/rad) that gives the locked-decoupler torsion a period of ``period_s``."""
    return (2 * math.pi / period_s) ** 2 * (p.I_D + p.I_G) / p.g


def setup(mode: str, params: BalloonParams, gain, *, sources: Sequence[str] = SOURCES,
          config: PointingConfig | None = None, scenario: str = "hold", duration_s: float = 3600.0,
          seed: int = 0, dt: float = 0.1, substeps: int = 40, command_deg: float = 10.0,
          flywheel_rpm: float = 60.0, command_entry: str = "error", noise_scale: float = 1.0,
          friction_feedforward: float = 0.0) -> Setup:
    """Build one run: plant, controller, sensors and disturbances.

    Parameters
    ----------
    mode : {"mimo", "decoupler_only", "elevation"}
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
    flywheel_rpm : float
        The MIMO loop's flywheel speed, commanded and initial (the failed
        flywheel of ``decoupler_only`` starts at rest, as in Fig. 8).
    command_entry : {"error", "integral"}
        As in :func:`balloonlqr.sim.simulate.azimuth_loop`.
    noise_scale : float
        Factor on every sensor's noise (for the noise-level study).
    friction_feedforward : float
        0 (off), or the fraction of the kinetic friction T_C of the decoupler
        (elevation) bearing that the amplifier feeds forward by the sign of the
        bearing's measured rate (a shaft encoder).
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    if scenario not in SCENARIOS:
        raise ValueError(f"scenario must be one of {', '.join(SCENARIOS)}, got {scenario!r}")
    src = _sources(sources)
    cfg = config or PointingConfig()
    on = set(src)
    nsamples = int(round(duration_s / dt))
    if nsamples < 1 or abs(nsamples * dt - duration_s) > 1e-9 * duration_s:
        raise ValueError(f"duration_s = {duration_s!r} must be a positive multiple of dt = {dt!r}")
    h = dt / substeps
    cmd_deg = command_deg if scenario == "slew" else 0.0
    rng_sensor, rng_wind = _streams(seed, mode)
    p = params
    if mode == "elevation":
        lp = sm.elevation_loop(p, gain, command_deg=cmd_deg, command_entry=command_entry)
        A, B = lp.A[0], lp.B[0]
        n = 3
        Cm = np.zeros((2, n))
        Cm[0, PHI], Cm[1, PHID] = 1.0, 1.0
        sig = np.array([cfg.elevation_noise_arcsec * ARCSEC, math.radians(cfg.gyro_noise_deg_s)])
        lsb = np.array([cfg.elevation_lsb_arcsec * ARCSEC, math.radians(cfg.gyro_lsb_deg_s)])
        meas = ("elevation encoder φ", "elevation rate gyro φ̇")
        nr, nd = 0, 0
        F = np.zeros((n, 0))
        Stw = np.zeros((0, n))
        Twd = np.zeros((0, 0))
        spring_k = np.zeros(0)
        angle = PHI
        limits = [(cfg.voltage_limit_V, cfg.current_limit_E_A, p.R_E)]
        currents = (IE,)
    else:
        loop = _LOOP[mode]
        lp = sm.azimuth_loop(loop, p, gain, command_deg=cmd_deg,
                             flywheel_rpm=flywheel_rpm if mode == "mimo" else 0.0,
                             command_entry=command_entry, drive="voltage")
        A, B = lp.A[0], lp.B[0]
        n = 12
        if mode == "mimo":
            Cm = np.zeros((3, n))
            Cm[0, VW], Cm[0, VG] = 1.0, -1.0                   # tachometer: θ̇ - ψ̇
            Cm[1, QG] = 1.0                                    # azimuth sensor: ψ
            Cm[2, VG] = 1.0                                    # rate gyro: ψ̇
            sig = np.array([cfg.tach_noise_rpm * RPM, cfg.azimuth_noise_arcsec * ARCSEC,
                            math.radians(cfg.gyro_noise_deg_s)])
            lsb = np.array([cfg.tach_lsb_rpm * RPM, cfg.azimuth_lsb_arcsec * ARCSEC,
                            math.radians(cfg.gyro_lsb_deg_s)])
            meas = ("flywheel tachometer θ̇ − ψ̇", "azimuth sensor ψ", "azimuth rate gyro ψ̇")
        else:
            Cm = np.zeros((2, n))
            Cm[0, QG], Cm[1, VG] = 1.0, 1.0
            sig = np.array([cfg.azimuth_noise_arcsec * ARCSEC, math.radians(cfg.gyro_noise_deg_s)])
            lsb = np.array([cfg.azimuth_lsb_arcsec * ARCSEC, math.radians(cfg.gyro_lsb_deg_s)])
            meas = ("azimuth sensor ψ", "azimuth rate gyro ψ̇")
        nr, nd = 2, 2
        F = dynamics.spring_residual_map(p)
        Stw = dynamics.twist_matrix()
        Twd = np.zeros((2, 2))
        Twd[0, 0] = 1.0                                        # the torsion twists the upper suspension
        spring_k = np.array([p.k_BD, p.k_GBH])
        angle = QG
        limits = [(cfg.voltage_limit_V, cfg.current_limit_W_A, p.R_W),
                  (cfg.voltage_limit_V, cfg.current_limit_D_A, p.R_D)]
        currents = (IW, ID)
    E, Sv = _friction_columns(p, mode)
    m, nb = B.shape[1], E.shape[1]
    # inputs w = [u, τ, r, d]; d = [torsion twist τ_T (rad), wind torque on the balloon (lbf·ft)]
    Bd = np.zeros((n, nd))
    if nd:
        Bd[:, 0] = -A[:, QD]                                   # T_BD = k_BD (q_D - q_B - τ_T)
        Bd[VB, 1] = p.g / p.I_B
    Bin = np.concatenate([B, E, F, Bd], axis=1)
    Phi, Gam, Lx, Lw, Pimp = _mode_matrices(A, Bin, E, Sv, h)
    # controller signals in the measurements: Ce x = Ce_y (Cm x), Cp x = Cp_y (Cm x)
    Cm_pinv = np.linalg.pinv(Cm)
    Ce_y, Cp_y = lp.Ce @ Cm_pinv, lp.Cp @ Cm_pinv
    assert np.allclose(Ce_y @ Cm, lp.Ce, atol=1e-14) and np.allclose(Cp_y @ Cm, lp.Cp, atol=1e-14)
    Ki, Kp = lp.Ki[0], lp.Kp[0]
    ctrl = np.array(lp.controlled, dtype=np.int64)
    gamma = dt / cfg.antiwindup_tracking_s
    Kaw = gamma * np.linalg.pinv(Ki)
    # back-emf of each motor, e_b = emf · x: L di/dt = u - R i - e_b
    emf = np.zeros((m, n))
    for j, i in enumerate(currents):
        row = A[i].copy()
        row[i] = 0.0
        emf[j] = -row / B[i, j]
    vmax = np.array([lim[0] for lim in limits])
    imax = np.array([lim[1] for lim in limits])
    Rw = np.array([lim[2] for lim in limits])
    bearings = cfg.bearings(mode)
    stiction = "stiction" in on
    Tc = np.array([b.coulomb for b in bearings])
    Ts = np.array([b.breakaway for b in bearings])
    vs = np.array([b.stribeck_velocity for b in bearings])
    # disturbances, per substep
    nsub = nsamples * substeps
    dsub = np.zeros((nsub, nd))
    a_T = math.radians(cfg.torsion_amplitude_deg) if "flight_train_torsion" in on and nd else 0.0
    w_T = 2 * math.pi / cfg.torsion_period_s
    wind = np.zeros(nsamples)
    if nd:
        if a_T:
            t_mid = (np.arange(nsub) + 0.5) * h
            dsub[:, 0] = a_T * np.sin(w_T * t_mid)
        if "wind" in on:
            phi = math.exp(-dt / cfg.wind_correlation_s)      # exact AR(1) of the Gauss-Markov torque
            white = rng_wind.standard_normal(nsamples)
            wind[0] = cfg.wind_torque_rms * white[0]
            scale = cfg.wind_torque_rms * math.sqrt(1 - phi * phi)
            for k in range(1, nsamples):
                wind[k] = phi * wind[k - 1] + scale * white[k]
            dsub[:, 1] = np.repeat(wind, substeps)
    noise = np.zeros((nsamples, Cm.shape[0]))
    white = rng_sensor.standard_normal((nsamples, Cm.shape[0]))
    if "sensor_noise" in on:
        noise = white * (sig * noise_scale)
    qstep = lsb if "quantization" in on else np.zeros_like(lsb)
    # the steady state that the run starts from
    x0 = np.zeros(n)
    if mode != "elevation":
        Om_B = math.radians(cfg.balloon_rate_deg_s) if "balloon_rotation" in on else 0.0
        x0[VB] = Om_B
        x0[VD] = Om_B + a_T * w_T                              # the decoupler body follows the twist
        if mode == "mimo":
            x0[VW] = flywheel_rpm * RPM
    v_rel = Sv @ x0
    stuck0 = np.array([stiction and v == 0.0 for v in v_rel])
    tau0 = np.array([0.0 if (not stiction or s) else float(stribeck(v, b.coulomb, b.breakaway, b.stribeck_velocity))
                     for v, s, b in zip(v_rel, stuck0, bearings)])
    # motor torques that hold it: every acceleration zero with the friction of the slipping bearings
    u0 = np.zeros(m)
    if mode != "elevation":
        T_DG = p.mu_D * v_rel[0] + tau0[0]
        T_GW = p.mu_W * v_rel[1] + tau0[1]
        x0[IW] = T_GW / p.K_W if mode == "mimo" else 0.0
        x0[ID] = -T_DG / p.K_D
    for j, i in enumerate(currents):
        u0[j] = -(A[i] @ x0) / B[i, j]
    if mode == "decoupler_only":
        u0[UW] = 0.0                                           # the failed flywheel's amplifier
    # friction feed-forward (BLAST's pivot law, in its simplest form): the decoupler amplifier adds the
    # voltage whose current cancels the bearing's kinetic friction, by the sign of the bearing's rate
    ffrow = np.zeros((m, n))
    ffV = np.zeros(m)
    if friction_feedforward and mode != "elevation":
        ffrow[UD] = Sv[0]
        ffV[UD] = -p.R_D * friction_feedforward * cfg.coulomb_D / p.K_D
    elif friction_feedforward:
        ffrow[0] = Sv[0]
        ffV[0] = p.R_E * friction_feedforward * cfg.coulomb_E / p.K_E
    arrays = dict(Phi=Phi, Gam=Gam, Lx=Lx, Lw=Lw, Pimp=Pimp, Sv=Sv, Tc=Tc, Ts=Ts, vs=vs, stiction=stiction,
                  stuck0=stuck0, x0=x0, ctrl=ctrl, u0=u0, Ki=Ki, Kp=Kp, Kaw=Kaw, Ce=Ce_y, ce=lp.ce,
                  Cp=Cp_y, cp=lp.cp, p0=lp.p0, Cm=Cm, noise=noise, qstep=qstep, vmax=vmax, imax=imax, Rw=Rw,
                  emf=emf, sat_on="saturation" in on, aw_on=("saturation" in on) and cfg.antiwindup,
                  delay_on="delay" in on, ffrow=ffrow, ffV=ffV, ff_band=math.radians(cfg.feedforward_deadband_deg_s),
                  spring_k=spring_k, Stw=Stw, Twd=Twd, dsub=dsub, n_sub=substeps, nsamples=nsamples, dt=dt, angle=angle, command=lp.command)
    arrays = {k: (np.ascontiguousarray(v, dtype=float) if isinstance(v, np.ndarray) and v.dtype != np.int64
                  and v.dtype != bool else v) for k, v in arrays.items()}
    return Setup(mode, scenario, src, dt, substeps, nsamples, lp.command, angle, A, Bin, E, Sv, bearings,
                 arrays, u0, wind, (a_T, w_T), lp.states, lp.inputs, meas)


#: The inputs of :func:`balloonlqr.sim.sdengine.run_kernel`, in its order (the keys of ``Setup.arrays``).
_KERNEL_ARGS = ("Phi", "Gam", "Lx", "Lw", "Pimp", "Sv", "Tc", "Ts", "vs", "stiction", "stuck0", "x0", "ctrl", "u0",
                "Ki", "Kp", "Kaw", "Ce", "ce", "Cp", "cp", "p0", "Cm", "noise", "qstep", "vmax", "imax", "Rw", "emf",
                "sat_on", "aw_on", "delay_on", "ffrow", "ffV", "ff_band", "spring_k", "Stw", "Twd", "dsub", "n_sub",
                "nsamples", "dt", "angle", "command")


def run(s: Setup) -> Run:
    """Step a :class:`Setup` with the compiled engine (:func:`balloonlqr.sim.sdengine.run_kernel`).

    Raises
    ------
    balloonlqr.sim.simulate.SimulationError
        If the state diverges.
    """
    a = s.arrays
    nt, n, m = s.nsamples + 1, s.A.shape[0], len(s.u0)
    out_err = np.empty(nt)
    out_x = np.empty((nt, n))
    out_u = np.empty((s.nsamples, m))
    out_uc = np.empty((s.nsamples, len(a["ctrl"])))
    out_sat = np.zeros(s.nsamples, dtype=np.bool_)
    events = np.zeros(len(s.bearings), dtype=np.int64)
    code = run_kernel(*(a[k] for k in _KERNEL_ARGS), out_err, out_x, out_u, out_uc, out_sat, events)
    if code:
        raise sm.SimulationError(f"the {s.mode} {s.scenario} run diverged at t = {(code - 1) * s.dt:g} s")
    return Run(s.t, out_err / ARCSEC, out_x, out_u, out_uc, out_sat, events, s)


def run_many(setups: Sequence[Setup], *, progress: bool = False) -> list[Run]:
    """Run several setups (in order); with ``progress``, show a tqdm bar."""
    it = setups
    if progress:
        from tqdm.auto import tqdm
        it = tqdm(setups, leave=False)
    return [run(s) for s in it]


def _window(r: Run) -> np.ndarray:
    return r.t >= HOLD_WINDOW_S


def hold_metrics(r: Run) -> dict:
    """The hold statistics over the window after the first :data:`HOLD_WINDOW_S` s.

    Returns
    -------
    dict
        ``rms_error_arcsec``, ``peak_error_arcsec``, ``p95_error_arcsec`` (of
        |error|), ``meets_0p1_deg`` (peak ≤ 0.1°), ``max_abs_voltage`` (of the
        controlled amplifiers), ``saturated_fraction`` (samples with an output
        at a limit), and for the MIMO loop ``flywheel_rpm_min`` / ``_max``;
        also ``stick_events`` per bearing.
    """
    win = _window(r)
    e = np.abs(r.error_arcsec[win])
    ctrl = list(r.setup.arrays["ctrl"])
    wu = win[:-1]
    out = {
        "rms_error_arcsec": float(np.sqrt(np.mean(e * e))),
        "peak_error_arcsec": float(e.max()),
        "p95_error_arcsec": float(np.percentile(e, 95)),
        "meets_0p1_deg": bool(e.max() <= REQUIREMENT_ARCSEC),
        "max_abs_voltage": float(np.abs(r.u[wu][:, ctrl]).max()),
        "saturated_fraction": float(np.mean(r.saturated[wu])),
    }
    if r.setup.mode == "mimo":
        rpm = r.flywheel_rpm
        out["flywheel_rpm_min"] = float(rpm.min())
        out["flywheel_rpm_max"] = float(rpm.max())
    out["stick_events"] = {b.name: int(k) for b, k in zip(r.setup.bearings, r.stick_events)}
    return out


def slew_metrics(r: Run, band_arcsec: float = REQUIREMENT_ARCSEC) -> dict:
    """The slew's numbers: the time to reach and stay within ``band_arcsec`` (None if it never does),
    the overshoot, and the hold statistics after it."""
    e = np.abs(r.error_arcsec)
    outside = np.nonzero(e > band_arcsec)[0]
    if outside.size == 0:
        t_in = 0.0
    elif outside[-1] == len(e) - 1:
        t_in = None
    else:
        t_in = float(r.t[outside[-1] + 1])
    step = math.degrees(r.setup.command) * 3600
    overshoot = float(max(0.0, -(r.error_arcsec.min())) / 3600 if step > 0 else 0.0)
    after = e[r.t >= (t_in if t_in is not None else r.t[-1])]
    return {
        "command_deg": math.degrees(r.setup.command),
        "time_to_0p1_deg_s": t_in,
        "overshoot_deg": overshoot,
        "max_abs_voltage": float(np.abs(r.u[:, list(r.setup.arrays["ctrl"])]).max()),
        "saturated_fraction": float(np.mean(r.saturated)),
        "rms_error_after_arcsec": float(np.sqrt(np.mean(after ** 2))) if after.size else None,
    }


def rss(values) -> float:
    """Root sum of squares."""
    v = np.asarray(list(values), dtype=float)
    return float(np.sqrt(np.sum(v * v)))


def error_budget(mode, params, gain, *, sources=SOURCES, **kw) -> dict:
    """Each source alone, all but each, and all together, for one mode (hold scenario).

    Returns
    -------
    dict
        ``{"none": metrics, "alone": {source: metrics or None}, "without": {source: metrics},
        "all": metrics, "runs": {...}}``; a source with no path to the mode
        (azimuth-only sources on the elevation axis) has ``None``.
    """
    src = _sources(sources)
    applicable = mode_sources(mode, src)
    jobs = {"none": []}
    for s in applicable:
        jobs[f"alone:{s}"] = [s]
    jobs["all"] = list(applicable)
    for s in applicable:
        jobs[f"without:{s}"] = [x for x in applicable if x != s]
    runs = {k: run(setup(mode, params, gain, sources=v, **kw)) for k, v in jobs.items()}
    met = {k: hold_metrics(r) for k, r in runs.items()}
    return {
        "none": met["none"],
        "alone": {s: met.get(f"alone:{s}") for s in src},
        "without": {s: met.get(f"without:{s}") for s in src},
        "all": met["all"],
        "runs": runs,
    }


# ----------------------------------------------------------------------------------------------
# The event-based reference: scipy.integrate.solve_ivp with the stick/slip transitions as events


def simulate_events(s: Setup, *, rtol: float = 1e-9, atol: float = 1e-12, method: str = "Radau",
                    max_step: float = np.inf) -> Run:
    """The same run as :func:`run`, integrated by ``solve_ivp`` with events at every stick/slip transition.

    Independent of the engine in what matters: the friction and the springs'
    residual are evaluated continuously (not held over a substep), the
    torsion twist is the exact sine, a slipping bearing's rate reaching 0 and
    a stuck bearing's constraint torque reaching its breakaway value are
    located as events, and the controller is written out again.  The
    matrices of the plant (A, the input map, where friction acts) are shared.
    """
    a = s.arrays
    A, Bin, E, Sv = s.A, s.Bin, s.E, s.Sv
    n, nw = Bin.shape
    m = len(s.u0)
    nb = Sv.shape[0]
    nr = a["Stw"].shape[0]
    o_tau, o_r, o_d = m, m + nb, m + nb + nr
    Tc, Ts, vs = a["Tc"], a["Ts"], a["vs"]
    stiction = a["stiction"]
    a_T, w_T = s.torsion
    dt = s.dt
    ctrl = list(a["ctrl"])
    proj = {}

    def projector(stuck):
        key = tuple(bool(b) for b in stuck)
        if key not in proj:
            idx = [b for b in range(nb) if key[b]]
            if idx:
                Ec, Sc = E[:, idx], Sv[idx]
                M = np.linalg.solve(Sc @ Ec, Sc)
                proj[key] = (np.eye(n) - Ec @ M, -M @ A, -M @ Bin, idx)
            else:
                proj[key] = (np.eye(n), None, None, idx)
        return proj[key]

    def inputs(t, x, u, k, stuck, dirn):
        w = np.zeros(nw)
        w[:m] = u
        if nr:
            d = np.array([a_T * math.sin(w_T * t), s.wind[min(k, len(s.wind) - 1)]])
            w[o_d:] = d
            tw = a["Stw"] @ x - a["Twd"] @ d
            w[o_r:o_d] = a["spring_k"] * (np.sin(tw) - tw)
        if stiction:
            for b in range(nb):
                if not stuck[b]:                      # the sign is the side it slips on (kept by the events)
                    v = Sv[b] @ x
                    w[o_tau + b] = dirn[b] * float(kinetic(v, Tc[b], Ts[b], vs[b]))
        return w

    def lam(t, x, u, k, stuck, dirn, c_stuck):
        P, Lxc, Lwc, idx = projector(c_stuck)
        w = inputs(t, x, u, k, c_stuck, dirn)
        return idx, Lxc @ x + Lwc @ w

    def _lam_b(t, xx, st, b):
        idx, lv = lam(t, xx, u_box[0], k_box[0], st, dirn, st)
        return lv[idx.index(b)]

    u_box, k_box = [None], [0]
    x = a["x0"].copy()
    xi = np.zeros(a["Ce"].shape[0])
    stuck = list(a["stuck0"])
    dirn = [float(np.sign(Sv[b] @ x)) for b in range(nb)]
    u_prev = a["u0"].copy()
    nt = s.nsamples + 1
    out_err = np.empty(nt)
    out_x = np.empty((nt, n))
    out_u = np.empty((s.nsamples, m))
    out_uc = np.empty((s.nsamples, len(ctrl)))
    out_sat = np.zeros(s.nsamples, dtype=bool)
    events = np.zeros(nb, dtype=np.int64)
    for k in range(nt):
        out_err[k] = a["command"] - x[s.angle]
        out_x[k] = x
        if k == s.nsamples:
            break
        y = a["Cm"] @ x + a["noise"][k]
        q = a["qstep"]
        y = np.where(q > 0, q * np.round(y / np.where(q > 0, q, 1.0)), y)
        e = a["Ce"] @ y + a["ce"]
        pp = a["Cp"] @ y + a["cp"] - a["p0"]
        uc = a["u0"][ctrl] - a["Ki"] @ xi - a["Kp"] @ pp
        rate = a["ffrow"][ctrl] @ x
        uc = uc + a["ffV"][ctrl] * np.where(np.abs(rate) > a["ff_band"], np.sign(rate), 0.0)
        us = uc.copy()
        sat = False
        if a["sat_on"]:
            for j, i_in in enumerate(ctrl):
                back = a["emf"][i_in] @ x
                hi = min(a["vmax"][i_in], back + a["Rw"][i_in] * a["imax"][i_in])
                lo = min(max(-a["vmax"][i_in], back - a["Rw"][i_in] * a["imax"][i_in]), hi)
                us[j] = min(max(uc[j], lo), hi)
                sat = sat or us[j] != uc[j]
        xi = xi + dt * e
        if a["aw_on"]:
            xi = xi + a["Kaw"] @ (uc - us)
        u_now = a["u0"].copy()
        u_now[ctrl] = us
        if a["delay_on"]:
            u, u_prev = u_prev, u_now
        else:
            u = u_now
        out_u[k], out_uc[k], out_sat[k] = u, uc, sat
        u_box[0], k_box[0] = u, k
        t0, t1 = k * dt, (k + 1) * dt
        while t0 < t1 - 1e-12:
            st = tuple(stuck)
            P = projector(st)[0]

            def rhs(t, xx, st=st, P=P):
                return P @ (A @ xx + Bin @ inputs(t, xx, u, k, st, dirn))

            evs = []
            if stiction:
                for b in range(nb):
                    if not st[b]:                     # slipping: its rate reaches 0 (from the side it moves on)
                        ev = (lambda t, xx, b=b, sg=dirn[b]: sg * (Sv[b] @ xx))
                        ev.direction = -1
                    else:                             # stuck: the holding torque reaches breakaway
                        ev = (lambda t, xx, b=b, st=st: abs(_lam_b(t, xx, st, b)) - Ts[b])
                        ev.direction = 1
                    ev.terminal = True
                    evs.append((b, ev))
            jac = {"jac": P @ A} if method in ("Radau", "BDF", "LSODA") else {}
            sol = solve_ivp(rhs, (t0, t1), x, method=method, rtol=rtol, atol=atol, max_step=max_step,
                            events=[ev for _, ev in evs] or None, **jac)
            if sol.status < 0:
                raise sm.SimulationError(f"solve_ivp failed at t = {sol.t[-1]:.6g} s: {sol.message}")
            x = sol.y[:, -1].copy()
            t_end = sol.t[-1]
            if sol.status == 1:
                for (b, _), te in zip(evs, sol.t_events):
                    if len(te) and abs(te[-1] - t_end) < 1e-12:
                        if stuck[b]:
                            stuck[b] = False
                            idx, lv = lam(t_end, x, u, k, st, dirn, st)
                            dirn[b] = 1.0 if lv[idx.index(b)] > 0 else -1.0
                        else:
                            trial = list(stuck)
                            trial[b] = True
                            idx, lv = lam(t_end, x, u, k, tuple(trial), dirn, tuple(trial))
                            if abs(lv[idx.index(b)]) <= Ts[b]:
                                stuck[b] = True
                                events[b] += 1
                                x = projector(tuple(stuck))[0] @ x
                            else:                     # it passes through 0 and slips the other way
                                dirn[b] = 1.0 if lv[idx.index(b)] > 0 else -1.0
            t0 = t_end
    return Run(s.t, out_err / ARCSEC, out_x, out_u, out_uc, out_sat, events, s)


# ----------------------------------------------------------------------------------------------
# What the chapter states about its assumptions, and what it compares with

#: For each :class:`PointingConfig` field: the source it belongs to, its unit, and why this default.
CONFIG_NOTES = {
    "coulomb_D": ("stiction", "lbf·ft", "T_C ≈ f W r: rolling friction f ≈ 0.001, the 5500 lb train load W "
                  "(Table 1's weights), a thrust bearing of r ≈ 0.09 ft"),
    "coulomb_W": ("stiction", "lbf·ft", "a wheel of about 65 lb (I_W = 260 lbm·ft² at a 2 ft rim) on bearings "
                  "of r ≈ 0.1 ft, f ≈ 0.0015"),
    "coulomb_E": ("stiction", "lbf·ft", "the 2000 lb payload (Table 1) on trunnion bearings of r ≈ 0.1 ft, "
                  "f ≈ 0.001"),
    "static_ratio": ("stiction", "", "breakaway over kinetic torque; 1.1-2 is the usual range for rolling "
                     "bearings (friction.STATIC_RATIO_RANGE)"),
    "stribeck_deg_s": ("stiction", "deg/s", "the rate over which friction falls from T_S to T_C; "
                       "a few mrad/s is typical of lubricated bearings"),
    "voltage_limit_V": ("saturation", "V", "a 28 V bus with a few volts of amplifier headroom"),
    "current_limit_D_A": ("saturation", "A", "a torque-motor amplifier of 5 A: 1.55 lbf·ft at K_D"),
    "current_limit_W_A": ("saturation", "A", "the same amplifier; the Fig. 6 step needs 4.95 A of the wheel"),
    "current_limit_E_A": ("saturation", "A", "the same amplifier (the elevation torquer needs far less)"),
    "antiwindup": ("saturation", "", "back-calculation on (the alternative, off, is shown below)"),
    "antiwindup_tracking_s": ("saturation", "s", "tracking time T_t, of the order of the loops' "
                              "integral time"),
    "azimuth_noise_arcsec": ("sensor_noise", "arcsec", "a fine sun sensor or star camera of the 1980s, "
                             "≈ 9″/√Hz at 10 Hz"),
    "elevation_noise_arcsec": ("sensor_noise", "arcsec", "a shaft encoder's electronics, ≈ 2″/√Hz"),
    "gyro_noise_deg_s": ("sensor_noise", "deg/s", "a rate-integrating gyro of ≈ 0.1 °/√h random walk "
                         "(1.7e-3 °/s/√Hz)"),
    "tach_noise_rpm": ("sensor_noise", "rpm", "a DC tachometer's ripple, ≈ 0.1 % of the 60 rpm set speed"),
    "azimuth_lsb_arcsec": ("quantization", "arcsec", "16 bits over 360°"),
    "elevation_lsb_arcsec": ("quantization", "arcsec", "a 16-bit shaft encoder"),
    "gyro_lsb_deg_s": ("quantization", "deg/s", "a 12-bit converter over ±5 °/s"),
    "tach_lsb_rpm": ("quantization", "rpm", "a 0.01 rpm count"),
    "balloon_rate_deg_s": ("balloon_rotation", "deg/s", "EBEX 2013: a full turn every 10-30 min, "
                           "0.2-0.6 °/s; the middle value"),
    "wind_torque_rms": ("wind", "lbf·ft", "makes the balloon's rate wander by ≈ 0.06 °/s rms, a fraction "
                        "of its turn rate"),
    "wind_correlation_s": ("wind", "s", "gusts and shear changing over a minute"),
    "torsion_amplitude_deg": ("flight_train_torsion", "deg", "EBEX 2013: tens of degrees"),
    "torsion_period_s": ("flight_train_torsion", "s", "EBEX 2013: 58-79 s; the middle value"),
    "feedforward_deadband_deg_s": ("(feed-forward)", "deg/s", "the rate resolution of a shaft encoder read "
                                   "at 10 Hz; below it the bearing counts as stuck and nothing is fed forward"),
}

#: What modern balloon pointing systems of the same pivot-plus-reaction-wheel kind achieve.
ANCHORS = (
    ("BLAST", 30.0, "about 30″ in real time (pivot + reaction wheel, with a friction feed-forward "
                    "'pivot law')"),
    ("SPIDER", 60.0, "sub-arcminute"),
    ("EBEX 2013", 1800.0, "0.5° requirement"),
)


def config_rows(cfg: PointingConfig) -> list[list]:
    """Rows ``[source, parameter, value, unit, why]`` for the chapter's table of assumptions."""
    rows = []
    for f in dataclasses.fields(cfg):
        source, unit, why = CONFIG_NOTES[f.name]
        v = getattr(cfg, f.name)
        rows.append([source, f.name, v, unit, why])
    return rows


def noise_density(cfg: PointingConfig, dt: float = 0.1) -> dict:
    """The white-noise densities the per-sample rms values stand for, ``σ / √(f_s/2)``, per √Hz."""
    k = 1 / math.sqrt(0.5 / dt)
    return {"azimuth_arcsec_rtHz": cfg.azimuth_noise_arcsec * k,
            "elevation_arcsec_rtHz": cfg.elevation_noise_arcsec * k,
            "gyro_deg_s_rtHz": cfg.gyro_noise_deg_s * k,
            "tach_rpm_rtHz": cfg.tach_noise_rpm * k}


def mode_gains(params: BalloonParams, weights: dict, dt: float) -> dict:
    """The discrete (ZOH) design gain of each mode, from ``weights`` (loop -> (Q_diag, R_diag))."""
    from ..design import synthesis
    d = synthesis.design_loops(params, weights, dt)
    return {mode: d[_LOOP[mode]].K_discrete_zoh for mode in MODES}


def verdict(modes: dict) -> dict:
    """Does each mode meet 0.1° (peak |error| over the hold window), and which anchors does its rms reach?"""
    out = {}
    for mode, m in modes.items():
        out[mode] = {"meets_0p1_deg": m["meets_0p1_deg"],
                     "peak_over_requirement": m["peak_error_arcsec"] / REQUIREMENT_ARCSEC,
                     "anchors_reached": [name for name, level, _ in ANCHORS if m["rms_error_arcsec"] <= level]}
    return out


#: Hold statistics below this are round-off (the ideal loop's error is ~1e-10″): shown as a bound.
ROUND_OFF_ARCSEC = 1e-3


def chaotic(sources) -> bool:
    """Whether a run's statistics depend on round-off: with stiction and anything that moves a bearing.

    Every stick and breakaway is a threshold decision, and thousands of them
    in an hour amplify the last bit: a relative change of 1e-12 of the
    plant's parameters moves an hour's rms error by up to 2 % (the pointing
    chapter's round-off check).  Their digits are therefore not shown; the
    decade is, and verify compares them with :data:`STATISTICAL_RTOL`.
    """
    s = set(sources)
    return "stiction" in s and bool(s - {"stiction", "saturation", "delay"})


#: What a table shows for a chaotic statistic that is not a headline value (the figure and the results
#: file carry it).
CHAOTIC_MARK = "†"


def show_arcsec(value, sources, *, headline: bool = True) -> str:
    """An error statistic for the book: a bound if round-off-sized, else 3 digits if not chaotic.

    A chaotic one shows its decade when ``headline`` (the chapter's headline
    values lie well inside their decades), else :data:`CHAOTIC_MARK`.
    """
    from ..book import report
    if value is None:
        return "n/a"
    if value < ROUND_OFF_ARCSEC:
        return "< 0.001"
    if chaotic(sources):
        return report.decade(value) if headline else CHAOTIC_MARK
    return report.sig(value, 3)


#: Criterion of the check against the event-based reference, fixed before it was run: the largest
#: angle difference below this fraction of the largest |error|.
REFERENCE_TOLERANCE = 1e-3


def stiction_checks(params, gains, *, config=None, duration_s=30.0, seed=0, dt=0.1, substeps=40) -> dict:
    """The friction model's two checks: against the event-based reference, and holding without drift.

    Returns
    -------
    dict
        ``reference``: for the decoupler-only hold (stiction, torsion,
        rotation) and the elevation slew (stiction, noise), the largest
        angle difference from :func:`simulate_events` (arcsec, and relative
        to the largest error) and whether it is within
        :data:`REFERENCE_TOLERANCE`; ``holding_drift_rad``: how far a stuck
        bearing's relative angle moved over an hour under 0.9 T_S with the
        loop open, for the decoupler and the elevation bearing.
    """
    cfg = config or PointingConfig()
    cases = (("decoupler_only hold: stiction, torsion, rotation", "decoupler_only", "hold",
              ["stiction", "flight_train_torsion", "balloon_rotation"]),
             ("elevation slew: stiction, sensor noise", "elevation", "slew", ["stiction", "sensor_noise"]))
    ref_rows = []
    for label, mode, scen, src in cases:
        s = setup(mode, params, gains[mode], sources=src, config=cfg, scenario=scen, duration_s=duration_s,
                  seed=seed, dt=dt, substeps=substeps)
        a, b = run(s), simulate_events(s, rtol=1e-10, atol=1e-13)
        diff = float(np.abs(a.error_arcsec - b.error_arcsec).max())
        peak = float(np.abs(b.error_arcsec).max())
        ref_rows.append({"case": label, "max_difference_arcsec": diff, "max_error_arcsec": peak,
                         "max_difference_relative": diff / peak, "matched": diff <= REFERENCE_TOLERANCE * peak})
    return {"reference": ref_rows, "holding_drift_rad": holding_drift(params, gains, config=cfg, dt=dt,
                                                                      substeps=substeps)}


def holding_drift(params, gains, *, config=None, dt=0.1, substeps=40, fraction=0.9,
                  duration_s=3600.0) -> dict:
    """How far a stuck bearing moves in ``duration_s`` under a constant torque of ``fraction`` · T_S.

    The loop is opened (zero gains) and the amplifier holds the voltage
    whose current gives that torque across the bearing: the decoupler
    motor (``decoupler_only``, balloon still) and the elevation motor.
    Returns the largest change of the bearing's relative angle, rad.
    """
    cfg = config or PointingConfig()
    out = {}
    for mode, name in (("decoupler_only", "decoupler"), ("elevation", "elevation")):
        s = setup(mode, params, gains[mode], sources=["stiction"], config=cfg, duration_s=duration_s, dt=dt,
                  substeps=substeps)
        a = s.arrays
        a["Ki"] = np.zeros_like(a["Ki"])
        a["Kp"] = np.zeros_like(a["Kp"])
        b = s.bearings[0]
        if mode == "elevation":
            a["u0"] = np.array([params.R_E * fraction * b.breakaway / params.K_E])
            rel = lambda x: x[:, PHI]                                  # noqa: E731
        else:
            u0 = a["u0"].copy()
            u0[UD] = params.R_D * fraction * b.breakaway / params.K_D
            a["u0"] = u0
            rel = lambda x: x[:, QG] - x[:, QD]                        # noqa: E731
        r = run(s)
        q = rel(r.x)
        out[name] = float(np.abs(q - q[0]).max())
    return out


def seed_spread(params, gains, *, sources=SOURCES, duration_s=3600.0, n_seeds=4, seed=0, **kw) -> dict:
    """The all-sources hold rms over ``n_seeds`` seeds spawned from ``seed``: min, max, mean per mode."""
    children = np.random.SeedSequence(seed).spawn(n_seeds)
    out = {}
    for mode in MODES:
        src = mode_sources(mode, sources)
        vals = [hold_metrics(run(setup(mode, params, gains[mode], sources=src, duration_s=duration_s,
                                       seed=int(c.generate_state(1)[0]), **kw)))["rms_error_arcsec"]
                for c in children]
        out[mode] = {"min": float(min(vals)), "max": float(max(vals)), "mean": float(np.mean(vals))}
    return out


def improvements(params, weights, *, sources=SOURCES, duration_s=3600.0, config=None, dt=0.1, **kw) -> dict:
    """The all-sources hold of every mode, as designed and with each of four changes.

    ``"as designed"``; ``"20 Hz sampling"`` (dt/2, gains redesigned with the
    same weights); ``"sensors ×1/10"`` (noise and quantisation ten times
    finer); ``"friction feed-forward"`` (the decoupler and elevation
    amplifiers feed T_C forward by the sign of the bearing rate);
    ``"state weights ×100"``.
    """
    cfg = config or PointingConfig()
    finer = cfg.replace(**{k: getattr(cfg, k) / 10 for k in (
        "azimuth_noise_arcsec", "elevation_noise_arcsec", "gyro_noise_deg_s", "tach_noise_rpm",
        "azimuth_lsb_arcsec", "elevation_lsb_arcsec", "gyro_lsb_deg_s", "tach_lsb_rpm")})
    heavier = {loop: ([100.0 * q for q in Q], R) for loop, (Q, R) in weights.items()}
    variants = {
        "as designed": (mode_gains(params, weights, dt), dt, cfg, 0.0),
        "20 Hz sampling": (mode_gains(params, weights, dt / 2), dt / 2, cfg, 0.0),
        "sensors ×1/10": (mode_gains(params, weights, dt), dt, finer, 0.0),
        "friction feed-forward": (mode_gains(params, weights, dt), dt, cfg, 1.0),
        "state weights ×100": (mode_gains(params, heavier, dt), dt, cfg, 0.0),
    }
    out = {}
    for name, (g, d, c, ff) in variants.items():
        out[name] = {}
        for mode in MODES:
            src = mode_sources(mode, sources)
            out[name][mode] = hold_metrics(run(setup(mode, params, g[mode], sources=src, duration_s=duration_s,
                                                     config=c, dt=d, friction_feedforward=ff, **kw)))
    return out


def rank_improvements(improvements: dict, mode: str) -> list[str]:
    """The changes of :func:`improvements` from the lowest rms error of ``mode`` to the highest."""
    return sorted(improvements, key=lambda k: improvements[k][mode]["rms_error_arcsec"])


def verdict_text(verdict: dict, modes: dict, improvements: dict, sources, budget: dict | None = None) -> str:
    """The chapter's answer to Sec. VI, in Markdown, from this run's numbers (decades where chaotic)."""
    lines = []
    for mode, v in verdict.items():
        m = modes[mode]
        src = mode_sources(mode, sources)
        peak = show_arcsec(m["peak_error_arcsec"], src)
        if v["meets_0p1_deg"]:
            lines.append(f"- **{mode}: meets 0.1°** (peak {peak}″ over the hold).")
        else:
            lines.append(f"- **{mode}: misses 0.1°** (peak {peak}″ against 360″).")
        if mode == "elevation" and not any(m["stick_events"].values()) and "stiction" in src:
            lines.append("  The paper's elevation axis (Eqs. (20)-(21)) has no disturbance torque, so its stuck "
                         "bearing never breaks away and the payload does not move: this verdict is only as "
                         "good as that model.")
        reached = v["anchors_reached"]
        lines.append(f"  Its rms ({show_arcsec(m['rms_error_arcsec'], src)}″) "
                     + (f"is within the level of {', '.join(reached)}." if reached
                        else "reaches none of the anchors (BLAST 30″, SPIDER 60″, EBEX 1800″)."))
    az = [m for m in ("mimo", "decoupler_only") if m in improvements["as designed"]]
    best = {m: rank_improvements(improvements, m)[0] for m in az}
    lines.append("")
    if set(sources) >= {"stiction", "flight_train_torsion"} and budget is not None:
        from ..book import report
        drops = []
        for m in az:
            b = budget[m]
            for s in ("stiction", "flight_train_torsion"):
                drops.append(f"{m} without {s}: {report.decade(b['all']['rms_error_arcsec'] / b['without'][s]['rms_error_arcsec'])}")
        lines.append("What limits the azimuth loops is the decoupler bearing's dry friction, reversed twice "
                     "per flight-train torsion period, against loops whose bandwidth is of the same order "
                     "as that period. Without stiction, or without the torsion, the rms error falls by a "
                     "factor of " + "; ".join(drops) + ".")
    lines.append("Of the four changes, the one that buys the most is: "
                 + "; ".join(f"{m}: **{best[m]}**" for m in az) + ".")
    return "\n".join(lines)


def budget_records(budget: dict, sources) -> list[dict]:
    """The error budget as the results file's list of ``{"source", "mode", "rms_arcsec", ...}``."""
    out = []
    for mode, b in budget.items():
        for s in sources:
            a, w = b["alone"][s], b["without"][s]
            out.append({"source": s, "mode": mode,
                        "rms_arcsec": None if a is None else a["rms_error_arcsec"],
                        "peak_arcsec": None if a is None else a["peak_error_arcsec"],
                        "rms_all_but_arcsec": None if w is None else w["rms_error_arcsec"]})
        out.append({"source": "all", "mode": mode, "rms_arcsec": b["all"]["rms_error_arcsec"],
                    "peak_arcsec": b["all"]["peak_error_arcsec"], "rms_all_but_arcsec": None})
        alone = [m["rms_error_arcsec"] for m in b["alone"].values() if m]
        out.append({"source": "rss", "mode": mode, "rms_arcsec": rss(alone), "peak_arcsec": None,
                    "rms_all_but_arcsec": None})
    return out


#: Relative tolerance with which verify compares the chaotic statistics (see :func:`statistical_spec`):
#: five times the largest change the round-off check measured (2 %, the decoupler-only rms with the
#: friction feed-forward).
STATISTICAL_RTOL = 0.1


def statistical_spec() -> dict:
    """The results file's ``statistical`` record: which keys are chaotic statistics, and their tolerance.

    Every error, voltage and time statistic of a run (the round-off-sized
    ones are stored as bounds, see :func:`record`).  The tolerance is set
    from the measured sensitivity: a relative change of 1e-12 of the plant
    moves an hour's stick-slip statistics by 1e-9 to 2e-2 (the decoupler
    loop, whose light body rattles against its bearing, the most).
    """
    stat = r"(rms|peak|p95)_error_arcsec|max_abs_voltage|saturated_fraction|flywheel_rpm_(min|max)"
    return {
        "rtol": STATISTICAL_RTOL,
        "keys": [
            rf"modes\.\w+\.({stat})",
            r"error_budget\[\d+\]\.(rms_arcsec|peak_arcsec|rms_all_but_arcsec)",
            rf"slew\.\w+\.(overshoot_deg|time_to_0p1_deg_s|rms_error_after_arcsec|{stat})",
            rf"improvements\.[^.]+\.\w+\.({stat})",
            r"verdict\.\w+\.peak_over_requirement",
            r"seed_spread\.\w+\.(min|max|mean)",
            r"stiction_check\.reference\[\d+\]\.(max_difference_arcsec|max_error_arcsec|"
            r"max_difference_relative)",
        ],
        "why": "stick-slip statistics depend on round-off in their last digits: a 1e-12 change of the plant "
               "moves them by up to 2 % (see the pointing chapter)",
    }


def record(value):
    """A statistic for the results file: the bound ``"< 0.001"`` if round-off-sized, else the number."""
    if value is None or isinstance(value, bool) or value >= ROUND_OFF_ARCSEC:
        return value
    return f"< {ROUND_OFF_ARCSEC:g}"


_ARCSEC_KEYS = ("rms_error_arcsec", "peak_error_arcsec", "p95_error_arcsec", "rms_arcsec", "peak_arcsec",
                "rms_all_but_arcsec", "rms_error_after_arcsec", "min", "max", "mean")


def _bounded(obj):
    if isinstance(obj, dict):
        return {k: (record(v) if k in _ARCSEC_KEYS and not isinstance(v, (dict, list)) else _bounded(v))
                for k, v in obj.items()}
    if isinstance(obj, list):
        return [_bounded(v) for v in obj]
    return obj


def chapter_results(*, modes, budget, sources, slew, windup, noise_levels, improvements, check, spread,
                    params, notebook_parameters) -> dict:
    """The pointing chapter's results file: the keys the chapter documents, round-off-sized values as bounds."""
    from ..book import report
    out = {
        "modes": {mode: {k: v for k, v in m.items() if k != "stick_events"}
                  | {"stick_slip": {b: bool(k) for b, k in m["stick_events"].items()}} for mode, m in modes.items()},
        "error_budget": budget_records(budget, sources),
        "slew": slew,
        "windup": windup,
        "noise_levels": noise_levels,
        "improvements": {name: {m: {k: v[m][k] for k in ("rms_error_arcsec", "peak_error_arcsec", "meets_0p1_deg")}
                                for m in MODES} for name, v in improvements.items()},
        "verdict": verdict(modes),
        "stiction_check": {**check, "holding_drift_rad": {k: report.below(v, 1e-12)
                                                          for k, v in check["holding_drift_rad"].items()}},
        "torsion": {"locked_period_s": torsion_period_locked(params),
                    "k_BD_for_ebex": [k_BD_for_period(params, P) for P in (79.0, 58.0)]},
        "seed_spread": spread,
        "statistical": statistical_spec(),
        "parameters": {"notebook": dict(notebook_parameters), "plant": params.as_dict()},
    }
    return _bounded(out)


# ----------------------------------------------------------------------------------------------
# The chapter's tables (Markdown-ready rows; the notebook only shows them)


def mode_sources(mode: str, sources) -> list[str]:
    """The sources that act on ``mode`` (the azimuth-only ones leave the elevation axis alone)."""
    return [s for s in sources if not (mode == "elevation" and s in AZIMUTH_SOURCES)]


def hold_table(modes: dict, sources) -> tuple[list, list]:
    """Headers and rows of the hold statistics of every mode."""
    rows = []
    for mode, m in modes.items():
        src = mode_sources(mode, sources)
        rows.append([mode] + [show_arcsec(m[k], src) for k in ("rms_error_arcsec", "p95_error_arcsec",
                                                                 "peak_error_arcsec")]
                    + ["yes" if m["meets_0p1_deg"] else "no", "yes" if m["saturated_fraction"] > 0 else "no",
                       ", ".join(f"{b} {'yes' if k else 'no'}" for b, k in m["stick_events"].items())])
    return ["mode", "rms (″)", "95 % (″)", "peak (″)", "peak ≤ 0.1°", "at a limit", "stick-slip"], rows


def budget_table(budget: dict, sources) -> tuple[list, list, list]:
    """Headers and rows of the error budget, and the bars of its figure (label, {mode: rms})."""
    rows, bars = [], []
    for s in sources:
        row = [s]
        for mode in MODES:
            a, w = budget[mode]["alone"][s], budget[mode]["without"][s]
            rest = [x for x in mode_sources(mode, sources) if x != s]
            row += [show_arcsec(a and a["rms_error_arcsec"], [s]),
                    show_arcsec(w and w["rms_error_arcsec"], rest, headline=False)]
        rows.append(row)
        bars.append((f"{s} alone", {m: budget[m]["alone"][s] and budget[m]["alone"][s]["rms_error_arcsec"]
                                    for m in MODES}))
    total, combined = ["all together"], ["RSS of the single sources"]
    for mode in MODES:
        b = budget[mode]
        total += [show_arcsec(b["all"]["rms_error_arcsec"], mode_sources(mode, sources)), ""]
        combined += [show_arcsec(rss(m["rms_error_arcsec"] for m in b["alone"].values() if m), []), ""]
    bars.append(("all together", {m: budget[m]["all"]["rms_error_arcsec"] for m in MODES}))
    head = ["source"] + [f"{mode} {k} (″ rms)" for mode in MODES for k in ("alone", "all but")]
    return head, rows + [total, combined], bars


def slew_table(windup: dict, slew: dict, sources) -> tuple[list, list]:
    """Headers and rows of the slews: saturation alone with anti-windup on and off, then every source."""
    from ..book import report
    rows = [[f"mimo, saturation only, anti-windup {k}", report.sig(v["overshoot_deg"], 3),
             report.settling(v["time_to_0p1_deg_s"], unit=" s"), report.sig(v["saturated_fraction"], 3)]
            for k, v in windup.items()]
    for mode, v in slew.items():
        c = chaotic(mode_sources(mode, sources))
        t_in = v["time_to_0p1_deg_s"]
        shown = report.decade if c else (lambda x: report.sig(x, 3))
        rows.append([f"{mode}, all sources", shown(v["overshoot_deg"]),
                     "never (in the run)" if t_in is None
                     else (report.decade(t_in) + " s" if c else report.settling(t_in, unit=" s")),
                     "yes" if v["saturated_fraction"] > 0 else "no"])
    return ["run", "overshoot (deg)", "time to stay within 0.1°", "fraction at a limit"], rows


def improvements_table(improvements: dict, sources) -> tuple[list, list]:
    """Headers and rows of the four changes against the design as it is."""
    rows = [[name] + [show_arcsec(v[m]["rms_error_arcsec"], mode_sources(m, sources)) for m in MODES]
            + [", ".join(m for m in MODES if v[m]["meets_0p1_deg"]) or "none"]
            for name, v in improvements.items()]
    return ["change"] + [f"{m} rms (″)" for m in MODES] + ["meets 0.1°"], rows
