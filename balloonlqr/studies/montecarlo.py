"""Monte Carlo robustness: how often the nominal design meets its specifications over what is not known.

The controller is designed once, on the nominal plant (Table 2's weights);
the plants it flies are drawn from the distributions of
:mod:`balloonlqr.studies.uncertainty`.  For every sample:

* **the Fig. 6 step** (sampled controller, nonlinear plant with motors),
  measured on the fly by :func:`balloonlqr.sim.mcengine.step_batch`;
* **linearised stability** of that sampled loop: the growth rate
  ``max ln|λ| / Δt`` of its one-interval map (``stable`` below
  :data:`GROWTH_TOLERANCE_PER_S`, see :func:`balloonlqr.sim.mcengine.growth_rate`),
  and of the robustness chapter's continuous loop ``A* − B* K`` (its
  ``loop_model``, with that loop's continuous LQR gain: ``design_stable``),
  which is what Eq. (46) and μ speak about;
* **the Eq. (46) test** on the design model with motors (the robustness
  chapter's default loop), with the sample's plant as the perturbed one
  (:func:`eq46_gaps`);
* the largest relative change of the friction coefficients and motor
  constants, to be compared with the box that μ certifies;
* for ``hold_samples`` of the samples, evenly spread, **the pointing hold** of
  the pointing chapter with all its error sources (rms and peak error).

**Chunks and seeds.**  The samples are cut into chunks of ``chunk_size``;
chunk i draws its points of the unit cube from the i-th child of
``numpy.random.SeedSequence(seed).spawn``.  What a chunk computes depends
only on its index, so the results are the same whichever scheduler runs the
chunks and however many workers it has (:func:`run_study`).
"""

from __future__ import annotations

import math
import os
import re
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numba
import numpy as np
import pandas as pd
from SALib.analyze import sobol as sobol_analyze
from SALib.sample import sobol as sobol_sample
from scipy import stats

from tqdm import tqdm

from ..design import loops, robustness as rb, stability, synthesis
from ..sim import mcengine, simulate as sm
from ..model import design_models as models
from . import pointing
from ..book import report
from ..design.loops import LoopTransfer
from ..model.params import BalloonParams
from .uncertainty import Spec, factors, params_from_factors

__all__ = ["Scenario", "Design", "SPECIFICATIONS", "GROWTH_TOLERANCE_PER_S", "CONFIDENCE", "SENSITIVITY_METRICS",
           "SCHEDULERS", "check_scheduler", "chunk_seeds", "eq46_gaps", "run_chunk", "run_study",
           "summarise", "binomial_ci", "sensitivity", "worst_samples", "SAMPLES_SUFFIX", "write_samples",
           "OMEGA_RANGE", "eq46_omega", "nominal_design", "nominal_step", "mu_boxes", "growth_record",
           "yield_table", "certification_table", "worst_table", "sensitivity_table", "HOLD_STATISTICS",
           "statistical_spec", "hold_summary", "verdict_text", "with_factors", "chapter_results", "pass_columns",
           "metric_values", "design_max_real", "rerun", "stress_record", "neutral_modes", "settling_split",
           "NEUTRAL_RATE_PER_S", "torsion_periods", "holds", "ecdf_panels", "settling_text"]

#: Growth rate (1/s) below which a mode of the sampled loop counts as not growing.  The loop has
#: neutral modes that no feedback reaches (:func:`neutral_modes`): the flywheel's angle, on which
#: nothing depends, and the balloon turning together with the decoupler body.  No external torque
#: acts, so the total angular momentum is conserved and that rotation is a double eigenvalue at 1
#: (a Jordan block), which floating point splits into 1 ± O(√ε): rates of order 1e-7/s either
#: side of 0.  An instability the controller causes grows at 1e-3/s or faster.
GROWTH_TOLERANCE_PER_S = 1e-5

#: Growth rates below this (1/s) in magnitude are counted as neutral by :func:`neutral_modes`.
NEUTRAL_RATE_PER_S = 1e-6

#: The specifications of the yield, in the order of the chapter's table.
SPECIFICATIONS = ("stable", "overshoot", "settled", "voltage", "all_step", "pointing")

#: Confidence level of the yields' intervals (Clopper-Pearson).
CONFIDENCE = 0.95

#: Metrics whose global sensitivity is measured (Sobol indices).
SENSITIVITY_METRICS = ("overshoot_deg", "settling_time_s", "max_abs_voltage", "flywheel_range_rpm")

#: Accepted ``scheduler`` values besides a Dask scheduler address.
SCHEDULERS = ("none", "local")

#: Suffix of the per-sample table written beside the results JSON.
SAMPLES_SUFFIX = "_samples.parquet"


def check_scheduler(scheduler) -> str:
    """``"none"``, ``"local"`` or a Dask scheduler address (``tcp://host:port``, ``tls://host:port``)."""
    if isinstance(scheduler, str) and (scheduler in SCHEDULERS or
                                       re.fullmatch(r"(tcp|tls)://[^\s:/]+:\d{1,5}", scheduler)):
        return scheduler
    raise ValueError(f"scheduler = {scheduler!r}: must be 'none' (in-process), 'local' (a LocalCluster) or "
                     "the address of a Dask scheduler, e.g. 'tcp://10.0.0.5:8786'")


@dataclass(frozen=True)
class Scenario:
    """What each sample runs, and the specifications it is judged by.

    Attributes
    ----------
    loop : {"mimo", "siso"}
        The azimuth loop (Fig. 6 or Fig. 8).
    t_final, dt, substeps : float, float, int
        The step run: length, controller interval, engine steps per interval.
    command_deg, flywheel_rpm : float
        The step and the flywheel speed (Sec. V).
    command_entry, drive : str
        As in the time-response chapter.
    overshoot_limit_deg : float
        The overshoot specification, deg.
    voltage_limit_V : float
        The amplifier limit: the step's peak voltage must stay within it.
    hold_samples, n_samples : int
        ``hold_samples`` of the ``n_samples`` samples also run the pointing
        hold, evenly spread: those with index ``⌊k n / h⌋``, k = 0 … h − 1;
        0 runs none.
    hold_duration_s : float
        Length of the hold (statistics after the first 60 s).
    hold_seed : int
        Seed of the hold's noise, the same for every sample (common random
        numbers: samples differ by their plant only).
    growth_tolerance_per_s : float
        See :data:`GROWTH_TOLERANCE_PER_S`.
    omega : tuple
        Frequency grid of the Eq. (46) test, rad/s.
    """

    loop: str = "mimo"
    t_final: float = 300.0
    dt: float = 0.1
    substeps: int = 1
    command_deg: float = 10.0
    flywheel_rpm: float = 60.0
    command_entry: str = "error"
    drive: str = "voltage"
    overshoot_limit_deg: float = 4.0
    voltage_limit_V: float = 24.0
    hold_samples: int = 0
    n_samples: int = 1
    hold_duration_s: float = 360.0
    hold_seed: int = 2026
    growth_tolerance_per_s: float = GROWTH_TOLERANCE_PER_S
    omega: tuple = field(default_factory=tuple)

    @property
    def hold_mode(self) -> str:
        """The pointing chapter's name of the loop."""
        return "mimo" if self.loop == "mimo" else "decoupler_only"


@dataclass(frozen=True)
class Design:
    """The nominal design every sample flies: the discrete gain, and the loop of the Eq. (46) test."""

    K_discrete: np.ndarray
    loop_transfer: LoopTransfer


def chunk_seeds(seed: int, n_chunks: int) -> list[np.random.SeedSequence]:
    """One independent stream per chunk: ``SeedSequence(seed).spawn(n_chunks)``."""
    return np.random.SeedSequence(seed).spawn(n_chunks)


def eq46_gaps(lt: LoopTransfer, plants, omega) -> np.ndarray:
    """The margin of the Eq. (46) test for each plant, dB; the test certifies the plant where it is > 0.

    ``min_ω [20 log10 σ(I + L⁻¹) − 20 log10 σ̄(L_p)]`` with ``T`` (Eq. (45)) of the
    nominal loop ``lt`` and ``L_p = G⁻¹ G* − I`` (Eqs. (48)-(51)) for the plant's
    design model (the same model kind as ``lt``), with the nominal gain.
    """
    w = rb.check_omega(omega)
    G = rb.loop_response(lt.A, lt.B, lt.K, w)
    sv_T = rb.db(rb.inverse_return_difference_sv(G)[:, -1])
    motor = lt.loop_model != "design"
    out = np.empty(len(plants))
    eye = np.eye(G.shape[-1])
    for i, p in enumerate(plants):
        star = models.design_model(lt.loop, p, motor=motor)
        Lp = np.linalg.solve(G, rb.loop_response(np.asarray(star.A), np.asarray(star.B), lt.K, w)) - eye
        out[i] = np.min(sv_T - rb.db(rb.singular_values(Lp)[:, 0]))
    return out


def design_max_real(lt: LoopTransfer, plants) -> np.ndarray:
    """Largest real part of the eigenvalues of ``A* − B* K`` (design model, nominal gain), per plant."""
    motor = lt.loop_model != "design"
    A = np.empty((len(plants), *lt.A.shape))
    for i, p in enumerate(plants):
        star = models.design_model(lt.loop, p, motor=motor)
        A[i] = np.asarray(star.A) - np.asarray(star.B) @ lt.K
    return np.linalg.eigvals(A).real.max(axis=-1)


def _mu_variation(spec_names, F, loop: str) -> np.ndarray:
    """Largest |relative change| of the friction coefficients and motor constants of the loop's motors."""
    motors = ("D", "W") if loop == "mimo" else ("D",)
    cols = [i for i, n in enumerate(spec_names) if n in {f"{k}_{m}" for k in ("mu", "K") for m in motors}]
    if not cols:
        return np.zeros(F.shape[0])
    return np.max(np.abs(F[:, cols] - 1.0), axis=1)


def holds(g: int, h: int, n: int) -> bool:
    """Whether sample ``g`` of ``n`` runs the hold when ``h`` do: ``g = ⌊k n / h⌋`` for some integer k."""
    return h > 0 and -(-g * h // n) * n < (g + 1) * h


def _hold(scenario: Scenario, plants, indices, K) -> tuple[np.ndarray, np.ndarray]:
    rms = np.full(len(plants), np.nan)
    peak = np.full(len(plants), np.nan)
    for i, (p, g) in enumerate(zip(plants, indices)):
        if not holds(int(g), scenario.hold_samples, scenario.n_samples):
            continue
        s = pointing.setup(scenario.hold_mode, p, K, duration_s=scenario.hold_duration_s, seed=scenario.hold_seed,
                           dt=scenario.dt, flywheel_rpm=scenario.flywheel_rpm, command_deg=scenario.command_deg,
                           command_entry=scenario.command_entry)
        try:
            m = pointing.hold_metrics(pointing.run(s))
        except sm.SimulationError:
            rms[i] = peak[i] = np.inf
            continue
        rms[i], peak[i] = m["rms_error_arcsec"], m["peak_error_arcsec"]
    return rms, peak


@dataclass(frozen=True)
class ChunkTask:
    """One chunk: its index, first sample, size, and everything its samples need."""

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


def _loop(scenario: Scenario, plants, K) -> sm.ClosedLoop:
    return sm.azimuth_loop(scenario.loop, plants, K, command_deg=scenario.command_deg,
                           flywheel_rpm=scenario.flywheel_rpm, command_entry=scenario.command_entry,
                           drive=scenario.drive)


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
    sc, spec = task.scenario, task.spec
    u = task.u if task.u is not None else np.random.default_rng(task.seed).random((task.n, len(spec.names)))
    F = factors(spec, u)
    plants = params_from_factors(spec, F, task.nominal)
    lp = _loop(sc, plants, task.design.K_discrete)
    cols: dict = {"sample": np.arange(task.start, task.start + task.n)}
    names = list(spec.names)
    if spec.back_emf_tied:
        names += [f"Kb_{n[2:]}" for n in spec.names if n in ("K_D", "K_W", "K_E")]
    for n in names:
        cols[n] = np.array([getattr(p, n) for p in plants])
    cols.update(mcengine.step_batch(lp, sc.t_final, sc.dt, substeps=sc.substeps))
    for key in ("settling_time_s", "settling_time_5pct_s"):
        cols[key] = np.round(cols[key], 9)              # sample times, without k·Δt's last-bit noise
    cols["stable"] = cols["growth_rate_per_s"] < sc.growth_tolerance_per_s
    if task.full:
        lt = task.design.loop_transfer
        cols["design_max_real"] = design_max_real(lt, plants)
        cols["design_stable"] = cols["design_max_real"] < 0
        cols["eq46_gap_db"] = eq46_gaps(lt, plants, np.asarray(sc.omega))
        cols["eq46_certified"] = cols["eq46_gap_db"] > 0
        cols["mu_variation"] = _mu_variation(spec.names, F, sc.loop)
        cols["hold_rms_arcsec"], cols["hold_peak_arcsec"] = _hold(sc, plants, cols["sample"],
                                                                  task.design.K_discrete)
    return cols


def _map(fn, tasks, scheduler: str, *, n_workers: int = 2, progress: bool = False) -> list:
    """``[fn(t) for t in tasks]``, in order: in-process, on a LocalCluster, or on a Dask scheduler."""
    scheduler = check_scheduler(scheduler)
    if scheduler == "none":
        if not progress:
            return [fn(t) for t in tasks]
        return [fn(t) for t in tqdm(tasks, leave=False, desc="chunks")]
    from dask.distributed import Client, LocalCluster, progress as dask_progress   # heavy: only for a cluster
    tasks = [replace(t, threads=1) for t in tasks]
    if scheduler == "local":
        cluster = LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        cluster, client = None, Client(scheduler)
    try:
        futures = client.map(fn, tasks, pure=False)
        if progress:
            dask_progress(futures)
        return client.gather(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _concat(parts: list[dict]) -> pd.DataFrame:
    keys = parts[0].keys()
    return pd.DataFrame({k: np.concatenate([p[k] for p in parts]) for k in keys})


def _tasks(n: int, chunk_size: int, seed: int, **common) -> list[ChunkTask]:
    starts = list(range(0, n, chunk_size))
    seeds = chunk_seeds(seed, len(starts))
    return [ChunkTask(i, s, min(chunk_size, n - s), seeds[i], **common) for i, s in enumerate(starts)]


def run_study(n_samples: int, seed: int, spec: Spec, scenario: Scenario, nominal: BalloonParams,
              design: Design, *, chunk_size: int = 500, scheduler: str = "none", n_workers: int = 2,
              progress: bool = False, full: bool = True) -> pd.DataFrame:
    """Run every sample; one row per sample (see :func:`run_chunk` for the columns).

    Parameters
    ----------
    n_samples, seed : int
        How many plants, and the seed of their SeedSequence.
    spec : Spec
        From :func:`balloonlqr.studies.uncertainty.parse_spec`.
    scenario : Scenario
    nominal : BalloonParams
        The nominal plant the factors multiply.
    design : Design
        The nominal controller.
    chunk_size : int
        Samples per chunk (per task): fixed, so that the chunks, and so the
        results, do not depend on the scheduler.
    scheduler : str
        ``"none"``, ``"local"`` (a ``LocalCluster`` of ``n_workers``
        processes) or a Dask scheduler's address.
    progress : bool
        Show tqdm's bar (in-process) or Dask's progress bar.
    full : bool
        False: the step run and its linearised stability only (no Eq. (46),
        μ variation or hold), as the benchmark times it.
    """
    tasks = _tasks(n_samples, chunk_size, seed, spec=spec, scenario=scenario, nominal=nominal, design=design,
                   full=full)
    return _concat(_map(run_chunk, tasks, scheduler, n_workers=n_workers, progress=progress))


def binomial_ci(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Clopper-Pearson (exact) interval of a proportion ``k/n``."""
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="exact")
    return float(ci.low), float(ci.high)


def pass_columns(table: pd.DataFrame, scenario: Scenario) -> dict[str, pd.Series]:
    """Whether each sample meets each specification (pointing: only the samples with a hold)."""
    vmax = table[["max_abs_voltage_D", "max_abs_voltage_W"]].max(axis=1)
    out = {
        "stable": table["stable"].astype(bool),
        "overshoot": table["overshoot_deg"] <= scenario.overshoot_limit_deg,
        "settled": table["settling_time_s"].notna(),
        "voltage": vmax <= scenario.voltage_limit_V,
    }
    out["all_step"] = out["stable"] & out["overshoot"] & out["settled"] & out["voltage"]
    if "hold_peak_arcsec" in table:
        held = table["hold_peak_arcsec"].notna()
        out["pointing"] = (table["hold_peak_arcsec"] <= pointing.REQUIREMENT_ARCSEC)[held]
    return out


def summarise(table: pd.DataFrame, scenario: Scenario, *, k_mu: float, k_exact: float) -> dict:
    """Yields with intervals, and the certified fractions against the stable ones.

    Returns
    -------
    dict
        ``yield`` (specification -> fraction), ``yield_ci`` (-> [low, high]),
        ``yield_n`` (-> samples judged), ``stable_fraction``,
        ``design_stable_fraction``, ``eq46_certified_fraction``,
        ``mu_box_fraction`` (samples whose friction and motor-constant changes
        lie in the μ-certified box), ``exact_box_fraction`` (in the largest box
        the eigenvalues show stable), ``certified_but_unstable`` (counts of
        samples certified by Eq. (46) or inside the μ box, yet unstable in the
        design model, or with ``_sampled``, in the sampled loop),
        ``unstable_only_sampled`` (unstable sampled loop, stable design model)
        and ``n_diverged``.
    """
    passes = pass_columns(table, scenario)
    out: dict = {"yield": {}, "yield_ci": {}, "yield_n": {}}
    for name in SPECIFICATIONS:
        if name not in passes or passes[name].size == 0:
            continue
        col = passes[name]
        k, n = int(col.sum()), int(col.size)
        out["yield"][name] = k / n if n else None
        out["yield_ci"][name] = list(binomial_ci(k, n)) if n else None
        out["yield_n"][name] = n
    n = len(table)
    in_mu = table["mu_variation"] < k_mu
    in_exact = table["mu_variation"] < k_exact
    out.update(
        stable_fraction=float(table["stable"].mean()),
        design_stable_fraction=float(table["design_stable"].mean()),
        eq46_certified_fraction=float(table["eq46_certified"].mean()),
        mu_box_fraction=float(in_mu.mean()),
        exact_box_fraction=float(in_exact.mean()),
        certified_but_unstable={
            "eq46": int((table["eq46_certified"] & ~table["design_stable"]).sum()),
            "mu_box": int((in_mu & ~table["design_stable"]).sum()),
            "eq46_sampled": int((table["eq46_certified"] & ~table["stable"]).sum()),
            "mu_box_sampled": int((in_mu & ~table["stable"]).sum()),
        },
        unstable_only_sampled=int((~table["stable"] & table["design_stable"]).sum()),
        n_diverged=int(table["diverged_at_s"].notna().sum()),
        n_samples=n,
    )
    return out


def worst_samples(table: pd.DataFrame, varied, n: int = 5) -> list[dict]:
    """The ``n`` worst samples: unstable ones first (fastest growth), then by overshoot."""
    key = np.where(table["stable"], table["overshoot_deg"].fillna(np.inf), np.inf)
    order = np.lexsort((-table["growth_rate_per_s"].to_numpy(), -key))[:n]
    cols = ["overshoot_deg", "settling_time_s", "max_abs_voltage_D", "max_abs_voltage_W", "growth_rate_per_s",
            "stable", "eq46_gap_db"]
    out = []
    for i in order:
        row = table.iloc[int(i)]
        out.append({"sample": int(row["sample"]),
                    "parameters": {v: float(row[v]) for v in varied},
                    "metrics": {c: (None if isinstance(row[c], float) and math.isnan(row[c]) else
                                    (bool(row[c]) if c == "stable" else float(row[c]))) for c in cols}})
    return out


def metric_values(table: pd.DataFrame, metric: str, t_final: float) -> np.ndarray:
    """A sensitivity metric per row: settling time capped at ``t_final``, the larger voltage, the rpm range."""
    if metric == "settling_time_s":
        return table["settling_time_s"].fillna(t_final).to_numpy()
    if metric == "max_abs_voltage":
        return table[["max_abs_voltage_D", "max_abs_voltage_W"]].max(axis=1).to_numpy()
    if metric == "flywheel_range_rpm":
        return (table["max_flywheel_rpm"] - table["min_flywheel_rpm"]).to_numpy()
    return table[metric].to_numpy()


def sensitivity(spec: Spec, scenario: Scenario, nominal: BalloonParams, design: Design, *, base_samples: int,
                seed: int, chunk_size: int = 500, scheduler: str = "none", n_workers: int = 2,
                progress: bool = False) -> dict:
    """Sobol indices (SALib) of the step metrics over the spec's parameters.

    SALib's Sobol design (``SALib.sample.sobol``, Saltelli's scheme, no
    second-order terms) of ``base_samples·(d+2)`` points of the unit cube is
    mapped through the distributions and run with the same engine; SALib's
    ``analyze.sobol`` gives the first-order (S1) and total (ST) indices and
    their 95 % bootstrap half-widths.  A metric undefined at some point (a
    diverged run) gets no indices.

    Returns
    -------
    dict
        ``base_samples``, ``n_runs``, and per metric ``{parameter: {S1,
        S1_conf, ST, ST_conf}}`` with ``ranking`` (parameters by ST).
    """
    d = len(spec.names)
    problem = {"num_vars": d, "names": list(spec.names), "bounds": [[0.0, 1.0]] * d}
    U = sobol_sample.sample(problem, base_samples, calc_second_order=False, seed=seed)
    starts = list(range(0, len(U), chunk_size))
    tasks = [ChunkTask(i, s, min(chunk_size, len(U) - s), None, spec, scenario, nominal, design,
                       u=U[s:s + chunk_size], full=False) for i, s in enumerate(starts)]
    table = _concat(_map(run_chunk, tasks, scheduler, n_workers=n_workers, progress=progress))
    out: dict = {"base_samples": int(base_samples), "n_runs": int(len(U)), "metrics": {}}
    for metric in SENSITIVITY_METRICS:
        Y = metric_values(table, metric, scenario.t_final)
        if not np.all(np.isfinite(Y)):
            out["metrics"][metric] = None
            continue
        S = sobol_analyze.analyze(problem, Y, calc_second_order=False, num_resamples=200, seed=seed)
        per = {n: {k: float(S[k][i]) for k in ("S1", "S1_conf", "ST", "ST_conf")} for i, n in enumerate(spec.names)}
        ranking = sorted(spec.names, key=lambda n: -per[n]["ST"])
        out["metrics"][metric] = {"indices": per, "ranking": ranking}
    return out


def write_samples(table: pd.DataFrame, stem: str, directory=".") -> str:
    """Write the per-sample table as ``<stem>_samples.parquet`` (atomically); return its file name."""
    name = f"{stem}{SAMPLES_SUFFIX}"
    fd, tmp = tempfile.mkstemp(prefix=f".{stem}.", suffix=".parquet.tmp", dir=directory)
    os.close(fd)
    try:
        table.to_parquet(tmp, index=False, engine="pyarrow")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, Path(directory) / name)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return name


# ----------------------------------------------------------------------------
# The chapter's pieces


#: Frequency range of the Eq. (46) test, rad/s (the robustness chapter's).
OMEGA_RANGE = (1e-4, 1e3)


def eq46_omega(points_per_decade: int) -> tuple:
    """The Eq. (46) grid: ``points_per_decade`` log-spaced frequencies per decade over :data:`OMEGA_RANGE`."""
    lo, hi = OMEGA_RANGE
    return tuple(rb.frequency_grid(lo, hi, int(round(points_per_decade * math.log10(hi / lo))) + 1))


def nominal_design(params: BalloonParams, weights: dict, loop: str, dt: float, loop_model: str) -> Design:
    """The design every sample flies: the nominal plant's discrete gain, and its ``loop_model`` loop."""
    d = synthesis.design_loops(params, weights, dt)
    return Design(d[loop].K_discrete_zoh, loops.build_loop(loop, loop_model, params, *weights[loop]))


def nominal_step(scenario: Scenario, nominal: BalloonParams, design: Design) -> dict:
    """The step figures of the nominal plant (one run of the same engine)."""
    r = mcengine.step_batch(_loop(scenario, [nominal], design.K_discrete), scenario.t_final, scenario.dt,
                            substeps=scenario.substeps)
    return {k: float(v[0]) for k, v in r.items()}


def mu_boxes(design: Design, nominal: BalloonParams, points_per_decade: int = 10) -> dict:
    """The μ-certified box and the exact box, for independent friction and motor-constant changes.

    ``k_mu = 1/μ_peak`` (:func:`balloonlqr.design.stability.mu_peak`, SLICOT AB13MD)
    and ``k_exact_independent`` of the robustness chapter: every motor's
    friction and motor constant varies on its own within ``±k``.
    """
    pl = stability.parametric_loop(design.loop_transfer, nominal)
    lo, hi = OMEGA_RANGE
    w = rb.frequency_grid(lo, hi, int(round(points_per_decade * math.log10(hi / lo))) + 1)
    peak, w_peak, _, _ = stability.mu_peak(pl, w)
    return {"mu_peak": float(peak), "omega_at_peak": float(w_peak), "k_mu": stability.k_mu(peak),
            "k_exact_independent": stability.k_exact_independent(pl),
            "blocks": [f"{p} {m}" for p, m in pl.blocks]}


def rerun(scenario: Scenario, design: Design, plants) -> sm.SimResult:
    """The step of ``plants`` again with :func:`balloonlqr.sim.simulate.simulate`, trajectories kept (for a figure)."""
    return sm.simulate(_loop(scenario, list(plants), design.K_discrete), scenario.t_final, scenario.dt,
                       substeps=scenario.substeps)


def stress_record(summary: dict, worst: list, tol: float) -> dict:
    """The stress test's part of the results file."""
    keys = ("yield", "yield_ci", "yield_n", "stable_fraction", "design_stable_fraction", "eq46_certified_fraction",
            "mu_box_fraction", "exact_box_fraction", "certified_but_unstable", "unstable_only_sampled",
            "n_diverged", "n_samples")
    return {**{k: summary[k] for k in keys}, "worst": _worst_records(worst, tol)}


def _worst_records(worst: list, tol: float) -> list:
    out = []
    for w in worst:
        m = dict(w["metrics"])
        m["growth_rate_per_s"] = growth_record(m["growth_rate_per_s"], tol)
        out.append({"sample": w["sample"], "parameters": w["parameters"], "metrics": m})
    return out


def neutral_modes(scenario: Scenario, nominal: BalloonParams, design: Design) -> list[list[str]]:
    """The nominal sampled loop's neutral modes: for each eigenvalue with |growth rate| below
    :data:`NEUTRAL_RATE_PER_S`, the states that make up most of its eigenvector (|component| > 0.5
    of the unit vector), sorted by name.

    The map is :func:`balloonlqr.sim.mcengine.interval_map`.  Returned sorted, so
    that the two computed halves of a split double eigenvalue appear as two equal entries.
    """
    lp = _loop(scenario, [nominal], design.K_discrete)
    aug = sm._augmented(lp, "sampled")
    steps = sm._step_matrices(lp, aug, scenario.dt, scenario.dt / scenario.substeps)
    lam, vec = np.linalg.eig(mcengine.interval_map(steps, aug.ns, scenario.substeps)[0])
    m = len(lp.inputs)
    n_int = aug.ns - 1 - len(lp.states) - m
    names = [*lp.states, *(f"held {u}" for u in lp.inputs), *(f"integrator {i + 1}" for i in range(n_int))]
    with np.errstate(divide="ignore"):
        rate = np.log(np.abs(lam)) / scenario.dt
    out = []
    for i in np.nonzero(np.abs(rate) < NEUTRAL_RATE_PER_S)[0]:
        v = np.abs(vec[:, i]) / np.linalg.norm(vec[:, i])
        out.append(sorted(names[j] for j in np.nonzero(v > 0.5)[0]))
    return sorted(out)


def ecdf_panels(table: pd.DataFrame, scenario: Scenario) -> list:
    """The chapter's ECDF panels: (label, values, specification or None, log x) per metric."""
    vmax = table[["max_abs_voltage_D", "max_abs_voltage_W"]].max(axis=1)
    return [
        ("overshoot (deg)", table["overshoot_deg"], scenario.overshoot_limit_deg, False),
        ("2 % settling time (s)", table["settling_time_s"], None, False),
        ("5 % settling time (s)", table["settling_time_5pct_s"], None, False),
        ("peak amplifier voltage (V)", vmax, scenario.voltage_limit_V, False),
        ("flywheel speed range, max − min (rpm)", table["max_flywheel_rpm"] - table["min_flywheel_rpm"], None,
         False),
        ("hold peak error (arcsec)", table["hold_peak_arcsec"], pointing.REQUIREMENT_ARCSEC, True),
    ]


def settling_text(table: pd.DataFrame, command_deg: float, nominal_undershoot_deg: float) -> str:
    """The line under the ECDFs: the nominal undershoot against the 2 % band, and :func:`settling_split`."""
    band = sm.SETTLING_BANDS[0] * abs(command_deg)
    split = settling_split(table, command_deg)
    parts = [f"{n} samples whose undershoot {where} the band settle at "
             + (f"{lo:.1f}–{hi:.1f} s" if lo is not None else "no time (none settles)")
             for where, (n, lo, hi) in (("leaves", split["outside"]), ("stays within", split["inside"]))]
    return (f"the nominal plant's undershoot is {nominal_undershoot_deg:.4f}° against the 2 % band's "
            f"{band:.4g}°; 2 % settling: " + "; ".join(parts))


def torsion_periods(table: pd.DataFrame, nominal: BalloonParams) -> np.ndarray:
    """Each sample's locked-decoupler torsion period, ``2π √((I_D + I_G) / (g k_BD))``, s (see
    :func:`balloonlqr.studies.pointing.torsion_period_locked`); parameters not in the table are nominal."""
    col = {n: (table[n].to_numpy() if n in table else np.full(len(table), getattr(nominal, n)))
           for n in ("I_D", "I_G", "k_BD")}
    return 2 * np.pi * np.sqrt((col["I_D"] + col["I_G"]) / (nominal.g * col["k_BD"]))


def settling_split(table: pd.DataFrame, command_deg: float) -> dict:
    """The 2 % settling times of the samples whose undershoot leaves the ±2 % band, and of the others.

    Returns ``{"outside": (n, min, max), "inside": (n, min, max)}`` (times in s; None where empty).
    """
    band = sm.SETTLING_BANDS[0] * abs(command_deg)
    out = {}
    for key, mask in (("outside", table["undershoot_deg"] > band), ("inside", table["undershoot_deg"] <= band)):
        t = table.loc[mask, "settling_time_s"].dropna()
        out[key] = (int(mask.sum()), float(t.min()), float(t.max())) if len(t) else (int(mask.sum()), None, None)
    return out


def growth_record(g: float, tolerance: float):
    """A growth rate for the results file: the bound ``"< tol"`` when it is round-off, else the number."""
    if g is None or not np.isfinite(g):
        return None
    return f"< {tolerance:g}" if g < tolerance else float(g)


def yield_table(summary: dict, scenario: Scenario) -> tuple[list, list]:
    """Rows (specification, criterion, samples, yield, 95 % interval)."""
    crit = {
        "stable": f"linearised sampled loop: growth rate < {scenario.growth_tolerance_per_s:g} /s",
        "overshoot": f"overshoot ≤ {scenario.overshoot_limit_deg:.3g}°",
        "settled": f"inside ±2 % of the step by t = {scenario.t_final:g} s, for good",
        "voltage": f"peak amplifier voltage ≤ {scenario.voltage_limit_V:g} V",
        "all_step": "all four above",
        "pointing": f"hold peak error ≤ 0.1° ({pointing.REQUIREMENT_ARCSEC:g}″), all error sources",
    }
    rows = []
    for name in SPECIFICATIONS:
        if summary["yield"].get(name) is None:
            continue
        lo, hi = summary["yield_ci"][name]
        rows.append([name, crit[name], summary["yield_n"][name], report.pct(summary["yield"][name], 2),
                     f"{report.pct(lo, 2)} … {report.pct(hi, 2)}"])
    return ["specification", "criterion", "samples", "yield", "95 % interval (Clopper-Pearson)"], rows


def certification_table(summary: dict, boxes: dict) -> tuple[list, list]:
    """Rows (what, fraction of the samples): actually stable against certified."""
    rows = [
        ["stable: the sampled loop on the full nonlinear plant, linearised", report.pct(summary["stable_fraction"], 2)],
        ["stable: the robustness chapter's continuous loop, A* − B*K", report.pct(summary["design_stable_fraction"], 2)],
        ["certified by the Eq. (46) test (on that continuous loop)", report.pct(summary["eq46_certified_fraction"], 2)],
        [f"inside the μ-certified box, every friction and motor constant within ±{boxes['k_mu']:.4f}",
         report.pct(summary["mu_box_fraction"], 2)],
        [f"inside the box of the same shape that the eigenvalues show stable (on a grid), "
         f"±{boxes['k_exact_independent']:.4f}",
         report.pct(summary["exact_box_fraction"], 2)],
    ]
    cu = summary["certified_but_unstable"]
    rows.append(["certified by Eq. (46), yet unstable: continuous loop; sampled loop",
                 f"{cu['eq46']}; {cu['eq46_sampled']} samples"])
    rows.append(["inside the μ box, yet unstable: continuous loop; sampled loop",
                 f"{cu['mu_box']}; {cu['mu_box_sampled']} samples"])
    return ["", "fraction of the samples"], rows


def worst_table(worst: list, varied) -> tuple[list, list]:
    """Columns: the worst samples; rows: overshoot, settling, peak voltage, Eq. (46) margin, then every
    varied parameter as its factor of the nominal value."""
    head = ["", *[f"sample {w['sample']}" for w in worst]]
    def num(x, d):
        return "—" if x is None else report.num(x, d)

    def growth(m):
        g = m["growth_rate_per_s"]
        return "stable" if m["stable"] else f"grows at {g:.2e} /s"
    rows = [
        ["linearised sampled loop", *[growth(w["metrics"]) for w in worst]],
        ["overshoot (deg)", *[num(w["metrics"]["overshoot_deg"], 3) for w in worst]],
        ["2 % settling time (s)", *[report.settling(w["metrics"]["settling_time_s"]) for w in worst]],
        ["peak flywheel voltage (V)", *[num(w["metrics"]["max_abs_voltage_W"], 2) for w in worst]],
        ["Eq. (46) margin (dB)", *[num(w["metrics"]["eq46_gap_db"], 3) for w in worst]],
        *[[f"{v} / nominal", *[num(w["factors"][v], 3) for w in worst]] for v in varied],
    ]
    return head, rows


def sensitivity_table(sens: dict, top: int = 5) -> tuple[list, list]:
    """Rows (metric, the ``top`` parameters by total Sobol index, with ST ± its 95 % half-width)."""
    rows = []
    for metric, res in sens["metrics"].items():
        if res is None:
            rows.append([metric, "undefined: some runs diverged"])
            continue
        ix = res["indices"]
        parts = [f"{n} {report.num(ix[n]['ST'], 2)} ± {report.num(ix[n]['ST_conf'], 2)} "
                 f"(S_1 {report.num(ix[n]['S1'], 2)})" for n in res["ranking"][:top]]
        rows.append([metric, "; ".join(parts)])
    return ["metric", f"largest total Sobol indices S_T ± 95 % half-width, with S_1 (top {top})"], rows


def verdict_text(summary: dict, hold: dict | None, boxes: dict, stress: dict | None = None) -> str:
    """The chapter's conclusions, as Markdown bullets, from the numbers."""
    y, n, ci = summary["yield"], summary["yield_n"], summary["yield_ci"]
    lines = []
    k = round(y["all_step"] * n["all_step"])
    text = (f"- **The step.** {k} of {n['all_step']} samples ({report.pct(y['all_step'], 2)}, 95 % interval "
            f"{report.pct(ci['all_step'][0], 2)} … {report.pct(ci['all_step'][1], 2)}) meet all four step "
            "specifications.")
    failing = [s for s in ("stable", "overshoot", "settled", "voltage") if y[s] < 1]
    if failing:
        worst = min(failing, key=lambda s: y[s])
        text += f" The specification missed most often is `{worst}` ({report.pct(1 - y[worst], 2)} of the samples)."
    lines.append(text)
    if hold is not None and y.get("pointing") is not None:
        kp = round(y["pointing"] * n["pointing"])
        lo, hi = hold["peak_arcsec"]["min"], hold["peak_arcsec"]["max"]
        span = report.decade(lo) if report.decade(lo) == report.decade(hi) else \
            f"{report.decade(lo)} to {report.decade(hi)}"
        lines.append(
            f"- **Pointing.** {kp} of {n['pointing']} samples that ran the hold meet 0.1° with every error "
            f"source: their peak errors lie in {span}″, against the requirement's "
            f"{pointing.REQUIREMENT_ARCSEC:g}″, and their median rms error in "
            f"{report.decade(hold['rms_arcsec']['median'])}″. For the nominal plant, the pointing chapter's "
            "budget traces this error to the decoupler's dry friction under the flight train's torsion; "
            "this chapter does not decompose it again per sample.")
    cu = summary["certified_but_unstable"]
    text = (f"- **Stable against certified.** {report.pct(summary['stable_fraction'], 2)} of the samples are "
            f"stable (sampled loop) and {report.pct(summary['design_stable_fraction'], 2)} (continuous loop). "
            f"Eq. (46) certifies {report.pct(summary['eq46_certified_fraction'], 2)}. The μ box "
            f"(±{boxes['k_mu']:.4f}) contains {report.pct(summary['mu_box_fraction'], 2)}, and the box the "
            f"eigenvalues show stable {report.pct(summary['exact_box_fraction'], 2)}.")
    if summary["stable_fraction"] == 1 and summary["design_stable_fraction"] == 1:
        text += (" No sample is unstable, so this spread cannot test whether the certificates are sound; "
                 "what they miss is the stable region outside them.")
    else:
        text += f" Certified yet unstable: {cu}."
    lines.append(text)
    if stress is not None:
        cu = stress["certified_but_unstable"]
        lines.append(
            f"- **The stress test.** {report.pct(stress['stable_fraction'], 2)} of its {stress['n_samples']} samples "
            f"are stable (sampled loop), {report.pct(stress['design_stable_fraction'], 2)} (continuous loop); "
            f"Eq. (46) certifies {report.pct(stress['eq46_certified_fraction'], 2)} and the μ box contains "
            f"{report.pct(stress['mu_box_fraction'], 2)}. Certified, yet unstable in the continuous loop: "
            f"{cu['eq46']} (Eq. (46)) and {cu['mu_box']} (μ box); in the sampled loop: {cu['eq46_sampled']} and "
            f"{cu['mu_box_sampled']}. Unstable in the sampled loop but stable in the continuous loop: "
            f"{stress['unstable_only_sampled']}. The certificates speak of the continuous loop (its continuous "
            "gain, no sampling, no suspension), so they cannot see these.")
    return "\n".join(lines)


#: Keys of the results file that are chaotic statistics of the stick-slip hold (see the pointing chapter).
HOLD_STATISTICS = r"hold\.(rms_arcsec|peak_arcsec)\.(min|median|max)"


def statistical_spec() -> dict:
    """The results file's ``statistical`` record for the hold statistics (as the pointing chapter's)."""
    return {"rtol": pointing.STATISTICAL_RTOL, "keys": [HOLD_STATISTICS],
            "why": "stick-slip statistics depend on round-off in their last digits (see the pointing chapter)"}


def hold_summary(table: pd.DataFrame) -> dict | None:
    """Minimum, median and maximum of the hold's rms and peak error over the samples that ran it."""
    held = table["hold_peak_arcsec"].notna()
    if not held.any():
        return None
    out = {"n": int(held.sum())}
    for key in ("rms", "peak"):
        v = table.loc[held, f"hold_{key}_arcsec"].to_numpy()
        out[f"{key}_arcsec"] = {"min": float(v.min()), "median": float(np.median(v)), "max": float(v.max())}
    return out


def with_factors(worst: list, nominal: BalloonParams) -> list:
    """The worst samples with each parameter also as its factor of the nominal value."""
    return [{**w, "factors": {k: v / getattr(nominal, k) for k, v in w["parameters"].items()}} for w in worst]


def chapter_results(*, n_samples, seed, chunk_size, spec: Spec, scenario: Scenario, summary, worst, sens,
                    boxes, nominal_metrics, hold, stress, samples_file, nominal: BalloonParams,
                    notebook_parameters) -> dict:
    """The chapter's results file."""
    tol = scenario.growth_tolerance_per_s
    worst_out = _worst_records(worst, tol)
    return {
        "n_samples": n_samples, "seed": seed, "chunk_size": chunk_size,
        "yield": summary["yield"], "yield_ci": summary["yield_ci"], "yield_n": summary["yield_n"],
        "stable_fraction": summary["stable_fraction"],
        "design_stable_fraction": summary["design_stable_fraction"],
        "eq46_certified_fraction": summary["eq46_certified_fraction"],
        "mu_box_fraction": summary["mu_box_fraction"], "exact_box_fraction": summary["exact_box_fraction"],
        "certified_but_unstable": summary["certified_but_unstable"],
        "unstable_only_sampled": summary["unstable_only_sampled"], "n_diverged": summary["n_diverged"],
        "boxes": {k: v for k, v in boxes.items() if k != "blocks"} | {"blocks": boxes["blocks"]},
        "limits": {"overshoot_deg": scenario.overshoot_limit_deg, "voltage_V": scenario.voltage_limit_V,
                   "growth_tolerance_per_s": tol},
        "nominal": {k: (growth_record(v, tol) if k == "growth_rate_per_s" else v)
                    for k, v in nominal_metrics.items() if not (isinstance(v, float) and math.isnan(v))},
        "worst": worst_out,
        "sensitivity": sens,
        "hold": hold,
        "stress": stress,
        "distributions": {n: d.as_mapping() for n, d in spec.distributions.items()},
        "back_emf_tied": spec.back_emf_tied,
        "samples_file": samples_file,
        "statistical": statistical_spec(),
        "parameters": {"notebook": dict(notebook_parameters), "plant": nominal.as_dict()},
    }
