"""The backup loop: the decoupler-only design (Table 2's SISO weights), which flies when the flywheel fails, with and
without the race.

The same envelope map as the designs' (twist amplitude × balloon rate, each cell over seeds), for the loop of
Fig. 8: the flywheel's amplifier off, the wheel at rest, the decoupler alone pointing the gondola.
"""

from __future__ import annotations

import numpy as np

from ..pointing import envelope as pe

__all__ = ["BACKUP_LOOP", "backup_envelopes"]

#: The backup loop (:data:`~balloonlqr.studies.pointing.LOOPS`).
BACKUP_LOOP = "decoupler_only"


def backup_envelopes(designs: dict, params, weights: dict, config, *, dt: float, amplitudes_deg, rates_deg_s, seeds,
                     **kw) -> dict:
    """The backup loop's envelope map for each of ``designs`` (each with its own decoupler-only gain).

    Returns
    -------
    dict
        Per design: ``yield`` (n_amplitudes, n_rates), ``peak_median_arcsec`` (n_amplitudes, n_rates),
        ``envelope_yield``, the fraction of all its runs that meet 0.1°, and ``peak_error_arcsec``
        (n_amplitudes, n_rates, n_seeds).
    """
    out = {}
    for name, d in designs.items():
        gain = d.gains(params, weights, dt)[BACKUP_LOOP]
        env = pe.envelope(BACKUP_LOOP, params, gain, config, amplitudes_deg=amplitudes_deg, rates_deg_s=rates_deg_s,
                          seeds=seeds, dt=dt, **d.run_settings(), **kw)
        out[name] = {"yield": env["yield"], "peak_median_arcsec": np.median(env["peak_error_arcsec"], axis=-1),
                     "envelope_yield": float(np.mean(env["yield"])), "peak_error_arcsec": env["peak_error_arcsec"]}
    return out
