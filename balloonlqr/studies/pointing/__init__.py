"""Pointing accuracy with the nonlinearities the paper leaves out (its Sec. VI question).

The sampled LQR controllers of Figs. 3-5 (the discrete gains of Table 2,
mechanized as in :mod:`balloonlqr.sim.closed_loop`) fly the nonlinear plant of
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
    the balloon turning steadily (EBEX 2013: 0.2-0.6 °/s);
``wind``
    a random torque on the balloon, a first-order Gauss-Markov process;
``flight_train_torsion``
    the flight train's torsional oscillation, as a prescribed twist of the
    suspension above the decoupler (EBEX 2013, a payload free to rotate in
    azimuth: tens of degrees, a period of 79 ± 12 s observed and 58 s from its
    bifilar model; the amplitude above an isolated gondola is a guess, which
    the envelope maps sweep).

The last three act on the azimuth axis only: the paper's elevation axis
(Eqs. (20)-(21)) is driven by nothing but its motor.

The controller reads only what it measures: the angle sensor (E_ψ or E_φ),
a rate gyro (ψ̇ or φ̇) and, for the MIMO loop, the flywheel tachometer (θ̇
relative to the gondola, to which the gyro rate is added).  The mechanized
law ``u = u0 - Ki ξ - Kp (p - p0)`` needs no other state, so nothing is
estimated or differentiated.

Scenarios: ``hold`` (point at a fixed target from the steady state) and
``slew`` (the Fig. 6 step, then a hold).  Randomness comes from one seed
through :class:`numpy.random.SeedSequence`, with one stream per loop and
kind of noise, so a run with one source has the same noise as the run with
all of them.

The modules, by concern: :mod:`.config` (sources, loops, magnitudes and their
checks), :mod:`.setup` (a run assembled by small builders for the compiled
engine of :mod:`balloonlqr.sim.stickslip`), :mod:`.runs` (running it, the
hold and slew figures), :mod:`.budget` (the error budget and the verdict),
:mod:`.checks` (the friction model's checks, the seed spread) and
:mod:`.improvements` (what would buy accuracy), :mod:`.envelope` (the verdict as maps over the
twist amplitude, the balloon's rate and the Coulomb torques, batched through the compiled engine) and
:mod:`.disturbances` (the torsion released as a mode, the balloon's bounded rate, the feed-forward on its
encoder with its estimate off).
"""

from .budget import ANCHORS, ROUND_OFF_ARCSEC, ROUNDOFF_DELTA, ROUNDOFF_MARGIN, STATISTICAL_RTOL, chaotic, error_budget, rss_alone, verdict
from .checks import (REFERENCE_CASES, REFERENCE_SOLVER, REFERENCE_TOLERANCE, held_open, holding_drift,
                     perturbed_plant, seed_spread, spawned_seeds, stiction_checks)
from .config import (ARCSEC, AZIMUTH_SOURCES, CHOICES, CONFIG_NOTES, DESIGN_LOOP, HOLD_WINDOW_S, LOOPS, REQUIREMENT_ARCSEC,
                     RPM, SCENARIOS, SENSOR_FIELDS, SOURCES, PointingConfig, check_config_field, check_hold_length,
                     check_loop, check_positive, check_scenario, check_seed, check_sources, check_substeps,
                     loop_sources, noise_density)
from .improvements import improvements, loop_gains, rank_improvements
from .runs import Run, hold_metrics, reference_run, run, run_many, slew_metrics
from .setup import Setup, setup
from ...model.torsion import k_BD_for_period, torsion_period_locked

__all__ = [
    "SOURCES", "AZIMUTH_SOURCES", "LOOPS", "DESIGN_LOOP", "SCENARIOS", "HOLD_WINDOW_S", "REQUIREMENT_ARCSEC",
    "ARCSEC", "RPM", "SENSOR_FIELDS", "CONFIG_NOTES", "CHOICES", "PointingConfig", "loop_sources", "noise_density",
    "check_sources", "check_loop", "check_scenario", "check_config_field", "check_positive", "check_hold_length",
    "check_seed", "check_substeps", "Setup", "setup", "Run", "run", "run_many", "reference_run", "hold_metrics",
    "slew_metrics", "ANCHORS", "ROUND_OFF_ARCSEC", "STATISTICAL_RTOL", "ROUNDOFF_MARGIN", "ROUNDOFF_DELTA", "error_budget", "rss_alone", "verdict",
    "chaotic", "REFERENCE_TOLERANCE", "REFERENCE_SOLVER", "REFERENCE_CASES", "stiction_checks", "holding_drift", "held_open",
    "seed_spread", "spawned_seeds", "perturbed_plant", "loop_gains", "improvements", "rank_improvements", "torsion_period_locked", "k_BD_for_period",
]
