"""The pointing engine against a straightforward solve_ivp implementation with stick/slip events.

Part 1, the speed target: one hour at 10 Hz of each loop with every error
source on (``balloonlqr.studies.pointing``, stepped by the compiled engine of
``balloonlqr.sim.stickslip``), against the target of 2 s per loop-hour.

Part 2, side by side at matched accuracy: the decoupler-only hold with
stiction, flight-train torsion and balloon rotation (stick-slip throughout),
30 s.  (Over longer windows the stick-slip trajectories of any two methods
diverge, as chaotic ones do: at 60 s the engine and the fine reference differ
by about 0.5 % of the error, so accuracy is compared over 30 s.)  The fine
reference is ``pointing.reference_run`` with ``pointing.REFERENCE_SOLVER``
(``balloonlqr.sim.stickslip_reference.simulate_events``: solve_ivp, DOP853,
every stick/slip transition an event, rtol 1e-10).  The engine runs at its
default 40 substeps per sample; solve_ivp runs, with DOP853 and with Radau, at
the loosest rtol of 1e-1 ... 1e-9 whose largest azimuth error against the fine
reference is no larger than the engine's: the first ratio, solve_ivp loosened
to the engine's accuracy.  Then the engine is tightened (its substeps doubled)
until its error is no larger than that solve_ivp run's: the second ratio,
the engine made as accurate as solve_ivp.  Printed: the times,
the errors and both ratios for each method; the fine reference is also
integrated by Radau at rtol 1e-10, to show how far the two fine references are
apart.

    .venv/bin/python benchmarks/bench_pointing.py
"""

import time

import numpy as np

from balloonlqr.studies import pointing as pt
from balloonlqr.design import study
from balloonlqr.model.params import BalloonParams
from balloonlqr.sim.engine import SimulationError

P = BalloonParams()
G = pt.loop_gains(P, {loop: study.weights(loop) for loop in ("mimo", "siso", "elevation")}, 0.1)


def best_of(fn, n=3):
    out, times = None, []
    for _ in range(n):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return out, min(times)


def main():
    pt.run(pt.setup("elevation", P, G["elevation"], duration_s=60.0))    # compile (or load) the engine
    print("Part 1: one hour at 10 Hz, every error source on (best of 3)")
    for loop in pt.LOOPS:
        s = pt.setup(loop, P, G[loop], duration_s=3600.0, seed=1)
        _, t_run = best_of(lambda: pt.run(s))
        _, t_setup = best_of(lambda: pt.setup(loop, P, G[loop], duration_s=3600.0, seed=1))
        print(f"  {loop:15s} setup {t_setup:6.3f} s + run {t_run:6.3f} s   (target 2 s: "
              f"{2.0 / (t_setup + t_run):.0f}x under it)")

    T = 30.0
    src = ["stiction", "flight_train_torsion", "balloon_rotation"]
    s = pt.setup("decoupler_only", P, G["decoupler_only"], sources=src, duration_s=T)
    print(f"\nPart 2: decoupler-only hold, {' + '.join(src)}, {T:.0f} s")
    t = time.perf_counter()
    fine = pt.reference_run(s, **pt.REFERENCE_SOLVER)
    print(f"  fine reference, solve_ivp DOP853 rtol 1e-10 with events: {time.perf_counter() - t:7.2f} s "
          f"({int(fine.stick_events.sum())} sticks)")
    t = time.perf_counter()
    radau = pt.reference_run(s, **{**pt.REFERENCE_SOLVER, "method": "Radau"})
    print(f"  the same with Radau rtol 1e-10:                          {time.perf_counter() - t:7.2f} s, "
          f"max |Δψ| from DOP853's {np.abs(radau.error_arcsec - fine.error_arcsec).max():.2g}″")
    eng, t_eng = best_of(lambda: pt.run(s))
    err_eng = np.abs(eng.error_arcsec - fine.error_arcsec).max()
    print(f"  engine, 40 substeps (best of 3):                         {t_eng:7.4f} s, "
          f"max |Δψ| {err_eng:.2g}″")
    for method in ("DOP853", "Radau"):
        for rtol in (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9):
            t = time.perf_counter()
            try:
                r = pt.reference_run(s, method=method, rtol=rtol, atol=rtol * 1e-3)
            except SimulationError as exc:               # too loose to integrate the stick/slip events
                print(f"  solve_ivp {method:6s} with events, rtol {rtol:.0e}:           failed ({exc})")
                continue
            t_ivp = time.perf_counter() - t
            err = np.abs(r.error_arcsec - fine.error_arcsec).max()
            print(f"  solve_ivp {method:6s} with events, rtol {rtol:.0e}:           {t_ivp:7.2f} s, "
                  f"max |Δψ| {err:.2g}″")
            if err <= err_eng:
                break
        # rtol 1e-3 is already more accurate than the engine at 40 substeps: tighten the engine (more
        # substeps, doubling) until its error is no larger than solve_ivp's, and compare the times there
        n, (tighter, t_n) = 40, (eng, t_eng)
        while np.abs(tighter.error_arcsec - fine.error_arcsec).max() > err and n < MAX_SUBSTEPS:
            n *= 2
            s_n = pt.setup("decoupler_only", P, G["decoupler_only"], sources=src, duration_s=T, substeps=n)
            tighter, t_n = best_of(lambda: pt.run(s_n))
        err_n = np.abs(tighter.error_arcsec - fine.error_arcsec).max()
        matched = err_n <= err
        print(f"  engine tightened to {n} substeps: {t_n:7.4f} s, max |Δψ| {err_n:.2g}″ "
              f"({'no larger than' if matched else 'still above'} solve_ivp {method} rtol {rtol:.0e}'s {err:.2g}″)")
        print(f"  ratios: solve_ivp {method} at rtol {rtol:.0e} (error {err:.2g}″, at most the engine's {err_eng:.2g}″) "
              f"/ engine at 40 substeps = {t_ivp / t_eng:.0f}x; / engine tightened to {n} substeps (error "
              f"{err_n:.2g}″) = {t_ivp / t_n:.1f}x{'' if matched else ' (not matched: MAX_SUBSTEPS reached)'}")


#: The most substeps the tightened engine tries (the error of the held friction torques falls as 1/substeps).
MAX_SUBSTEPS = 40 * 2 ** 10


if __name__ == "__main__":
    main()
