"""The pointing verdict as a map over what is not known (issue 19, A): the hold over a grid of the flight train's
twist amplitude against the balloon's turn rate, and of the bearings' Coulomb torque against the amplitude, each
cell over several seeds.

Why there is a boundary: with the gondola held still, the decoupler bearing turns at the balloon's rate plus the
imposed twist's, ``v = Ω_B + a ω_T cos(ω_T t)`` with ``ω_T = 2π/P``.  While ``a ω_T < Ω_B`` it turns one way and
slips on its kinetic friction, which the loop's integrators hold; once ``a > Ω_B P/(2π)``
(:func:`boundary_amplitude_deg`) it reverses twice a period, sticks and breaks away, and every breakaway kicks the
gondola.  The second map's limit is the amplifier's: a bearing whose breakaway torque exceeds what the decoupler
motor can give at its current limit (:func:`breakaway_limit_factor`) cannot be driven through a reversal.

Each map is one call of the compiled engine's batch (:func:`balloonlqr.sim.stickslip.simulate_batch`): the cells
share the plant, the gains, the springs and the amplifiers, and differ in the start, the bearings' torques, the
seed and the twist's amplitude.
"""

from __future__ import annotations

import math
import numbers
from typing import Sequence

import numpy as np

from ...model.params import BalloonParams
from ...sim import metrics
from ...sim import stickslip as ss
from ...sim.engine import SimulationError
from .config import ARCSEC, HOLD_WINDOW_S, REQUIREMENT_ARCSEC, PointingConfig
from .setup import Setup, setup, twist_wave, wind_mean_torque
from .runs import engine_threads

__all__ = ["boundary_amplitude_deg", "breakaway_limit_factor", "hold_cells", "envelope", "coulomb_envelope",
           "check_axis", "check_envelope_seeds", "MAX_AXIS_POINTS", "cell_settings"]

#: The most values one axis of a map may have (a map of 64 × 64 cells is already 4096 holds per seed).
MAX_AXIS_POINTS = 64


def check_axis(name: str, value, *, lower: float = 0.0, closed: bool = False) -> list[float]:
    """An axis of an envelope map: 1 to :data:`MAX_AXIS_POINTS` finite numbers, increasing, each above
    ``lower`` (or equal to it when ``closed``).

    Examples
    --------
    >>> check_axis("envelope_rates_deg_s", [0.1, 0.4])
    [0.1, 0.4]
    >>> check_axis("envelope_rates_deg_s", [0.4, 0.1])
    Traceback (most recent call last):
    ...
    ValueError: envelope_rates_deg_s = [0.4, 0.1]: must be increasing
    """
    if not isinstance(value, (list, tuple)) or not 1 <= len(value) <= MAX_AXIS_POINTS or any(
            isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) for v in value):
        raise ValueError(f"{name} = {value!r}: must be a list of 1 to {MAX_AXIS_POINTS} finite numbers")
    v = [float(x) for x in value]
    if any(b <= a for a, b in zip(v, v[1:])):
        raise ValueError(f"{name} = {value!r}: must be increasing")
    if v[0] < lower or (v[0] == lower and not closed):
        raise ValueError(f"{name} = {value!r}: every value must be {'>=' if closed else '>'} {lower:g}")
    return v


def check_envelope_seeds(name: str, value) -> int:
    """Seeds per cell: an integer >= 1 (the yield of a cell is the fraction of them that meet 0.1°; the chapter
    bounds it by its cost)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"{name} = {value!r}: must be an integer >= 1 (seeds per cell)")
    return int(value)


def boundary_amplitude_deg(balloon_rate_deg_s, torsion_period_s: float):
    """The twist amplitude above which the decoupler bearing reverses: ``a = Ω_B P/(2π)``, deg (a float, or an
    array for an array of rates).

    Examples
    --------
    >>> round(boundary_amplitude_deg(0.4, 68.0), 3)
    4.329
    """
    a = np.asarray(balloon_rate_deg_s, dtype=float) * (torsion_period_s / (2 * math.pi))
    return float(a) if a.ndim == 0 else a


def breakaway_limit_factor(params: BalloonParams, cfg: PointingConfig) -> float:
    """The factor on the Coulomb torques at which the decoupler's breakaway torque ``T_S = r T_C`` equals the
    torque of its motor at the amplifier's current limit, ``I_max K_D``.

    Examples
    --------
    >>> round(breakaway_limit_factor(BalloonParams(), PointingConfig()), 3)
    2.067
    """
    return cfg.current_limit_D_A * params.K_D / (cfg.static_ratio * cfg.coulomb_D)


#: The inputs in which the runs of one batch may differ (part, field of the engine's :class:`~balloonlqr.sim.stickslip.Model`).
_VARYING = {("plant", "x0"), ("plant", "nsamples"), ("friction", "Tc"), ("friction", "Ts"), ("friction", "stuck0"),
            ("controller", "u0"), ("controller", "ff_prev0"), ("sensors", "noise"), ("disturbances", "d"),
            ("friction", "ripple"), ("friction", "phase"), ("controller", "dither_volts")}


def _check_shared(base: Setup, cell: Setup, what: str) -> None:
    """Refuse a cell whose model differs from the batch's in more than :data:`_VARYING`."""
    for part, a, b in zip(ss.Model._fields, base.model, cell.model):
        for name, x, y in zip(type(a)._fields, a, b):
            if (part, name) not in _VARYING and not np.array_equal(x, y):
                raise ValueError(f"{what}: its {part}.{name} differs from the first cell's; "
                                 "a batch shares everything but the start, the bearings, the seed and the twist")
    if cell.continuous.torsion_rate != base.continuous.torsion_rate:
        raise ValueError(f"{what}: its torsion period differs from the first cell's")


def hold_cells(loop: str, params: BalloonParams, gain, configs: Sequence[PointingConfig], seeds: Sequence[int], *,
               sources, duration_s: float, dt: float = 0.1, substeps: int = 40, **kw) -> dict:
    """The hold of ``loop`` for every configuration and seed, in one batch of the compiled engine.

    ``kw`` goes to :func:`~balloonlqr.studies.pointing.setup.setup` (the chapter's common settings).  The
    configurations may differ in the balloon's rate, the twist's amplitude and the bearings' torques
    (anything else is refused); each seed gives the sensor noise and the wind of its runs, the same in
    every cell.

    Returns
    -------
    dict
        ``rms_error_arcsec`` and ``peak_error_arcsec``, arrays (n_configs, n_seeds) over the hold window
        after :data:`HOLD_WINDOW_S`, and ``meets`` (peak ≤ 0.1°).
    """
    with engine_threads():   # BLAS on one thread: the set-up's calls, then the batch on numba's threads
        # each seed's noise and wind, the wind without the steady torque of a damped balloon (each run's, below)
        calm = configs[0].replace(balloon_rate_deg_s=0.0)
        full = [setup(loop, params, gain, sources=sources, config=calm, duration_s=duration_s, seed=s, dt=dt,
                      substeps=substeps, **kw) for s in seeds]
        base = full[0]
        cells = [setup(loop, params, gain, sources=sources, config=c, duration_s=dt, seed=seeds[0], dt=dt,
                       substeps=substeps, **kw) for c in configs]
        for i, c in enumerate(cells):
            _check_shared(base, c, f"cell {i}")
        C, S = len(cells), len(full)
        rep = np.repeat
        batch = ss.Batch(x0=rep([c.model.plant.x0 for c in cells], S, axis=0),
                         stuck0=rep([c.model.friction.stuck0 for c in cells], S, axis=0),
                         u0=rep([c.model.controller.u0 for c in cells], S, axis=0),
                         ff_prev0=rep([c.model.controller.ff_prev0 for c in cells], S, axis=0),
                         Tc=rep([c.model.friction.Tc for c in cells], S, axis=0),
                         Ts=rep([c.model.friction.Ts for c in cells], S, axis=0),
                         seed_of=np.tile(np.arange(S), C),
                         noise=np.array([f.model.sensors.noise for f in full]),
                         d=np.array([f.model.disturbances.d for f in full]),
                         amp=rep([c.continuous.torsion_amplitude for c in cells], S),
                         unit_twist=twist_wave(base.continuous.torsion_rate, base.nsamples * substeps, dt / substeps),
                         d_bias=rep([[0.0, wind_mean_torque(c, set(sources), params)] for c in configs], S, axis=0),
                         ripple=rep([c.model.friction.ripple for c in cells], S, axis=0),
                         phase=np.tile([f.model.friction.phase for f in full], (C, 1)),
                         dither_volts=rep([c.model.controller.dither_volts for c in cells], S, axis=0))
        error, code = ss.simulate_batch(base.model, batch)
        if np.any(code):
            r = int(np.flatnonzero(code)[0])
            raise SimulationError(f"the {loop} hold of cell {r // S} (seed {seeds[r % S]}) diverged at "
                                  f"t = {(code[r] - 1) * dt:g} s")
        e = error[:, base.t >= HOLD_WINDOW_S] / ARCSEC
        # row by row, as hold_metrics takes them (numpy sums a 2-D array's rows in another order)
        rms = np.array([metrics.rms(row) for row in e]).reshape(C, S)
        peak = np.array([metrics.peak(row) for row in e]).reshape(C, S)
        return {"rms_error_arcsec": rms, "peak_error_arcsec": peak, "meets": peak <= REQUIREMENT_ARCSEC}


def envelope(loop: str, params: BalloonParams, gain, cfg: PointingConfig, *, amplitudes_deg, rates_deg_s, seeds,
             **kw) -> dict:
    """The hold over twist amplitude × balloon rate: the yield of 0.1° in each cell over ``seeds``.

    Returns
    -------
    dict
        ``yield`` (n_amplitudes, n_rates), the fraction of seeds whose peak error is within 0.1°;
        ``rms_error_arcsec`` and ``peak_error_arcsec`` (n_amplitudes, n_rates, n_seeds).
    """
    configs = [cfg.replace(torsion_amplitude_deg=float(a), balloon_rate_deg_s=float(w))
               for a in amplitudes_deg for w in rates_deg_s]
    return _map(hold_cells(loop, params, gain, configs, seeds, **kw), (len(amplitudes_deg), len(rates_deg_s)))


def coulomb_envelope(loop: str, params: BalloonParams, gain, cfg: PointingConfig, *, factors, amplitudes_deg, seeds,
                     **kw) -> dict:
    """The hold over a factor on every bearing's Coulomb torque × twist amplitude (the balloon at its rate).

    Returns the dict of :func:`envelope`, shaped (n_factors, n_amplitudes).
    """
    configs = [cfg.replace(coulomb_D=f * cfg.coulomb_D, coulomb_W=f * cfg.coulomb_W, coulomb_E=f * cfg.coulomb_E,
                           torsion_amplitude_deg=float(a)) for f in factors for a in amplitudes_deg]
    return _map(hold_cells(loop, params, gain, configs, seeds, **kw), (len(factors), len(amplitudes_deg)))


def _map(cells: dict, shape: tuple) -> dict:
    S = cells["meets"].shape[1]
    return {"yield": cells["meets"].mean(axis=1).reshape(shape),
            "rms_error_arcsec": cells["rms_error_arcsec"].reshape(*shape, S),
            "peak_error_arcsec": cells["peak_error_arcsec"].reshape(*shape, S)}


def cell_settings(settings: dict, **kw) -> dict:
    """The run settings a batch of cells shares: ``settings`` (keywords of :func:`~.setup.setup`) without the
    configuration and the seed, which each cell and seed sets, and with ``kw`` added.

    >>> cell_settings({"config": None, "seed": 1, "dt": 0.1}, duration_s=300.0)
    {'dt': 0.1, 'duration_s': 300.0}
    """
    return {**{k: v for k, v in settings.items() if k not in ("config", "seed")}, **kw}
