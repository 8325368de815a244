"""Dry friction in the bearings: a stick/slip state machine with a Stribeck curve.

The paper keeps only viscous bearing friction (Eqs. (3), (4), (21)) and names
the transition from static to kinetic friction as the nonlinearity that
"will ultimately limit" the backup mode (Sec. II).  This module describes
that friction; :mod:`balloonlqr.sim.stickslip` and
:func:`balloonlqr.sim.stickslip_reference.simulate_events` step it.

The model: hybrid stick/slip (Karnopp's idea, with an exact stuck state)
--------------------------------------------------------------------------
A bearing is either *slipping*, with the dry-friction torque on the Stribeck
curve at its relative rate v (on top of the viscous ``μ v`` of Table 1)::

    τ(v) = sgn(v) [T_C + (T_S - T_C) exp(-(v / v_S)²)],

or *stuck*: v = 0 exactly, and the torque is whatever holds it (the
constraint torque λ), as long as ``|λ| ≤ T_S``.  It breaks away when
``|λ| > T_S`` and sticks when v reaches 0 with ``|λ| ≤ T_S``.

Why this model rather than the alternatives:

* LuGre (a bristle state) creeps: under a constant torque below breakaway
  its bristle deflection relaxes through the viscous term and the bearing
  drifts.  A pointing study is exactly the case of long holds under
  sub-breakaway torque, so the drift would be an artefact.
* Karnopp's model holds a stuck bearing with a velocity dead band, which
  needs a small band and small steps to be accurate at transitions.
* The state machine holds exactly (the stuck relative rate is held at 0 by
  the constraint, see :mod:`balloonlqr.sim.stickslip`) and has no tuning
  parameter besides the physical T_C, T_S and v_S.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Bearing", "kinetic", "stribeck", "STATIC_RATIO_RANGE"]

#: Plausible range of the static-to-kinetic friction ratio T_S / T_C of a rolling bearing (the
#: default is 1.5; see the pointing chapter).
STATIC_RATIO_RANGE = (1.1, 2.0)


@dataclass(frozen=True)
class Bearing:
    """The dry friction of one bearing.

    Attributes
    ----------
    name : str
    coulomb : float
        Kinetic (Coulomb) friction torque T_C, lbf·ft.
    static_ratio : float
        Breakaway torque over kinetic torque, ``T_S / T_C`` (≥ 1).
    stribeck_velocity : float
        Stribeck velocity v_S, rad/s: the rate over which the friction falls
        from T_S to T_C.
    """

    name: str
    coulomb: float
    static_ratio: float
    stribeck_velocity: float

    def __post_init__(self):
        for label, value, ok in (("coulomb", self.coulomb, self.coulomb >= 0),
                                 ("static_ratio", self.static_ratio, self.static_ratio >= 1),
                                 ("stribeck_velocity", self.stribeck_velocity, self.stribeck_velocity > 0)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and ok):
                need = {"coulomb": ">= 0", "static_ratio": ">= 1", "stribeck_velocity": "> 0"}[label]
                raise ValueError(f"bearing {self.name!r}: {label} must be a finite number {need}, got {value!r}")

    @property
    def breakaway(self) -> float:
        """The static (breakaway) torque ``T_S = ratio · T_C``, lbf·ft.

        Examples
        --------
        >>> Bearing("D", coulomb=0.02, static_ratio=1.5, stribeck_velocity=1e-3).breakaway
        0.03
        """
        return self.static_ratio * self.coulomb


def kinetic(v, T_C: float, T_S: float, v_S: float):
    """The magnitude of a slipping bearing's dry friction at relative rate v: ``T_C + (T_S - T_C) exp(-(v/v_S)²)``.

    It acts against the side the bearing slips on (see :func:`stribeck`); at
    v = 0 that side is the direction of the torque that broke it away.

    Examples
    --------
    From the breakaway torque at rest down to the Coulomb torque at speed:

    >>> kinetic([0.0, 1.0], 1.0, 1.5, 0.01).tolist()
    [1.5, 1.0]
    """
    v = np.asarray(v, dtype=float)
    return T_C + (T_S - T_C) * np.exp(-(v / v_S) ** 2)


def stribeck(v, T_C: float, T_S: float, v_S: float):
    """The slipping bearing's dry-friction torque at relative rate v (0 at v = 0; stuck is separate).

    ``τ(v) = sgn(v) [T_C + (T_S - T_C) exp(-(v/v_S)²)]``, lbf·ft.

    Examples
    --------
    >>> stribeck([-1.0, 0.0, 1.0], 1.0, 1.5, 0.01).tolist()
    [-1.0, 0.0, 1.0]
    """
    return np.sign(np.asarray(v, dtype=float)) * kinetic(v, T_C, T_S, v_S)
