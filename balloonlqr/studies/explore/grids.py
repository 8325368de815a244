"""The grids of the Explore page, each computed with the package's batched engines.

:func:`fig6_grid` runs the Fig. 6 step (the time-response chapter's MIMO run) for every pair of
scales of the two largest Table 2 state weights, batched: one :func:`balloonlqr.sim.engine.simulate`
call per command entry and drive, with one gain per plant.  :func:`return_difference_grid` gives the
curves of Figs. 9 and 10 and the Eq. (46) verdict for each loop model and Sec. V variation, as the
singular-value chapter computes them (:func:`balloonlqr.design.loops.analyse_models`).
:func:`stability_maps` gives the stability map of each loop with its certified boxes
(:func:`balloonlqr.design.stability.certified_boxes`).
"""

from __future__ import annotations

import itertools

import numpy as np

from ...design import loops, robustness as rb, stability, synthesis
from ...model.params import BalloonParams
from ...sim import discretize, engine, metrics
from ...sim.closed_loop import azimuth_loop

__all__ = ["FIG6_METRICS", "STATE_NAMES", "check_scales", "fig6_weights", "fig6_grid", "return_difference_grid",
           "stability_maps"]

#: The step figures each Fig. 6 grid point keeps (:func:`balloonlqr.sim.metrics.step_metrics`), the 2 % settling
#: time with its spread (how far it moves with the band from 1.9 % to 2.1 %: the time is ill-conditioned where an
#: excursion grazes the band).
FIG6_METRICS = ("overshoot_deg", "iae_deg_s", "settling_time_s", "settling_time_2pct_spread_s",
                "settling_time_5pct_s")

#: The MIMO design states, as the page names the weights on them (Eq. (40)).
STATE_NAMES = ("E_θ̇", "θ̈", "E_ψ", "Ė_ψ", "ψ̈")


def check_scales(name: str, value) -> list[float]:
    """A list of at least two distinct, increasing, finite scales > 0 that includes 1 (the paper's weight)."""
    try:
        v = [float(x) for x in value]
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: must be a list of numbers") from None
    if len(v) < 2 or not all(np.isfinite(v)) or min(v) <= 0 or any(b <= a for a, b in zip(v, v[1:])) \
            or 1.0 not in v:
        raise ValueError(f"{name} = {value!r}: must be at least two increasing scales > 0, among them 1 "
                         "(the paper's weight)")
    return v


def fig6_weights(Q_diag) -> tuple[int, int]:
    """The indices of the two largest state weights, largest first (Table 2's MIMO: Ė_ψ 1000, E_ψ 50)."""
    order = np.argsort(-np.asarray(Q_diag, dtype=float), kind="stable")
    return int(order[0]), int(order[1])


def fig6_grid(params: BalloonParams, Q_diag, R_diag, *, scales, entries, drives, command_deg: float,
              flywheel_rpm: float, t_final: float, dt: float, sampling: str = "sampled", every: int = 10) -> dict:
    """The Fig. 6 step for every pair of scales of the two largest weights, entry and drive.

    The gains are the time-response chapter's (:func:`balloonlqr.design.synthesis.design_loops`,
    the discrete ZOH gain when sampled, the continuous one otherwise), one per scale pair; each
    ``(entry, drive)`` is one batched run of every pair on the nominal plant.

    Parameters
    ----------
    params : BalloonParams
    Q_diag, R_diag : sequence of float
        The MIMO weights the scales multiply.
    scales : sequence of float
        The factors of each of the two largest weights (:func:`fig6_weights`).
    entries, drives : sequence of str
        Command entries and drives (:mod:`balloonlqr.sim.closed_loop`).
    command_deg, flywheel_rpm, t_final, dt, sampling
        The run, as in the time-response chapter.
    every : int
        Keep every ``every``-th sample of the curves.

    Returns
    -------
    dict
        ``weights`` (the two indices), ``scales``, ``t`` (kept samples, s) and ``points``: one dict per
        grid point with ``scale_first``, ``scale_second``, ``command_entry``, ``drive``, ``Q_diag``,
        the :data:`FIG6_METRICS` and ``angle_deg`` (the kept samples).
    """
    if sampling not in discretize.SAMPLINGS:
        raise ValueError(f"sampling = {sampling!r}: must be one of {discretize.SAMPLINGS}")
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ValueError(f"every = {every!r}: must be an integer >= 1")
    i, j = fig6_weights(Q_diag)
    pairs = list(itertools.product(scales, scales))
    gains = []
    for a, b in pairs:
        Q = [float(q) for q in Q_diag]
        Q[i], Q[j] = Q[i] * a, Q[j] * b
        d = synthesis.design_loops(params, {"mimo": (Q, list(R_diag))}, dt)["mimo"]
        gains.append((Q, d.K_discrete_zoh if sampling == "sampled" else d.K_continuous))
    K = np.stack([g for _, g in gains])
    points, t = [], None
    for entry, drive in itertools.product(entries, drives):
        lp = azimuth_loop("mimo", [params] * len(pairs), K, command_deg=command_deg, flywheel_rpm=flywheel_rpm,
                          command_entry=entry, drive=drive)
        r = engine.simulate(lp, t_final, dt, sampling=sampling)
        t = r.t[::every]
        for (a, b), (Q, _), m, y in zip(pairs, gains, metrics.step_metrics(r, command_deg), r.angle_deg):
            points.append({"scale_first": a, "scale_second": b, "command_entry": entry, "drive": drive, "Q_diag": Q,
                           **{k: m[k] for k in FIG6_METRICS}, "angle_deg": y[::every]})
    return {"weights": [i, j], "scales": list(scales), "t": t, "points": points}


def return_difference_grid(params: BalloonParams, Q_diag, R_diag, *, frictions, motor_constants, omega,
                           every: int = 1) -> dict:
    """Figs. 9 and 10 for every MIMO loop model and every Sec. V variation on the grid.

    For each ``(friction, motor_constant)`` change, :func:`balloonlqr.design.loops.analyse_models`
    gives, for each loop model, σ_min(I + L) (Fig. 9, which does not depend on the change),
    σ_min(T) with T = I + L⁻¹ and σ_max(L_p) of Eq. (51) (Fig. 10), and the Eq. (46) verdict.

    Parameters
    ----------
    params : BalloonParams
        The nominal plant.
    Q_diag, R_diag : sequence of float
        The MIMO weights.
    frictions, motor_constants : sequence of float
        The relative changes of Sec. V (:meth:`BalloonParams.varied`).
    omega : array_like
        The frequency grid, rad/s.
    every : int
        Keep every ``every``-th frequency of the curves.

    Returns
    -------
    dict
        ``omega`` (kept frequencies) and ``cells``: one dict per (loop model, friction,
        motor_constant) with ``min_sv_db`` (the smallest σ(I + L), dB), ``min_gap_db``,
        ``omega_at_min_gap``, ``passed`` and the curves ``sv_min_return_difference_db``,
        ``sv_min_T_db``, ``sv_max_Lp_db`` (kept frequencies).
    """
    omega = np.asarray(omega, dtype=float)
    cells = []
    with np.errstate(divide="ignore"):              # L_p = 0 for the unchanged plant: -inf dB
        for f, k in itertools.product(frictions, motor_constants):
            cells.extend(_cells(params, Q_diag, R_diag, omega, float(f), float(k), every))
    return {"omega": omega[::every], "cells": cells}


def _cells(params, Q_diag, R_diag, omega, f: float, k: float, every: int) -> list[dict]:
    """:func:`return_difference_grid`'s cells of one variation, one per loop model."""
    case = params.varied(friction=f, motor_constant=k)
    cells = []
    for model, r in loops.analyse_models("mimo", params, Q_diag, R_diag, omega, case).items():
        test = r["test"]
        cells.append({"loop_model": model, "friction": f, "motor_constant": k,
                      "min_sv_db": float(rb.db(r["min_sv"])), "min_gap_db": float(test.min_gap_db),
                      "omega_at_min_gap": float(test.omega_at_min_gap), "passed": bool(test.passed),
                      "sv_min_return_difference_db": rb.db(r["sv_return_difference"].min(axis=-1))[::every],
                      "sv_min_T_db": rb.db(r["sv_inverse_return_difference"].min(axis=-1))[::every],
                      "sv_max_Lp_db": rb.db(r["sv_error"].max(axis=-1))[::every]})
    return cells


def stability_maps(params: BalloonParams, weights: dict, loops_models, *, friction, motor_constant, omega,
                   mu_omega, complex_fraction: float) -> dict:
    """The stability map of each ``(loop, loop_model)`` over friction × motor-constant changes, with its boxes.

    The map is the largest real part of the perturbed closed loop's eigenvalues
    (:func:`balloonlqr.design.stability.stability_map`); the boxes are those of
    :func:`balloonlqr.design.stability.certified_boxes` (μ, Eq. (46) and the exact box), as the
    singular-value chapter computes them.

    Returns
    -------
    dict
        ``friction``, ``motor_constant`` (the axes) and ``loops``: one dict per loop with ``loop``,
        ``loop_model``, ``max_real`` (friction × motor constant), ``k_mu``, ``k_eq46``, ``k_exact`` and
        ``k_exact_independent``.
    """
    fr, mk = np.asarray(friction, dtype=float), np.asarray(motor_constant, dtype=float)
    out = []
    for loop, model in loops_models:
        lt = loops.build_loop(loop, model, params, *weights[loop])
        b = stability.certified_boxes(lt, params, omega, mu_omega, complex_fraction=complex_fraction)
        out.append({"loop": loop, "loop_model": model, "max_real": stability.stability_map(b["parametric"], fr, mk),
                    **{key: float(b[key]) for key in ("k_mu", "k_eq46", "k_exact", "k_exact_independent")}})
    return {"friction": fr, "motor_constant": mk, "loops": out}
