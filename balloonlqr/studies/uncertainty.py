"""What the Monte Carlo study does not know: a distribution for every uncertain parameter.

Every distribution is of a *factor* that multiplies the parameter's nominal
value (Table 1, or the assumed value of the dynamics chapter), so one spec
fits any nominal plant.  The kinds:

================ =============================================================
``uniform``      ``low``, ``high``: the factor is uniform on [low, high];
``loguniform``   ``low``, ``high``: its logarithm is uniform (for quantities
                 known to a ratio, such as friction);
``normal``       ``sd`` and optionally ``mean`` (default 1) and ``truncate``
                 (default 3): a normal distribution cut at mean ± truncate·sd,
                 so that its support is bounded;
``fixed``        the parameter keeps its nominal value.
================ =============================================================

Every parameter whose factor is drawn is one dimension of the unit cube
``[0, 1)^d``; a point of the cube becomes factors through each
distribution's inverse CDF (:func:`factors`).  The same map serves the
random samples and SALib's Sobol design.

:data:`DEFAULT_SPEC` holds the study's assumptions, each with its reason
(:data:`REASONS`); a user's spec (``-p distributions '{…}'`` or ``-f``)
replaces the entries it names.  :func:`parse_spec` refuses unknown
parameters, unknown kinds or keys, and distributions whose support leaves
the parameter's valid range (a factor <= 0, or < 0 for a friction
coefficient; a hopper inertia that can reach the gondola's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .. import lazy
from ..model.params import BalloonParams
from ..model.torsion import k_BD_for_period

stats = lazy.module("scipy.stats")  # executed at first use (balloonlqr.lazy)

__all__ = ["KINDS", "Distribution", "Spec", "DEFAULT_SPEC", "STRESS_DISTRIBUTIONS", "REASONS", "TORSION_PERIOD_RANGE_S",
           "default_spec", "parse_spec", "factors", "params_from_factors"]

#: Kinds of distribution and the keys each takes (required, optional with default).
KINDS = {
    "uniform": ({"low", "high"}, {}),
    "loguniform": ({"low", "high"}, {}),
    "normal": ({"sd"}, {"mean": 1.0, "truncate": 3.0}),
    "fixed": (set(), {}),
}

#: Torsion periods of the flight train with the decoupler locked, s: EBEX 2013's bifilar model (58 s) and its
#: observation (79 s, ± 12 s).
TORSION_PERIOD_RANGE_S = (58.0, 79.0)


@dataclass(frozen=True)
class Distribution:
    """The distribution of one parameter's factor (see the module docstring)."""

    kind: str
    low: float = math.nan
    high: float = math.nan
    sd: float = math.nan
    mean: float = 1.0
    truncate: float = 3.0

    @property
    def support(self) -> tuple[float, float]:
        """Smallest and largest factor the distribution can draw."""
        if self.kind in ("uniform", "loguniform"):
            return self.low, self.high
        if self.kind == "normal":
            return self.mean - self.truncate * self.sd, self.mean + self.truncate * self.sd
        return 1.0, 1.0

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """The factor at the CDF values ``u`` in [0, 1) (the inverse CDF)."""
        u = np.asarray(u, dtype=float)
        if self.kind == "uniform":
            return self.low + u * (self.high - self.low)
        if self.kind == "loguniform":
            return np.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        if self.kind == "normal":
            return stats.truncnorm.ppf(u, -self.truncate, self.truncate, loc=self.mean, scale=self.sd)
        return np.ones_like(u)

    def as_mapping(self) -> dict:
        """The distribution in the spec's own form, ``{dist: kind, key: value, …}`` (see :func:`parse_spec`)."""
        required, optional = KINDS[self.kind]
        return {"dist": self.kind, **{k: getattr(self, k) for k in sorted(required | set(optional))}}

    def describe(self) -> str:
        """A short text: ``uniform ×0.8…×1.2``, ``normal sd 3.33 %, cut at ±3 sd``."""
        lo, hi = self.support
        if self.kind == "uniform":
            return f"uniform ×{lo:.4g}…×{hi:.4g}"
        if self.kind == "loguniform":
            return f"log-uniform ×{lo:.4g}…×{hi:.4g}"
        if self.kind == "normal":
            return f"normal ×{self.mean:.4g}, sd {100 * self.sd:.3g} %, cut at ±{self.truncate:g} sd"
        return "fixed"


@dataclass(frozen=True)
class Spec:
    """A validated spec: the distribution of every parameter drawn, and whether back-emf constants follow.

    Attributes
    ----------
    distributions : dict
        Field name -> :class:`Distribution`, in ``BalloonParams`` order, for
        every parameter that varies (``fixed`` ones are left out).
    back_emf_tied : bool
        If true, each back-emf constant ``Kb_m`` takes the factor of its
        motor constant ``K_m`` (one magnet flux sets both).
    """

    distributions: dict
    back_emf_tied: bool

    @property
    def names(self) -> tuple[str, ...]:
        """The varied parameters: the dimensions of the unit cube, in order."""
        return tuple(self.distributions)


def _k_bd_range(nominal: BalloonParams) -> tuple[float, float]:
    """Factors of k_BD that give the locked-decoupler torsion periods of :data:`TORSION_PERIOD_RANGE_S`."""
    lo = k_BD_for_period(nominal, TORSION_PERIOD_RANGE_S[1]) / nominal.k_BD
    hi = k_BD_for_period(nominal, TORSION_PERIOD_RANGE_S[0]) / nominal.k_BD
    return float(f"{lo:.4g}"), float(f"{hi:.4g}")


#: Why each default distribution is what it is.
REASONS = {
    "I_G": "inertias from a mass budget and CAD: ±20 %",
    "I_W": "the flywheel is machined to drawing: ±5 %",
    "mu_D": "viscous bearing friction changes with temperature and lubricant: a ratio, ×0.5…×3",
    "mu_W": "as μ_D",
    "K_D": "motor data sheets state ±10 % on the torque constant",
    "K_W": "as K_D",
    "L_D": "winding inductance: ±10 %",
    "L_W": "as L_D",
    "R_D": "copper resistance moves 0.39 %/K; float temperatures span about ±40 K: ±15 %",
    "R_W": "as R_D",
    "I_B": "the envelope's mass and radius depend on the balloon chosen: a ratio, ×0.5…×2",
    "I_D": "the decoupler body is guessed from its parts: a ratio, ×0.5…×2",
    "I_BH": "the hopper empties as ballast is dropped: ×0.2…×1",
    "k_BD": "flight data: EBEX 2013 observed a torsion period of 79 ± 12 s (its bifilar model: 58 s); this range "
            "gives 58-79 s",
    "k_GBH": "the hopper suspension is guessed from k = W r²/L: a ratio, ×0.5…×2",
}


def default_spec(nominal: BalloonParams | None = None) -> dict:
    """The study's assumed distributions, as a spec mapping (see :func:`parse_spec`).

    The elevation axis's parameters, the weights and g are not varied: the
    azimuth scenarios do not use them.  ``k_BD``'s range is computed from
    the measured torsion periods for the nominal plant.
    """
    nominal = BalloonParams() if nominal is None else nominal
    lo, hi = _k_bd_range(nominal)
    motor = {"dist": "normal", "sd": 0.1 / 3, "truncate": 3.0}
    return {
        "I_G": {"dist": "uniform", "low": 0.8, "high": 1.2},
        "I_W": {"dist": "uniform", "low": 0.95, "high": 1.05},
        "mu_D": {"dist": "loguniform", "low": 0.5, "high": 3.0},
        "mu_W": {"dist": "loguniform", "low": 0.5, "high": 3.0},
        "K_D": dict(motor),
        "K_W": dict(motor),
        "L_D": {"dist": "uniform", "low": 0.9, "high": 1.1},
        "L_W": {"dist": "uniform", "low": 0.9, "high": 1.1},
        "R_D": {"dist": "uniform", "low": 0.85, "high": 1.15},
        "R_W": {"dist": "uniform", "low": 0.85, "high": 1.15},
        "I_B": {"dist": "loguniform", "low": 0.5, "high": 2.0},
        "I_D": {"dist": "loguniform", "low": 0.5, "high": 2.0},
        "I_BH": {"dist": "uniform", "low": 0.2, "high": 1.0},
        "k_BD": {"dist": "uniform", "low": lo, "high": hi},
        "k_GBH": {"dist": "loguniform", "low": 0.5, "high": 2.0},
    }


#: The stress test's changes to the default spec: the friction coefficients over the whole range of
#: Sec. V's P and M corners (×0…×2), and the motor constants to ±90 %, past the corners' ±50 %,
#: to find where the loop fails.
STRESS_DISTRIBUTIONS = {
    "mu_D": {"dist": "uniform", "low": 0.0, "high": 2.0},
    "mu_W": {"dist": "uniform", "low": 0.0, "high": 2.0},
    "K_D": {"dist": "uniform", "low": 0.1, "high": 1.9},
    "K_W": {"dist": "uniform", "low": 0.1, "high": 1.9},
}

#: The default spec for the nominal plant of this session.
DEFAULT_SPEC = default_spec()


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
            or not math.isfinite(value):
        raise ValueError(f"{where} = {value!r}: must be a finite number")
    return float(value)


def _distribution(name: str, entry: Any) -> Distribution:
    where = f"distributions.{name}"
    if entry is None:
        return Distribution("fixed")
    if not isinstance(entry, Mapping):
        raise ValueError(f"{where} = {entry!r}: must be a mapping such as "
                         "{dist: uniform, low: 0.8, high: 1.2}, or null to keep the nominal value")
    kind = entry.get("dist")
    if kind not in KINDS:
        raise ValueError(f"{where}.dist = {kind!r}: must be one of {', '.join(KINDS)} (the entry read was "
                         f"{dict(entry)!r}; in YAML flow mappings put a space after each colon)")
    required, optional = KINDS[kind]
    keys = set(entry) - {"dist"}
    unknown = sorted(keys - required - set(optional))
    if unknown:
        raise ValueError(f"{where} = {dict(entry)!r}: unknown key(s) {', '.join(map(repr, unknown))} for a "
                         f"{kind} distribution (it takes {', '.join(sorted(required | set(optional))) or 'none'})")
    missing = sorted(required - keys)
    if missing:
        raise ValueError(f"{where} = {dict(entry)!r}: a {kind} distribution needs {', '.join(missing)}")
    values = {k: _number(f"{where}.{k}", entry[k]) for k in keys}
    values = {**optional, **values}
    if kind in ("uniform", "loguniform") and not values["high"] > values["low"]:
        raise ValueError(f"{where} = {dict(entry)!r}: high must exceed low")
    if kind == "loguniform" and values["low"] <= 0:
        raise ValueError(f"{where}.low = {entry['low']!r}: a log-uniform distribution needs low > 0 "
                         "(use uniform to reach 0)")
    if kind == "normal":
        if values["sd"] <= 0:
            raise ValueError(f"{where}.sd = {entry['sd']!r}: must be > 0 (a negative or zero scale is "
                             "not a distribution; use null to keep the nominal value)")
        if values["truncate"] <= 0:
            raise ValueError(f"{where}.truncate = {values['truncate']!r}: must be > 0 (in standard deviations)")
    return Distribution(kind, **values)


def parse_spec(user: Mapping[str, Any] | None = None, *, back_emf_tied: bool = True,
               nominal: BalloonParams | None = None) -> Spec:
    """The default spec with the user's entries, validated.

    Parameters
    ----------
    user : mapping, optional
        Field name -> distribution mapping (``{dist: …, …}``) or None/``{dist:
        fixed}`` to keep the nominal value; replaces the default's entries.
    back_emf_tied : bool
        See :class:`Spec`.  When true, a back-emf constant may not have a
        distribution of its own.
    nominal : BalloonParams, optional
        The nominal plant (for the validity checks and k_BD's default range).

    Raises
    ------
    ValueError
        Naming the parameter and the offending value: an unknown parameter,
        kind or key, a missing key, a non-finite number, ``high <= low``,
        ``sd <= 0``, a support that reaches a factor <= 0 (< 0 for a friction
        coefficient), a tied back-emf constant given its own distribution, or
        a hopper inertia that can reach the gondola's.
    """
    nominal = BalloonParams() if nominal is None else nominal
    if not isinstance(back_emf_tied, bool):
        raise ValueError(f"back_emf_tied = {back_emf_tied!r}: must be true or false")
    user = {} if user is None else user
    if not isinstance(user, Mapping):
        raise ValueError(f"distributions = {user!r}: must be a mapping of parameter name to distribution")
    fields = BalloonParams.field_names()
    unknown = [k for k in user if k not in fields]
    if unknown:
        raise ValueError(f"distributions: unknown parameter(s) {', '.join(map(repr, unknown))}; the parameters "
                         f"are the BalloonParams fields: {', '.join(fields)}")
    merged = {**default_spec(nominal), **dict(user)}
    kinds = {f: BalloonParams.__dataclass_fields__[f].metadata["kind"] for f in fields}
    out = {}
    for name in fields:
        if name not in merged:
            continue
        d = _distribution(name, merged[name])
        if d.kind == "fixed":
            continue
        if back_emf_tied and name.startswith("Kb_"):
            raise ValueError(f"distributions.{name}: the back-emf constant follows K_{name[3:]} "
                             "(back_emf_tied = true); set back_emf_tied false to give it its own distribution")
        lo, hi = d.support
        floor_ok = lo >= 0 if kinds[name] == "friction" else lo > 0
        if not floor_ok:
            bound = ">= 0" if kinds[name] == "friction" else "> 0"
            raise ValueError(f"distributions.{name} = {merged[name]!r}: its support reaches the factor {lo:.6g}, "
                             f"but {name} must be {bound}; narrow the range or cut the normal closer "
                             "(truncate)")
        out[name] = d
    i_bh = out["I_BH"].support[1] if "I_BH" in out else 1.0
    i_g = out["I_G"].support[0] if "I_G" in out else 1.0
    if i_bh * nominal.I_BH >= i_g * nominal.I_G:
        raise ValueError(f"distributions: I_BH can reach {i_bh * nominal.I_BH:.6g} lbm·ft², and I_G can fall to "
                         f"{i_g * nominal.I_G:.6g}; the hopper is part of the gondola (I_BH < I_G)")
    return Spec(out, back_emf_tied)


def factors(spec: Spec, u: np.ndarray) -> np.ndarray:
    """Points ``u`` (n, d) of the unit cube as factors (n, d) of the spec's parameters (inverse CDFs)."""
    u = np.asarray(u, dtype=float)
    if u.ndim != 2 or u.shape[1] != len(spec.names):
        raise ValueError(f"u must have shape (n, {len(spec.names)}), got {u.shape}")
    return np.column_stack([d.ppf(u[:, i]) for i, d in enumerate(spec.distributions.values())]) \
        if spec.names else np.ones((u.shape[0], 0))


def params_from_factors(spec: Spec, F: np.ndarray, nominal: BalloonParams | None = None) -> list[BalloonParams]:
    """One :class:`BalloonParams` per row of factors ``F`` (n, d)."""
    nominal = BalloonParams() if nominal is None else nominal
    base = nominal.as_dict()
    out = []
    for row in np.asarray(F, dtype=float):
        changes = {name: base[name] * float(f) for name, f in zip(spec.names, row)}
        if spec.back_emf_tied:
            for m in ("D", "W", "E"):
                if f"K_{m}" in changes:
                    changes[f"Kb_{m}"] = base[f"Kb_{m}"] * changes[f"K_{m}"] / base[f"K_{m}"]
        out.append(nominal.replace(**changes))
    return out
