"""Monte Carlo robustness: how often the nominal design meets its specifications over what is not known.

The controller is designed once, on the nominal plant (Table 2's weights);
the plants it flies are drawn from the distributions of
:mod:`balloonlqr.studies.uncertainty`.  The rooms:

* :mod:`~.scenario`: what every sample flies (:class:`Scenario`, the nominal
  :class:`Design`), and what the nominal plant gives (its step, its neutral
  modes, the boxes that μ and the eigenvalues certify around it);
* :mod:`~.chunk`: the work of one chunk of samples: the Fig. 6 step streamed by
  the compiled engine, the linearised stability of the sampled loop and of the
  continuous loop, the Eq. (46) test, the pointing hold;
* :mod:`~.scheduling`: chunks and their seeds, run in-process, on a
  ``LocalCluster`` or on any Dask scheduler with identical results;
* :mod:`~.analysis`: yields with Clopper-Pearson intervals, stable against
  certified, the worst samples;
* :mod:`~.sensitivity`: Sobol indices (SALib).

The chapter (`notebooks/07_monte_carlo.ipynb`) calls these in its cells; its tables, figures and verdict are
formatted by :mod:`balloonlqr.book.pages.monte_carlo`, its results file by :mod:`balloonlqr.chapters.monte_carlo`.
"""

from .analysis import (CONFIDENCE, SPECIFICATIONS, WORST_COLUMNS, binomial_ci, hold_summary, pass_columns,
                       peak_drive, settling_split, summarise, torsion_periods, with_factors, worst_samples)
from .chunk import ChunkTask, holds, mu_variation, run_chunk
from .scenario import (GROWTH_TOLERANCE_PER_S, NEUTRAL_RATE_PER_S, OMEGA_RANGE, OMEGA_LIMIT, Design, Scenario, azimuth_loop,
                       certificate_grid, population_median,
                       eq46_omega, mu_boxes, neutral_modes, nominal_design, nominal_step, rerun)
from .scheduling import MAIN_STREAM, SCHEDULERS, STRESS_STREAM, check_scheduler, chunk_seeds, chunk_tasks, map_chunks, run_study, run_tasks
from .sensitivity import (JUMP_METRICS, SENSITIVITY_METRICS, check_base_samples, convergence_check, metric_values,
                          sensitivity)

__all__ = [
    "GROWTH_TOLERANCE_PER_S", "NEUTRAL_RATE_PER_S", "OMEGA_RANGE", "OMEGA_LIMIT", "certificate_grid", "population_median", "Scenario", "Design", "eq46_omega",
    "azimuth_loop", "nominal_design", "nominal_step", "mu_boxes", "neutral_modes", "rerun",
    "ChunkTask", "holds", "mu_variation", "run_chunk",
    "SCHEDULERS", "check_scheduler", "chunk_seeds", "chunk_tasks", "map_chunks", "run_tasks", "run_study",
    "SPECIFICATIONS", "CONFIDENCE", "WORST_COLUMNS", "peak_drive", "binomial_ci", "pass_columns", "summarise",
    "worst_samples", "with_factors", "hold_summary", "settling_split", "torsion_periods",
    "SENSITIVITY_METRICS", "JUMP_METRICS", "convergence_check", "MAIN_STREAM", "STRESS_STREAM", "check_base_samples", "metric_values", "sensitivity",
]
