"""What would buy accuracy: the all-sources hold of every loop as designed and with each of four changes."""

from __future__ import annotations

from functools import partial

from ...design import synthesis
from .budget import ROUND_OFF_ARCSEC
from .config import DESIGN_LOOP, LOOPS, SENSOR_FIELDS, SOURCES, PointingConfig, loop_sources
from .runs import hold_metrics, run_many
from .setup import setup

__all__ = ["loop_gains", "improvements", "rank_improvements"]


def loop_gains(params, weights: dict, dt: float) -> dict:
    """The discrete (ZOH) design gain of each loop, from ``weights`` (design loop -> (Q_diag, R_diag))."""
    d = synthesis.design_loops(params, weights, dt)
    return {loop: d[DESIGN_LOOP[loop]].K_discrete_zoh for loop in LOOPS}


def improvements(params, weights, *, sources=SOURCES, duration_s=3600.0, config=None, dt=0.1, **kw) -> dict:
    """The all-sources hold of every loop, as designed and with each of four changes.

    ``"as designed"``; ``"20 Hz sampling"`` (dt/2, gains redesigned with the
    same weights); ``"sensors ×1/10"`` (noise and quantisation ten times
    finer); ``"friction feed-forward"`` (the decoupler and elevation
    amplifiers feed T_C forward by the sign of the bearing rate);
    ``"state weights ×100"``.  ``kw`` goes to :func:`~balloonlqr.studies.pointing.setup.setup`.
    """
    cfg = config or PointingConfig()
    finer = cfg.replace(**{k: getattr(cfg, k) / 10 for k in SENSOR_FIELDS})
    heavier = {loop: ([100.0 * q for q in Q], R) for loop, (Q, R) in weights.items()}
    variants = {
        "as designed": (loop_gains(params, weights, dt), dt, cfg, 0.0),
        "20 Hz sampling": (loop_gains(params, weights, dt / 2), dt / 2, cfg, 0.0),
        "sensors ×1/10": (loop_gains(params, weights, dt), dt, finer, 0.0),
        "friction feed-forward": (loop_gains(params, weights, dt), dt, cfg, 1.0),
        "state weights ×100": (loop_gains(params, heavier, dt), dt, cfg, 0.0),
    }
    cases = [(name, loop) for name in variants for loop in LOOPS]

    def job(name, loop):
        g, d, c, ff = variants[name]
        return setup(loop, params, g[loop], sources=loop_sources(loop, sources), duration_s=duration_s, config=c,
                     dt=d, friction_feedforward=ff, **kw)
    out = {name: {} for name in variants}
    for (name, loop), r in zip(cases, run_many([partial(job, *c) for c in cases], desc="improvement runs")):
        out[name][loop] = hold_metrics(r)
    return out


def rank_improvements(improvements: dict, loop: str) -> list[str]:
    """The changes of :func:`improvements` from the lowest rms error of ``loop`` to the highest.

    Round-off-sized errors (below :data:`~balloonlqr.studies.pointing.budget.ROUND_OFF_ARCSEC`, the ideal
    loop's) tie, in their order of :func:`improvements`: with no error source ``"as designed"`` comes first.
    """
    def key(k):
        v = improvements[k][loop]["rms_error_arcsec"]
        return v if v >= ROUND_OFF_ARCSEC else 0.0
    return sorted(improvements, key=key)
