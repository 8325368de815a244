"""The friction model's checks (against the event-based reference, holding without drift) and the seed spread."""

from __future__ import annotations

import dataclasses
from functools import partial

import numpy as np

from ...model.dynamics import PHI, QD, QG, UD
from ..progress import bar
from .config import LOOPS, SOURCES, PointingConfig, loop_sources
from .runs import hold_metrics, reference_run, run, run_many
from .setup import Setup, setup

__all__ = ["REFERENCE_TOLERANCE", "REFERENCE_SOLVER", "REFERENCE_CASES", "stiction_checks", "holding_drift",
           "held_open", "seed_spread", "perturbed_plant", "spawned_seeds"]

#: Criterion of the check against the event-based reference, fixed before it was run: the largest
#: angle difference below this fraction of the largest ``|error|``.
REFERENCE_TOLERANCE = 1e-3

#: The event-based reference's integrator.  DOP853 rather than an implicit method: between events
#: the loop is not stiff at these tolerances, and on the two runs of :data:`REFERENCE_CASES` DOP853
#: at rtol 1e-10 agrees with itself at rtol 1e-11 to 1.2e-8″, while Radau at rtol 1e-10 is 2.8e-7″
#: from both and takes 6-12 times as long (measured when the method was changed; the benchmark
#: ``benchmarks/bench_pointing.py`` times both methods, and a test checks DOP853 against rtol 1e-11).
REFERENCE_SOLVER = {"method": "DOP853", "rtol": 1e-10, "atol": 1e-13}

#: The runs of the reference check: (label, loop, scenario, sources).
REFERENCE_CASES = (("decoupler_only hold: stiction, torsion, rotation", "decoupler_only", "hold",
                    ["stiction", "flight_train_torsion", "balloon_rotation"]),
                   ("elevation slew: stiction, sensor noise", "elevation", "slew", ["stiction", "sensor_noise"]))


def stiction_checks(params, gains, *, config=None, duration_s=30.0, seed=0, dt=0.1, substeps=40) -> dict:
    """The friction model's two checks: against the event-based reference, and holding without drift.

    Returns
    -------
    dict
        ``reference``: for the runs of :data:`REFERENCE_CASES`, the largest
        angle difference from the event-based reference (arcsec, and relative
        to the largest error; :func:`~balloonlqr.studies.pointing.runs.reference_run`
        with :data:`REFERENCE_SOLVER`) and whether it is within :data:`REFERENCE_TOLERANCE`;
        ``holding_drift_rad``: :func:`holding_drift`.
    """
    cfg = config or PointingConfig()
    ref_rows = []
    for label, loop, scenario, src in bar(REFERENCE_CASES, "reference checks"):
        s = setup(loop, params, gains[loop], sources=src, config=cfg, scenario=scenario, duration_s=duration_s,
                  seed=seed, dt=dt, substeps=substeps)
        a, b = run(s), reference_run(s, **REFERENCE_SOLVER)
        diff = float(np.abs(a.error_arcsec - b.error_arcsec).max())
        peak = float(np.abs(b.error_arcsec).max())
        ref_rows.append({"case": label, "max_difference_arcsec": diff, "max_error_arcsec": peak,
                         "max_difference_relative": diff / peak, "matched": diff <= REFERENCE_TOLERANCE * peak})
    return {"reference": ref_rows,
            "holding_drift_rad": holding_drift(params, gains, config=cfg, dt=dt, substeps=substeps)}


def held_open(s: Setup, u0) -> Setup:
    """``s`` with the loop opened (zero gains) and the amplifiers holding the outputs ``u0``."""
    ct = s.model.controller
    opened = ct._replace(Ki=np.zeros_like(ct.Ki), Kp=np.zeros_like(ct.Kp), u0=np.asarray(u0, dtype=float))
    return dataclasses.replace(s, model=s.model._replace(controller=opened))


def holding_drift(params, gains, *, config=None, dt=0.1, substeps=40, fraction=0.9, duration_s=3600.0) -> dict:
    """How far a stuck bearing moves in ``duration_s`` under a constant torque of ``fraction`` · T_S.

    The loop is opened (:func:`held_open`) and the amplifier holds the voltage
    whose current gives that torque across the bearing: the decoupler motor
    (``decoupler_only``, balloon still) and the elevation motor.  Returns the
    largest change of the bearing's relative angle, rad.
    """
    cfg = config or PointingConfig()
    out = {}
    for loop, name in bar((("decoupler_only", "decoupler"), ("elevation", "elevation")), "holding-drift runs"):
        s = setup(loop, params, gains[loop], sources=["stiction"], config=cfg, duration_s=duration_s, dt=dt,
                  substeps=substeps)
        T_S = s.bearings[0].breakaway
        u0 = s.model.controller.u0.copy()
        if loop == "elevation":
            u0[0] = params.R_E * fraction * T_S / params.K_E
        else:
            u0[UD] = params.R_D * fraction * T_S / params.K_D
        x = run(held_open(s, u0)).x
        q = x[:, PHI] if loop == "elevation" else x[:, QG] - x[:, QD]
        out[name] = float(np.abs(q - q[0]).max())
    return out


def perturbed_plant(params, delta: float):
    """``params`` with every field changed by the relative ``±delta``, the signs alternating from + in field
    order: the perturbation of ``balloonlqr run --perturb`` (:data:`balloonlqr.model.params.PERTURB_ENV`),
    applied to one plant.

    Examples
    --------
    >>> from balloonlqr.model.params import BalloonParams
    >>> p, q = BalloonParams(), perturbed_plant(BalloonParams(), 1e-12)
    >>> first, second = BalloonParams.field_names()[:2]
    >>> getattr(q, first) / getattr(p, first) - 1 > 0 > getattr(q, second) / getattr(p, second) - 1
    True
    """
    names = type(params).field_names()
    return params.replace(**{n: getattr(params, n) * (1.0 + (delta if i % 2 == 0 else -delta))
                             for i, n in enumerate(names)})


def spawned_seeds(seed: int, n: int) -> list[int]:
    """``n`` seeds spawned from ``seed`` (:meth:`numpy.random.SeedSequence.spawn`, one word of each child's state).

    Examples
    --------
    >>> s = spawned_seeds(2026, 3)
    >>> len(set(s)), s == spawned_seeds(2026, 3)
    (3, True)
    """
    return [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(seed).spawn(n)]


def seed_spread(params, gains, *, sources=SOURCES, duration_s=3600.0, n_seeds=4, seed=0, **kw) -> dict:
    """The all-sources hold rms over ``n_seeds`` seeds spawned from ``seed``: min, max, mean per loop."""
    out = {}
    cases = [(loop, c) for loop in LOOPS for c in spawned_seeds(seed, n_seeds)]
    made = run_many([partial(setup, loop, params, gains[loop], sources=loop_sources(loop, sources),
                             duration_s=duration_s, seed=c, **kw) for loop, c in cases], desc="seed-spread runs")
    vals = {loop: [] for loop in LOOPS}
    for (loop, _), r in zip(cases, made):
        vals[loop].append(hold_metrics(r)["rms_error_arcsec"])
    for loop in LOOPS:
        v = vals[loop]
        out[loop] = {"min": float(min(v)), "max": float(max(v)), "mean": float(np.mean(v))}
    return out
