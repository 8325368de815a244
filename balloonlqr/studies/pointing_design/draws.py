"""The Monte Carlo samples of the design comparison: a plant from the Monte Carlo chapter's spread, with the
disturbances' magnitudes drawn from stated distributions.

Each sample's plant factors come from :mod:`balloonlqr.studies.uncertainty` (the Monte Carlo chapter's
default distributions: inertias, frictions, motor constants, and ``k_BD`` for a locked-decoupler
torsion period of 58-79 s); its disturbances from :class:`DisturbanceSpec`; and the sensor noise of
its run from a seed of its own.  One :class:`numpy.random.SeedSequence` gives everything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...model.params import BalloonParams
from .. import uncertainty as un
from ..pointing.checks import spawned_seeds
from ..pointing.config import PointingConfig

__all__ = ["DisturbanceSpec", "Sample", "draw_samples", "check_range", "worst_corner"]


def check_range(name: str, value, *, closed: bool = False) -> tuple:
    """A distribution's ``(low, high)``: two finite numbers with 0 < low < high (0 <= low when ``closed``).

    Examples
    --------
    >>> check_range("mc_coulomb_factor", [0.5, 2.0])
    (0.5, 2.0)
    >>> check_range("mc_coulomb_factor", [0.0, 2.0])
    Traceback (most recent call last):
    ...
    ValueError: mc_coulomb_factor = [0.0, 2.0]: must be [low, high], two finite numbers with 0 < low < high
    """
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for x in value)
            or not value[0] < value[1] or value[0] < 0 or (value[0] == 0 and not closed)):
        raise ValueError(f"{name} = {value!r}: must be [low, high], two finite numbers with "
                         f"0 {'<=' if closed else '<'} low < high")
    return (float(value[0]), float(value[1]))


@dataclass(frozen=True)
class DisturbanceSpec:
    """The distributions of the disturbances' magnitudes (each ``(low, high)``).

    Attributes
    ----------
    amplitude_deg : uniform
        The prescribed twist's amplitude: a guess spanning the envelope maps' axis (EBEX 2013 saw tens of
        degrees, on a payload free to rotate in azimuth).
    balloon_rate_deg_s : uniform
        The balloon's turn rate: EBEX 2013's 0.2-0.6 °/s.
    coulomb_factor : log-uniform
        One factor on every bearing's Coulomb torque: known to a ratio, as the Monte Carlo chapter's
        friction coefficients.
    torsion_period_s : uniform
        The prescribed twist's period: EBEX 2013's bifilar model (58 s) to its observation (79 s).
    """

    amplitude_deg: tuple = (0.0, 30.0)
    balloon_rate_deg_s: tuple = (0.2, 0.6)
    coulomb_factor: tuple = (0.5, 2.0)
    torsion_period_s: tuple = (58.0, 79.0)

    def __post_init__(self):
        for name in ("amplitude_deg", "balloon_rate_deg_s", "coulomb_factor", "torsion_period_s"):
            check_range(name, getattr(self, name), closed=name == "amplitude_deg")

    def values(self, u: np.ndarray) -> dict:
        """The magnitudes at the points ``u`` (n, 4) of the unit cube, by inverse CDF."""
        lin = lambda k, lo_hi: lo_hi[0] + (lo_hi[1] - lo_hi[0]) * u[:, k]          # noqa: E731
        lo, hi = self.coulomb_factor
        return {"amplitude_deg": lin(0, self.amplitude_deg), "balloon_rate_deg_s": lin(1, self.balloon_rate_deg_s),
                "coulomb_factor": np.exp(math.log(lo) + math.log(hi / lo) * u[:, 2]),
                "torsion_period_s": lin(3, self.torsion_period_s)}


@dataclass(frozen=True)
class Sample:
    """One Monte Carlo sample: its plant, its disturbances' magnitudes (as a configuration), its noise seed."""

    params: BalloonParams
    config: PointingConfig
    seed: int
    magnitudes: dict


def draw_samples(n: int, seed: int, *, config: PointingConfig, nominal: BalloonParams,
                 disturbances: DisturbanceSpec = DisturbanceSpec(), plant_spec=None) -> list[Sample]:
    """``n`` samples from one seed: plants of ``plant_spec`` (default: the Monte Carlo chapter's), the
    disturbances of ``disturbances`` applied to ``config``, and a noise seed each.

    Examples
    --------
    >>> s = draw_samples(3, 1, config=PointingConfig(), nominal=BalloonParams())
    >>> len(s), all(0 <= x.config.torsion_amplitude_deg <= 30 for x in s)
    (3, True)
    >>> s[0].config.coulomb_D / PointingConfig().coulomb_D == s[0].magnitudes["coulomb_factor"]
    True
    """
    spec = plant_spec or un.parse_spec(nominal=nominal)
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    u = rng.random((n, len(spec.names) + 4))
    plants = un.params_from_factors(spec, un.factors(spec, u[:, :len(spec.names)]), nominal)
    mags = disturbances.values(u[:, len(spec.names):])
    seeds = spawned_seeds(seed, n)
    out = []
    for i in range(n):
        f = float(mags["coulomb_factor"][i])
        m = {k: float(v[i]) for k, v in mags.items()}
        cfg = config.replace(torsion_amplitude_deg=m["amplitude_deg"], balloon_rate_deg_s=m["balloon_rate_deg_s"],
                             torsion_period_s=m["torsion_period_s"], coulomb_D=f * config.coulomb_D,
                             coulomb_W=f * config.coulomb_W, coulomb_E=f * config.coulomb_E)
        out.append(Sample(plants[i], cfg, int(seeds[i]), m))
    return out


def worst_corner(config: PointingConfig, disturbances: DisturbanceSpec) -> PointingConfig:
    """``config`` at the corner of the Monte Carlo's support where the twist swings fastest against the balloon's
    turn: the largest amplitude, the slowest balloon and the shortest period (the bearing's rate swing
    ``a 2π/P`` is largest there, its mean rate ``Ω_B`` smallest).

    >>> c = worst_corner(PointingConfig(), DisturbanceSpec())
    >>> c.torsion_amplitude_deg, c.balloon_rate_deg_s, c.torsion_period_s
    (30.0, 0.2, 58.0)
    """
    return config.replace(torsion_amplitude_deg=disturbances.amplitude_deg[1],
                          balloon_rate_deg_s=disturbances.balloon_rate_deg_s[0],
                          torsion_period_s=disturbances.torsion_period_s[0])
