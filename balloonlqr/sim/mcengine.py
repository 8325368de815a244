"""The Monte Carlo engine: many Fig. 6 step runs, their figures of merit streamed, no trajectories kept.

:func:`balloonlqr.sim.engine.simulate` keeps every sample of every state
(12 states × 3001 samples × 8 bytes per plant, 2.9 GB for 10⁴ plants) and
then measures them.  Here the same step matrices
(:func:`balloonlqr.sim.discretize.discretize`) are stepped by a compiled kernel
(numba, one thread per plant), which feeds every sample to the same compiled
accumulator of the step figures, :func:`balloonlqr.sim.metrics.step_update`,
that :func:`balloonlqr.sim.metrics.step_metrics` runs over a kept trajectory:
memory is a few kilobytes per plant, whatever the run's length.

The figures therefore have one definition.  What differs is the stepping:
the kernel's matrix-vector products are summed in a fixed loop order, numpy's
by BLAS, so the trajectories (and with them the figures) agree to round-off
only; ``tests/test_simulate.py`` states the bound.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from ..model.dynamics import QG, VW
from . import metrics
from .closed_loop import ClosedLoop
from .discretize import check_times, discretize

__all__ = ["METRICS", "NEUTRAL_RATE_PER_S", "interval_map", "growth_rate", "decay_rate", "step_batch"]

#: The figures of :func:`step_batch`, per plant (settling times are NaN when not settled).  The
#: ``max_abs_voltage_*`` figures are the amplifier outputs' peaks: amperes under the current drive.
METRICS = ("overshoot_deg", "undershoot_deg", "settling_time_s", "settling_time_5pct_s",
           "settling_time_2pct_spread_s", "iae_deg_s", "final_error_deg", "max_abs_voltage_D",
           "max_abs_voltage_W", "min_flywheel_rpm", "max_flywheel_rpm", "final_flywheel_rpm", "diverged_at_s",
           "growth_rate_per_s", "decay_rate_per_s")

#: Rates (1/s) of the interval map's modes below this in magnitude are neutral (no feedback reaches them:
#: the flywheel's angle, and the balloon turning with the decoupler body, whose double eigenvalue at 1
#: floating point splits into rates of order 1e-7/s either side of 0); :func:`decay_rate` skips them.
NEUTRAL_RATE_PER_S = 1e-6


class Steps(NamedTuple):
    """The Lawson step matrices of every plant, the sample step and the hold step stacked on axis 1."""

    Big: np.ndarray     # (N, 2, ns, ns + 6)
    T: np.ndarray       # (N, 2, 6, ns)
    M2: np.ndarray      # (N, 2, 2, 2)
    M3: np.ndarray
    M4: np.ndarray


class Plants(NamedTuple):
    """Per plant: the initial augmented state, the spring constants, the control law ``u = G s``."""

    s0: np.ndarray      # (N, ns)
    k: np.ndarray       # (N, 2)
    G: np.ndarray       # (N, m, ns)


class Grid(NamedTuple):
    """The run: samples, steps per sample, the sample interval (s), the divergence limit on ``|s|``."""

    nsamples: int
    substeps: int
    dt: float
    limit: float


class Command(NamedTuple):
    """The step: its size (deg), its sign, the settling bands' half-widths (:func:`metrics.settling_bands`)."""

    command_deg: float
    sign: float
    bands: np.ndarray


class Outputs(NamedTuple):
    """What the kernel leaves per plant: the step figures' accumulator, the output peaks, the wheel's
    min/max/final speed (rad/s), and the sample at which the state diverged (-1: none)."""

    figures: np.ndarray     # (N, len(metrics.FIGURES) + 4)
    umax: np.ndarray        # (N, m)
    wheel: np.ndarray       # (N, 3)
    diverged: np.ndarray    # (N,)


@njit(cache=True)
def _residual(k, w):
    """The spring residual ``k (sin w - w)`` of one twist."""
    return k * (math.sin(w) - w)


@njit(cache=True)
def _lawson(st, j, kind, k, s, q, v):
    """One Lawson RK4 step of plant j in place (:class:`balloonlqr.sim.discretize.LawsonStep`)."""
    ns = s.shape[0]
    for r in range(6):
        acc = 0.0
        for c in range(ns):
            acc += st.T[j, kind, r, c] * s[c]
        q[r] = acc
    r1a, r1b = _residual(k[0], q[4]), _residual(k[1], q[5])
    r2a = _residual(k[0], q[0] + (st.M2[j, kind, 0, 0] * r1a + st.M2[j, kind, 0, 1] * r1b))
    r2b = _residual(k[1], q[1] + (st.M2[j, kind, 1, 0] * r1a + st.M2[j, kind, 1, 1] * r1b))
    r3a = _residual(k[0], q[0] + (st.M3[j, kind, 0, 0] * r2a + st.M3[j, kind, 0, 1] * r2b))
    r3b = _residual(k[1], q[1] + (st.M3[j, kind, 1, 0] * r2a + st.M3[j, kind, 1, 1] * r2b))
    r4a = _residual(k[0], q[2] + (st.M4[j, kind, 0, 0] * r3a + st.M4[j, kind, 0, 1] * r3b))
    r4b = _residual(k[1], q[3] + (st.M4[j, kind, 1, 0] * r3a + st.M4[j, kind, 1, 1] * r3b))
    v[:ns] = s
    v[ns], v[ns + 1] = r1a, r1b
    v[ns + 2], v[ns + 3] = r2a + r3a, r2b + r3b
    v[ns + 4], v[ns + 5] = r4a, r4b
    for r in range(ns):
        acc = 0.0
        for c in range(ns + 6):
            acc += st.Big[j, kind, r, c] * v[c]
        s[r] = acc


@njit(cache=True)
def _measure(pl, cmd, j, kk, t, s, fig, umax, wheel):
    """Feed sample ``kk`` of plant j to the figures: the step figures, the output peaks, the wheel."""
    metrics.step_update(fig, kk, t, s[QG] * (180.0 / math.pi) - cmd.command_deg, cmd.sign, cmd.bands)
    for iu in range(umax.shape[0]):
        u = 0.0
        for c in range(s.shape[0]):
            u += pl.G[j, iu, c] * s[c]
        if abs(u) > umax[iu]:
            umax[iu] = abs(u)
    w = s[VW]
    wheel[0] = min(wheel[0], w)
    wheel[1] = max(wheel[1], w)
    wheel[2] = w


@njit(cache=True)
def _bounded(s, limit):
    for r in range(s.shape[0]):
        if not (abs(s[r]) <= limit):
            return False
    return True


@njit(cache=True)
def _run(st, pl, grid, cmd, out, j):
    """Step plant j over the grid, measuring each sample as it goes; its results in row j of ``out``."""
    s = pl.s0[j].copy()
    q = np.empty(6)
    v = np.empty(s.shape[0] + 6)
    fig = metrics.new_figures(cmd.bands.shape[0])
    umax = np.zeros(pl.G.shape[1])
    wheel = np.array([np.inf, -np.inf, 0.0])
    out.diverged[j] = -1.0
    for kk in range(grid.nsamples + 1):
        if not _bounded(s, grid.limit):
            out.diverged[j] = kk
            break
        _measure(pl, cmd, j, kk, kk * grid.dt, s, fig, umax, wheel)
        if kk == grid.nsamples:
            break
        for i in range(grid.substeps):
            _lawson(st, j, 0 if i == 0 else 1, pl.k[j], s, q, v)
    out.figures[j] = fig
    out.umax[j] = umax
    out.wheel[j] = wheel


@njit(cache=True, parallel=True)
def _kernel(st, pl, grid, cmd, out):
    """Every plant of the batch, one thread each (:func:`_run`; the NamedTuples are read and written
    inside it: numba's parallel loops write a NamedTuple's arrays to copies)."""
    for j in prange(pl.s0.shape[0]):
        _run(st, pl, grid, cmd, out, j)


def interval_map(steps: dict, ns: int, substeps: int) -> np.ndarray:
    """The linearised loop's map over one sample interval (``sin w ≈ w``), per plant, (N, ns-1, ns-1).

    The linear part of the engine's step matrices: the step that starts at the
    sample, then ``substeps - 1`` hold steps.  The augmented state's constant 1
    is left out; its eigenvalue is 1 exactly.

    Examples
    --------
    >>> from balloonlqr.sim import closed_loop as cl, discretize as dz
    >>> aug, steps, _ = dz.discretize(cl.elevation_loop(None, [[-0.3, -1.3, 1.4]]), "sampled", 0.1)
    >>> interval_map(steps, aug.ns, 1).shape
    (1, 5, 5)
    """
    M = steps["sample"][0][:, :ns, :ns]
    H = steps["hold"][0][:, :ns, :ns]
    for _ in range(substeps - 1):
        M = H @ M
    return M[:, :-1, :-1]


def growth_rate(steps: dict, ns: int, dt: float, substeps: int) -> np.ndarray:
    """Growth rate ``max ln|λ| / Δt`` (1/s) of the linearised loop's map over one sample interval, per plant.

    The map is :func:`interval_map`.

    Examples
    --------
    >>> from balloonlqr.sim import closed_loop as cl, discretize as dz
    >>> aug, steps, _ = dz.discretize(cl.elevation_loop(None, [[-0.3, -1.3, 1.4]]), "sampled", 0.1)
    >>> bool(growth_rate(steps, aug.ns, 0.1, 1)[0] < 0)       # a stable loop decays
    True
    """
    return _rates(steps, ns, dt, substeps).max(axis=-1)


def _rates(steps: dict, ns: int, dt: float, substeps: int) -> np.ndarray:
    """``ln|λ| / Δt`` (1/s) of every eigenvalue of :func:`interval_map`, per plant."""
    lam = np.abs(np.linalg.eigvals(interval_map(steps, ns, substeps)))
    with np.errstate(divide="ignore"):
        return np.log(lam) / dt


def decay_rate(rates: np.ndarray) -> np.ndarray:
    """The slowest decay of each plant's loop: the largest of its modes' rates below −:data:`NEUTRAL_RATE_PER_S`.

    A stable loop's growth rate (:func:`growth_rate`) is that of its neutral modes, round-off about 0;
    this is the rate at which the slowest mode that feedback reaches dies away (its time constant is
    ``-1/rate``).

    Parameters
    ----------
    rates : ndarray, shape (n_plants, n_modes)
        Every mode's ``ln|λ| / Δt`` (1/s).

    Examples
    --------
    >>> decay_rate(np.array([[-1e-8, 2e-8, -0.3, -5e-4], [0.1, -2.0, -1e-7, -1e-7]])).tolist()
    [-0.0005, -2.0]
    """
    r = np.where(rates < -NEUTRAL_RATE_PER_S, rates, -np.inf)
    return r.max(axis=-1)


def _figures(lp: ClosedLoop, out: Outputs, nsamples: int, dt: float) -> dict:
    """The kernel's outputs as :data:`METRICS` (NaN for a diverged plant), by the definitions of :mod:`metrics`."""
    t = np.arange(nsamples + 1) * dt
    F = {name: out.figures[:, i] for i, name in enumerate(metrics.FIGURES)}
    ts = [metrics.settling_from_last(out.figures[:, len(metrics.FIGURES) + b], t) for b in range(4)]
    wheel = out.wheel * 60 / (2 * np.pi)             # rpm, as SimResult.flywheel_rpm
    iw, iD = lp.inputs.index("u_W"), lp.inputs.index("u_D")
    res = {
        "overshoot_deg": F["overshoot"], "undershoot_deg": F["undershoot"],
        "settling_time_s": ts[0], "settling_time_5pct_s": ts[3],
        "settling_time_2pct_spread_s": metrics.band_spread(ts[:3]),
        "iae_deg_s": F["iae"], "final_error_deg": F["error"],
        "max_abs_voltage_D": out.umax[:, iD], "max_abs_voltage_W": out.umax[:, iw],
        "min_flywheel_rpm": wheel[:, 0], "max_flywheel_rpm": wheel[:, 1], "final_flywheel_rpm": wheel[:, 2],
    }
    div = out.diverged >= 0
    res = {key: np.where(div, np.nan, value) for key, value in res.items()}
    res["diverged_at_s"] = np.where(div, out.diverged * dt, np.nan)
    return res


def step_batch(lp: ClosedLoop, t_final: float, dt: float, *, substeps: int = 1,
               divergence_limit: float = 1e8) -> dict:
    """The step figures of every plant of ``lp``, sampled, without keeping trajectories.

    Parameters
    ----------
    lp : ClosedLoop
        An azimuth loop (:func:`balloonlqr.sim.closed_loop.azimuth_loop`), any number of plants.
    t_final, dt, substeps, divergence_limit
        As for :func:`balloonlqr.sim.engine.simulate`.

    Returns
    -------
    dict
        :data:`METRICS` name -> array (N,).  A plant whose state leaves
        ``divergence_limit`` or becomes non-finite has ``diverged_at_s`` set
        (NaN otherwise) and its other figures NaN.  Settling times are NaN
        when the last sample is outside the band (did not settle).

    Examples
    --------
    >>> from balloonlqr.design import synthesis, study
    >>> from balloonlqr.model import design_models
    >>> from balloonlqr.sim import closed_loop as cl
    >>> from balloonlqr.model.params import BalloonParams
    >>> p = BalloonParams()
    >>> d = synthesis.design(design_models.design_model("mimo", p, motor=False), *study.weights("mimo"), 0.1)
    >>> r = step_batch(cl.azimuth_loop("mimo", [p, p], d.K_discrete_zoh), 300.0, 0.1)
    >>> bool(r["overshoot_deg"][0] == r["overshoot_deg"][1]), bool(r["settling_time_s"][0] < 300)
    (True, True)
    """
    if lp.F is None or lp.name == "elevation":
        raise ValueError("step_batch runs the azimuth loops (mimo, siso) only")
    t_final, dt, nsamples = check_times(t_final, dt, substeps)
    command_deg = math.degrees(lp.command)
    if command_deg == 0:
        raise ValueError("step_batch needs a nonzero step command")
    aug, steps, s0 = discretize(lp, "sampled", dt, substeps)
    st = Steps(*(np.ascontiguousarray(np.stack([a, b], axis=1)) for a, b in zip(steps["sample"], steps["hold"])))
    pl = Plants(s0, np.ascontiguousarray(lp.k), np.ascontiguousarray(aug.G))
    cmd = Command(command_deg, 1.0 if command_deg > 0 else -1.0, metrics.settling_bands(command_deg))
    N, m = lp.n_plants, aug.G.shape[1]
    out = Outputs(np.zeros((N, len(metrics.FIGURES) + 4)), np.zeros((N, m)), np.zeros((N, 3)), np.zeros(N))
    _kernel(st, pl, Grid(nsamples, substeps, dt, float(divergence_limit)), cmd, out)
    res = _figures(lp, out, nsamples, dt)
    rates = _rates(steps, aug.ns, dt, substeps)
    res["growth_rate_per_s"] = rates.max(axis=-1)
    res["decay_rate_per_s"] = decay_rate(rates)
    return res
