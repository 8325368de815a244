"""What the pointing study simulates: the error sources, the loops, and the magnitudes assumed for them.

Nothing here is in the paper: every magnitude is an assumption, and
:data:`CONFIG_NOTES` gives each one's unit and reason beside its default in
:class:`PointingConfig`.  The check functions (``check_*``) are the validators
of the pointing chapter's parameters: each takes ``(name, value)`` and raises
:class:`ValueError` with a message that starts ``name = value:``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass

from ...model.friction import Bearing

__all__ = [
    "SOURCES", "AZIMUTH_SOURCES", "LOOPS", "DESIGN_LOOP", "SCENARIOS", "HOLD_WINDOW_S", "REQUIREMENT_ARCSEC",
    "ARCSEC", "RPM", "PointingConfig", "CONFIG_NOTES", "CHOICES", "SENSOR_FIELDS", "loop_sources", "noise_density",
    "check_sources", "check_loop", "check_scenario", "check_config_field", "check_hold_length",
    "check_positive", "check_seed", "check_substeps",
]

#: The error sources, in the order of the issue that asked for them.
SOURCES = ("stiction", "saturation", "sensor_noise", "quantization", "delay", "balloon_rotation", "wind",
           "flight_train_torsion")
#: Sources that act on the azimuth axis only (the elevation model of Eqs. (20)-(21) has no path for them).
AZIMUTH_SOURCES = ("balloon_rotation", "wind", "flight_train_torsion")
#: The three loops: flywheel + decoupler, decoupler only (flywheel failed, as in Fig. 8), elevation.
LOOPS = ("mimo", "decoupler_only", "elevation")
#: Each loop's design (the loop names of :mod:`balloonlqr.design.synthesis`).
DESIGN_LOOP = {"mimo": "mimo", "decoupler_only": "siso", "elevation": "elevation"}
#: The scenarios a run can be: a hold, or a slew.
SCENARIOS = ("hold", "slew")
#: The hold statistics leave out the first minute.
HOLD_WINDOW_S = 60.0
#: The paper's goal, 0.1 deg (Sec. VI), in arcsec.
REQUIREMENT_ARCSEC = 360.0
ARCSEC = math.pi / (180 * 3600)
RPM = 2 * math.pi / 60


@dataclass(frozen=True)
class PointingConfig:
    """The magnitudes of every error source, and how the hardware is assumed to be.

    The paper gives none of these; each default is reasoned in
    :data:`CONFIG_NOTES` (and the pointing chapter), and every one is a
    parameter of that chapter.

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
    balloon_rate_model : {"gauss_markov", "random_walk"}
        How the wind moves the balloon's rate.  ``"gauss_markov"``: the
        balloon's aerodynamic damping (time constant
        ``balloon_rate_correlation_s``) bounds it, so that it wanders about its
        turn rate with standard deviation ``balloon_rate_sigma_deg_s`` (the
        wind torque's rms follows from these); ``"random_walk"``: no damping,
        the wind torque of rms ``wind_torque_rms`` integrated without bound.
    balloon_rate_sigma_deg_s, balloon_rate_correlation_s : float
        The Gauss-Markov rate's standard deviation (deg/s) and correlation time (s).
    torsion_amplitude_deg, torsion_period_s : float
        Amplitude and period of the flight train's torsional oscillation.
    torsion_model : {"prescribed", "mode"}
        ``"prescribed"``: the twist ``a sin(2π t / P)`` imposed on the
        suspension above the decoupler (a motion, not a mode of the plant);
        ``"mode"``: the suspension released from a twist of ``a`` at t = 0,
        to swing as the plant's own dynamics make it (period from k_BD and the
        inertias, :func:`balloonlqr.model.torsion.isolated_period`).
    feedforward_deadband_deg_s : float
        Rate below which the friction feed-forward (an option of the setup,
        not a source) treats the bearing as stuck.
    encoder_bits : int
        The bearing shaft encoder the feed-forward reads (bits over a turn;
        0: an ideal, unquantised reading); its rate is the difference of two
        readings over the sample interval.
    friction_ripple : float
        ε: every bearing's kinetic and breakaway torques vary with its relative
        angle θ as ``T (1 + ε sin(k θ + φ))`` (0: constant friction, the
        default), φ drawn from the run's seed ...
    friction_ripple_harmonic : int
        ... k, the ripple's cycles per revolution of the bearing.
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
    balloon_rate_model: str = "gauss_markov"
    balloon_rate_sigma_deg_s: float = 0.1
    balloon_rate_correlation_s: float = 300.0
    torsion_amplitude_deg: float = 20.0
    torsion_period_s: float = 68.0
    torsion_model: str = "prescribed"
    feedforward_deadband_deg_s: float = 0.001
    encoder_bits: int = 16
    friction_ripple: float = 0.0
    friction_ripple_harmonic: int = 1

    def replace(self, **changes) -> "PointingConfig":
        """A copy with some fields changed."""
        unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise ValueError(f"unknown pointing parameter(s) {', '.join(map(repr, unknown))}")
        return dataclasses.replace(self, **changes)

    def bearings(self, loop: str) -> tuple[Bearing, ...]:
        """The bearings of a loop, in the engine's order."""
        v_S = math.radians(self.stribeck_deg_s)
        if loop == "elevation":
            return (Bearing("elevation", self.coulomb_E, self.static_ratio, v_S),)
        return (Bearing("decoupler", self.coulomb_D, self.static_ratio, v_S),
                Bearing("flywheel", self.coulomb_W, self.static_ratio, v_S))


#: The noise and quantisation fields (the "sensors ×1/10" improvement scales them all).
SENSOR_FIELDS = ("azimuth_noise_arcsec", "elevation_noise_arcsec", "gyro_noise_deg_s", "tach_noise_rpm",
                 "azimuth_lsb_arcsec", "elevation_lsb_arcsec", "gyro_lsb_deg_s", "tach_lsb_rpm")

#: For each :class:`PointingConfig` field: the source it belongs to, its unit, and why this default.
CONFIG_NOTES = {
    "coulomb_D": ("stiction", "lbf·ft", "T_C ≈ f W r: rolling friction f ≈ 0.001, the 5500 lb train load W "
                  "(Table 1's weights), a thrust bearing of r ≈ 0.09 ft"),
    "coulomb_W": ("stiction", "lbf·ft", "a wheel of about 65 lb (I_W = 260 lbm·ft² at a 2 ft rim) on bearings "
                  "of r ≈ 0.1 ft, f ≈ 0.0015"),
    "coulomb_E": ("stiction", "lbf·ft", "the 2000 lb payload (Table 1) on trunnion bearings of r ≈ 0.1 ft, "
                  "f ≈ 0.001"),
    "static_ratio": ("stiction", "", "breakaway over kinetic torque; 1.1-2 is the usual range for rolling "
                     "bearings (`friction.STATIC_RATIO_RANGE`)"),
    "stribeck_deg_s": ("stiction", "deg/s", "the rate over which friction falls from T_S to T_C: "
                       "0.87 mrad/s, a guess (no source for these bearings)"),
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
    "balloon_rate_deg_s": ("balloon_rotation", "deg/s", "EBEX 2013: 0.2-0.6 °/s; the middle value"),
    "wind_torque_rms": ("wind", "lbf·ft", "the random walk only (`balloon_rate_model: random_walk`): the balloon's "
                        "rate changes by ≈ 0.06 °/s over a minute, and without bound over the run"),
    "wind_correlation_s": ("wind", "s", "gusts and shear changing over a minute"),
    "balloon_rate_model": ("wind", "", "`gauss_markov`: the balloon's aerodynamic damping bounds its rate (the "
                           "alternative, `random_walk`, has none and is shown beside it)"),
    "balloon_rate_sigma_deg_s": ("wind", "deg/s", "a guess: EBEX 2013's 0.2-0.6 °/s read as the turn rate ± 2σ"),
    "balloon_rate_correlation_s": ("wind", "s", "a guess: the rate changes over minutes"),
    "torsion_amplitude_deg": ("flight_train_torsion", "deg", "a guess, swept by the envelope maps: EBEX 2013 "
                              "saw tens of degrees, but on a payload free to rotate in azimuth; no source "
                              "gives the twist above an isolated gondola"),
    "torsion_period_s": ("flight_train_torsion", "s", "EBEX 2013: 79 ± 12 s observed, 58 s from its bifilar "
                         "model; a value between (the prescribed twist only)"),
    "torsion_model": ("flight_train_torsion", "", "prescribed: a motion imposed above the decoupler, its amplitude "
                      "swept by the envelope maps (the alternative, mode, releases the plant's own torsion and is "
                      "shown beside it)"),
    "feedforward_deadband_deg_s": ("(feed-forward)", "deg/s", "below it the bearing counts as stuck and nothing is "
                                   "fed forward (any count of the encoder exceeds it)"),
    "encoder_bits": ("(feed-forward)", "bits", "a 16-bit shaft encoder, like the angle sensors: 19.8″ a count, "
                     "0.055 °/s a count per 0.1 s sample"),
    "friction_ripple": ("stiction", "", "0: constant friction (the alternative, a torque that varies around the "
                        "bearing's revolution, is swept by the design chapter; its size for these bearings is a "
                        "guess)"),
    "friction_ripple_harmonic": ("stiction", "cycles/rev", "1: once per revolution, as a race's or a preload's "
                                 "eccentricity would give"),
}

#: The fields that name a modelling choice, and their choices (the first is the default).
CHOICES = {"balloon_rate_model": ("gauss_markov", "random_walk"), "torsion_model": ("prescribed", "mode")}

#: The fields that must be > 0 (a rate, a limit, a time); the other magnitudes must be >= 0.
_POSITIVE = ("stribeck_deg_s", "voltage_limit_V", "current_limit_D_A", "current_limit_W_A", "current_limit_E_A",
             "antiwindup_tracking_s", "wind_correlation_s", "torsion_period_s", "balloon_rate_correlation_s")


def loop_sources(loop: str, sources) -> list[str]:
    """The sources that act on ``loop`` (the azimuth-only ones leave the elevation axis alone)."""
    return [s for s in sources if not (loop == "elevation" and s in AZIMUTH_SOURCES)]


def noise_density(cfg: PointingConfig, dt: float = 0.1) -> dict:
    """The white-noise densities the per-sample rms values stand for, ``σ / √(f_s/2)``, per √Hz."""
    k = 1 / math.sqrt(0.5 / dt)
    return {"azimuth_arcsec_rtHz": cfg.azimuth_noise_arcsec * k,
            "elevation_arcsec_rtHz": cfg.elevation_noise_arcsec * k,
            "gyro_deg_s_rtHz": cfg.gyro_noise_deg_s * k,
            "tach_rpm_rtHz": cfg.tach_noise_rpm * k}


# -- checks: each (name, value), raising ValueError "name = value: why" ------------------------


def _fail(name: str, value, reason: str):
    raise ValueError(f"{name} = {value!r}: {reason}")


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        _fail(name, value, "must be a number")
    if not math.isfinite(value):
        _fail(name, value, "must be a finite number")
    return float(value)


def _positive(name: str, value, what: str) -> float:
    x = _number(name, value)
    if x <= 0:
        _fail(name, value, f"must be > 0 ({what})")
    return x


def check_sources(name: str, sources) -> tuple[str, ...]:
    """A list of source names of :data:`SOURCES`, each once; returned as a tuple."""
    if isinstance(sources, str) or not isinstance(sources, (list, tuple)):
        _fail(name, sources, f"must be a list of source names (any of {', '.join(SOURCES)}), "
                             "or [] for the ideal loop")
    unknown = [s for s in sources if s not in SOURCES]
    if unknown:
        _fail(name, list(sources), f"unknown source(s) {', '.join(map(repr, unknown))}; the sources are "
                                   f"{', '.join(SOURCES)}")
    if len(set(sources)) != len(sources):
        _fail(name, list(sources), "names a source twice")
    return tuple(sources)


def check_loop(name: str, loop) -> str:
    """One of :data:`LOOPS`."""
    if loop not in LOOPS:
        raise ValueError(f"{name} must be one of {', '.join(LOOPS)}, got {loop!r}")
    return loop


def check_scenario(name: str, scenario) -> str:
    """One of :data:`SCENARIOS`."""
    if scenario not in SCENARIOS:
        raise ValueError(f"{name} must be one of {', '.join(SCENARIOS)}, got {scenario!r}")
    return scenario


def check_config_field(name: str, value):
    """A :class:`PointingConfig` field: one of :data:`CHOICES` for a modelling choice, an integer 0-32 for
    ``encoder_bits``, 1-1000 for ``friction_ripple_harmonic``, [0, 1) for ``friction_ripple``, a bool for
    ``antiwindup``; > 0 for the rates, limits and times
    (:data:`_POSITIVE`); ``static_ratio`` >= 1; every other magnitude >= 0."""
    unit = CONFIG_NOTES[name][1]
    if name in CHOICES:
        if value not in CHOICES[name]:
            _fail(name, value, f"must be one of {', '.join(CHOICES[name])}")
        return value
    if name == "encoder_bits":
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not 0 <= value <= 32:
            _fail(name, value, "must be an integer from 0 to 32 (bits over a turn; 0: an ideal reading)")
        return int(value)
    if name == "friction_ripple_harmonic":
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not 1 <= value <= 1000:
            _fail(name, value, "must be an integer from 1 to 1000 (the ripple's cycles per revolution)")
        return int(value)
    if name == "friction_ripple":
        if not 0 <= _number(name, value) < 1:
            _fail(name, value, "must be >= 0 and < 1 (the ripple's fraction of the friction torque)")
        return float(value)
    if name == "antiwindup":
        if not isinstance(value, bool):
            _fail(name, value, "must be true or false")
        return value
    if name in _POSITIVE:
        return _positive(name, value, unit)
    if name == "static_ratio":
        if _number(name, value) < 1:
            _fail(name, value, "must be >= 1: the breakaway torque is at least the kinetic one (1.1-2 is usual)")
        return value
    if _number(name, value) < 0:
        _fail(name, value, f"must be >= 0 ({unit or 'a magnitude'})")
    return value


def check_positive(what: str):
    """A check that the value is a finite number > 0, naming ``what`` it is."""
    def check(name: str, value) -> float:
        return _positive(name, value, what)
    check.__doc__ = f"Must be > 0: {what}."
    return check


def check_hold_length(name: str, duration_s) -> float:
    """A hold longer than the :data:`HOLD_WINDOW_S` its statistics leave out."""
    d = _positive(name, duration_s, "the length of the hold runs, s")
    if d <= HOLD_WINDOW_S:
        _fail(name, duration_s, f"must be longer than the first {HOLD_WINDOW_S:g} s, which the hold statistics "
                                "leave out")
    return d


#: Largest seed: numpy's SeedSequence takes any integer >= 0, but every seed of the package is one
#: rule, bounded by the largest int64, which every table and results file keeps exactly.
SEED_MAX = 2**63 - 1


def check_seed(name: str, seed) -> int:
    """A seed of :class:`numpy.random.SeedSequence`: an integer from 0 to :data:`SEED_MAX` (every seed's rule).

    Examples
    --------
    >>> check_seed("seed", 2026)
    2026
    >>> check_seed("seed", 2**63)
    Traceback (most recent call last):
    ...
    ValueError: seed = 9223372036854775808: must be an integer from 0 to 2**63 - 1 (the seed of numpy's SeedSequence)
    """
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= seed <= SEED_MAX:
        _fail(name, seed, "must be an integer from 0 to 2**63 - 1 (the seed of numpy's SeedSequence)")
    return int(seed)


def check_substeps(name: str, substeps) -> int:
    """Engine substeps per sample: an integer from 1 to 10000."""
    if isinstance(substeps, bool) or not isinstance(substeps, numbers.Integral) or not 1 <= substeps <= 10000:
        _fail(name, substeps, "must be an integer from 1 to 10000 (engine substeps per sample)")
    return int(substeps)
