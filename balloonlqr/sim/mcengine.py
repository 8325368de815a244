"""The Monte Carlo engine: many Fig. 6 step runs, their figures of merit streamed, no trajectories kept.

:func:`balloonlqr.sim.simulate.simulate` keeps every sample of every state
(12 states × 3001 samples × 8 bytes per plant, 2.9 GB for 10⁴ plants) and
then measures them.  Here the same step matrices (the Lawson RK4 step of
:func:`balloonlqr.sim.simulate._step_matrices`, exact for the linear part) are
stepped by a compiled kernel (numba, one thread per plant), which updates
the figures of :func:`balloonlqr.sim.simulate.step_metrics` at every sample as it
goes: memory is a few kilobytes per plant, whatever the run's length.

The kernel does the arithmetic of :func:`balloonlqr.sim.simulate._step_through`
in the same order per plant, so its figures equal those of ``simulate`` +
``step_metrics`` to round-off (``tests/test_montecarlo.py`` checks it).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from . import simulate as sm
from ..model.dynamics import QG, VW

__all__ = ["METRICS", "interval_map", "growth_rate", "step_batch"]

#: The figures of :func:`step_batch`, per plant (settling times are NaN when not settled).
METRICS = ("overshoot_deg", "undershoot_deg", "settling_time_s", "settling_time_5pct_s",
           "settling_time_2pct_spread_s", "iae_deg_s", "final_error_deg", "max_abs_voltage_D",
           "max_abs_voltage_W", "min_flywheel_rpm", "max_flywheel_rpm", "final_flywheel_rpm", "diverged_at_s", "growth_rate_per_s")


@njit(cache=True, parallel=True)
def _kernel(Big, T, M2, M3, M4, kk, s0, G, cmd, sign, bands, nsamples, substeps, dt, limit, out):
    """Step every plant; ``out`` (N, 16) gets, per plant: overshoot, undershoot, last-outside index
    for each of the 4 bands (-1: never outside), IAE, final error, max |u| (2), min/max/final
    ψ̇_W (rad/s), the diverged sample (-1: none), and 2 spare slots."""
    N = s0.shape[0]
    ns = s0.shape[1]
    m = G.shape[1]
    nb = bands.shape[0]
    for j in prange(N):
        s = s0[j].copy()
        v = np.empty(ns + 6)
        sn = np.empty(ns)
        q = np.zeros(6)
        over = 0.0
        under = 0.0
        crossed = False
        last = np.full(nb, -1.0)
        iae = 0.0
        prev_abs = 0.0
        umax = np.zeros(m)
        wmin = np.inf
        wmax = -np.inf
        err = 0.0
        div = -1.0
        for i in range(nsamples * substeps + 1):
            if i % substeps == 0:
                k = i // substeps
                ok = True
                for r in range(ns):
                    if not (abs(s[r]) <= limit):
                        ok = False
                if not ok:
                    div = k
                    break
                err = (s[QG] - cmd) * (180.0 / math.pi)
                e = sign * err
                if e > over:
                    over = e
                if e >= 0:
                    crossed = True
                if crossed and -e > under:
                    under = -e
                a = abs(err)
                for b in range(nb):
                    if a > bands[b]:
                        last[b] = k
                if k > 0:
                    iae += 0.5 * (a + prev_abs) * dt
                prev_abs = a
                w = s[VW]
                if w < wmin:
                    wmin = w
                if w > wmax:
                    wmax = w
                for iu in range(m):
                    uq = 0.0
                    for c in range(ns):
                        uq += G[j, iu, c] * s[c]
                    if abs(uq) > umax[iu]:
                        umax[iu] = abs(uq)
                if k == nsamples:
                    break
            kind = 0 if i % substeps == 0 else 1
            # the stages' twists, then the residuals (sin w - w) k, as in simulate._step_through
            for r in range(6):
                acc = 0.0
                for c in range(ns):
                    acc += T[j, kind, r, c] * s[c]
                q[r] = acc
            r1a = kk[j, 0] * (math.sin(q[4]) - q[4])
            r1b = kk[j, 1] * (math.sin(q[5]) - q[5])
            wa = q[0] + (M2[j, kind, 0, 0] * r1a + M2[j, kind, 0, 1] * r1b)
            wb = q[1] + (M2[j, kind, 1, 0] * r1a + M2[j, kind, 1, 1] * r1b)
            r2a = kk[j, 0] * (math.sin(wa) - wa)
            r2b = kk[j, 1] * (math.sin(wb) - wb)
            wa = q[0] + (M3[j, kind, 0, 0] * r2a + M3[j, kind, 0, 1] * r2b)
            wb = q[1] + (M3[j, kind, 1, 0] * r2a + M3[j, kind, 1, 1] * r2b)
            r3a = kk[j, 0] * (math.sin(wa) - wa)
            r3b = kk[j, 1] * (math.sin(wb) - wb)
            wa = q[2] + (M4[j, kind, 0, 0] * r3a + M4[j, kind, 0, 1] * r3b)
            wb = q[3] + (M4[j, kind, 1, 0] * r3a + M4[j, kind, 1, 1] * r3b)
            r4a = kk[j, 0] * (math.sin(wa) - wa)
            r4b = kk[j, 1] * (math.sin(wb) - wb)
            for c in range(ns):
                v[c] = s[c]
            v[ns], v[ns + 1] = r1a, r1b
            v[ns + 2], v[ns + 3] = r2a + r3a, r2b + r3b
            v[ns + 4], v[ns + 5] = r4a, r4b
            for r in range(ns):
                acc = 0.0
                for c in range(ns + 6):
                    acc += Big[j, kind, r, c] * v[c]
                sn[r] = acc
            for r in range(ns):
                s[r] = sn[r]
        out[j, 0] = over
        out[j, 1] = under
        for b in range(nb):
            out[j, 2 + b] = last[b]
        out[j, 6] = iae
        out[j, 7] = err
        out[j, 8] = umax[0]
        out[j, 9] = umax[1] if m > 1 else 0.0
        out[j, 10] = wmin
        out[j, 11] = wmax
        out[j, 12] = s[VW]
        out[j, 13] = div


def _settling(last: np.ndarray, nsamples: int, dt: float) -> np.ndarray:
    """Settling time from the last index outside the band: 0 if never, NaN if still outside at the end."""
    t = (last + 1) * dt                        # the sample time, as simulate.settling_time gives it
    t = np.where(last < 0, 0.0, t)
    return np.where(last >= nsamples, np.nan, t)


def interval_map(steps: dict, ns: int, substeps: int) -> np.ndarray:
    """The linearised loop's map over one sample interval (``sin w ≈ w``), per plant, (N, ns-1, ns-1).

    The linear part of the engine's step matrices: the step that starts at the
    sample, then ``substeps - 1`` hold steps.  The augmented state's constant 1
    is left out; its eigenvalue is 1 exactly.
    """
    M = steps["sample"][0][:, :ns, :ns]
    H = steps["hold"][0][:, :ns, :ns]
    for _ in range(substeps - 1):
        M = H @ M
    return M[:, :-1, :-1]


def growth_rate(steps: dict, ns: int, dt: float, substeps: int) -> np.ndarray:
    """Growth rate ``max ln|λ| / Δt`` (1/s) of the linearised loop's map over one sample interval, per plant.

    The map is :func:`interval_map`.
    """
    lam = np.abs(np.linalg.eigvals(interval_map(steps, ns, substeps))).max(axis=-1)
    with np.errstate(divide="ignore"):
        return np.log(lam) / dt


def step_batch(lp: sm.ClosedLoop, t_final: float, dt: float, *, substeps: int = 1,
               divergence_limit: float = 1e8) -> dict:
    """The step figures of every plant of ``lp``, sampled mode, without keeping trajectories.

    Parameters
    ----------
    lp : ClosedLoop
        An azimuth loop (:func:`balloonlqr.sim.simulate.azimuth_loop`), any number of plants.
    t_final, dt, substeps, divergence_limit
        As for :func:`balloonlqr.sim.simulate.simulate`.

    Returns
    -------
    dict
        :data:`METRICS` name -> array (N,).  A plant whose state leaves
        ``divergence_limit`` or becomes non-finite has ``diverged_at_s`` set
        (NaN otherwise) and its other figures NaN.  Settling times are NaN
        when the last sample is outside the band (did not settle).
    """
    if lp.F is None or lp.name == "elevation":
        raise ValueError("step_batch runs the azimuth loops (mimo, siso) only")
    t_final, dt, nsamples = sm._check_times(t_final, dt, substeps)
    aug = sm._augmented(lp, "sampled")
    steps = sm._step_matrices(lp, aug, dt, dt / substeps)
    stack = [np.ascontiguousarray(np.stack([steps["sample"][i], steps["hold"][i]], axis=1)) for i in range(5)]
    s0 = sm._initial_state(lp, aug)
    step = abs(math.degrees(lp.command))
    if step == 0:
        raise ValueError("step_batch needs a nonzero step command")
    b2, b5 = sm.SETTLING_BANDS
    spread = sm.SETTLING_BAND_SPREAD
    bands = np.array([b2, b2 * (1 - spread), b2 * (1 + spread), b5]) * step
    sign = 1.0 if lp.command >= 0 else -1.0
    out = np.zeros((lp.n_plants, 16))
    _kernel(*stack, np.ascontiguousarray(lp.k), s0, np.ascontiguousarray(aug.G), lp.command, sign, bands,
            nsamples, substeps, dt, float(divergence_limit), out)
    rpm = 60 / (2 * np.pi)
    ts = [_settling(out[:, 2 + b], nsamples, dt) for b in range(4)]
    res = {
        "overshoot_deg": out[:, 0], "undershoot_deg": out[:, 1],
        "settling_time_s": ts[0], "settling_time_5pct_s": ts[3],
        "settling_time_2pct_spread_s": np.round(np.maximum.reduce(ts[:3]) - np.minimum.reduce(ts[:3]), 9),
        "iae_deg_s": out[:, 6], "final_error_deg": out[:, 7],
        "max_abs_voltage_D": out[:, 9] if lp.name == "mimo" else out[:, 8],
        "max_abs_voltage_W": out[:, 8] if lp.name == "mimo" else np.zeros(lp.n_plants),
        "min_flywheel_rpm": out[:, 10] * rpm, "max_flywheel_rpm": out[:, 11] * rpm,
        "final_flywheel_rpm": out[:, 12] * rpm,
    }
    div = out[:, 13] >= 0
    for key in res:
        res[key] = np.where(div, np.nan, res[key])
    res["diverged_at_s"] = np.where(div, out[:, 13] * dt, np.nan)
    res["growth_rate_per_s"] = growth_rate(steps, aug.ns, dt, substeps)
    return res
