"""Physical parameters of the balloon system (Table 1 of White & Etter).

The paper works in English engineering units: inertias in lbm·ft², torques in
lbf·ft, friction in lbf·ft·s/rad.  Newton's law for a rotating body therefore
carries the conversion constant ``g = 32.174 lbm·ft/(lbf·s²)``, which appears
explicitly in the design matrices of Eqs. (38)-(40):
``angular acceleration [rad/s²] = g * torque [lbf·ft] / inertia [lbm·ft²]``.

Every field of :class:`BalloonParams` records its symbol, unit and source in
its dataclass metadata, so tables of parameters are generated from the code
rather than typed by hand (see :func:`parameter_table`).

**Round-off check.**  When the environment variable ``BALLOONLQR_PERTURB``
holds a number δ (``balloonlqr run/verify --perturb δ`` sets it for the
notebook kernel), every default value is multiplied by ``1 + δ`` or
``1 - δ``, alternately in declaration order, once, when this module is
imported.  With δ = 1e-12 this moves every result by far more than the
round-off of another CPU would, and the test suite requires the book's
displayed digits to survive it (see the Reproducing chapter).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import numbers
import os
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

from .perturbation import MAX_PERTURBATION, PERTURB_ENV, check_perturbation, perturbation_from_env

__all__ = ["BalloonParams", "MOTORS", "parameter_table", "ASSUMED", "assumed_parameter_derivation", "check_positive",
           "PERTURB_ENV", "MAX_PERTURBATION", "perturbation_from_env", "check_perturbation", "GUARD_FACTOR",
           "check_guarded"]

#: Motor labels used in field names: elevation, decoupler, flywheel.
MOTORS = ("E", "D", "W")

_TABLE1 = "Table 1"

_PERTURB = perturbation_from_env()


_SIGNS = itertools.cycle((1.0, -1.0))


def _p(value, symbol, unit, description, kind, source=_TABLE1):
    if _PERTURB:
        value = value * (1.0 + next(_SIGNS) * _PERTURB)
    return field(
        default=value,
        metadata={
            "symbol": symbol,
            "unit": unit,
            "description": description,
            "kind": kind,
            "source": source,
        },
    )


@dataclass(frozen=True)
class BalloonParams:
    """Table 1 of the paper, plus the unit-conversion constant ``g``.

    All values are in the paper's units.  Instances are immutable; use
    :meth:`replace` or :meth:`varied` to derive new ones.

    Parameters
    ----------
    W_gondola, W_payload, W_ballast : float
        Weights of the gondola, science payload and ballast, lbm (Table 1).
        They do not enter the design models of Eqs. (38)-(40).
    I_G : float
        Azimuth-axis inertia of the gondola, lbm·ft² (Table 1).
    I_W : float
        Azimuth-axis inertia of the flywheel, lbm·ft² (Table 1).
    I_E : float
        Elevation-axis inertia of the payload, lbm·ft² (Table 1).
    mu_D, mu_W, mu_E : float
        Viscous bearing-friction coefficients of the decoupler, flywheel and
        elevation motors, lbf·ft·s/rad (Table 1; Eqs. (3), (4), (21)).
    K_D, K_W, K_E : float
        Motor torque constants, lbf·ft/A (Table 1; Eq. (30)).
    Kb_D, Kb_W, Kb_E : float
        Back-emf constants, V·s/rad (Table 1; Eq. (31)).
    L_D, L_W, L_E : float
        Winding inductances, H (Table 1; Eq. (31)).
    R_D, R_W, R_E : float
        Winding resistances, Ω (Table 1; Eq. (31)).
    I_B, I_D, I_BH : float
        Azimuth inertias of the balloon envelope, of the decoupler body on the
        suspension side, and of the ballast hopper, lbm·ft².  Not in the
        paper: assumed (see the dynamics chapter).  Table 1's gondola inertia
        ``I_G`` is read as the gondola *with* its hopper, which the design
        models treat as rigidly attached (β = 0, Sec. II.B); the nonlinear
        model's gondola body has ``I_G - I_BH``, so ``I_BH < I_G`` is required.
    k_BD, k_GBH : float
        Torsional stiffnesses of the balloon-decoupler and gondola-hopper
        cable suspensions, lbf·ft/rad, Eqs. (1)-(2).  Not in the paper:
        assumed from ``k ≈ W r²/L`` (see the dynamics chapter).
    g : float
        Conversion constant, lbm·ft/(lbf·s²), of Eqs. (38)-(40).  The
        standard value is 32.174; the paper's printed open-loop eigenvalue
        -0.00008014 of the decoupler-only loop implies its authors used 32.2
        (see the Table 2 chapter).

    Raises
    ------
    ValueError
        If an inertia, weight, stiffness, motor constant, back-emf constant,
        inductance, resistance or ``g`` is not finite and > 0, a friction
        coefficient is not finite and >= 0, or ``I_BH >= I_G``.  The message
        names the field and the value.

    Examples
    --------
    >>> p = BalloonParams()
    >>> p.I_G, p.K_D, p.g
    (20090.28, 0.31, 32.174)
    >>> BalloonParams(I_BH=30000.0)
    Traceback (most recent call last):
    ...
    ValueError: BalloonParams.I_BH (ballast hopper inertia, part of I_G) must be less than I_G = 20090.28, got 30000.0
    """

    W_gondola: float = _p(2500.0, "W_G", "lbm", "gondola weight", "weight")
    W_payload: float = _p(2000.0, "W_P", "lbm", "payload weight", "weight")
    W_ballast: float = _p(1000.0, "W_BH", "lbm", "ballast weight", "weight")

    I_G: float = _p(20090.28, "I_G", "lbm·ft²", "gondola azimuth inertia", "inertia")
    I_W: float = _p(260.42, "I_W", "lbm·ft²", "flywheel azimuth inertia", "inertia")
    I_E: float = _p(2798.61, "I_E", "lbm·ft²", "payload elevation inertia", "inertia")

    mu_D: float = _p(0.05, "μ_D", "lbf·ft·s", "decoupler friction", "friction")
    mu_W: float = _p(0.05, "μ_W", "lbf·ft·s", "flywheel friction", "friction")
    mu_E: float = _p(0.05, "μ_E", "lbf·ft·s", "elevation friction", "friction")

    K_D: float = _p(0.31, "K_D", "lbf·ft/A", "decoupler motor constant", "motor_constant")
    K_W: float = _p(0.996, "K_W", "lbf·ft/A", "flywheel motor constant", "motor_constant")
    K_E: float = _p(112.65, "K_E", "lbf·ft/A", "elevation motor constant", "motor_constant")

    Kb_D: float = _p(0.42, "K_bD", "V·s/rad", "decoupler back-emf constant", "back_emf")
    Kb_W: float = _p(1.36, "K_bW", "V·s/rad", "flywheel back-emf constant", "back_emf")
    Kb_E: float = _p(0.42, "K_bE", "V·s/rad", "elevation back-emf constant", "back_emf")

    L_D: float = _p(0.0026, "L_D", "H", "decoupler winding inductance", "inductance")
    L_W: float = _p(0.005, "L_W", "H", "flywheel winding inductance", "inductance")
    L_E: float = _p(0.0026, "L_E", "H", "elevation winding inductance", "inductance")

    R_D: float = _p(1.23, "R_D", "Ω", "decoupler winding resistance", "resistance")
    R_W: float = _p(1.55, "R_W", "Ω", "flywheel winding resistance", "resistance")
    R_E: float = _p(1.23, "R_E", "Ω", "elevation winding resistance", "resistance")

    I_B: float = _p(3.92e7, "I_B", "lbm·ft²", "balloon envelope azimuth inertia", "inertia",
                    source="assumed, see the dynamics chapter (thin shell, 3000 lbm, radius 140 ft)")
    I_D: float = _p(49.0, "I_D", "lbm·ft²", "decoupler (suspension side) azimuth inertia", "inertia",
                    source="assumed, see the dynamics chapter (100 lbm at 0.7 ft)")
    I_BH: float = _p(2000.0, "I_BH", "lbm·ft²", "ballast hopper azimuth inertia (part of I_G)", "inertia",
                     source="assumed, see the dynamics chapter (1000 lbm of ballast, radius 2 ft)")
    k_BD: float = _p(123.75, "k_BD", "lbf·ft/rad", "balloon-decoupler suspension torsional stiffness", "stiffness",
                     source="assumed, see the dynamics chapter (k = W r²/L: 5500 lbf, 1.5 ft, 100 ft)")
    k_GBH: float = _p(600.0, "k_GBH", "lbf·ft/rad", "gondola-hopper suspension torsional stiffness", "stiffness",
                      source="assumed, see the dynamics chapter (k = W r²/L: 1000 lbf, 3 ft, 15 ft)")

    g: float = _p(
        32.174,
        "g",
        "lbm·ft/(lbf·s²)",
        "unit conversion constant",
        "constant",
        source="standard gravity in English units; Eqs. (38)-(40)",
    )

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(
                    f"BalloonParams.{f.name} must be a real number, got {value!r}"
                )
            value = float(value)
            object.__setattr__(self, f.name, value)
            if f.metadata["kind"] == "friction":
                if not (math.isfinite(value) and value >= 0.0):
                    raise ValueError(
                        f"BalloonParams.{f.name} ({f.metadata['description']}) must be "
                        f"finite and >= 0, got {value!r}"
                    )
            elif not (math.isfinite(value) and value > 0.0):
                raise ValueError(
                    f"BalloonParams.{f.name} ({f.metadata['description']}) must be "
                    f"finite and > 0, got {value!r}"
                )
        if self.I_BH >= self.I_G:
            raise ValueError(
                f"BalloonParams.I_BH (ballast hopper inertia, part of I_G) must be less than "
                f"I_G = {self.I_G!r}, got {self.I_BH!r}"
            )

    @property
    def I_G_body(self) -> float:
        """Inertia of the gondola body alone, ``I_G - I_BH`` (nonlinear model, Eq. (8)), lbm·ft².

        Examples
        --------
        >>> BalloonParams().I_G_body
        18090.28
        """
        return self.I_G - self.I_BH

    # ------------------------------------------------------------------
    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of all parameters, in declaration order.

        Examples
        --------
        >>> BalloonParams.field_names()[:4]
        ('W_gondola', 'W_payload', 'W_ballast', 'I_G')
        """
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **changes: Any) -> "BalloonParams":
        """Return a copy with some fields changed.

        Parameters
        ----------
        **changes : float
            New values, by field name.

        Raises
        ------
        ValueError
            If a name is not a parameter, or a value is invalid.

        Examples
        --------
        >>> BalloonParams().replace(g=32.2).g
        32.2
        >>> BalloonParams().replace(K_Q=1.0)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: unknown balloon parameter(s) 'K_Q'; known parameters are: W_gondola, ...
        """
        unknown = sorted(set(changes) - set(self.field_names()))
        if unknown:
            raise ValueError(
                f"unknown balloon parameter(s) {', '.join(map(repr, unknown))}; "
                f"known parameters are: {', '.join(self.field_names())}"
            )
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_overrides(cls, overrides: Mapping[str, Any] | None = None) -> "BalloonParams":
        """Nominal Table 1 values with ``overrides`` applied (see :meth:`replace`).

        Examples
        --------
        >>> BalloonParams.from_overrides({"g": 32.2, "K_D": 0.3105}).K_D
        0.3105
        >>> BalloonParams.from_overrides(None) == BalloonParams()
        True
        """
        if overrides is None:
            return cls()
        if not isinstance(overrides, Mapping):
            raise ValueError(
                f"plant parameter overrides must be a mapping of name to value, "
                f"got {overrides!r}"
            )
        return cls().replace(**dict(overrides))

    def varied(
        self,
        friction: float = 0.0,
        motor_constant: float = 0.0,
        back_emf: float = 0.0,
        motors: Iterable[str] = MOTORS,
    ) -> "BalloonParams":
        """Off-nominal parameters, as in the P and M cases of Sec. V.

        Each variation is a relative change: ``friction=+1.0`` doubles the
        friction coefficients, ``motor_constant=-0.5`` halves the motor
        constants.  The paper's cases are

        * P (MIMO): ``varied(friction=+1.0, motor_constant=-0.5)``;
        * P (decoupler-only): ``varied(motor_constant=-0.2, motors="D")``;
        * M: ``varied(friction=-1.0, motor_constant=+0.5)``.

        Parameters
        ----------
        friction : float
            Relative change of ``mu_i`` for the selected motors; must be >= -1.
        motor_constant : float
            Relative change of the torque constants ``K_i``; must be > -1.
        back_emf : float
            Relative change of the back-emf constants ``Kb_i``; must be > -1.
            The paper does not say whether its variations include the back-emf
            constants, so by default they are left unchanged.
        motors : iterable of {"E", "D", "W"}
            Motors whose parameters are varied (default: all three).

        Returns
        -------
        BalloonParams

        Raises
        ------
        ValueError
            If a variation is not finite or out of range, or a motor label is
            unknown.

        Examples
        --------
        The P case of the MIMO loop doubles the friction and halves the motor constants:

        >>> P = BalloonParams().varied(friction=1.0, motor_constant=-0.5)
        >>> P.mu_D, P.K_D, P.Kb_D
        (0.1, 0.155, 0.42)
        >>> BalloonParams().varied(motor_constant=-0.2, motors="D").K_W
        0.996
        """
        for name, value, lower, closed in (
            ("friction", friction, -1.0, True),
            ("motor_constant", motor_constant, -1.0, False),
            ("back_emf", back_emf, -1.0, False),
        ):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"variation {name} must be a finite number, got {value!r}")
            if value < lower or (value == lower and not closed):
                bound = ">= -1" if closed else "> -1"
                raise ValueError(f"variation {name} must be {bound}, got {value!r}")
        motors = tuple(motors)
        bad = [m for m in motors if m not in MOTORS]
        if bad:
            raise ValueError(f"motors must be drawn from {MOTORS}, got {bad!r}")
        changes: dict[str, float] = {}
        for m in motors:
            changes[f"mu_{m}"] = getattr(self, f"mu_{m}") * (1.0 + friction)
            changes[f"K_{m}"] = getattr(self, f"K_{m}") * (1.0 + motor_constant)
            changes[f"Kb_{m}"] = getattr(self, f"Kb_{m}") * (1.0 + back_emf)
        return self.replace(**changes)

    def as_dict(self) -> dict[str, float]:
        """All parameter values, by field name, in declaration order.

        Examples
        --------
        >>> d = BalloonParams().as_dict()
        >>> len(d), d["I_W"]
        (27, 260.42)
        """
        return {name: getattr(self, name) for name in self.field_names()}


def parameter_table(params: BalloonParams | None = None) -> list[dict[str, Any]]:
    """Rows (name, symbol, value, unit, description, source) for every field.

    Examples
    --------
    >>> row = parameter_table()[3]
    >>> row["name"], row["value"], row["unit"], row["source"]
    ('I_G', 20090.28, 'lbm·ft²', 'Table 1')
    """
    params = BalloonParams() if params is None else params
    return [
        {
            "name": f.name,
            "symbol": f.metadata["symbol"],
            "value": getattr(params, f.name),
            "unit": f.metadata["unit"],
            "description": f.metadata["description"],
            "source": f.metadata["source"],
        }
        for f in dataclasses.fields(params)
    ]


#: Inputs of the estimates of the parameters the paper does not give.
ASSUMED = {
    "balloon_envelope_mass_lbm": 3000.0,   # a zero-pressure balloon of ~11 million ft³ for a ~6000 lb load
    "balloon_radius_ft": 140.0,            # its radius at float
    "decoupler_mass_lbm": 100.0,           # motor stator, housing and suspension fittings
    "decoupler_gyration_radius_ft": 0.7,
    "hopper_mass_lbm": 1000.0,             # the ballast of Table 1
    "hopper_radius_ft": 2.0,
    "upper_suspension_radius_ft": 1.5,     # line spacing at the decoupler
    "upper_suspension_length_ft": 100.0,   # parachute and ladder, balloon to decoupler
    "lower_suspension_radius_ft": 3.0,     # hopper cable spacing
    "lower_suspension_length_ft": 15.0,
}


def assumed_parameter_derivation(a: dict | None = None) -> list[dict]:
    """How the five missing parameters are estimated: name, formula, value.

    * ``I_B``: the envelope as a thin spherical shell, ``(2/3) m r²``.
    * ``I_D``: ``m k²`` with a radius of gyration k.
    * ``I_BH``: the hopper as a solid cylinder, ``½ m r²``.
    * ``k_BD``, ``k_GBH``: a multi-line cable suspension of length L with the
      lines at radius r carrying a weight W resists a twist θ with
      ``W r² sin θ / L`` (for small twists), so ``k = W r²/L``.  The upper
      suspension carries gondola, payload and ballast (Table 1's weights,
      5500 lbf); the lower one carries the ballast.

    Examples
    --------
    >>> rows = {r["name"]: r for r in assumed_parameter_derivation()}
    >>> rows["I_B"]["value"], rows["k_BD"]["value"], rows["k_BD"]["formula"]
    (39200000.0, 123.75, 'W r² / L, W = 5500 lbf')
    """
    a = dict(ASSUMED if a is None else a)
    W_upper = BalloonParams.W_gondola + BalloonParams.W_payload + BalloonParams.W_ballast
    rows = [
        ("I_B", "(2/3) m r²", 2 / 3 * a["balloon_envelope_mass_lbm"] * a["balloon_radius_ft"] ** 2),
        ("I_D", "m k²", a["decoupler_mass_lbm"] * a["decoupler_gyration_radius_ft"] ** 2),
        ("I_BH", "½ m r²", 0.5 * a["hopper_mass_lbm"] * a["hopper_radius_ft"] ** 2),
        ("k_BD", "W r² / L, W = 5500 lbf",
         W_upper * a["upper_suspension_radius_ft"] ** 2 / a["upper_suspension_length_ft"]),
        ("k_GBH", "W r² / L, W = 1000 lbf",
         a["hopper_mass_lbm"] * a["lower_suspension_radius_ft"] ** 2 / a["lower_suspension_length_ft"]),
    ]
    return [{"name": n, "formula": f, "value": float(v)} for n, f, v in rows]


#: How far from its Table 1 (or assumed) value a chapter's parameters may move a field: within this
#: factor either way (a friction coefficient from 0 up).  A guard against typos and overflow (g = 1e-300
#: or 1e300 gives a plant no design can hold), not a physical range: the checks before a run refuse
#: beyond it, while the studies may scale a field further on purpose (the rigid limit).
GUARD_FACTOR = 1e3


def check_guarded(name: str, field_name: str, value) -> None:
    """Refuse a positive ``value`` of the Table 1 field ``field_name`` beyond :data:`GUARD_FACTOR` of its default.

    A value that is not a positive finite number is left to :class:`BalloonParams`, whose
    message says what the field must be.

    Raises
    ------
    ValueError
        ``name = value: must be within a factor 1000 of Table 1's ...``.

    Examples
    --------
    >>> check_guarded("plant['g']", "g", 32.2)
    >>> check_guarded("plant['g']", "g", 1e-300)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: plant['g'] = 1e-300: must be > 0 and within a factor 1000 of its nominal value, 32.174 ...
    """
    f = BalloonParams.__dataclass_fields__[field_name]
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
        return
    default = f.default
    friction = f.metadata["kind"] == "friction"
    low, high = (0.0 if friction else default / GUARD_FACTOR), default * GUARD_FACTOR
    if not low <= value <= high:
        source = f.metadata["source"]
        where = ("Table 1" if source == _TABLE1 else "the assumed value" if source.startswith("assumed")
                 else "the standard value")
        span = f"from 0 to {high:.6g}" if friction else f"from {low:.6g} to {high:.6g}"
        raise ValueError(
            f"{name} = {value!r}: must be {'>= 0' if friction else '> 0'} and within a factor {GUARD_FACTOR:g} of "
            f"its nominal value, {default:.6g} {f.metadata['unit']} ({where}): {span} (a guard against typos and "
            "overflow, not a physical limit)")


def check_positive(name: str, value, what: str) -> float:
    """``value`` as a float if it is a finite number > 0; the shared rule of intervals and lengths.

    Parameters
    ----------
    name : str
        The parameter's name, for the message.
    value : float
    what : str
        What the value is, with its unit, for the message.

    Raises
    ------
    ValueError
        ``name = value: must be > 0 (what)``, or ``must be a (finite) number``.

    Examples
    --------
    >>> check_positive("t_final", 300, "the length of the run, s")
    300.0
    >>> check_positive("t_final", float("inf"), "the length of the run, s")
    Traceback (most recent call last):
    ...
    ValueError: t_final = inf: must be a finite number
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} = {value!r}: must be a number")
    if not math.isfinite(value):
        raise ValueError(f"{name} = {value!r}: must be a finite number")
    if value <= 0:
        raise ValueError(f"{name} = {value!r}: must be > 0 ({what})")
    return float(value)
