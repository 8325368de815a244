"""The Fig. 6 closed loop: balloonlqr's engine against python-control's input_output_response.

Both run the same loop: the nonlinear azimuth plant with motor dynamics
(Eqs. (1)-(10), (30)-(31)) under the MIMO controller sampled at 10 Hz with
zero-order-hold voltages, 300 s from the 60 rpm steady state, 10 deg step.
python-control integrates the plant over each sample interval with
``control.input_output_response`` (LSODA, rtol 1e-10), with the same controller
arithmetic between intervals.  Printed: wall times, their ratio, and the
largest difference in azimuth between the two.  A second part times a batch
of 1000 perturbed plants in one call, kept (``engine.simulate`` + ``metrics.step_metrics``)
and streamed (the compiled ``mcengine.step_batch``), and prints how far their figures differ.

    .venv/bin/python benchmarks/bench_simulation.py
"""

import time

import control as ct
import numpy as np

from balloonlqr.design import study, synthesis
from balloonlqr.model import dynamics, design_models as models
from balloonlqr.model.params import BalloonParams
from balloonlqr.sim import closed_loop as cl, engine, mcengine, metrics, reference

T_FINAL, DT, STEP = study.RUN["t_final"], study.RUN["dt"], study.RUN["command_deg"]


def control_library_run(lp, p):
    plant = ct.nlsys(lambda t, x, u, params: dynamics.azimuth_rhs(p, x, u), None,
                     inputs=2, outputs=12, states=12, name="azimuth")
    n = int(round(T_FINAL / DT))
    law, rates = reference.reference_controller(lp)
    x = lp.x0[0].copy()
    xi = np.zeros_like(rates(x))
    psi = np.empty(n + 1)
    for k in range(n + 1):
        psi[k] = x[dynamics.QG]
        u = law(x, xi)
        xi = xi + DT * rates(x)
        if k == n:
            break
        resp = ct.input_output_response(plant, [k * DT, (k + 1) * DT], np.column_stack([u, u]), x,
                                        solve_ivp_method="LSODA",
                                        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})
        x = resp.states[:, -1]
    return psi


def main():
    p = BalloonParams()
    d = synthesis.design(models.design_model("mimo", p, motor=False), *study.weights("mimo"), DT)
    lp = cl.azimuth_loop("mimo", p, d.K_discrete_zoh)
    engine.simulate(lp, T_FINAL, DT)  # warm up
    times = []
    for _ in range(5):
        t = time.perf_counter()
        ours = engine.simulate(lp, T_FINAL, DT)
        times.append(time.perf_counter() - t)
    t_ours = min(times)
    t = time.perf_counter()
    psi_ct = control_library_run(lp, p)
    t_ct = time.perf_counter() - t
    dev = np.max(np.abs(ours.x[0, :, 2] - psi_ct))
    print(f"Fig. 6 loop, {T_FINAL:.0f} s at a {DT} s ZOH controller, nonlinear plant with motors")
    print(f"  balloonlqr.sim.engine.simulate (best of 5):    {t_ours:8.3f} s")
    print(f"  control.input_output_response per interval: {t_ct:8.3f} s")
    print(f"  speed ratio: {t_ct / t_ours:.0f}x; max |Δψ| between them: {dev:.1e} rad")

    rng = np.random.default_rng(20261213)
    plist = [p.varied(friction=rng.uniform(-1, 1), motor_constant=rng.uniform(-0.5, 0.5)) for _ in range(1000)]
    batch_lp = cl.azimuth_loop("mimo", plist, d.K_discrete_zoh)
    t = time.perf_counter()
    kept = metrics.step_metrics(engine.simulate(batch_lp, T_FINAL, DT), STEP)
    t_batch = time.perf_counter() - t
    mcengine.step_batch(cl.azimuth_loop("mimo", plist[:2], d.K_discrete_zoh), 1.0, DT)   # compile
    t = time.perf_counter()
    streamed = mcengine.step_batch(batch_lp, T_FINAL, DT)
    t_stream = time.perf_counter() - t
    over = np.array([m["overshoot_deg"] for m in kept])
    print(f"  1000 perturbed plants x {T_FINAL:.0f} s, kept and measured: {t_batch:.2f} s; streamed "
          f"(compiled): {t_stream:.2f} s (worst overshoot {over.max():.2f} deg; largest difference of the "
          f"two paths' overshoots {np.max(np.abs(streamed['overshoot_deg'] - over)):.1e} deg)")


if __name__ == "__main__":
    main()
