"""The Monte Carlo engine against what a user would otherwise write, on the same 10⁴ sampled plants.

Every method runs the Fig. 6 step (the sampled MIMO loop, 300 s, on the
nonlinear plant with motors) for the samples that ``balloonlqr.studies.montecarlo``
draws with seed 2026 from the default spec, and measures the step figures:

* **montecarlo, in-process**: ``run_study(..., full=False)``: chunks of 500,
  the compiled kernel of ``balloonlqr.sim.mcengine`` streaming the figures, no
  trajectory kept;
* **montecarlo, LocalCluster**: the same on a 2-worker ``dask.distributed``
  LocalCluster (the time includes starting the cluster);
* **batched simulate, chunks of 500**: ``balloonlqr.sim.engine.simulate`` (which keeps every
  trajectory), then ``step_metrics``, 500 plants per call, on all samples;
* **batched simulate, one call**: the same on the first ``--once-n`` samples in
  one call (its cost per plant grows with the batch: 16 ms at 500 plants, 58 ms
  at 2000, and its trajectories take 2.9 GB at 10⁴), scaled up;
* **per-sample loop**: ``simulate`` + ``step_metrics`` one plant at a time
  (timed on the first ``--loop-n`` samples and scaled up).

Each method runs in a fresh process, so that its peak memory (the process's
maximum resident set, including the interpreter and libraries, whose size
after the imports is printed too) is its own.  All methods do the same
arithmetic, and the printed differences of the overshoot show it.

    .venv/bin/python benchmarks/bench_montecarlo.py [--n 10000] [--once-n 2000] [--loop-n 300]
"""

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np

from balloonlqr.design import study
from balloonlqr.model.params import BalloonParams
from balloonlqr.sim import engine, mcengine, metrics
from balloonlqr.studies import montecarlo as mc, uncertainty as uq

N_DEFAULT, ONCE_N, LOOP_N, SEED = 10000, 2000, 300, 2026


def _maxrss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def child(method: str, n: int) -> dict:
    p = BalloonParams()
    weights = {k: study.weights(k) for k in ("mimo", "siso", "elevation")}
    design = mc.nominal_design(p, weights, "mimo", 0.1, "motor")
    spec = uq.parse_spec()
    sc = mc.Scenario()
    mcengine.step_batch(mc.azimuth_loop(sc, [p], design.K_discrete), 1.0, 0.1)   # load the compiled kernel
    base = _maxrss_mb()
    t0 = time.perf_counter()
    if method in ("mc", "mc_local"):
        table = mc.run_study(n, SEED, spec, sc, p, design, full=False,
                             scheduler="none" if method == "mc" else "local", n_workers=2)
        over = table["overshoot_deg"].to_numpy()
    else:
        # the same samples as run_study draws, chunk by chunk
        parts = []
        for task in mc.chunk_tasks(max(n, 500), 500, SEED, spec=spec, scenario=sc, nominal=p, design=design):
            u = np.random.default_rng(task.seed).random((task.n, len(spec.names)))
            parts += uq.params_from_factors(spec, uq.factors(spec, u), p)
        parts = parts[:n]
        if method.startswith("simulate"):
            size = 500 if method == "simulate_chunks" else n
            over = []
            for i in range(0, n, size):
                res = engine.simulate(mc.azimuth_loop(sc, parts[i:i + size], design.K_discrete), sc.t_final,
                                      sc.dt)
                over += [m["overshoot_deg"] for m in metrics.step_metrics(res, sc.command_deg)]
                del res
            over = np.array(over)
        else:
            one = [engine.simulate(mc.azimuth_loop(sc, [q], design.K_discrete), sc.t_final, sc.dt) for q in parts]
            over = np.array([metrics.step_metrics(r, sc.command_deg)[0]["overshoot_deg"] for r in one])
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "n": n, "maxrss_mb": _maxrss_mb(), "base_mb": base, "overshoot": over.tolist()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=N_DEFAULT)
    ap.add_argument("--once-n", type=int, default=ONCE_N)
    ap.add_argument("--loop-n", type=int, default=LOOP_N)
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        print(json.dumps(child(a.child[0], int(a.child[1]))))
        return
    rows = {}
    for method, n in (("mc", a.n), ("mc_local", a.n), ("simulate_chunks", a.n),
                      ("simulate_once", min(a.once_n, a.n)), ("loop", min(a.loop_n, a.n))):
        out = subprocess.run([sys.executable, __file__, "--child", method, str(n)], capture_output=True,
                             text=True, check=True)
        rows[method] = json.loads(out.stdout.strip().splitlines()[-1])
    ref = np.array(rows["mc"]["overshoot"])
    names = {"mc": "montecarlo, in-process", "mc_local": "montecarlo, 2-worker LocalCluster",
             "simulate_chunks": "batched simulate, chunks of 500", "simulate_once": "batched simulate, one call",
             "loop": "per-sample simulate loop"}
    print(f"{a.n} sampled plants (seed {SEED}, default spec), Fig. 6 step, 300 s at 10 Hz, nonlinear plant")
    print(f"{'method':38s} {'wall (s)':>10s} {'per plant (ms)':>15s} {'peak RSS (MB)':>14s} "
          f"{'after imports':>14s} {'vs montecarlo':>14s} {'max |Δ overshoot| (deg)':>24s}")
    t_mc = rows["mc"]["seconds"]
    for method, r in rows.items():
        per = r["seconds"] / r["n"]
        wall = per * a.n
        dev = np.max(np.abs(np.array(r["overshoot"]) - ref[:r["n"]]))
        note = "" if r["n"] == a.n else f"  (timed on {r['n']}, time scaled; memory at {r['n']})"
        print(f"{names[method]:38s} {wall:10.2f} {1e3 * per:15.3f} {r['maxrss_mb']:14.0f} {r['base_mb']:14.0f} "
              f"{wall / t_mc:13.1f}x {dev:24.1e}{note}")
    target = t_mc <= 15 and rows["mc"]["maxrss_mb"] <= 1536
    print(f"target (10^4 plants <= 15 s and <= 1.5 GB, in-process): "
          f"{'met' if target else 'NOT met'} ({t_mc:.1f} s, {rows['mc']['maxrss_mb']:.0f} MB)")


if __name__ == "__main__":
    main()
