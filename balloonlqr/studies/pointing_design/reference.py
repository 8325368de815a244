"""Two integrators for the designs: the compiled engine against the event-based reference
(:func:`balloonlqr.sim.stickslip_reference.simulate_events`) on the race, the ripple and the dither.

The criterion is the pointing study's, fixed before its runs (:data:`~balloonlqr.studies.pointing.REFERENCE_TOLERANCE`):
the largest difference of the pointing error below that fraction of the reference's largest ``|error|``.  The runs
have stiction, the flight train's torsion and the balloon's rotation (the sources that make the bearings slip,
reverse and stick; noise and quantisation would only add the same inputs to both).
"""

from __future__ import annotations

import numpy as np

from ..pointing.checks import REFERENCE_SOLVER, REFERENCE_TOLERANCE
from ..pointing.runs import reference_run, run
from ..pointing.setup import setup
from .race import race_boundary_amplitude_deg

__all__ = ["REFERENCE_SOURCES", "reference_cells", "reference_checks"]

#: The sources of the reference runs.
REFERENCE_SOURCES = ("stiction", "flight_train_torsion", "balloon_rotation")


def reference_cells(config, corner, *, race_rate_deg_s: float, period_s: float = 40.0) -> dict:
    """The three cells of the check: ``config``'s own, the Monte Carlo's worst ``corner``, and one past the race's
    line, ``a = (Ω_B + r) P/(2π)`` (at ``period_s``, with 1.5 times its amplitude)."""
    a = 1.5 * race_boundary_amplitude_deg(config.balloon_rate_deg_s, race_rate_deg_s, period_s)
    return {"default": config, "worst corner": corner,
            "past the race's line": config.replace(torsion_amplitude_deg=float(round(a)), torsion_period_s=period_s)}


def reference_checks(cases, params, gains: dict, *, duration_s: float, dt: float, substeps: int) -> list[dict]:
    """Each case ``(design, label, cell config)`` flown by the engine and by the reference.

    Returns
    -------
    list of dict
        ``design``, ``cell`` (a, Ω_B, P as text), ``friction_ripple``, ``max_difference_arcsec``,
        ``max_error_arcsec``, ``max_difference_relative`` and ``matched`` (within the criterion).
    """
    rows = []
    for d, label, cfg in cases:
        s = setup("mimo", params, gains[d.name], sources=list(REFERENCE_SOURCES), config=cfg, duration_s=duration_s,
                  dt=dt, substeps=substeps, **d.run_settings())
        a, b = run(s), reference_run(s, **REFERENCE_SOLVER)
        diff = float(np.abs(a.error_arcsec - b.error_arcsec).max())
        peak = float(np.abs(b.error_arcsec).max())
        rows.append({"design": d.name, "label": label,
                     "cell": f"{cfg.torsion_amplitude_deg:g}°, {cfg.balloon_rate_deg_s:g} °/s, {cfg.torsion_period_s:g} s"
                             + (f", ε = {cfg.friction_ripple:g}" if cfg.friction_ripple else ""),
                     "friction_ripple": cfg.friction_ripple, "max_difference_arcsec": diff, "max_error_arcsec": peak,
                     "max_difference_relative": diff / peak, "matched": diff <= REFERENCE_TOLERANCE * peak})
    return rows
