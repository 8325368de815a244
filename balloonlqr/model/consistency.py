"""Checks of the model of Sec. II against itself: linearisation, rigid limit, conservation.

The nonlinear five-body model (:mod:`balloonlqr.model.dynamics`) is checked three ways:

* its Jacobian, by central differences, against the linear model of Eqs. (22)-(31), and that
  linear model in the paper's variables against Eqs. (22)-(29) written out term by term;
* its rigid limit (stiff suspensions, a heavy balloon, the paper's back-emf assumption)
  against the design model of Eq. (40);
* with the motors off, the conservation of angular momentum (always: every torque is
  internal) and of energy (without friction).
"""

from __future__ import annotations

import numpy as np

from . import dynamics, paper_variables
from .design_models import mimo_azimuth_design
from .params import BalloonParams

__all__ = ["jacobian_error", "coordinate_error", "rigid_limit_errors", "relative_drift",
           "energy_monotone", "FREE_MOTION_START"]

#: The start of the free-motion runs: twisted suspensions, a spinning flywheel, moving bodies
#: (``[q_B, q_D, q_G, q_W, q_BH, q̇_B, q̇_D, q̇_G, q̇_W, q̇_BH]``, rad and rad/s).
FREE_MOTION_START = (0.0, 0.2, -0.1, 0.3, 0.25, 0.001, -0.05, 0.02, 2 * np.pi, -0.03)


def jacobian_error(p: BalloonParams, *, relative_emf: bool = True, h: float = 1e-6) -> float:
    """``max |J - A| / max |A|``: the Jacobian of Eqs. (1)-(10), (30), (31) against Eqs. (22)-(31).

    J is the central-difference Jacobian of :func:`~balloonlqr.model.dynamics.azimuth_rhs`
    at rest with the flywheel at 1 rev/s and no voltage; A is
    :func:`~balloonlqr.model.dynamics.azimuth_linear`.  With ``h = 1e-6`` the truncation
    error is of order h² and the round-off of order ε/h ≈ 2e-10.

    Examples
    --------
    >>> bool(jacobian_error(BalloonParams()) < 1e-8)
    True
    """
    A, _ = dynamics.azimuth_linear(p, relative_emf=relative_emf)
    x0 = np.zeros(12)
    x0[dynamics.VW] = 2 * np.pi
    J = np.column_stack([
        (dynamics.azimuth_rhs(p, x0 + h * e, [0, 0], relative_emf=relative_emf)
         - dynamics.azimuth_rhs(p, x0 - h * e, [0, 0], relative_emf=relative_emf)) / (2 * h)
        for e in np.eye(12)
    ])
    return np.max(np.abs(J - A)) / np.max(np.abs(A))


def coordinate_error(p: BalloonParams, *, relative_emf: bool = True) -> float:
    """``max |T A T⁻¹ - A₂₂₋₂₉| / max |A₂₂₋₂₉|``: Eqs. (22)-(31) in absolute against the paper's variables.

    T is :func:`~balloonlqr.model.paper_variables.paper_coordinates`; A₂₂₋₂₉ is
    :func:`~balloonlqr.model.paper_variables.paper_linear_model`.  The change of coordinates is exact
    algebra, so only round-off is left.

    Examples
    --------
    >>> bool(coordinate_error(BalloonParams()) < 1e-14)
    True
    """
    T = paper_variables.paper_coordinates()
    A, _ = dynamics.azimuth_linear(p, relative_emf=relative_emf)
    A_rel, _ = paper_variables.paper_linear_model(p, relative_emf=relative_emf)
    return np.max(np.abs(T @ A @ np.linalg.inv(T) - A_rel)) / np.max(np.abs(A_rel))


def rigid_limit_errors(p: BalloonParams, scale: float, omegas) -> list[float]:
    """Relative errors of the stiffened linear model's voltage-to-rate responses against Eq. (40).

    ``k_BD``, ``k_GBH`` and ``I_B`` are multiplied by ``scale``; the linear model of
    Eqs. (22)-(31) with the paper's back-emf assumption (``ω_W = θ̇``) maps ``u`` to
    ``[θ̇, ψ̇]``, Eq. (40) maps ``u̇`` to ``[θ̈, ψ̈]``, which is the same map.  At each
    frequency ω the error is ``max |G - G₄₀| / max |G₄₀|``; it falls as 1/scale.

    Examples
    --------
    >>> bool(max(rigid_limit_errors(BalloonParams(), 1e10, [1e-3, 0.1, 1.0])) < 1e-8)
    True
    """
    C = np.zeros((2, 12))
    C[0, dynamics.VW], C[1, dynamics.VG] = 1, 1
    C40 = np.zeros((2, 7))
    C40[0, 1], C40[1, 4] = 1, 1                         # θ̈, ψ̈ of Eq. (40)
    q = p.replace(k_BD=p.k_BD * scale, k_GBH=p.k_GBH * scale, I_B=p.I_B * scale)
    A, B = dynamics.azimuth_linear(q, relative_emf=False)
    m40 = mimo_azimuth_design(q, motor=True)
    errors = []
    for w in omegas:
        G = C @ np.linalg.solve(1j * w * np.eye(12) - A, B)
        G40 = C40 @ np.linalg.solve(1j * w * np.eye(7) - m40.A, m40.B)
        errors.append(np.max(np.abs(G - G40)) / np.max(np.abs(G40)))
    return errors


def relative_drift(series) -> float:
    """``max |v / v₀ - 1|`` over a time series of a conserved quantity.

    Examples
    --------
    >>> round(float(relative_drift([2.0, 2.0, 2.002])), 12)
    0.001
    """
    v = np.asarray(series, dtype=float)
    return np.max(np.abs(v / v[0] - 1))


def energy_monotone(energy) -> bool:
    """Whether an energy series never rises by more than 1e-12 of its start (friction dissipates).

    Examples
    --------
    >>> energy_monotone([3.0, 2.0, 2.0, 1.0]), energy_monotone([1.0, 1.1])
    (True, False)
    """
    E = np.asarray(energy, dtype=float)
    return bool(np.all(np.diff(E) <= 1e-12 * E[0]))
