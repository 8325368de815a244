"""Chapter 06, pointing accuracy with every nonlinearity (the paper's Sec. VI question).

:class:`Params` holds its parameters (the error sources' magnitudes take
:class:`~balloonlqr.studies.pointing.PointingConfig`'s defaults); the notebook runs the study
(:mod:`balloonlqr.studies.pointing`), :mod:`balloonlqr.book.pages.pointing_accuracy` shows it, and :func:`record`
builds ``06_pointing_accuracy.json`` (bounds and tolerances: :mod:`.pointing_records`).
"""

from __future__ import annotations

import dataclasses
from functools import partial
from types import SimpleNamespace
from typing import ClassVar

from ..book import results
from ..design import problem, study, synthesis
from ..sim import closed_loop, discretize
from ..studies import pointing as pt
from ..studies.pointing import envelope as pe
from ..limits import costs
from . import pointing_records as rec
from .base import WeightParams, check_plant, param, plant_params
from ..limits.bounds import COMMAND_NOTE, DT_NOTE, SEED_NOTE, Size, Sizes, check_command, check_sample_rule

__all__ = ["Params", "record", "save", "start"]

_CFG, _RUN = pt.PointingConfig(), study.RUN
#: The run lengths and substeps, their bounds (:func:`balloonlqr.limits.costs.pointing`); dt sets their cost too.
SIZES = Sizes(costs.pointing, (Size("hold_duration_s", "s"), Size("slew_duration_s", "s"), Size("reference_duration_s", "s"),
                               Size("substeps"), Size("envelope_duration_s", "s"), Size("envelope_seeds")),
              costs=("dt", "envelope_amplitudes_deg", "envelope_rates_deg_s", "envelope_coulomb_factors"))


def _config(name: str, help: str):
    """A parameter that is a :class:`~balloonlqr.studies.pointing.PointingConfig` field: its default, unit
    (:data:`~balloonlqr.studies.pointing.CONFIG_NOTES`) and check are the study's."""
    return param(getattr(_CFG, name), help, unit=pt.CONFIG_NOTES[name][1], check=pt.check_config_field)


@dataclasses.dataclass(frozen=True)
class Params(WeightParams):
    """The pointing chapter's parameters."""

    stem: ClassVar[str] = "06_pointing_accuracy"
    renamed: ClassVar[dict] = {"duration_s": "hold_duration_s", "reference_s": "reference_duration_s"}
    sources: list[str] = param(list(pt.SOURCES), "error sources switched on; [] is the ideal loop",
                               check=pt.check_sources)
    hold_duration_s: float = param(3600.0, f"length of the hold runs (statistics after the first {pt.HOLD_WINDOW_S:g} s)",
                              unit="s", check=pt.check_hold_length, limit=SIZES.note("hold_duration_s"))
    slew_duration_s: float = param(600.0, "length of the slew runs (the Fig. 6 step, then a hold)", unit="s",
                                   check=pt.check_positive("the length of the slews, s"),
                                   limit=SIZES.note("slew_duration_s"))
    seed: int = param(2026, "seed of all the noise (numpy SeedSequence)", check=pt.check_seed, limit=SEED_NOTE)
    substeps: int = param(40, "engine substeps per sample interval", check=pt.check_substeps,
                          limit=SIZES.note("substeps"))
    reference_duration_s: float = param(30.0, "length of the check against the event-based solve_ivp reference", unit="s",
                               check=pt.check_positive("the length of the reference check, s"),
                               limit=SIZES.note("reference_duration_s"))
    dt: float = param(_RUN["dt"], "controller sample interval (Table 2)", unit="s",
                      check=partial(problem.check_dt, what="the controller sample interval, s"), limit=DT_NOTE)
    command_deg: float = param(_RUN["command_deg"], "the slew's step (Fig. 6)", unit="deg", check=check_command,
                               limit=COMMAND_NOTE)
    flywheel_rpm: float = param(_RUN["flywheel_rpm"], "flywheel speed, commanded and initial (Sec. V)", unit="rpm",
                                check=closed_loop.check_finite)
    coulomb_D: float = _config("coulomb_D", "decoupler bearing's kinetic dry friction")
    coulomb_W: float = _config("coulomb_W", "flywheel bearing's kinetic dry friction")
    coulomb_E: float = _config("coulomb_E", "elevation bearing's kinetic dry friction")
    static_ratio: float = _config("static_ratio", "breakaway over kinetic friction")
    stribeck_deg_s: float = _config("stribeck_deg_s", "Stribeck velocity")
    voltage_limit_V: float = _config("voltage_limit_V", "amplifier output limit, ±")
    current_limit_D_A: float = _config("current_limit_D_A", "decoupler amplifier current limit, ±")
    current_limit_W_A: float = _config("current_limit_W_A", "flywheel amplifier current limit, ±")
    current_limit_E_A: float = _config("current_limit_E_A", "elevation amplifier current limit, ±")
    antiwindup: bool = _config("antiwindup", "back-calculation anti-windup of the integrators")
    antiwindup_tracking_s: float = _config("antiwindup_tracking_s", "its tracking time")
    azimuth_noise_arcsec: float = _config("azimuth_noise_arcsec", "azimuth sensor noise, rms per sample")
    elevation_noise_arcsec: float = _config("elevation_noise_arcsec", "elevation encoder noise, rms per sample")
    gyro_noise_deg_s: float = _config("gyro_noise_deg_s", "rate gyro noise, rms per sample")
    tach_noise_rpm: float = _config("tach_noise_rpm", "tachometer noise, rms per sample")
    azimuth_lsb_arcsec: float = _config("azimuth_lsb_arcsec", "azimuth sensor quantisation step (16 bits)")
    elevation_lsb_arcsec: float = _config("elevation_lsb_arcsec", "elevation encoder quantisation step (16 bits)")
    gyro_lsb_deg_s: float = _config("gyro_lsb_deg_s", "rate gyro quantisation step (12 bits over ±5 deg/s)")
    tach_lsb_rpm: float = _config("tach_lsb_rpm", "tachometer quantisation step")
    balloon_rate_deg_s: float = _config("balloon_rate_deg_s", "balloon's steady turn rate (EBEX 2013: 0.2-0.6)")
    wind_torque_rms: float = _config("wind_torque_rms", "rms wind torque on the balloon (random_walk only)")
    wind_correlation_s: float = _config("wind_correlation_s", "its correlation time")
    balloon_rate_model: str = _config("balloon_rate_model", "how the wind moves the balloon's rate (or random_walk)")
    balloon_rate_sigma_deg_s: float = _config("balloon_rate_sigma_deg_s", "its standard deviation (Gauss-Markov)")
    balloon_rate_correlation_s: float = _config("balloon_rate_correlation_s", "its correlation time (Gauss-Markov)")
    torsion_amplitude_deg: float = _config("torsion_amplitude_deg", "flight-train torsion amplitude (a guess; EBEX 2013, "
                                           "a free payload: tens of degrees)")
    torsion_period_s: float = _config("torsion_period_s", "flight-train torsion period (EBEX 2013: 79 ± 12 s "
                                      "observed, 58 s modelled)")
    torsion_model: str = _config("torsion_model", "the torsion as a prescribed twist (or mode: released)")
    feedforward_deadband_deg_s: float = _config("feedforward_deadband_deg_s", "rate below which the friction "
                                                "feed-forward counts a bearing as stuck")
    encoder_bits: int = _config("encoder_bits", "the bearing encoder the feed-forward reads")
    friction_ripple: float = _config("friction_ripple", "every bearing's friction T (1 + ε sin(k θ + φ)) around its "
                                     "revolution θ, ε (0: constant)")
    friction_ripple_harmonic: int = _config("friction_ripple_harmonic", "the ripple's cycles per revolution k")
    friction_estimate_errors: list[float] = param([0.5, 0.8, 1.0, 1.2], "the feed-forward's friction estimate over "
                                                  "the true T_C, each run", check=pe.check_axis)
    envelope_amplitudes_deg: list[float] = param([0.0, 2.0, 4.0, 5.0, 8.0, 15.0, 30.0], "torsion amplitudes of the "
                                                 "envelope maps", unit="deg", check=partial(pe.check_axis, closed=True))
    envelope_rates_deg_s: list[float] = param([0.1, 0.2, 0.4, 0.6, 0.8], "balloon rates of the first envelope map",
                                              unit="deg/s", check=pe.check_axis)
    envelope_coulomb_factors: list[float] = param([0.25, 0.5, 1.0, 2.0, 3.0], "factors on every Coulomb torque of the "
                                                  "second envelope map", check=pe.check_axis)
    envelope_seeds: int = param(5, "seeds per cell of the envelope maps (spawned from seed); the yield is over them",
                                check=pe.check_envelope_seeds, limit=SIZES.note("envelope_seeds"))
    envelope_duration_s: float = param(300.0, "length of each envelope hold", unit="s", check=pt.check_hold_length,
                                       limit=SIZES.note("envelope_duration_s"))
    envelope_wind: bool = param(False, "wind in the envelope maps (False: each cell's balloon keeps its rate)")
    plant: dict = param({}, "Table 1 / assumed-parameter overrides, e.g. {k_BD: 5.34}", check=check_plant)

    @property
    def config(self) -> pt.PointingConfig:
        """The magnitudes of the error sources."""
        return pt.PointingConfig(**{f.name: getattr(self, f.name) for f in dataclasses.fields(pt.PointingConfig)})

    @property
    def run_settings(self) -> dict:
        """The settings every run shares (keywords of :func:`balloonlqr.studies.pointing.setup`)."""
        return dict(config=self.config, seed=self.seed, dt=self.dt, substeps=self.substeps,
                    flywheel_rpm=self.flywheel_rpm, command_deg=self.command_deg)

    @property
    def envelope_sources(self) -> list:
        """The envelope's sources: the chapter's, without the wind unless ``envelope_wind`` (the wind moves the
        balloon's rate, the first map's axis)."""
        return [s for s in self.sources if self.envelope_wind or s != "wind"]

    def validate(self) -> None:
        """The runs are within their bounds, the plant exists, every run holds whole sample intervals, and
        the designs exist at a ``dt`` the closed loops allow."""
        SIZES.check(self)
        params = plant_params(self)
        for name, what in (("hold_duration_s", "the hold runs"), ("slew_duration_s", "the slews"),
                           ("reference_duration_s", "the reference check")):
            try:
                discretize.check_multiple(name, getattr(self, name), self.dt)
            except ValueError as exc:
                raise ValueError(f"{exc} ({what})") from None
        synthesis.check_loop_weights(params, self.weights, self.dt)
        check_sample_rule(params, self.weights, self.dt)


def record(P: Params, params, *, modes, budget, slew, windup, noise_levels, improvements, check, spread,
           torsion, envelope, disturbances=None) -> dict:
    """The results record of ``06_pointing_accuracy.json``, the round-off-sized statistics as bounds
    (``disturbances``: the section's ``torsion``, ``balloon``, ``feedforward`` and ``boundary_deg``, or None)."""
    dist = disturbances
    out = {
        "modes": {loop: {k: v for k, v in m.items() if k != "stick_events"}
                  | {"stick_slip": {b: bool(k) for b, k in m["stick_events"].items()}} for loop, m in modes.items()},
        "error_budget": rec.budget_records(budget, P.sources),
        "slew": slew, "windup": windup, "noise_levels": noise_levels,
        "improvements": {name: {m: {k: v[m][k] for k in ("rms_error_arcsec", "peak_error_arcsec", "meets_0p1_deg")}
                                for m in pt.LOOPS} for name, v in improvements.items()},
        "verdict": pt.verdict(modes),
        "stiction_check": {**check, "holding_drift_rad": {k: results.below(v, rec.DRIFT_BOUND_RAD)
                                                          for k, v in check["holding_drift_rad"].items()}},
        "torsion": torsion, "seed_spread": spread,
        **rec.envelope_records(P, envelope),
        **(rec.disturbance_records(dist) if dist else {}),
        "statistical": rec.statistical_spec(rec.yield_tolerance(envelope), [rec.feedforward_group(
            dist["feedforward"]["roundoff_spread"])] if dist else ()),
        "parameters": {"notebook": P.record(), "plant": params.as_dict()},
    }
    return rec.bounded(out)


def save(P: Params, record: dict, directory=".") -> None:
    """Write ``06_pointing_accuracy.json`` into ``directory``."""
    print(f"wrote {results.save(P.stem, record, directory).name}")


def start(P: Params) -> SimpleNamespace:
    """The chapter's plant, the discrete (ZOH) gains of its loops and its run settings (for the benchmarks)."""
    params = plant_params(P)
    return SimpleNamespace(P=P, params=params, gains=pt.loop_gains(params, P.weights, P.dt), common=P.run_settings)
