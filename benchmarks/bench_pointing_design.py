"""The design chapter's cost: its full rerun, and its race map batched through the compiled engine against the loop
of runs a user would otherwise write.

Printed, side by side in one run:

* the race's map at the chapter's defaults (amplitude × period × balloon rate × seeds, 300 s holds): one batch
  per period (``pointing_design.race_limits``, i.e. ``envelope.hold_cells``) against
  ``pointing.run(pointing.setup(...))`` for each cell and seed; the two give the same peaks to the last bit, so
  the accuracy is matched by construction;
* the wall time of ``balloonlqr run pointing_design`` at its defaults (the target: at most 120 s on 2 cores).

    .venv/bin/python benchmarks/bench_pointing_design.py
"""

import os
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np

from balloonlqr.chapters import pointing_design as chapter
from balloonlqr.chapters.base import plant_params
from balloonlqr.studies import pointing as pt
from balloonlqr.studies import pointing_design as pdz
from bench_pointing import best_of

TARGET_S = 120.0


def main():
    P = chapter.Params()
    params, config = plant_params(P), P.config
    race = P.designs(1.0, 1.0)["race"]
    gain = race.gains(params, P.weights, P.dt)["mimo"]
    seeds = pt.spawned_seeds(P.seed, P.limits_seeds)
    run = dict(sources=P.sources, duration_s=P.design_hold_duration_s, dt=P.dt, substeps=P.substeps)
    axes = dict(amplitudes_deg=P.race_limits_amplitudes_deg, periods_s=P.race_limits_periods_s,
                rates_deg_s=P.race_limits_rates_deg_s)
    n = len(P.race_limits_amplitudes_deg) * len(P.race_limits_periods_s) * len(P.race_limits_rates_deg_s) * len(seeds)
    print(f"the race's map: {n} holds of {P.design_hold_duration_s:g} s, {numba.get_num_threads()} numba threads")
    pdz.race_limits(race, params, gain, config, seeds=seeds[:1], amplitudes_deg=[0.0], periods_s=[58.0],
                    rates_deg_s=[0.2], **run)                                              # compile outside the timing
    batch, t_batch = best_of(lambda: pdz.race_limits(race, params, gain, config, seeds=seeds, **axes, **run), n=2)

    def loop_over_runs():
        return np.array([[[[pt.hold_metrics(pt.run(pt.setup(
            "mimo", params, gain, config=config.replace(torsion_amplitude_deg=a, torsion_period_s=per,
                                                        balloon_rate_deg_s=w), seed=s, **race.run_settings(),
            **run)))["peak_error_arcsec"] for s in seeds] for w in axes["rates_deg_s"]] for per in axes["periods_s"]]
            for a in axes["amplitudes_deg"]])
    peaks, t_loop = best_of(loop_over_runs, n=1)
    same = bool(np.array_equal(peaks, batch["peak_error_arcsec"]))
    print(f"  batch (race_limits):              {t_batch:6.2f} s")
    print(f"  loop of pointing.run(setup(...)): {t_loop:6.2f} s")
    print(f"  ratio loop / batch: {t_loop / t_batch:.2f}x; peaks identical to the bit: {same}")
    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        subprocess.run([os.path.join(os.path.dirname(sys.executable), "balloonlqr"), "run", "pointing_design",
                        "--out", out], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t_chapter = time.perf_counter() - t
    print(f"  balloonlqr run pointing_design (defaults): {t_chapter:6.1f} s, target {TARGET_S:g} s: "
          f"{'within' if t_chapter <= TARGET_S else 'OVER'} ({os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
