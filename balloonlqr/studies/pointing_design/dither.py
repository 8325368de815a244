"""The software remedy: a dither on the decoupler's command, chosen by a small search within the amplifier's limit.

A periodic torque added to the decoupler's command keeps its bearing moving through the twist's reversals, so that
it spends less time stuck (the classic answer to stiction).  The search flies each amplitude × frequency of its grid
at one cell (the Monte Carlo's worst corner), each setting one batch of the compiled engine over the seeds, and keeps
the settings the amplifier can give: the dither's amplitude on top of the current that the bearing's
breakaway torque takes, ``I_d + T_S/K_D ≤ I_max``.
"""

from __future__ import annotations

import numpy as np

from ..pointing import envelope as pe
from ..pointing.config import REQUIREMENT_ARCSEC, PointingConfig

__all__ = ["breakaway_current_A", "dither_search"]


def breakaway_current_A(params, config: PointingConfig) -> float:
    """The decoupler current whose torque equals its bearing's breakaway torque, ``T_S / K_D`` (A).

    Examples
    --------
    >>> from balloonlqr.model.params import BalloonParams
    >>> round(breakaway_current_A(BalloonParams(), PointingConfig()), 2)
    2.42
    """
    return config.static_ratio * config.coulomb_D / params.K_D


def dither_search(params, gain, cell: PointingConfig, *, amplitudes_A, frequencies_hz, seeds, **kw) -> dict:
    """The hold at ``cell`` for every dither amplitude × frequency, and the one chosen.

    The rule, stated before the runs: of the settings within the amplifier's current limit
    (``I_d ≤ I_max - T_S/K_D``), the one with the smallest median peak error over ``seeds``; a tie goes to the
    smaller amplitude, then the lower frequency.  ``kw`` goes to
    :func:`~balloonlqr.studies.pointing.envelope.hold_cells` (the runs' sources, length, substeps).

    Returns
    -------
    dict
        ``peak_error_arcsec`` (n_amplitudes, n_frequencies, n_seeds), ``peak_median_arcsec`` and ``yield``
        (n_amplitudes, n_frequencies), ``within_limit`` (n_amplitudes,), ``headroom_A`` (the limit less the
        breakaway current) and ``chosen`` ({amplitude_A, frequency_hz, peak_median_arcsec}; None if no setting is
        within the limit).
    """
    headroom = cell.current_limit_D_A - breakaway_current_A(params, cell)
    peaks = np.full((len(amplitudes_A), len(frequencies_hz), len(seeds)), np.nan)
    for j, f in enumerate(frequencies_hz):
        for i, a in enumerate(amplitudes_A):
            peaks[i, j] = pe.hold_cells("mimo", params, gain, [cell], seeds, dither_amplitude_A=float(a),
                                        dither_frequency_hz=float(f), **kw)["peak_error_arcsec"][0]
    med = np.median(peaks, axis=-1)
    ok = np.array([a <= headroom for a in amplitudes_A])
    chosen = None
    if ok.any():
        masked = np.where(ok[:, None], med, np.inf)
        i, j = np.unravel_index(int(np.argmin(masked)), masked.shape)     # first minimum: smaller a, then lower f
        chosen = {"amplitude_A": float(amplitudes_A[i]), "frequency_hz": float(frequencies_hz[j]),
                  "peak_median_arcsec": float(med[i, j])}
    return {"peak_error_arcsec": peaks, "peak_median_arcsec": med, "yield": (peaks <= REQUIREMENT_ARCSEC).mean(-1),
            "within_limit": ok, "headroom_A": float(headroom), "chosen": chosen}
