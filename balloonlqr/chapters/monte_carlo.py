"""Chapter 07, Monte Carlo robustness (beyond the paper: Sec. V's robustness question at scale).

:class:`Params` holds the chapter's parameters and their checks; :mod:`.monte_carlo_records` writes
``07_monte_carlo.json`` and the table of samples beside it.  The study itself is the notebook's calls into
:mod:`balloonlqr.studies.montecarlo` and :mod:`balloonlqr.studies.uncertainty`; its page is
:mod:`balloonlqr.book.pages.monte_carlo`.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import ClassVar

from ..design import loops, problem, study, synthesis
from ..model import dynamics
from ..model.params import BalloonParams
from ..sim import closed_loop as cl, discretize
from ..studies import montecarlo as mc, pointing, uncertainty as uq
from ..limits import costs
from .base import ParameterError, WeightParams, check_plant, param, plant_params
from ..limits.bounds import (COMMAND_NOTE, check_count, DT_NOTE, SEED_NOTE, Size, Sizes, check_command, check_design_models,
                     check_sample_rule)
from .monte_carlo_records import HOLD_STATISTICS, SAMPLES_SUFFIX, record, save, statistical_spec

__all__ = ["Params", "setup", "record", "save", "SAMPLES_SUFFIX", "HOLD_STATISTICS", "statistical_spec"]


# -- validators: the domain checks, as ``check(name, value)`` ---------------------------------


def _check_overshoot_ratio(name, value):
    pointing.check_positive("times the nominal overshoot")(name, value)
    if value < 1:
        raise ValueError(f"{name} = {value!r}: must be >= 1: the nominal plant itself must meet the overshoot "
                         "specification")


_RUN = study.RUN
#: The sample counts, run lengths and workers, and their bounds (:func:`balloonlqr.limits.costs.monte_carlo`),
#: higher on a cluster, where only this machine's memory counts.
SIZES = Sizes(costs.monte_carlo, tuple(Size(n) for n in ("n_samples", "hold_samples", "stress_samples"))
              + (Size("sobol_base_samples", powers_of_two=True), Size("sobol_max_base_samples", powers_of_two=True),
                 Size("step_duration_s", "s"), Size("sample_hold_duration_s", "s"),
                 Size("chunk_size"), Size("n_workers")),
              costs=("dt", "eq46_points_per_decade", "distributions", "scheduler"), keep=("scheduler",),
              contexts=(("in-process", {}), ("on a LocalCluster", {"scheduler": "local"}),
                        ("on a tcp:// or tls:// cluster", {"scheduler": "tcp://scheduler:8786"})))


@dataclass(frozen=True)
class Params(WeightParams):
    """The Monte Carlo chapter's parameters."""

    stem: ClassVar[str] = "07_monte_carlo"
    renamed: ClassVar[dict] = {"t_final": "step_duration_s", "hold_duration_s": "sample_hold_duration_s"}
    removed: ClassVar[dict] = {"progress": "balloonlqr run shows the chunks' progress itself (--no-progress hides it)"}
    coupled: ClassVar[dict] = {"hold_samples": lambda v: min(200, v["n_samples"])}
    n_samples: int = param(10000, "number of sampled plants", check=check_count(2, 10**9, "the number of sampled plants"),
                           limit=SIZES.note("n_samples"))
    seed: int = param(2026, "seed of the samples (numpy SeedSequence, one child per chunk; the stress test's "
                      "stream is SeedSequence([seed, 1]))", check=pointing.check_seed,
                      limit=SEED_NOTE)
    chunk_size: int = param(500, "samples per chunk, the unit of work of a Dask task, and part of the seed (each "
                            "chunk draws from its own stream): results depend on it, not on the scheduler", check=check_count(1, 10**6, "samples per chunk, the unit of work of a "
                                                                   "Dask task"), limit=SIZES.note("chunk_size"))
    scheduler: str = param("none", '"none" (in-process), "local" (a LocalCluster) or a Dask scheduler\'s '
                           'address, "tcp://host:8786"', check=mc.check_scheduler)
    n_workers: int = param(2, 'processes of the LocalCluster (scheduler "local")',
                           check=check_count(1, 1024, "processes of the LocalCluster"), limit=SIZES.note("n_workers"))
    distributions: dict = param({}, "distributions that replace the defaults, e.g. {K_D: {dist: normal, sd: "
                                "0.05}}; null fixes one")
    back_emf_tied: bool = param(True, "each back-emf constant follows its motor constant (one magnet flux sets "
                                "both)")
    loop: str = param("mimo", 'azimuth loop: "mimo" (Fig. 6) or "siso" (the decoupler-only loop, Fig. 8)',
                      choices=cl.AZIMUTH_LOOPS)
    step_duration_s: float = param(_RUN["t_final"], "length of the step runs (Fig. 6)", unit="s",
                                   check=dynamics.check_t_final, limit=SIZES.note("step_duration_s"))
    dt: float = param(_RUN["dt"], "controller sample interval (Table 2)", unit="s", check=problem.check_dt,
                      limit=DT_NOTE)
    command_deg: float = param(_RUN["command_deg"], "azimuth step command (Sec. V)", unit="deg", check=check_command,
                               limit=COMMAND_NOTE)
    flywheel_rpm: float = param(_RUN["flywheel_rpm"], "flywheel speed, commanded and initial (Sec. V)",
                                unit="rpm", check=cl.check_finite)
    command_entry: str = param(_RUN["command_entry"], '"error" (the step enters the P term too) or "integral" '
                               '(I-PD)', check=cl.check_command_entry)
    drive: str = param(_RUN["drive"], '"voltage" (Table 2\'s gains as voltage rates) or "current" (ideal '
                       'current amplifiers)', check=cl.check_drive)
    overshoot_limit_ratio: float = param(2.0, "overshoot specification: at most this times the overshoot "
                                         "of the population's median plant", check=_check_overshoot_ratio)
    voltage_limit_V: float = param(pointing.PointingConfig().voltage_limit_V, "amplifier limit, +-V (pointing "
                                   "chapter)", check=pointing.check_positive("the amplifier limit, V"))
    hold_samples: int = param(200, "samples that also run the pointing hold, evenly spread (0: none)",
                              check=check_count(0, 10**9, "samples that also run the pointing hold"),
                              limit=lambda cls: f"default min(200, n_samples), at most n_samples; "
                                                f"{SIZES.note('hold_samples')(cls)}")
    sample_hold_duration_s: float = param(360.0, "length of each sample's pointing hold (statistics after the first "
                                          "60 s)", unit="s",
                                          check=pointing.check_positive("the length of the pointing hold, s"),
                                          limit=SIZES.note("sample_hold_duration_s"))
    hold_seed: int = param(2026, "seed of the hold's noise, the same for every sample", check=pointing.check_seed,
                           limit=SEED_NOTE)
    stress_samples: int = param(2000, "samples of the stress test (0: none)",
                                check=check_count(0, 10**9, "samples of the stress test; 0: none"),
                                limit=SIZES.note("stress_samples"))
    stress_distributions: dict = param(dict(uq.STRESS_DISTRIBUTIONS), "the stress test's changes to the spec")
    sobol_base_samples: int = param(128, "first base of SALib's Sobol design (base * (d + 2) step runs), doubled "
                                    "until the ranking has converged; 0 skips the sensitivity",
                                    check=mc.check_base_samples, limit=SIZES.note("sobol_base_samples"))
    sobol_max_base_samples: int = param(2048, "largest base the doubling may reach (not converged there: said so)",
                                        check=mc.check_base_samples, limit=SIZES.note("sobol_max_base_samples"))
    eq46_points_per_decade: int = param(20, "frequencies per decade of the Eq. (46) test",
                                        check=check_count(5, 1000, "frequencies per decade of the Eq. (46) test"))
    loop_model: str = param("motor", 'design model of the Eq. (46) test and μ: "design", "motor" or '
                            '"design_gains_on_motor"', choices=loops.LOOP_MODELS)
    plant: dict = param({}, "overrides of Table 1 values by field name: the nominal plant the factors multiply",
                        check=check_plant)

    def validate(self) -> None:
        SIZES.check(self)
        params = plant_params(self)
        if self.hold_samples > self.n_samples:
            check_count(0, self.n_samples, "samples that also run the pointing hold; at most n_samples")(
                "hold_samples", self.hold_samples)
        if self.sobol_base_samples and self.sobol_max_base_samples < self.sobol_base_samples:
            raise ValueError(f"sobol_max_base_samples = {self.sobol_max_base_samples}: must be at least "
                             f"sobol_base_samples = {self.sobol_base_samples}")
        discretize.check_multiple("step_duration_s", self.step_duration_s, self.dt)
        if self.hold_samples:
            pointing.check_hold_length("sample_hold_duration_s", self.sample_hold_duration_s)
        discretize.check_multiple("sample_hold_duration_s", self.sample_hold_duration_s, self.dt)
        self.spec(params)
        self.stress_spec(params)
        synthesis.check_loop_weights(params, self.weights, self.dt)
        check_sample_rule(params, self.weights, self.dt)
        check_design_models(params, self.plant, {self.loop: self.weights[self.loop]}, motor=(True,))

    def spec(self, params: BalloonParams) -> uq.Spec:
        """The samples' distributions: the defaults with ``distributions`` over them."""
        return uq.parse_spec(self.distributions, back_emf_tied=self.back_emf_tied, nominal=params)

    def stress_spec(self, params: BalloonParams) -> uq.Spec:
        """The stress test's distributions: ``stress_distributions`` over :meth:`spec`'s."""
        try:
            return uq.parse_spec({**self.distributions, **self.stress_distributions},
                                 back_emf_tied=self.back_emf_tied, nominal=params)
        except ValueError as exc:
            raise ParameterError(f"stress_distributions (over distributions): {exc}") from None


def setup(P: Params) -> SimpleNamespace:
    """The study's nominal inputs (``params``, ``spec``, ``design``) from ``P``, as the notebook builds them
    (kept for ``tests/test_stability.py``)."""
    params = plant_params(P)
    return SimpleNamespace(params=params, spec=P.spec(params),
                           design=mc.nominal_design(params, P.weights, P.loop, P.dt, P.loop_model))
