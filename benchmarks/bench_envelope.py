"""The pointing chapter's envelope maps: one batch of the compiled engine against a Python loop over runs.

The first map of the pointing chapter at its defaults (7 twist amplitudes × 5 balloon rates × 5 seeds,
300 s holds, every source but the wind), for the MIMO loop: 175 runs.  Side by side:

* ``envelope.hold_cells``: every run assembled once per seed and once per cell, then stepped by one call
  of ``stickslip.simulate_batch`` (numba's threads over the runs);
* the loop a user would otherwise write: ``pointing.run(pointing.setup(...))`` for each cell and seed.

The two give the same numbers to the last bit (``tests/test_envelope.py``), so the accuracy is matched
by construction.  Printed: both times (best of 3), their ratio, and the batch's time with numba held to
one thread (the ratio the batch's assembly alone buys).

    .venv/bin/python benchmarks/bench_envelope.py
"""

import time

import numba
import numpy as np

from balloonlqr.chapters import pointing_accuracy as chapter, pointing_envelope as penv
from balloonlqr.studies import pointing as pt
from balloonlqr.studies.pointing import envelope as pe
from bench_pointing import best_of          # the same timing rule (best of n) as the pointing benchmark


def main():
    P = chapter.Params()
    ch = chapter.start(P)
    cfg, loop = P.config, "mimo"
    seeds = pt.spawned_seeds(P.seed, P.envelope_seeds)
    configs = [cfg.replace(torsion_amplitude_deg=a, balloon_rate_deg_s=w)
               for a in P.envelope_amplitudes_deg for w in P.envelope_rates_deg_s]
    kw = penv.run_settings(ch)
    n = len(configs) * len(seeds)
    print(f"MIMO envelope map: {len(configs)} cells x {len(seeds)} seeds = {n} holds of {P.envelope_duration_s:g} s, "
          f"{numba.get_num_threads()} numba threads")
    pe.hold_cells(loop, ch.params, ch.gains[loop], configs[:1], seeds[:1], **kw)       # compile outside the timing
    batch, t_batch = best_of(lambda: pe.hold_cells(loop, ch.params, ch.gains[loop], configs, seeds, **kw))
    numba.set_num_threads(1)
    _, t_one = best_of(lambda: pe.hold_cells(loop, ch.params, ch.gains[loop], configs, seeds, **kw))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)

    def loop_over_runs():
        return np.array([[pt.hold_metrics(pt.run(pt.setup(loop, ch.params, ch.gains[loop], config=c, seed=s, **kw)))
                          ["peak_error_arcsec"] for s in seeds] for c in configs])
    peaks, t_loop = best_of(loop_over_runs)
    same = bool(np.array_equal(peaks, batch["peak_error_arcsec"]))
    print(f"  batch (simulate_batch):           {t_batch:6.2f} s  ({1e3 * t_batch / n:5.1f} ms a hold)")
    print(f"  batch, one numba thread:          {t_one:6.2f} s")
    print(f"  loop of pointing.run(setup(...)): {t_loop:6.2f} s  ({1e3 * t_loop / n:5.1f} ms a hold)")
    print(f"  ratio loop / batch: {t_loop / t_batch:.2f}x (one thread: {t_loop / t_one:.2f}x); "
          f"peaks identical to the bit: {same}")


if __name__ == "__main__":
    main()
