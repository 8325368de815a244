"""The Fig. 6 closed loop: balloonlqr's engine against python-control's input_output_response.

Both run the same loop: the nonlinear azimuth plant with motor dynamics
(Eqs. (1)-(10), (30)-(31)) under the MIMO controller sampled at 10 Hz with
zero-order-hold voltages, 300 s from the 60 rpm steady state, 10 deg step.
python-control integrates the plant over each sample interval with
``control.input_output_response`` (LSODA, rtol 1e-10), with the same controller
arithmetic between intervals.  Printed: wall times, their ratio, and the
largest difference in azimuth between the two.  A second part times a batch
of 1000 perturbed plants in one call.

    .venv/bin/python benchmarks/bench_simulation.py
"""

import time

import control as ct
import numpy as np

from balloonlqr.model import dynamics, design_models as models
from balloonlqr.sim import simulate as sm
from balloonlqr.design import synthesis
from balloonlqr.model.params import BalloonParams

T_FINAL, DT = 300.0, 0.1


def control_library_run(lp, p):
    plant = ct.nlsys(lambda t, x, u, params: dynamics.azimuth_rhs(p, x, u), None,
                     inputs=2, outputs=12, states=12, name="azimuth")
    n = int(round(T_FINAL / DT))
    law, rates = sm.reference_controller(lp)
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
    d = synthesis.design(models.design_model("mimo", p, motor=False), [1, 0, 50, 1000, 0], [1, 10], DT)
    lp = sm.azimuth_loop("mimo", p, d.K_discrete_zoh)
    sm.simulate(lp, T_FINAL, DT)  # warm up
    times = []
    for _ in range(5):
        t = time.perf_counter()
        ours = sm.simulate(lp, T_FINAL, DT)
        times.append(time.perf_counter() - t)
    t_ours = min(times)
    t = time.perf_counter()
    psi_ct = control_library_run(lp, p)
    t_ct = time.perf_counter() - t
    dev = np.max(np.abs(ours.x[0, :, 2] - psi_ct))
    print(f"Fig. 6 loop, {T_FINAL:.0f} s at a {DT} s ZOH controller, nonlinear plant with motors")
    print(f"  balloonlqr.sim.simulate (best of 5):            {t_ours:8.3f} s")
    print(f"  control.input_output_response per interval: {t_ct:8.3f} s")
    print(f"  speed ratio: {t_ct / t_ours:.0f}x; max |Δψ| between them: {dev:.1e} rad")

    rng = np.random.default_rng(20261213)
    plist = [p.varied(friction=rng.uniform(-1, 1), motor_constant=rng.uniform(-0.5, 0.5)) for _ in range(1000)]
    t = time.perf_counter()
    batch = sm.simulate(sm.azimuth_loop("mimo", plist, d.K_discrete_zoh), T_FINAL, DT)
    t_batch = time.perf_counter() - t
    print(f"  1000 perturbed plants x {T_FINAL:.0f} s in one call: {t_batch:.2f} s "
          f"(worst overshoot {max(m['overshoot_deg'] for m in sm.step_metrics(batch, 10)):.2f} deg)")


if __name__ == "__main__":
    main()
