"""Which parameters matter: Sobol indices of the step metrics (SALib), with the same engine and chunks."""

from __future__ import annotations

import numpy as np

from ...model.params import BalloonParams
from ..uncertainty import Spec
from .analysis import peak_drive
from .scenario import Design, Scenario
from .scheduling import chunk_tasks, run_tasks
from ... import lazy

pd = lazy.module("pandas")  # executed at first use (balloonlqr.lazy)

__all__ = ["SENSITIVITY_METRICS", "JUMP_METRICS", "TOP", "check_base_samples", "metric_values", "sensitivity",
           "convergence_check"]

#: Metrics whose global sensitivity is measured (Sobol indices).  The IAE is the robust measure of
#: the step's speed, beside the 2 % settling time.
SENSITIVITY_METRICS = ("overshoot_deg", "iae_deg_s", "settling_time_s", "max_abs_voltage", "flywheel_range_rpm")

#: Metrics that jump (a threshold crossing: the 2 % settling time moves by whole oscillation half-periods
#: when an undershoot grazes the band), whose variance is not a sum of the parameters' shares; their
#: indices are shown but take no part in the ranking's convergence (issue 21: the IAE ranks instead).
JUMP_METRICS = ("settling_time_s",)

#: The ranking whose stability the convergence check asks for: the top three parameters by S_T.
TOP = 3


def check_base_samples(name: str, value) -> int:
    """0 (no sensitivity analysis) or a power of 2 >= 8: SALib's Sobol design takes powers of 2."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or \
            not (value == 0 or (value >= 8 and value & (value - 1) == 0)):
        raise ValueError(f"{name} = {value!r}: must be 0 (no sensitivity analysis) or a power of 2 >= 8 "
                         "(SALib's Sobol design needs powers of 2)")
    return int(value)


def metric_values(table: pd.DataFrame, metric: str, t_final: float) -> np.ndarray:
    """A sensitivity metric per row: settling time capped at ``t_final``, the larger voltage, the rpm range."""
    if metric == "settling_time_s":
        return table["settling_time_s"].fillna(t_final).to_numpy()
    if metric == "max_abs_voltage":
        return peak_drive(table).to_numpy()
    if metric == "flywheel_range_rpm":
        return (table["max_flywheel_rpm"] - table["min_flywheel_rpm"]).to_numpy()
    return table[metric].to_numpy()


def _indices(problem: dict, table: pd.DataFrame, t_final: float, seed: int) -> dict:
    """SALib's indices of every metric on the rows of ``table``, with the ranking by S_T."""
    from SALib.analyze import sobol as sobol_analyze  # here, not at import: SALib loads pandas (0.65 s)
    out: dict = {}
    for metric in SENSITIVITY_METRICS:
        Y = metric_values(table, metric, t_final)
        if not np.all(np.isfinite(Y)):
            out[metric] = None
            continue
        S = sobol_analyze.analyze(problem, Y, calc_second_order=False, num_resamples=200, seed=seed)
        names = problem["names"]
        per = {n: {k: float(S[k][i]) for k in ("S1", "S1_conf", "ST", "ST_conf")} for i, n in enumerate(names)}
        out[metric] = {"indices": per, "ranking": sorted(names, key=lambda n: -per[n]["ST"]),
                       "sum_S1": float(np.sum(S["S1"])), "jumps": metric in JUMP_METRICS}
    return out


def convergence_check(previous: dict, current: dict, top: int = TOP) -> dict:
    """Has the Sobol ranking converged from one base to its double?  (Issue 21's rule.)

    For every metric that does not jump (:data:`JUMP_METRICS`), the ``top``
    parameters by S_T must be the same, in the same order, at both bases,
    and every index (S_1 and S_T of every parameter) at the larger base must
    lie inside the smaller base's 95 % interval (estimate ± half-width).

    Parameters
    ----------
    previous, current : dict
        ``{metric: {"indices", "ranking"} or None}`` at a base and at its double.

    Returns
    -------
    dict
        ``passed`` and, per checked metric, ``top_stable`` and ``outside`` (the
        indices outside the previous interval, as "parameter S1" or
        "parameter ST").  A metric undefined at either base fails.

    Examples
    --------
    >>> a = {"m": {"ranking": ["x", "y"], "indices": {"x": {"S1": .6, "S1_conf": .1, "ST": .7, "ST_conf": .1},
    ...                                                  "y": {"S1": .2, "S1_conf": .1, "ST": .3, "ST_conf": .1}}}}
    >>> b = {"m": {"ranking": ["x", "y"], "indices": {"x": {"S1": .65, "S1_conf": .05, "ST": .72, "ST_conf": .05},
    ...                                                  "y": {"S1": .35, "S1_conf": .05, "ST": .3, "ST_conf": .05}}}}
    >>> convergence_check(a, b, top=2)
    {'passed': False, 'metrics': {'m': {'top_stable': True, 'outside': ['y S1']}}}
    """
    out: dict = {}
    for metric in current:
        if metric in JUMP_METRICS:
            continue
        p, c = previous.get(metric), current[metric]
        if p is None or c is None:
            out[metric] = {"top_stable": False, "outside": ["undefined"]}
            continue
        outside = [f"{n} {k}" for n in c["indices"] for k in ("S1", "ST")
                   if abs(c["indices"][n][k] - p["indices"][n][k]) > p["indices"][n][f"{k}_conf"]]
        out[metric] = {"top_stable": c["ranking"][:top] == p["ranking"][:top], "outside": outside}
    return {"passed": all(m["top_stable"] and not m["outside"] for m in out.values()), "metrics": out}


def sensitivity(spec: Spec, scenario: Scenario, nominal: BalloonParams, design: Design, *, base_samples: int,
                max_base_samples: int | None = None, seed: int, chunk_size: int = 500, scheduler: str = "none",
                n_workers: int = 2, desc: str = "Sobol chunks") -> dict:
    """Sobol indices (SALib) of the step metrics over the spec's parameters, at a base that has converged.

    SALib's Sobol design (``SALib.sample.sobol``, Saltelli's scheme, no
    second-order terms) of ``N·(d+2)`` points of the unit cube is mapped
    through the distributions and run with the same engine; SALib's
    ``analyze.sobol`` gives the first-order (S_1) and total (S_T) indices and
    their 95 % bootstrap half-widths.  A metric undefined at some point (a
    diverged run) gets no indices.

    The base N starts at ``base_samples`` and doubles, up to
    ``max_base_samples``, until :func:`convergence_check` passes between a
    base and its double (issue 21).  The design at 2N begins with the design
    at N (the same scrambled Sobol sequence), so only the new rows are run:
    the whole search costs what its last base costs.

    Returns
    -------
    dict
        ``base_samples`` (the base reported: the last one run),
        ``start_base_samples``, ``max_base_samples``, ``n_runs``,
        ``converged``, ``history`` (per doubling: the base, ``passed`` and the
        check of :func:`convergence_check`), and ``metrics``: per metric
        ``{"indices": {parameter: {S1, S1_conf, ST, ST_conf}}, "ranking",
        "sum_S1", "jumps"}`` or None.
    """
    max_base = base_samples if max_base_samples is None else max_base_samples
    if max_base < base_samples:
        raise ValueError(f"max_base_samples = {max_base}: below base_samples = {base_samples}")
    d = len(spec.names)
    problem = {"num_vars": d, "names": list(spec.names), "bounds": [[0.0, 1.0]] * d}
    from SALib.sample import sobol as sobol_sample

    tables: list = []
    history: list = []
    previous = None
    base = base_samples
    while True:
        U = sobol_sample.sample(problem, base, calc_second_order=False, seed=seed)
        done = sum(len(t) for t in tables)
        tasks = chunk_tasks(len(U) - done, chunk_size, None, u=U[done:], spec=spec, scenario=scenario,
                            nominal=nominal, design=design, full=False)
        tables.append(run_tasks(tasks, scheduler, n_workers=n_workers, desc=f"{desc} (base {base})"))
        current = _indices(problem, pd.concat(tables, ignore_index=True), scenario.t_final, seed)
        if previous is not None:
            history.append({"base_samples": int(base), **convergence_check(previous, current)})
        converged = bool(history and history[-1]["passed"])
        if converged or 2 * base > max_base:
            break
        previous, base = current, 2 * base
    return {"base_samples": int(base), "start_base_samples": int(base_samples), "max_base_samples": int(max_base),
            "n_runs": int(len(U)), "converged": converged, "top": TOP, "history": history, "metrics": current}
