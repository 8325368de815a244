"""The cost models of the chapters with size parameters: one section per chapter, with its constants.

Each ``estimate(P)`` gives a :class:`~balloonlqr.limits.bounds.Estimate` (one core's CPU seconds
and the peak bytes) of a run of the chapter with the parameters ``P``, by arithmetic alone; the
chapter's :class:`~balloonlqr.limits.bounds.Sizes` derives its bounds from it.

**How the constants were measured** (December 2026, at commit 17a52f4, on this class of
machine: 2 cores of an AMD EPYC, 24 GiB, shared with other work, load average 0.4 to 9): each
chapter's notebook code was executed in one process (the parameters cell, the overrides, then
every cell; ``OMP_NUM_THREADS=1``), timed with ``time.process_time()`` (one core's CPU seconds) and
``ru_maxrss`` (the peak); first with the defaults, then with one size parameter raised two to
twenty times.  A per-unit cost is the difference over the change.  Where a run was measured twice
the larger value is taken; every constant is then rounded up by about 10 %.  The loaded machine
makes CPU times vary by up to 30 % between repeats, which the budget's margin
(:data:`~balloonlqr.limits.bounds.CPU_SECONDS`, half of the hour) absorbs.
"""

from __future__ import annotations

import math

from .bounds import Estimate

__all__ = ["DYNAMICS", "SINGULAR_VALUES", "TIME_RESPONSES", "POINTING", "MONTE_CARLO", "POINTING_DESIGN",
           "dynamics", "singular_values", "time_responses", "pointing", "monte_carlo", "pointing_design"]

_MiB = 2**20


# -- 01_dynamics ------------------------------------------------------------------------------

#: Defaults: 11.6 s, 161 MB.  conservation_duration_s 1000 -> 4000 s: +24.9 s (8.3 ms per simulated
#: second of DOP853 at rtol 1e-12); friction_duration_s 300 -> 1200 s: +5.4 s (6.0 ms/s).  The runs keep
#: a fixed number of outputs, so the peak (161 MB in all three) does not grow with their length.
DYNAMICS = {"fixed_s": 2.0, "fixed_bytes": 200 * _MiB, "conservation_s_per_s": 9e-3, "friction_s_per_s": 7e-3}


def dynamics(P) -> Estimate:
    """The dynamics chapter: its two free-motion runs, per simulated second, and the rest."""
    c = DYNAMICS
    return Estimate(c["fixed_s"] + c["conservation_s_per_s"] * P.conservation_duration_s
                    + c["friction_s_per_s"] * P.friction_duration_s, c["fixed_bytes"])


# -- 04_singular_values -----------------------------------------------------------------------

#: Defaults: about 26 s, 221 MB.  n_omega 400 -> 2000 -> 20000: 18.1, 22.0, 56.3 s and 221, 223,
#: 290 MB (1.95 ms and 3.5 kB per frequency, of which 2.9 us per frequency and Eq. (46) map point:
#: eq46_map_stride 10 at n_omega 20000 took 5.8 s less); map_friction's points 51 -> 101: +2.8 s
#: (0.9 ms per map point, each an eigensolve of every certified loop); mu_points_per_decade 10 -> 40:
#: +11 s (52 ms per frequency of the μ bound).
SINGULAR_VALUES = {"fixed_s": 12.0, "fixed_bytes": 230 * _MiB, "omega_s": 1.7e-3, "omega_eq46_point_s": 3.2e-6,
                   "omega_bytes": 3.8e3, "map_point_s": 1.0e-3, "map_point_bytes": 2e3, "mu_omega_s": 0.058}


def singular_values(P) -> Estimate:
    """The singular-value chapter: per frequency, per map point (and Eq. (46) point), per μ frequency."""
    c = SINGULAR_VALUES
    nf, nk, stride = int(P.map_friction[2]), int(P.map_motor_constant[2]), max(int(P.eq46_map_stride), 1)
    eq46_points = math.ceil(nf / stride) * math.ceil(nk / stride)
    decades = math.log10(P.omega_max / P.omega_min) if 0 < P.omega_min < P.omega_max else 0.0
    mu_omega = decades * P.mu_points_per_decade + 1
    seconds = (c["fixed_s"] + P.n_omega * (c["omega_s"] + c["omega_eq46_point_s"] * eq46_points)
               + c["map_point_s"] * nf * nk + c["mu_omega_s"] * mu_omega)
    return Estimate(seconds, c["fixed_bytes"] + c["omega_bytes"] * P.n_omega + c["map_point_bytes"] * nf * nk)


# -- 05_time_responses ------------------------------------------------------------------------

#: Defaults (dt = 0.1 s): 5.0 s, 281 MB.  mimo_duration_s 300 -> 1200 and 6000 s: +4.1 and +29.6 s, +16 and
#: +109 MB (5.2 ms and 19 kB per simulated second over the chapter's MIMO runs, which it keeps);
#: siso_duration_s 400 -> 1600 s: +2.6 s, +15 MB (2.2 ms, 12 kB per second).  Per sample interval:
TIME_RESPONSES = {"fixed_s": 2.5, "fixed_bytes": 270 * _MiB, "mimo_interval_s": 5.7e-4, "mimo_interval_bytes": 2.1e3,
                  "siso_interval_s": 2.5e-4, "siso_interval_bytes": 1.3e3}

#: Length of the elevation run, s (the chapter's ``ELEVATION_T_FINAL``), costed as a decoupler-only run.
_ELEVATION_S = 30.0


def time_responses(P) -> Estimate:
    """The time-response chapter: its MIMO and decoupler-only runs per sample interval, and the rest."""
    c = TIME_RESPONSES
    mimo, siso = P.mimo_duration_s / P.dt, (P.siso_duration_s + _ELEVATION_S) / P.dt
    return Estimate(c["fixed_s"] + c["mimo_interval_s"] * mimo + c["siso_interval_s"] * siso,
                    c["fixed_bytes"] + c["mimo_interval_bytes"] * mimo + c["siso_interval_bytes"] * siso)


# -- 06_pointing_accuracy ---------------------------------------------------------------------

#: Defaults (dt = 0.1 s, 40 substeps): 38-46 s, 1221 MB.  hold_duration_s 3600 -> 7200 s: +30 and +34 s,
#: +897 MB (9.4 ms and 250 kB per second of the hold runs, all of them: holds, seed spread, budget,
#: improvements); substeps 40 -> 80: +26 s, +639 MB (so 71 % of that memory grows with the substeps,
#: and, taken whole, the time); dt 0.1 -> 0.05 s: as hold_duration_s doubled; slew_duration_s 600 -> 3600 s:
#: +7.8 s, +9 MB (2.6 ms, 3 kB per second); reference_duration_s 30 -> 90 s: +12.3 s (0.2 s per second of the
#: event-based solve_ivp reference).  The run-length terms scale with (0.1 s / dt) · (substeps / 40).
#: The envelope maps: 0.11 ms per second of each of their holds on one thread (the MIMO hour's 0.39 s), and
#: per seed the disturbance inputs of every substep (twice: the seed's setup and the batch's stack).
POINTING = {"fixed_s": 4.0, "fixed_bytes": 300 * _MiB, "hold_s_per_s": 1.05e-2, "hold_bytes_per_s": 2.75e5,
            "hold_bytes_substep_share": 0.71, "slew_s_per_s": 2.9e-3, "slew_bytes_per_s": 3.3e3,
            "reference_s_per_s": 0.22, "envelope_s_per_run_s": 1.1e-4, "envelope_bytes_per_seed_s": 1.3e4,
            "envelope_bytes_per_run_s": 2e2}


def pointing(P) -> Estimate:
    """The pointing chapter: its hold, slew and reference runs per simulated second, and the rest."""
    c = POINTING
    rate, sub = 0.1 / P.dt, P.substeps / 40
    mem = rate * (1 - c["hold_bytes_substep_share"] + c["hold_bytes_substep_share"] * sub)
    runs = 2 * P.envelope_seeds * len(P.envelope_amplitudes_deg) * (len(P.envelope_rates_deg_s)
                                                                    + len(P.envelope_coulomb_factors))
    seconds = c["fixed_s"] + rate * sub * (c["hold_s_per_s"] * P.hold_duration_s + c["slew_s_per_s"] * P.slew_duration_s
                                           + c["reference_s_per_s"] * P.reference_duration_s
                                           + c["envelope_s_per_run_s"] * runs * P.envelope_duration_s)
    envelope_bytes = rate * P.envelope_duration_s * (c["envelope_bytes_per_seed_s"] * sub * P.envelope_seeds
                                                     + c["envelope_bytes_per_run_s"] * runs)
    return Estimate(seconds, c["fixed_bytes"] + envelope_bytes + mem * (c["hold_bytes_per_s"] * P.hold_duration_s
                                                                        + c["slew_bytes_per_s"] * P.slew_duration_s))


# -- 07_monte_carlo ---------------------------------------------------------------------------

#: In-process (dt = 0.1 s, step_duration_s = 300 s, 20 frequencies per decade): 1000, 4000, 20000 samples
#: took 6.4, 17.4, 65.2 s (3.1 ms a sample) and peaked at 354, 359, 371 MB (1.3 kB a sample kept);
#: step_duration_s 1200 s: +5.4 s per 1000 samples (0.6 us per sample interval); 200 frequencies per decade:
#: +1.4 ms a sample (1.1 us per frequency); chunk_size 20000: +488 MB (25 kB per sample of the chunk
#: that runs); 40 holds of 360 s: +1.0 s, 4 of 7200 s: +3.7 s, +122 MB (up to 0.13 ms and 17 kB per
#: second of hold, 1.7 kB per interval, one hold at a time); SALib's Sobol design of 16 base samples:
#: 272 step runs in 0.71 s; a LocalCluster worker peaked at 361-362 MB.
MONTE_CARLO = {"fixed_s": 5.0, "fixed_bytes": 350 * _MiB, "sample_s": 1.3e-3, "sample_interval_s": 6.6e-7,
               "sample_omega_s": 1.2e-6, "sample_bytes": 1.5e3, "chunk_sample_bytes": 2.7e4,
               "hold_interval_s": 1.4e-5, "hold_interval_bytes": 1.9e3, "worker_bytes": 400 * _MiB,
               "client_interval_s": 4 * 6.6e-7, "client_interval_bytes": 1.2e3}

#: The decades of the Monte Carlo Eq. (46) grid (:data:`balloonlqr.studies.montecarlo.scenario.OMEGA_RANGE`).
_MC_DECADES = 13


def _varied(P) -> int:
    """How many parameters the samples vary: the default spec's, with ``distributions`` over them."""
    from ..studies import uncertainty as uq

    merged = {**uq.DEFAULT_SPEC, **dict(P.distributions)}
    return sum(v is not None for v in merged.values())


def monte_carlo(P) -> Estimate:
    """The Monte Carlo chapter: its step samples (samples, stress test, Sobol design), holds and the rest.

    With a ``tcp://`` or ``tls://`` scheduler the samples run on the cluster: what counts here is
    the memory of this machine, which gathers every sample's row, plus one task's.
    """
    c = MONTE_CARLO
    intervals = P.step_duration_s / P.dt
    sobol_base = max(P.sobol_base_samples, P.sobol_max_base_samples) if P.sobol_base_samples else 0
    steps = P.n_samples + P.stress_samples + sobol_base * (_varied(P) + 2)     # the doubling's worst case
    per_sample = c["sample_s"] + c["sample_interval_s"] * intervals + c["sample_omega_s"] * (
        _MC_DECADES * P.eq46_points_per_decade + 1)
    hold_intervals = P.sample_hold_duration_s / P.dt if P.hold_samples else 0.0
    task_bytes = (c["chunk_sample_bytes"] * min(P.chunk_size, max(P.n_samples, P.stress_samples))
                  + c["hold_interval_bytes"] * hold_intervals)
    client_bytes = c["fixed_bytes"] + c["sample_bytes"] * steps + c["client_interval_bytes"] * intervals
    client_s = c["fixed_s"] + c["client_interval_s"] * intervals
    if P.scheduler.startswith(("tcp://", "tls://")):
        return Estimate(client_s, client_bytes + task_bytes, cluster=True)
    workers = P.n_workers if P.scheduler == "local" else 0
    seconds = client_s + steps * per_sample + P.hold_samples * c["hold_interval_s"] * hold_intervals
    return Estimate(seconds, client_bytes + max(workers, 1) * task_bytes + workers * c["worker_bytes"])


# -- 08_pointing_design -----------------------------------------------------------------------------

#: Defaults (4 designs, 100 samples and 7 x 5 cells x 5 seeds of 300 s holds, dt = 0.1 s, 40 substeps), December
#: 2026 at this commit, two threads: 3.9 s (envelope) and 4.6 s (100 samples) of wall time per design, about
#: 0.13 ms (envelope, one batch) and 0.31 ms (a sample's own setup and run) of one core per simulated second;
#: the disk margins and the imports about 8 s.  Memory: the batch's disturbance inputs per seed and substep
#: (as the pointing chapter's envelope), and a sample's run while it is measured.
POINTING_DESIGN = {"fixed_s": 10.0, "fixed_bytes": 400 * _MiB, "envelope_s_per_run_s": 1.4e-4,
                   "sample_s_per_run_s": 3.4e-4, "envelope_bytes_per_seed_s": 1.3e4, "designs": 5, "backup_designs": 2}


def pointing_design(P) -> Estimate:
    """The design chapter: per design, its envelope map's and its samples' holds, per simulated second."""
    c = POINTING_DESIGN
    rate, sub = 0.1 / P.dt, P.substeps / 40
    cells = len(P.envelope_amplitudes_deg) * len(P.envelope_rates_deg_s) * P.envelope_seeds
    n = len
    limits = P.limits_seeds * (n(P.race_limits_amplitudes_deg) * n(P.race_limits_periods_s) * n(P.race_limits_rates_deg_s)
                               + n(P.ripple_race_rates_deg_s) * n(P.ripple_fractions)
                               + n(P.dither_search_amplitudes_A) * n(P.dither_search_frequencies_hz)
                               + c["backup_designs"] * n(P.backup_amplitudes_deg) * n(P.backup_rates_deg_s))
    seconds = c["fixed_s"] + rate * sub * P.design_hold_duration_s * (
        c["designs"] * (c["envelope_s_per_run_s"] * cells + c["sample_s_per_run_s"] * P.mc_samples)
        + (c["designs"] + 1) * c["sample_s_per_run_s"] * P.bound_samples        # + the race at the ripple's rate
        + c["envelope_s_per_run_s"] * limits)
    return Estimate(seconds, c["fixed_bytes"] + rate * sub * P.design_hold_duration_s * c["envelope_bytes_per_seed_s"]
                    * P.envelope_seeds)
