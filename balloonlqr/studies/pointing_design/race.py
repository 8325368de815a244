"""The race to its limits: where it fails, what a rippled bearing does to it, and what it costs.

The race keeps the gondola's bearing turning one way at ``v = Ω_B + r + a ω_T cos(ω_T t)`` (``ω_T = 2π/P``):
it reverses once the twist's rate swing exceeds the race's and the balloon's rates together,
``a > (Ω_B + r) P/(2π)`` (:func:`race_boundary_amplitude_deg`), the race's own line, which the Monte Carlo's
support stays far inside.  :func:`race_limits` flies the race's map past that line; :func:`ripple_sweep` flies
race rate × friction ripple at the worst corner (a bearing whose torque varies around its revolution puts a
disturbance at ``(Ω_B + r)/360°`` cycles per second, in the loop's weak band for a slow race);
:func:`race_budget` is what the race costs in the decoupler's current and the race servo's power.

Every map is one batch of the compiled engine per twist period or race rate
(:func:`balloonlqr.studies.pointing.envelope.hold_cells`).
"""

from __future__ import annotations

import math

import numpy as np

from ...model.dynamics import ID
from ..pointing import envelope as pe
from ..pointing.config import REQUIREMENT_ARCSEC, PointingConfig
from ..pointing.setup import setup

__all__ = ["LBF_FT_RAD_S_W", "race_boundary_amplitude_deg", "race_limits", "ripple_sweep", "race_budget",
           "choose_race_rate"]

#: One lbf·ft turning at one rad/s, in watts.
LBF_FT_RAD_S_W = 1.3558179483314004


def race_boundary_amplitude_deg(balloon_rate_deg_s, race_rate_deg_s: float, torsion_period_s):
    """The twist amplitude above which the raced bearing reverses: ``a = (Ω_B + r) P/(2π)``, deg (0 where the
    balloon turns against the race faster than it runs, ``Ω_B + r ≤ 0``).

    Examples
    --------
    >>> round(race_boundary_amplitude_deg(0.2, 4.0, 58.0), 2)
    38.77
    >>> race_boundary_amplitude_deg([-0.6, 0.6], 4.0, 40.0).round(2).tolist()
    [21.65, 30.56]
    """
    v = np.asarray(balloon_rate_deg_s, dtype=float) + race_rate_deg_s
    a = np.maximum(v, 0.0) * (np.asarray(torsion_period_s, dtype=float) / (2 * math.pi))
    return float(a) if a.ndim == 0 else a


def _yield(peaks):
    return (np.asarray(peaks) <= REQUIREMENT_ARCSEC).mean(axis=-1)


def race_limits(design, params, gain, config: PointingConfig, *, amplitudes_deg, periods_s, rates_deg_s, seeds,
                loop: str = "mimo", **kw) -> dict:
    """The design's hold over twist amplitude × twist period × balloon rate (of either sign), each cell over
    ``seeds``: one batch per period.

    Returns
    -------
    dict
        ``peak_error_arcsec`` (n_amplitudes, n_periods, n_rates, n_seeds), ``peak_median_arcsec`` and ``yield``
        (n_amplitudes, n_periods, n_rates), and ``boundary_amplitude_deg`` (n_periods, n_rates), the race's line
        :func:`race_boundary_amplitude_deg` at the design's rate, and ``as_designed_boundary_amplitude_deg``,
        the unraced bearing's ``|Ω_B| P/(2π)``.
    """
    peaks = np.empty((len(amplitudes_deg), len(periods_s), len(rates_deg_s), len(seeds)))
    for j, P in enumerate(periods_s):
        cfgs = [config.replace(torsion_amplitude_deg=float(a), torsion_period_s=float(P), balloon_rate_deg_s=float(w))
                for a in amplitudes_deg for w in rates_deg_s]
        cells = pe.hold_cells(loop, params, gain, cfgs, seeds, **design.run_settings(), **kw)
        peaks[:, j] = cells["peak_error_arcsec"].reshape(len(amplitudes_deg), len(rates_deg_s), len(seeds))
    line = np.array([[race_boundary_amplitude_deg(w, design.race_rate_deg_s, P) for w in rates_deg_s]
                     for P in periods_s])
    plain = np.array([[abs(w) * P / (2 * math.pi) for w in rates_deg_s] for P in periods_s])
    return {"peak_error_arcsec": peaks, "peak_median_arcsec": np.median(peaks, axis=-1), "yield": _yield(peaks),
            "boundary_amplitude_deg": line, "as_designed_boundary_amplitude_deg": plain}


def ripple_sweep(design, params, gain, cell: PointingConfig, *, race_rates_deg_s, ripples, seeds, **kw) -> dict:
    """The hold at one cell over race rate × friction ripple ε (:class:`~balloonlqr.studies.pointing.PointingConfig`
    ``friction_ripple``), each over ``seeds``: one batch per rate.  Rate 0 is the design without its race.

    Returns
    -------
    dict
        ``peak_error_arcsec`` (n_rates, n_ripples, n_seeds), ``peak_median_arcsec`` and ``yield``
        (n_rates, n_ripples), and ``ripple_hz`` (n_rates,), the once-per-revolution frequency of the raced
        bearing at the cell's balloon rate, ``|Ω_B + r|/360°``.
    """
    peaks = np.empty((len(race_rates_deg_s), len(ripples), len(seeds)))
    for i, r in enumerate(race_rates_deg_s):
        settings = {**design.run_settings(), "race_rate_deg_s": float(r)}
        cells = pe.hold_cells("mimo", params, gain, [cell.replace(friction_ripple=float(e)) for e in ripples], seeds,
                              **settings, **kw)
        peaks[i] = cells["peak_error_arcsec"]
    hz = np.abs(cell.balloon_rate_deg_s + np.asarray(race_rates_deg_s, dtype=float)) / 360.0
    return {"peak_error_arcsec": peaks, "peak_median_arcsec": np.median(peaks, axis=-1), "yield": _yield(peaks),
            "ripple_hz": hz}


def choose_race_rate(sweep: dict, race_rates_deg_s, ripples, design_ripple: float) -> float | None:
    """The race rate the sweep supports: the slowest whose every run meets 0.1° at every ripple up to
    ``design_ripple`` (None if none does)."""
    cols = [k for k, e in enumerate(ripples) if e <= design_ripple]
    for r, row in zip(race_rates_deg_s, sweep["yield"]):
        if r > 0 and all(row[k] == 1.0 for k in cols):
            return float(r)
    return None


def race_budget(params, gain, config: PointingConfig, *, race_rates_deg_s, coulomb_factors=(1.0, 2.0),
                loop: str = "mimo", dt: float = 0.1) -> dict:
    """What the race costs in its steady state, for each race rate and each factor on the Coulomb torques.

    The decoupler motor holds the raced bearing's friction all the time: its steady current is the engine's
    steady state (:func:`~balloonlqr.studies.pointing.setup`, the bearing slipping at ``Ω_B + r`` with the
    twist at rest), its copper loss ``I² R_D``.  The race servo carries the same bearing's torque, ``T_C`` at
    that rate plus the viscous ``μ_D (Ω_B + r)``, turning at r: its mechanical power ``T r``.  The current
    margin is what the amplifier's limit leaves, ``I_max - |I|``.

    Returns
    -------
    dict
        One entry per row (rate × factor, the factors varying fastest): ``race_rate_deg_s``, ``coulomb_factor``,
        ``decoupler_current_A``, ``copper_loss_W``, ``servo_torque_lbf_ft``, ``servo_power_W`` and
        ``current_margin_A``.
    """
    out = {k: [] for k in ("race_rate_deg_s", "coulomb_factor", "decoupler_current_A", "copper_loss_W",
                           "servo_torque_lbf_ft", "servo_power_W", "current_margin_A")}
    for race_rate_deg_s in race_rates_deg_s:
        _budget_rows(out, params, gain, config, float(race_rate_deg_s), coulomb_factors, loop, dt)
    return out


def _budget_rows(out, params, gain, config, race_rate_deg_s, coulomb_factors, loop, dt):
    """Append the rows of one race rate to :func:`race_budget`'s ``out``."""
    r = math.radians(race_rate_deg_s)
    for f in coulomb_factors:
        cfg = config.replace(coulomb_D=f * config.coulomb_D, coulomb_W=f * config.coulomb_W,
                             coulomb_E=f * config.coulomb_E)
        s = setup(loop, params, gain, sources=["stiction", "balloon_rotation"], config=cfg, duration_s=dt, dt=dt,
                  race_rate_deg_s=race_rate_deg_s)
        i = float(s.model.plant.x0[ID])
        torque = abs(i) * params.K_D
        out["race_rate_deg_s"].append(race_rate_deg_s)
        out["coulomb_factor"].append(float(f))
        out["decoupler_current_A"].append(abs(i))
        out["copper_loss_W"].append(i * i * params.R_D)
        out["servo_torque_lbf_ft"].append(torque)
        out["servo_power_W"].append(torque * r * LBF_FT_RAD_S_W)
        out["current_margin_A"].append(cfg.current_limit_D_A - abs(i))
