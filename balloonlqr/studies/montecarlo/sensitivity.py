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

__all__ = ["SENSITIVITY_METRICS", "check_base_samples", "metric_values", "sensitivity"]

#: Metrics whose global sensitivity is measured (Sobol indices).
SENSITIVITY_METRICS = ("overshoot_deg", "settling_time_s", "max_abs_voltage", "flywheel_range_rpm")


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


def sensitivity(spec: Spec, scenario: Scenario, nominal: BalloonParams, design: Design, *, base_samples: int,
                seed: int, chunk_size: int = 500, scheduler: str = "none", n_workers: int = 2,
                desc: str = "Sobol chunks") -> dict:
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
    from SALib.analyze import sobol as sobol_analyze  # here, not at import: SALib loads pandas (0.65 s)
    from SALib.sample import sobol as sobol_sample

    U = sobol_sample.sample(problem, base_samples, calc_second_order=False, seed=seed)
    tasks = chunk_tasks(len(U), chunk_size, None, u=U, spec=spec, scenario=scenario, nominal=nominal, design=design,
                        full=False)
    table = run_tasks(tasks, scheduler, n_workers=n_workers, desc=desc)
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
