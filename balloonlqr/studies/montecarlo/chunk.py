"""The work of one chunk: draw its samples, fly them, and measure every figure of each.

For every sample of a chunk (:func:`run_chunk`):

* **the Fig. 6 step** (sampled controller, nonlinear plant with motors),
  measured on the fly by :func:`balloonlqr.sim.mcengine.step_batch`;
* **linearised stability** of that sampled loop: the growth rate
  ``max ln|λ| / Δt`` of its one-interval map (``stable`` below the scenario's
  tolerance, see :func:`balloonlqr.sim.mcengine.growth_rate`), and of the
  robustness chapter's continuous loop ``A* − B* K`` (its ``loop_model``, with
  that loop's continuous LQR gain: ``design_stable``,
  :func:`balloonlqr.design.stability.closed_loop_max_real`), which is what
  Eq. (46) and μ speak about;
* **the Eq. (46) test** on that continuous loop, with the sample's plant as the
  perturbed one (:func:`balloonlqr.design.stability.eq46_plant_gaps`);
* the largest relative change of the friction coefficients and motor
  constants (:func:`mu_variation`), to be compared with the box that μ certifies;
* for the samples that :func:`holds` picks, **the pointing hold** of the
  pointing chapter with all its error sources (rms and peak error).

**One BLAS thread.**  OpenBLAS orders the sums of a LAPACK solve differently
with one thread than with two: the Padé step of ``scipy.linalg.expm`` (the
engine's step matrices) then differs in its last bit, which the 3000 steps of
a run carry to 1e-13 of the IAE and the split Jordan block of the neutral
modes to 4e-10 /s of the growth rate.  Dask's workers run OpenBLAS with one
thread, the notebook's process with one per core, so every chunk is computed
with one BLAS thread (``threadpoolctl``) wherever it runs: the results are then
the same on any scheduler and any number of cores.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from threadpoolctl import threadpool_limits

from ...design import stability
from ...model.params import BalloonParams
from ...sim import engine, mcengine
from .. import pointing
from ..uncertainty import Spec, factors, params_from_factors
from .scenario import Design, Scenario, azimuth_loop

__all__ = ["ChunkTask", "holds", "mu_variation", "run_chunk"]


@dataclass(frozen=True)
class ChunkTask:
    """One chunk: its index, first sample, size, and everything its samples need.

    ``seed`` draws the chunk's points of the unit cube, unless ``u`` gives
    them (SALib's Sobol design); ``full`` False measures the step and its
    linearised stability only; ``threads`` sets numba's thread count (one per
    Dask worker).
    """

    index: int
    start: int
    n: int
    seed: np.random.SeedSequence | None
    spec: Spec
    scenario: Scenario
    nominal: BalloonParams
    design: Design
    u: np.ndarray | None = None
    full: bool = True
    threads: int | None = None


def mu_variation(spec: Spec, F: np.ndarray, loop: str) -> np.ndarray:
    """Largest ``|relative change|`` of the friction coefficients and motor constants of the loop's motors.

    ``F`` (n, d) holds the factors of the spec's parameters; a sample is inside
    the box ``±k`` of μ when this is below ``k``.
    """
    motors = ("D", "W") if loop == "mimo" else ("D",)
    names = {f"{k}_{m}" for k in ("mu", "K") for m in motors}
    cols = [i for i, n in enumerate(spec.names) if n in names]
    if not cols:
        return np.zeros(F.shape[0])
    return np.max(np.abs(F[:, cols] - 1.0), axis=1)


def holds(g: int, h: int, n: int) -> bool:
    """Whether sample ``g`` of ``n`` runs the hold when ``h`` do: ``g = ⌊k n / h⌋`` for some integer k."""
    return h > 0 and -(-g * h // n) * n < (g + 1) * h


def _hold(scenario: Scenario, plants, indices, K) -> tuple[np.ndarray, np.ndarray]:
    """The pointing hold's rms and peak error (arcsec) of the samples that :func:`holds` picks, NaN elsewhere."""
    rms = np.full(len(plants), np.nan)
    peak = np.full(len(plants), np.nan)
    for i, (p, g) in enumerate(zip(plants, indices)):
        if not holds(int(g), scenario.hold_samples, scenario.n_samples):
            continue
        s = pointing.setup(scenario.hold_loop, p, K, duration_s=scenario.hold_duration_s, seed=scenario.hold_seed,
                           dt=scenario.dt, flywheel_rpm=scenario.flywheel_rpm, command_deg=scenario.command_deg,
                           command_entry=scenario.command_entry)
        try:
            m = pointing.hold_metrics(pointing.run(s))
        except engine.SimulationError:
            rms[i] = peak[i] = np.inf
            continue
        rms[i], peak[i] = m["rms_error_arcsec"], m["peak_error_arcsec"]
    return rms, peak


def _parameter_columns(spec: Spec, plants) -> dict:
    """One column per varied parameter, and per back-emf constant that follows one, in its units."""
    names = list(spec.names)
    if spec.back_emf_tied:
        names += [f"Kb_{n[2:]}" for n in spec.names if n in ("K_D", "K_W", "K_E")]
    return {n: np.array([getattr(p, n) for p in plants]) for n in names}


def run_chunk(task: ChunkTask) -> dict:
    """Draw a chunk's samples (or take ``task.u``) and measure them; columns as arrays.

    Returns
    -------
    dict
        ``sample`` (global index), one column per varied parameter and per
        back-emf constant that follows one (the values, in the parameter's
        units), the step figures of :data:`balloonlqr.sim.mcengine.METRICS`,
        ``growth_rate_per_s`` and ``stable``; with ``task.full`` also
        ``design_max_real``, ``design_stable``, ``eq46_gap_db``,
        ``eq46_certified``, ``mu_variation``, ``hold_rms_arcsec`` and
        ``hold_peak_arcsec`` (NaN for samples without a hold).
    """
    if task.threads is not None:
        numba.set_num_threads(task.threads)
    with threadpool_limits(limits=1, user_api="blas"):
        return _measure(task)


def _measure(task: ChunkTask) -> dict:
    sc, spec = task.scenario, task.spec
    u = task.u if task.u is not None else np.random.default_rng(task.seed).random((task.n, len(spec.names)))
    F = factors(spec, u)
    plants = params_from_factors(spec, F, task.nominal)
    cols: dict = {"sample": np.arange(task.start, task.start + task.n), **_parameter_columns(spec, plants)}
    lp = azimuth_loop(sc, plants, task.design.K_discrete)
    cols.update(mcengine.step_batch(lp, sc.t_final, sc.dt, substeps=sc.substeps))
    for key in ("settling_time_s", "settling_time_5pct_s"):
        cols[key] = np.round(cols[key], 9)              # sample times, without k·Δt's last-bit noise
    cols["stable"] = cols["growth_rate_per_s"] < sc.growth_tolerance_per_s
    if task.full:
        lt = task.design.loop_transfer
        cols["design_max_real"] = stability.closed_loop_max_real(lt, plants)
        cols["design_stable"] = cols["design_max_real"] < 0
        cols["eq46_gap_db"] = stability.eq46_plant_gaps(lt, plants, np.asarray(sc.omega))
        cols["eq46_certified"] = cols["eq46_gap_db"] > 0
        cols["mu_variation"] = mu_variation(spec, F, sc.loop)
        cols["hold_rms_arcsec"], cols["hold_peak_arcsec"] = _hold(sc, plants, cols["sample"],
                                                                  task.design.K_discrete)
    return cols
