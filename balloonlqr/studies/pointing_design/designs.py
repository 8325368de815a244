"""The designs compared: each a named remedy with its parameters, its gains and the settings of its runs.

* ``as_designed``: the paper's MIMO LQR (Table 2's weights), as the pointing chapter flies it;
* ``race``: the same gains, with the decoupler's bearing on a race driven at ``race_rate_deg_s``
  relative to the decoupler body, so that the gondola's bearing turns one way while the twist's rate
  swing ``a 2π/P`` stays below it (the idea of BLAST-TNG keeping its wheel away from zero speed,
  applied to the bearing that reverses);
* ``feedforward``: the same gains, with the friction feed-forward of the bearing's kinetic torque on
  its 16-bit encoder (the friction term of BLAST's pivot law, on measured signals): the MIMO LQR
  already has the pivot law's structure, its decoupler row acting on the flywheel's speed error and
  its integral (Table 2);
* ``reweighted``: the LQR with every state weight ×``weights_factor`` (a stiffer loop against the
  friction transients);
* ``dither``: the same gains, with a sine of ``dither_amplitude_A`` at ``dither_frequency_hz`` added to
  the decoupler's command, which keeps the bearing slipping through the twist's reversals (the classic
  software answer to stiction; :func:`~balloonlqr.studies.pointing_design.dither_search` chooses it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..pointing.improvements import loop_gains

__all__ = ["DESIGN_NAMES", "Design", "designs"]

#: The designs, in the order the chapter shows them.
DESIGN_NAMES = ("as_designed", "race", "feedforward", "reweighted", "dither")


@dataclass(frozen=True)
class Design:
    """One design: its name, what it changes, and its parameters.

    Attributes
    ----------
    name, title, remedy : str
        Key, label, and the remedy in a sentence.
    weights_factor : float
        Factor on every state weight of the LQR design (1: the paper's).
    race_rate_deg_s : float
        Rate of the decoupler bearing's driven race, deg/s (0: an ordinary bearing).
    friction_feedforward : float
        The feed-forward's estimate of the decoupler bearing's kinetic friction over the true one (0: off).
    dither_amplitude_A, dither_frequency_hz : float
        The dither added to the decoupler's command: its current amplitude (A) and frequency (Hz); 0: none.
    """

    name: str
    title: str
    remedy: str
    weights_factor: float = 1.0
    race_rate_deg_s: float = 0.0
    friction_feedforward: float = 0.0
    dither_amplitude_A: float = 0.0
    dither_frequency_hz: float = 0.0

    def weights(self, weights: dict) -> dict:
        """The design's LQR weights: ``weights`` (design loop -> (Q_diag, R_diag)) with Q × ``weights_factor``."""
        return {loop: ([self.weights_factor * q for q in Q], list(R)) for loop, (Q, R) in weights.items()}

    def gains(self, params, weights: dict, dt: float) -> dict:
        """The discrete (ZOH) gain of each loop for the design (:func:`~balloonlqr.studies.pointing.loop_gains`)."""
        return loop_gains(params, self.weights(weights), dt)

    def run_settings(self) -> dict:
        """The keywords of :func:`~balloonlqr.studies.pointing.setup` that make the design."""
        out = {"race_rate_deg_s": self.race_rate_deg_s, "friction_feedforward": self.friction_feedforward}
        if self.dither_amplitude_A:
            out.update(dither_amplitude_A=self.dither_amplitude_A, dither_frequency_hz=self.dither_frequency_hz)
        return out

    def record(self) -> dict:
        """The design's parameters for the results file."""
        return {"title": self.title, "remedy": self.remedy, "weights_factor": self.weights_factor,
                "race_rate_deg_s": self.race_rate_deg_s, "friction_feedforward": self.friction_feedforward,
                "dither_amplitude_A": self.dither_amplitude_A, "dither_frequency_hz": self.dither_frequency_hz}


def designs(*, race_rate_deg_s: float, feedforward_estimate: float, weights_factor: float,
            dither_amplitude_A: float, dither_frequency_hz: float) -> dict:
    """The designs of :data:`DESIGN_NAMES` with the given parameters, by name.

    Examples
    --------
    >>> d = designs(race_rate_deg_s=4.0, feedforward_estimate=1.0, weights_factor=100.0,
    ...             dither_amplitude_A=1.0, dither_frequency_hz=2.0)
    >>> list(d), d["race"].run_settings()
    (['as_designed', 'race', 'feedforward', 'reweighted', 'dither'], {'race_rate_deg_s': 4.0, 'friction_feedforward': 0.0})
    """
    for name, v in (("race_rate_deg_s", race_rate_deg_s), ("feedforward_estimate", feedforward_estimate),
                    ("weights_factor", weights_factor), ("dither_amplitude_A", dither_amplitude_A),
                    ("dither_frequency_hz", dither_frequency_hz)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ValueError(f"{name} = {v!r}: must be a finite number > 0")
    return {
        "as_designed": Design("as_designed", "as designed", "the paper's MIMO LQR (Table 2's weights)"),
        "race": Design("race", f"race {race_rate_deg_s:g} °/s",
                       "the decoupler bearing on a race driven one way, faster than the twist swings",
                       race_rate_deg_s=float(race_rate_deg_s)),
        "feedforward": Design("feedforward", "friction feed-forward",
                              "the bearing's kinetic friction fed forward by the sign of its encoder's rate",
                              friction_feedforward=float(feedforward_estimate)),
        "reweighted": Design("reweighted", f"weights ×{weights_factor:g}",
                             "the LQR re-weighted: every state weight multiplied",
                             weights_factor=float(weights_factor)),
        "dither": Design("dither", f"dither {dither_amplitude_A:g} A, {dither_frequency_hz:g} Hz",
                         "a sine added to the decoupler's command that keeps the bearing slipping",
                         dither_amplitude_A=float(dither_amplitude_A), dither_frequency_hz=float(dither_frequency_hz)),
    }
