"""Running a :class:`~balloonlqr.studies.pointing.setup.Setup`, and the figures of a hold and of a slew.

The statistics are those of :mod:`balloonlqr.sim.metrics` (rms, peak, 95th
percentile of ``|error|``, the settling time in a band), over the hold window
after the first :data:`~balloonlqr.studies.pointing.config.HOLD_WINDOW_S`.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Callable, Sequence

import numba
import numpy as np
from threadpoolctl import threadpool_limits

from ...model.dynamics import VG, VW
from ...sim import metrics
from ...sim import stickslip as ss
from ...sim.engine import SimulationError
from ...sim.stickslip_reference import simulate_events
from ..progress import bar
from .config import ARCSEC, HOLD_WINDOW_S, REQUIREMENT_ARCSEC, RPM
from .setup import Setup

__all__ = ["Run", "run", "run_many", "threaded", "engine_threads", "reference_run", "hold_metrics", "slew_metrics"]


@dataclass
class Run:
    """A simulated pointing run.

    Attributes
    ----------
    t : ndarray (nt,)
    error_arcsec : ndarray (nt,)
        True pointing error (command − angle) at the samples, arcsec.
    x : ndarray (nt, n)
        Plant state at the samples.
    u : ndarray (nt - 1, m)
        Amplifier outputs applied over each interval (V).
    u_unlimited : ndarray (nt - 1, mc)
        The controller's outputs before the limits.
    saturated : ndarray (nt - 1,) of bool
    stick_events : ndarray (nb,)
        How many times each bearing stuck.
    setup : Setup
    """

    t: np.ndarray
    error_arcsec: np.ndarray
    x: np.ndarray
    u: np.ndarray
    u_unlimited: np.ndarray
    saturated: np.ndarray
    stick_events: np.ndarray
    setup: Setup

    @classmethod
    def of(cls, s: Setup, out: ss.Outputs) -> "Run":
        """The run of ``s`` from the engine's (or the reference's) outputs."""
        return cls(s.t, out.error / ARCSEC, out.x, out.u, out.u_unlimited, out.saturated, out.stick_events, s)

    @property
    def flywheel_rpm_rel(self) -> np.ndarray:
        """Flywheel speed relative to the gondola, rpm (azimuth loops)."""
        return (self.x[:, VW] - self.x[:, VG]) / RPM

    @property
    def controlled(self) -> list:
        """The amplifier inputs the controller drives."""
        return list(self.setup.controlled)


def run(s: Setup) -> Run:
    """Step a :class:`Setup` with the compiled engine (:func:`balloonlqr.sim.stickslip.simulate`).

    Raises
    ------
    balloonlqr.sim.engine.SimulationError
        If the state diverges.
    """
    out, code = ss.simulate(s.model)
    if code:
        raise SimulationError(f"the {s.loop} {s.scenario} run diverged at t = {(code - 1) * s.dt:g} s")
    return Run.of(s, out)


def reference_run(s: Setup, **solver) -> Run:
    """The same run integrated by the event-based reference
    (:func:`balloonlqr.sim.stickslip_reference.simulate_events`; ``solver``: its rtol, atol, method, max_step)."""
    return Run.of(s, simulate_events(s.model, s.continuous, **solver))


def engine_threads():
    """A context in which BLAS runs one thread, for runs of the engine on numba's threads.

    OpenBLAS's threads keep spinning for a while after each call, on the cores the engine's threads need: with
    the runs' set-up (small matrices) between them, the design chapter's Monte Carlo ran 1.56 times slower on
    2 cores than with one BLAS thread (December 2026).  One thread gives the same results.
    """
    return threadpool_limits(limits=1, user_api="blas")


def threaded(jobs: Sequence[Callable], *, desc: str) -> list:
    """Call each job on as many threads as numba's (the engine releases the GIL), BLAS on one
    (:func:`engine_threads`); the results in their order, with a progress bar when the command shows one
    (:mod:`~balloonlqr.studies.progress`)."""
    with engine_threads(), ThreadPoolExecutor(max_workers=numba.get_num_threads()) as pool:
        return list(bar(pool.map(lambda job: job(), jobs), desc, total=len(jobs)))


def run_many(jobs: Sequence[Callable[[], Setup]], *, desc: str = "pointing runs") -> list[Run]:
    """Build and run each job's :class:`Setup`, on as many threads as numba's (the engine releases the GIL).

    ``jobs`` are callables that return a setup; the runs come back in their order, the same runs as one
    after the other would give (each is the compiled engine on its own inputs), with a progress bar when
    the command shows one (:mod:`~balloonlqr.studies.progress`).
    """
    return threaded([lambda job=job: run(job()) for job in jobs], desc=desc)


def hold_metrics(r: Run) -> dict:
    """The hold statistics over the window after the first :data:`HOLD_WINDOW_S` s.

    Returns
    -------
    dict
        ``rms_error_arcsec``, ``peak_error_arcsec``, ``p95_error_arcsec`` (of
        ``|error|``, :mod:`balloonlqr.sim.metrics`), ``meets_0p1_deg`` (peak ≤
        0.1°), ``max_abs_voltage`` (of the controlled amplifiers, V),
        ``saturated_fraction`` (samples with an output at a limit), and for the
        MIMO loop ``flywheel_rpm_min`` / ``_max`` (relative to the gondola);
        also ``stick_events`` per bearing.
    """
    win = r.t >= HOLD_WINDOW_S
    e = r.error_arcsec[win]
    wu = win[:-1]
    peak = float(metrics.peak(e))
    out = {
        "rms_error_arcsec": float(metrics.rms(e)),
        "peak_error_arcsec": peak,
        "p95_error_arcsec": float(metrics.p95(e)),
        "meets_0p1_deg": bool(peak <= REQUIREMENT_ARCSEC),
        "max_abs_voltage": float(metrics.peak(r.u[wu][:, r.controlled])),
        "saturated_fraction": float(np.mean(r.saturated[wu])),
    }
    if r.setup.loop == "mimo":
        rpm = r.flywheel_rpm_rel
        out["flywheel_rpm_min"] = float(rpm.min())
        out["flywheel_rpm_max"] = float(rpm.max())
    out["stick_events"] = {b.name: int(k) for b, k in zip(r.setup.bearings, r.stick_events)}
    return out


def slew_metrics(r: Run, band_arcsec: float = REQUIREMENT_ARCSEC) -> dict:
    """The slew's numbers: the time to reach and stay within ``band_arcsec`` (None if it never does,
    :func:`balloonlqr.sim.metrics.settling_time`), the overshoot, and the rms error after it."""
    t_in = metrics.settling_time(r.t, r.error_arcsec, band_arcsec)
    step = math.degrees(r.setup.command) * 3600
    overshoot = float(max(0.0, -(r.error_arcsec.min())) / 3600 if step > 0 else 0.0)
    after = r.error_arcsec[r.t >= (t_in if t_in is not None else r.t[-1])]
    return {
        "command_deg": math.degrees(r.setup.command),
        "time_to_0p1_deg_s": t_in,
        "overshoot_deg": overshoot,
        "max_abs_voltage": float(metrics.peak(r.u[:, r.controlled])),
        "saturated_fraction": float(np.mean(r.saturated)),
        "rms_error_after_arcsec": float(metrics.rms(after)) if after.size else None,
    }
