"""Validation of the chapters' parameters, with messages that name the notebook parameter.

Each chapter notebook has one function here, taking the notebook's parameters
as keyword arguments; it raises :class:`ValueError` with a message that
starts ``NAME = VALUE:`` and says what the valid values are, or why the value
cannot work.  ``balloonlqr run`` calls :func:`check_notebook` before it starts
a kernel (a refusal is exit status 2, nothing written), and each notebook
calls it in its setup cell, so that a notebook executed directly with
papermill gets the same message.

The functions check more than ranges where a check is cheap: the LQR designs
are computed (milliseconds), so a weight or a sample interval for which no
design exists is refused up front, and the time-response chapter runs its two
nominal steps to check that they settle within the run.
"""

from __future__ import annotations

import inspect
import math
from typing import Any, Callable, Mapping

import numpy as np

from ..design import loops, robustness as rb, stability, synthesis
from ..model import design_models as models
from ..sim import simulate as sm
from ..model.params import BalloonParams

__all__ = [
    "check_notebook",
    "parameter_names",
    "summary",
    "dynamics",
    "state_spaces",
    "lqr_synthesis",
    "time_responses",
    "pointing_accuracy",
    "singular_values",
    "errata",
    "reproducing",
]

#: Loop names as the messages call them.
_LOOP_NAMES = {"mimo": "MIMO", "siso": "decoupler-only", "elevation": "elevation"}


def _fail(name: str, value: Any, reason: str):
    raise ValueError(f"{name} = {value!r}: {reason}")


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        _fail(name, value, "must be a number")
    if not math.isfinite(value):
        _fail(name, value, "must be a finite number")
    return float(value)


def _positive(name: str, value: Any, what: str) -> float:
    x = _number(name, value)
    if x <= 0:
        _fail(name, value, f"must be > 0 ({what})")
    return x


def _variation(name: str, value: Any, *, closed: bool, what: str) -> float:
    x = _number(name, value)
    if x < -1.0 or (x == -1.0 and not closed):
        bound = ">= -1 (-1 removes it)" if closed else "> -1 (-1 would make it zero)"
        _fail(name, value, f"is a relative change of the {what} and must be {bound}")
    return x


def _plant(plant: Any, own: Mapping[str, Any] | None = None) -> BalloonParams:
    """Table 1 overrides ``plant``, with the notebook's own Table 1 parameters ``own``."""
    own = dict(own or {})
    if not isinstance(plant, Mapping):
        _fail("plant", plant, "must be a mapping of Table 1 field name to value, e.g. {g: 32.2}")
    fields = BalloonParams.field_names()
    unknown = [k for k in plant if k not in fields]
    if unknown:
        _fail("plant", dict(plant), f"unknown Table 1 field(s) {', '.join(map(repr, unknown))}; "
                                    f"the fields are: {', '.join(fields)}")
    for key in plant:
        if key in own:
            raise ValueError(
                f"plant['{key}'] = {plant[key]!r} conflicts with the notebook parameter "
                f"{key} = {own[key]!r}: give {key} once, as the parameter {key} (-p {key} VALUE), "
                "not also inside plant")
    for key, value in own.items():
        _number(key, value)
    for key, value in plant.items():
        _number(f"plant['{key}']", value)
    try:
        return BalloonParams.from_overrides({**own, **plant})
    except ValueError as exc:
        text = str(exc)
        for key in own:
            if f"BalloonParams.{key} " in text:
                _fail(key, own[key], text)
        _fail("plant", dict(plant), text)


def _weights(loop: str, q_name: str, Q: Any, r_name: str, R: Any, params: BalloonParams):
    """One loop's diagonal LQR weights, checked against its motor-free design model."""
    model = models.design_model(loop, params, motor=False)
    for name, value, labels in ((q_name, Q, model.state_labels), (r_name, R, model.input_labels)):
        if not isinstance(value, (list, tuple)):
            _fail(name, value, f"must be a list of {len(labels)} numbers")
        if len(value) != len(labels):
            kind = "state" if name == q_name else "control"
            _fail(name, value, f"must have {len(labels)} entries, one per {kind} of the "
                               f"{_LOOP_NAMES[loop]} loop [{', '.join(labels)}], got {len(value)}")
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                _fail(name, value, "must hold finite numbers")
    if any(q < 0 for q in Q):
        _fail(q_name, Q, "state weights must be >= 0")
    if any(r <= 0 for r in R):
        _fail(r_name, R, "control weights must be > 0 (R must be positive definite)")
    if max(R) / min(R) > synthesis.R_COND_MAX:
        _fail(r_name, R, f"the ratio of the largest to the smallest control weight, "
                         f"{max(R) / min(R):.3g}, exceeds {synthesis.R_COND_MAX:.0e}: beyond it the "
                         "Riccati equation cannot be solved reliably in double precision")
    try:
        synthesis.check_detectable(model.A, np.diag(np.asarray(Q, dtype=float)))
    except ValueError as exc:
        _fail(q_name, Q, f"on [{', '.join(model.state_labels)}]: {exc}")
    return model


def _design(loop: str, model, q_name, Q, r_name, R, dt_name, dt):
    """The continuous and sampled designs exist; blame the weights or the interval."""
    try:
        synthesis.lqr(model, Q, R)
    except ValueError as exc:
        raise ValueError(f"{q_name} = {Q!r}, {r_name} = {R!r}: no {_LOOP_NAMES[loop]} LQR design "
                         f"exists: {exc}") from None
    if dt_name is None:
        return
    Phi, Gam = synthesis.zoh(model.A, model.B, dt)
    pbh = models.pbh_test(Phi, Gam)
    if not pbh.controllable:
        _fail(dt_name, dt, f"the {_LOOP_NAMES[loop]} design model sampled every {dt:g} s "
                           f"(zero-order hold) is not controllable to working precision (PBH min "
                           f"σ = {pbh.min_sigma:.3g}), so no discrete gain exists; use a shorter "
                           "sample interval (Table 2: 0.1 s)")
    try:
        synthesis.design(model, Q, R, dt)
    except ValueError as exc:
        _fail(dt_name, dt, f"the sampled {_LOOP_NAMES[loop]} design fails at this interval: {exc}")


def _all_weights(params, dt, *, mimo_Q_diag, mimo_R_diag, siso_Q_diag, siso_R_diag,
                 elevation_Q_diag, elevation_R_diag, dt_name="dt"):
    given = {"mimo": (mimo_Q_diag, mimo_R_diag), "siso": (siso_Q_diag, siso_R_diag),
             "elevation": (elevation_Q_diag, elevation_R_diag)}
    for loop, (Q, R) in given.items():
        names = (f"{loop}_Q_diag", f"{loop}_R_diag")
        model = _weights(loop, names[0], Q, names[1], R, params)
        _design(loop, model, names[0], Q, names[1], R, dt_name, dt)


# ----------------------------------------------------------------------------
# One function per chapter


def summary(*, plant) -> None:
    """``00_summary``: Table 1 overrides."""
    _plant(plant)


def dynamics(*, I_B, I_D, I_BH, k_BD, k_GBH, conservation_t_final, friction_t_final, plant) -> None:
    """``01_dynamics``: the five assumed Table 1 values, the run lengths, Table 1 overrides."""
    _plant(plant, {"I_B": I_B, "I_D": I_D, "I_BH": I_BH, "k_BD": k_BD, "k_GBH": k_GBH})
    _positive("conservation_t_final", conservation_t_final, "the length of the frictionless run, s")
    _positive("friction_t_final", friction_t_final, "the length of the run with friction, s")


def state_spaces(*, plant) -> None:
    """``02_state_spaces``: Table 1 overrides."""
    _plant(plant)


def lqr_synthesis(*, mimo_Q_diag, mimo_R_diag, siso_Q_diag, siso_R_diag, elevation_Q_diag,
                  elevation_R_diag, dt, plant) -> None:
    """``03_lqr_synthesis``: weights of the three loops, the sample interval, Table 1 overrides."""
    params = _plant(plant)
    dt = _positive("dt", dt, "the sample interval of the discrete gains, s")
    _all_weights(params, dt, mimo_Q_diag=mimo_Q_diag, mimo_R_diag=mimo_R_diag, siso_Q_diag=siso_Q_diag,
                 siso_R_diag=siso_R_diag, elevation_Q_diag=elevation_Q_diag,
                 elevation_R_diag=elevation_R_diag)


#: Length of the elevation run of the time-response chapter, s.
ELEVATION_T_FINAL = 30.0


def time_responses(*, command_deg, flywheel_rpm, t_final, siso_t_final, dt, mode, command_entry, drive, P_friction,
                   P_motor_constant, P_siso_decoupler_constant, M_friction, M_motor_constant,
                   back_emf_varies, I_B, I_D, I_BH, k_BD, k_GBH, mimo_Q_diag, mimo_R_diag, siso_Q_diag,
                   siso_R_diag, elevation_Q_diag, elevation_R_diag, plant) -> None:
    """``05_time_responses``: command, run lengths, interval, mode, controller structure, P/M cases, plant, weights.

    Also runs the nominal MIMO and decoupler-only steps (a fraction of a
    second) and refuses run lengths within which they do not settle: the
    chapter's Sec. V claims compare settling times and overshoots.
    """
    params = _plant(plant, {"I_B": I_B, "I_D": I_D, "I_BH": I_BH, "k_BD": k_BD, "k_GBH": k_GBH})
    cmd = _number("command_deg", command_deg)
    if cmd == 0:
        _fail("command_deg", command_deg, "must be a nonzero step, deg: the overshoot and the ±2 % "
                                          "settling band are measured relative to it")
    _number("flywheel_rpm", flywheel_rpm)
    if mode not in ("sampled", "continuous"):
        _fail("mode", mode, "must be 'sampled' or 'continuous'")
    if not isinstance(command_entry, str) or command_entry not in sm.COMMAND_ENTRIES:
        _fail("command_entry", command_entry, "must be 'error' (the step enters the proportional term "
                                              "too) or 'integral' (through the integrators only, I-PD)")
    if not isinstance(drive, str) or drive not in sm.DRIVES:
        _fail("drive", drive, "must be 'voltage' (the gains drive motor voltages) or 'current' (ideal "
                              "current amplifiers)")
    if not isinstance(back_emf_varies, bool):
        _fail("back_emf_varies", back_emf_varies, "must be true or false")
    lengths = {"t_final": _positive("t_final", t_final, "the length of the MIMO runs, s"),
               "siso_t_final": _positive("siso_t_final", siso_t_final,
                                         "the length of the decoupler-only runs, s")}
    dt = _positive("dt", dt, "the controller sample interval, s")
    for name, T in (*lengths.items(), ("the elevation run", ELEVATION_T_FINAL)):
        n = T / dt
        if abs(n - round(n)) > 1e-9 * max(1.0, n):
            _fail("dt", dt, f"the sample interval must divide {name} = {T:g} s")
    _variation("P_friction", P_friction, closed=True, what="friction coefficients")
    _variation("M_friction", M_friction, closed=True, what="friction coefficients")
    for name, value in (("P_motor_constant", P_motor_constant), ("M_motor_constant", M_motor_constant),
                        ("P_siso_decoupler_constant", P_siso_decoupler_constant)):
        _variation(name, value, closed=False, what="motor constants")
    _all_weights(params, dt, mimo_Q_diag=mimo_Q_diag, mimo_R_diag=mimo_R_diag, siso_Q_diag=siso_Q_diag,
                 siso_R_diag=siso_R_diag, elevation_Q_diag=elevation_Q_diag,
                 elevation_R_diag=elevation_R_diag)
    for loop, name, Q, R, rpm in (("mimo", "t_final", mimo_Q_diag, mimo_R_diag, flywheel_rpm),
                                  ("siso", "siso_t_final", siso_Q_diag, siso_R_diag, 0.0)):
        d = synthesis.design(models.design_model(loop, params, motor=False), Q, R, dt)
        K = d.K_discrete_zoh if mode == "sampled" else d.K_continuous
        try:
            run = sm.simulate(sm.azimuth_loop(loop, params, K, command_deg=cmd, flywheel_rpm=rpm,
                                              command_entry=command_entry, drive=drive),
                              lengths[name], dt, mode=mode)
        except sm.SimulationError as exc:
            _fail(name, lengths[name], f"the nominal {_LOOP_NAMES[loop]} step diverges: {exc}")
        if sm.step_metrics(run, cmd)[0]["settling_time_s"] is None:
            _fail(name, t_final if name == "t_final" else siso_t_final,
                  f"the nominal {_LOOP_NAMES[loop]} step has not settled (entered its ±2 % band for "
                  f"good) by the end of the run, and the chapter's Sec. V claims compare settling "
                  f"times; use a longer run (the paper's: {300 if loop == 'mimo' else 400} s)")


def singular_values(*, omega_min, omega_max, n_omega, loop_model, friction_variation,
                    motor_constant_variation, siso_motor_constant_variation, mimo_Q_diag, mimo_R_diag,
                    siso_Q_diag, siso_R_diag, elevation_Q_diag, elevation_R_diag, map_friction,
                    map_motor_constant, eq46_map_stride, mu_points_per_decade, mu_complex_fraction,
                    plant) -> None:
    """``04_singular_values``: grid, loop model, variations, weights, stability maps, μ, plant.

    ``n_omega`` must give at least :data:`balloonlqr.design.robustness.MIN_POINTS_PER_DECADE`
    points per decade, or the grid misses the minimum of σ(I + L).
    """
    params = _plant(plant)
    rb.frequency_grid(omega_min, omega_max, 2)  # names omega_min / omega_max
    if isinstance(n_omega, bool) or not isinstance(n_omega, (int, np.integer)):
        _fail("n_omega", n_omega, "must be an integer number of frequencies")
    need = rb.min_grid_points(omega_min, omega_max)
    if n_omega < need:
        decades = math.log10(omega_max / omega_min)
        _fail("n_omega", n_omega,
              f"too coarse a grid: at least {need} frequencies are needed from {omega_min:g} to "
              f"{omega_max:g} rad/s ({rb.MIN_POINTS_PER_DECADE} per decade over {decades:.3g} decades), "
              f"or the narrow dip of σ(I + L) is missed (at 5 per decade its minimum comes out up to "
              f"0.25 dB too high)")
    try:
        loops.check_loop_model(loop_model)
    except ValueError as exc:
        _fail("loop_model", loop_model, str(exc))
    _variation("friction_variation", friction_variation, closed=True, what="friction coefficients")
    _variation("motor_constant_variation", motor_constant_variation, closed=False, what="motor constants")
    _variation("siso_motor_constant_variation", siso_motor_constant_variation, closed=False,
               what="decoupler motor constant")
    for name, spec, closed in (("map_friction", map_friction, True),
                               ("map_motor_constant", map_motor_constant, False)):
        try:
            stability.check_grid(name, spec, -1.0, closed)
        except ValueError as exc:
            raise ValueError(str(exc)) from None
    for name, value in (("eq46_map_stride", eq46_map_stride), ("mu_points_per_decade", mu_points_per_decade)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            _fail(name, value, "must be an integer >= 1")
    if mu_points_per_decade < 5:
        _fail("mu_points_per_decade", mu_points_per_decade,
              "at least 5 frequencies per decade are needed for the refinement of the μ peak to find it")
    eps = _number("mu_complex_fraction", mu_complex_fraction)
    if not 0 <= eps <= 1:
        _fail("mu_complex_fraction", mu_complex_fraction,
              "must be in [0, 1] (0: purely real blocks, whose peak a frequency grid misses)")
    _all_weights(params, None, mimo_Q_diag=mimo_Q_diag, mimo_R_diag=mimo_R_diag, siso_Q_diag=siso_Q_diag,
                 siso_R_diag=siso_R_diag, elevation_Q_diag=elevation_Q_diag,
                 elevation_R_diag=elevation_R_diag, dt_name=None)


def errata(*, plant) -> None:
    """``08_errata``: Table 1 overrides."""
    _plant(plant)


def reproducing(*, example_mimo_R_diag) -> None:
    """``09_reproducing``: the worked example's MIMO control weights (on Table 2's Q)."""
    params = BalloonParams()
    Q = [1, 0, 50, 1000, 0]
    model = _weights("mimo", "mimo_Q_diag", Q, "example_mimo_R_diag", example_mimo_R_diag, params)
    _design("mimo", model, "mimo_Q_diag", Q, "example_mimo_R_diag", example_mimo_R_diag, None, None)
    try:
        synthesis.design(model, Q, example_mimo_R_diag, 0.1)
    except ValueError as exc:
        _fail("example_mimo_R_diag", example_mimo_R_diag, f"no sampled design exists: {exc}")


def _multiple(name: str, T: float, dt: float, what: str) -> None:
    n = T / dt
    if abs(n - round(n)) > 1e-9 * max(1.0, n):
        _fail(name, T, f"must be a whole number of sample intervals dt = {dt:g} s ({what})")


def pointing_accuracy(*, sources, duration_s, slew_duration_s, seed, substeps, reference_s, dt, command_deg,
                      flywheel_rpm, coulomb_D, coulomb_W, coulomb_E, static_ratio, stribeck_deg_s,
                      voltage_limit_V, current_limit_D_A, current_limit_W_A, current_limit_E_A, antiwindup,
                      antiwindup_tracking_s, azimuth_noise_arcsec, elevation_noise_arcsec, gyro_noise_deg_s,
                      tach_noise_rpm, azimuth_lsb_arcsec, elevation_lsb_arcsec, gyro_lsb_deg_s, tach_lsb_rpm,
                      balloon_rate_deg_s, wind_torque_rms, wind_correlation_s, torsion_amplitude_deg,
                      torsion_period_s, feedforward_deadband_deg_s, mimo_Q_diag, mimo_R_diag, siso_Q_diag, siso_R_diag, elevation_Q_diag,
                      elevation_R_diag, plant) -> None:
    """``06_pointing_accuracy``: the sources, run lengths, seed, every source's magnitude, weights, plant."""
    from ..studies import pointing
    params = _plant(plant)
    if not isinstance(sources, (list, tuple)):
        _fail("sources", sources, f"must be a list of source names (any of {', '.join(pointing.SOURCES)}), "
                                  "or [] for the ideal loop")
    unknown = [s for s in sources if s not in pointing.SOURCES]
    if unknown:
        _fail("sources", list(sources), f"unknown source(s) {', '.join(map(repr, unknown))}; the sources are "
                                        f"{', '.join(pointing.SOURCES)}")
    if len(set(sources)) != len(sources):
        _fail("sources", list(sources), "names a source twice")
    dt = _positive("dt", dt, "the controller sample interval, s")
    d = _positive("duration_s", duration_s, "the length of the hold runs, s")
    if d <= pointing.HOLD_WINDOW_S:
        _fail("duration_s", duration_s, f"must be longer than the first {pointing.HOLD_WINDOW_S:g} s, which "
                                        "the hold statistics leave out")
    _multiple("duration_s", d, dt, "the hold runs")
    _multiple("slew_duration_s", _positive("slew_duration_s", slew_duration_s, "the length of the slews, s"),
              dt, "the slews")
    _multiple("reference_s", _positive("reference_s", reference_s, "the length of the reference check, s"),
              dt, "the reference check")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        _fail("seed", seed, "must be an integer >= 0 (the seed of numpy's SeedSequence)")
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or not 1 <= substeps <= 10000:
        _fail("substeps", substeps, "must be an integer from 1 to 10000 (engine substeps per sample)")
    if _number("command_deg", command_deg) == 0:
        _fail("command_deg", command_deg, "must be a nonzero step, deg (the slew)")
    _number("flywheel_rpm", flywheel_rpm)
    if not isinstance(antiwindup, bool):
        _fail("antiwindup", antiwindup, "must be true or false")
    nonneg = dict(coulomb_D=coulomb_D, coulomb_W=coulomb_W, coulomb_E=coulomb_E,
                  azimuth_noise_arcsec=azimuth_noise_arcsec, elevation_noise_arcsec=elevation_noise_arcsec,
                  gyro_noise_deg_s=gyro_noise_deg_s, tach_noise_rpm=tach_noise_rpm,
                  azimuth_lsb_arcsec=azimuth_lsb_arcsec, elevation_lsb_arcsec=elevation_lsb_arcsec,
                  gyro_lsb_deg_s=gyro_lsb_deg_s, tach_lsb_rpm=tach_lsb_rpm, balloon_rate_deg_s=balloon_rate_deg_s,
                  wind_torque_rms=wind_torque_rms, torsion_amplitude_deg=torsion_amplitude_deg,
                  feedforward_deadband_deg_s=feedforward_deadband_deg_s)
    for name, value in nonneg.items():
        if _number(name, value) < 0:
            _fail(name, value, f"must be >= 0 ({pointing.CONFIG_NOTES[name][1] or 'a magnitude'})")
    positive = dict(stribeck_deg_s=stribeck_deg_s, voltage_limit_V=voltage_limit_V,
                    current_limit_D_A=current_limit_D_A, current_limit_W_A=current_limit_W_A,
                    current_limit_E_A=current_limit_E_A, antiwindup_tracking_s=antiwindup_tracking_s,
                    wind_correlation_s=wind_correlation_s, torsion_period_s=torsion_period_s)
    for name, value in positive.items():
        _positive(name, value, pointing.CONFIG_NOTES[name][1])
    if _number("static_ratio", static_ratio) < 1:
        _fail("static_ratio", static_ratio, "must be >= 1: the breakaway torque is at least the kinetic one "
                                            "(1.1-2 is usual)")
    _all_weights(params, dt, mimo_Q_diag=mimo_Q_diag, mimo_R_diag=mimo_R_diag, siso_Q_diag=siso_Q_diag,
                 siso_R_diag=siso_R_diag, elevation_Q_diag=elevation_Q_diag, elevation_R_diag=elevation_R_diag)


def _integer(name: str, value: Any, low: int, high: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not low <= value <= high:
        _fail(name, value, f"must be an integer from {low} to {high} ({what})")
    return int(value)


def monte_carlo(*, n_samples, seed, chunk_size, scheduler, n_workers, progress, distributions, back_emf_tied,
                loop, t_final, dt, command_deg, flywheel_rpm, command_entry, drive, overshoot_limit_ratio,
                voltage_limit_V, hold_samples, hold_duration_s, hold_seed, stress_samples, stress_distributions,
                sobol_base_samples,
                eq46_points_per_decade, loop_model, mimo_Q_diag, mimo_R_diag, siso_Q_diag, siso_R_diag,
                elevation_Q_diag, elevation_R_diag, plant) -> None:
    """``07_monte_carlo``: sample count, seed, chunks, scheduler, the spec, the scenario, weights, plant."""
    from ..studies import montecarlo, pointing, uncertainty
    params = _plant(plant)
    n = _integer("n_samples", n_samples, 2, 10**9, "the number of sampled plants")
    _integer("seed", seed, 0, 2**63 - 1, "the seed of numpy's SeedSequence")
    _integer("chunk_size", chunk_size, 1, 10**6, "samples per chunk, the unit of work of a Dask task")
    try:
        montecarlo.check_scheduler(scheduler)
    except ValueError as exc:
        raise ValueError(str(exc)) from None
    _integer("n_workers", n_workers, 1, 1024, "processes of the LocalCluster")
    for name, value in (("progress", progress), ("back_emf_tied", back_emf_tied)):
        if not isinstance(value, bool):
            _fail(name, value, "must be true or false")
    try:
        uncertainty.parse_spec(distributions, back_emf_tied=back_emf_tied, nominal=params)
    except ValueError as exc:
        raise ValueError(str(exc)) from None
    if loop not in ("mimo", "siso"):
        _fail("loop", loop, "must be 'mimo' (Fig. 6) or 'siso' (the decoupler-only loop, Fig. 8)")
    dt = _positive("dt", dt, "the controller sample interval, s")
    _multiple("t_final", _positive("t_final", t_final, "the length of the step runs, s"), dt, "the step runs")
    if _number("command_deg", command_deg) == 0:
        _fail("command_deg", command_deg, "must be a nonzero step, deg: the overshoot and the settling band "
                                          "are relative to it")
    _number("flywheel_rpm", flywheel_rpm)
    if not isinstance(command_entry, str) or command_entry not in sm.COMMAND_ENTRIES:
        _fail("command_entry", command_entry, "must be 'error' or 'integral'")
    if not isinstance(drive, str) or drive not in sm.DRIVES:
        _fail("drive", drive, "must be 'voltage' or 'current'")
    if _positive("overshoot_limit_ratio", overshoot_limit_ratio, "times the nominal overshoot") < 1:
        _fail("overshoot_limit_ratio", overshoot_limit_ratio, "must be >= 1: the nominal plant itself must "
                                                              "meet the overshoot specification")
    _positive("voltage_limit_V", voltage_limit_V, "the amplifier limit, V")
    h = _integer("hold_samples", hold_samples, 0, n, "samples that also run the pointing hold; at most "
                                                     "n_samples")
    hd = _positive("hold_duration_s", hold_duration_s, "the length of the pointing hold, s")
    if h and hd <= pointing.HOLD_WINDOW_S:
        _fail("hold_duration_s", hold_duration_s, f"must be longer than the first {pointing.HOLD_WINDOW_S:g} s, "
                                                  "which the hold statistics leave out")
    _multiple("hold_duration_s", hd, dt, "the pointing hold")
    _integer("hold_seed", hold_seed, 0, 2**63 - 1, "the seed of the hold's noise")
    _integer("stress_samples", stress_samples, 0, 10**9, "samples of the stress test; 0: none")
    if not isinstance(stress_distributions, Mapping):
        _fail("stress_distributions", stress_distributions, "must be a mapping of parameter name to distribution")
    try:
        uncertainty.parse_spec({**distributions, **stress_distributions}, back_emf_tied=back_emf_tied,
                               nominal=params)
    except ValueError as exc:
        raise ValueError(f"stress_distributions (over distributions): {exc}") from None
    if isinstance(sobol_base_samples, bool) or not isinstance(sobol_base_samples, (int, np.integer)) or \
            not (sobol_base_samples == 0 or (sobol_base_samples >= 8 and
                                             sobol_base_samples & (sobol_base_samples - 1) == 0)):
        _fail("sobol_base_samples", sobol_base_samples, "must be 0 (no sensitivity analysis) or a power of 2 "
                                                        ">= 8 (SALib's Sobol design needs powers of 2)")
    _integer("eq46_points_per_decade", eq46_points_per_decade, 5, 1000,
             "frequencies per decade of the Eq. (46) test")
    try:
        loops.check_loop_model(loop_model)
    except ValueError as exc:
        _fail("loop_model", loop_model, str(exc))
    _all_weights(params, dt, mimo_Q_diag=mimo_Q_diag, mimo_R_diag=mimo_R_diag, siso_Q_diag=siso_Q_diag,
                 siso_R_diag=siso_R_diag, elevation_Q_diag=elevation_Q_diag, elevation_R_diag=elevation_R_diag)


_CHECKS: dict[str, Callable[..., None]] = {
    "00_summary": summary,
    "01_dynamics": dynamics,
    "02_state_spaces": state_spaces,
    "03_lqr_synthesis": lqr_synthesis,
    "05_time_responses": time_responses,
    "06_pointing_accuracy": pointing_accuracy,
    "07_monte_carlo": monte_carlo,
    "04_singular_values": singular_values,
    "08_errata": errata,
    "09_reproducing": reproducing,
}


def parameter_names(stem: str) -> tuple[str, ...]:
    """The parameters that the check of notebook ``stem`` takes, in order."""
    return tuple(inspect.signature(_CHECKS[stem]).parameters)


def check_notebook(stem: str, values: Mapping[str, Any]) -> None:
    """Check the parameters of notebook ``stem`` (e.g. ``"03_lqr_synthesis"``).

    Parameters
    ----------
    stem : str
        The notebook's file stem.
    values : mapping
        Every parameter of the notebook by name (defaults included); other
        names are ignored, so a notebook may pass ``globals()``.

    Raises
    ------
    ValueError
        ``NAME = VALUE: why`` for the first parameter found wrong.
    KeyError
        If ``stem`` is not a chapter notebook.
    """
    fn = _CHECKS[stem]
    fn(**{name: values[name] for name in parameter_names(stem)})
