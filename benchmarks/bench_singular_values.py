"""Singular values of I + L for the 7-state MIMO loop: balloonlqr against python-control.

Runs both on the same loop and frequency grid in one process and prints the
speed ratio and the largest relative difference of the singular values.

    .venv/bin/python benchmarks/bench_singular_values.py [N_FREQUENCIES]
"""

import sys
import time

import control as ct
import numpy as np

from balloonlqr.design import loops, robustness as rb, study
from balloonlqr.model.params import BalloonParams


def best_of(f, repeat=7):
    f()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def main(n=10_000):
    transfer = loops.build_loop("mimo", "motor", BalloonParams(), *study.weights("mimo"))
    w = np.logspace(-3, 3, n)
    ours = lambda: rb.return_difference_sv(rb.loop_response(transfer.A, transfer.B, transfer.K, w))
    sys_rd = ct.ss(transfer.A, transfer.B, transfer.K, np.eye(2))  # frequency response I + K(sI - A)^-1 B
    theirs = lambda: ct.singular_values_response(sys_rd, w)
    t_ours, t_theirs = best_of(ours), best_of(theirs)
    sv_ours = ours()
    sv_theirs = np.asarray(theirs().magnitude)[:, 0, :].T
    diff = np.max(np.abs(sv_ours - sv_theirs) / sv_theirs)
    print(f"7-state MIMO loop, {n} frequencies from 1e-3 to 1e3 rad/s (best of 7)")
    print(f"  balloonlqr.design.robustness: {t_ours * 1e3:8.2f} ms")
    print(f"  control.singular_values_response: {t_theirs * 1e3:8.2f} ms")
    print(f"  speed ratio: {t_theirs / t_ours:.1f}x; max relative difference of the singular values: {diff:.1e}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000)
