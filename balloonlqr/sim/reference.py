"""The slow, independent reference: the sampled loop integrated by ``scipy.integrate.solve_ivp``.

:func:`reference_controller` writes the mechanized controller out again from
the design gain (not from the matrices that :mod:`balloonlqr.sim.discretize`
folds it into), and :func:`simulate_reference` applies it at the samples to
the nonlinear right-hand sides of :mod:`balloonlqr.model.dynamics`, so that
the tests can check :func:`balloonlqr.sim.engine.simulate` against it.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from ..model import dynamics
from ..model.dynamics import ID, IW, PHI, PHID, QG, UD, UW, VG, VW
from ..model.params import BalloonParams
from .closed_loop import ClosedLoop
from .discretize import check_times
from .engine import SimResult, SimulationError

__all__ = ["reference_controller", "simulate_reference"]


def reference_controller(lp: ClosedLoop) -> tuple[Callable, Callable]:
    """The mechanized controller of one plant, written out from its design gain.

    ``u - u0 = -K ∫x_d dt`` (Sec. III.A, Figs. 3-5), with ``∫x_d`` formed
    from the named plant states and the integrator states ξ:

    * MIMO (Fig. 4): ``ξ̇ = [θ̇_C - θ̇, ψ_C - ψ]`` and
      ``∫x_d = [ξ₁, θ̇ - θ̇(0), ξ₂, E_ψ - E_ψ(0⁻), ψ̇ - ψ̇(0)]``;
    * decoupler-only (Fig. 5): ``ξ̇ = ψ_C - ψ``,
      ``∫x_d = [ξ, E_ψ - E_ψ(0⁻), ψ̇ - ψ̇(0)]``, the flywheel held at ``u0``;
    * elevation (Fig. 3): the same with φ.

    ``E(0⁻)`` is the error before the step, with the command still at 0.
    With ``command_entry="integral"`` (I-PD) the entry ``E - E(0⁻)`` is
    ``-(ψ - ψ(0))`` (or with φ) instead: the command enters through ξ only.
    The output is a voltage or, with ``drive="current"``, a current.

    Returns
    -------
    law : callable
        ``law(x, xi) -> u``, the amplifier outputs.
    rates : callable
        ``rates(x) -> ξ̇``, the integrated errors.

    Raises
    ------
    ValueError
        If the loop holds more than one plant.

    Examples
    --------
    >>> import numpy as np
    >>> from balloonlqr.sim import closed_loop as cl
    >>> law, rates = reference_controller(cl.elevation_loop(None, [[-0.3, -1.3, 1.4]], command_deg=10.0))
    >>> x = np.zeros(3)
    >>> law(x, np.array([0.0])).round(6).tolist(), rates(x).round(6).tolist()   # the kick 1.3 φ_C
    ([0.226893], [0.174533])
    """
    if lp.n_plants != 1:
        raise ValueError(f"reference_controller takes a loop of one plant, got {lp.n_plants}")
    K, u0, x0, c = lp.K[0], lp.u0[0], lp.x0[0], lp.command
    angle = PHI if lp.name == "elevation" else QG

    def proportional(x):
        """The integral of Ė: ``E - E(0⁻)`` (error entry) or ``-(angle - angle(0))`` (I-PD)."""
        if lp.command_entry == "error":
            return (c - x[angle]) - (0.0 - x0[angle])
        return -(x[angle] - x0[angle])

    if lp.name == "elevation":
        def rates(x):
            return np.array([c - x[PHI]])

        def design_integral(x, xi):
            return np.array([xi[0], proportional(x), x[PHID] - x0[PHID]])
    elif lp.name == "siso":
        def rates(x):
            return np.array([c - x[QG]])

        def design_integral(x, xi):
            return np.array([xi[0], proportional(x), x[VG] - x0[VG]])
    else:
        wc = lp.flywheel_command

        def rates(x):
            return np.array([wc - x[VW], c - x[QG]])

        def design_integral(x, xi):
            return np.array([xi[0], x[VW] - x0[VW], xi[1], proportional(x), x[VG] - x0[VG]])
    driven = [UD] if lp.name == "siso" else slice(None)

    def law(x, xi):
        u = u0.copy()
        u[driven] = u0[driven] - K @ design_integral(x, xi)
        return u

    return law, rates


def _elevation_rhs(params: BalloonParams, current: bool):
    """The elevation axis' right-hand side, Eqs. (20)-(21), (30)-(31), and its Jacobian."""
    A_el, _ = dynamics.elevation_linear(params)
    if not current:
        return (lambda t, x, u: dynamics.elevation_rhs(params, x, u)), (lambda t, x, u: A_el)
    A_el[:, 2] = A_el[2, :] = 0.0
    p = params

    def rhs(t, x, u):     # Eq. (21) with the commanded current
        return np.array([x[1], p.g * (-p.mu_E * x[1] + p.K_E * u[0]) / p.I_E, 0.0])
    return rhs, (lambda t, x, u: A_el)


def _azimuth_rhs(params: BalloonParams, current: bool, relative_emf: bool):
    """The five-body azimuth right-hand side, Eqs. (6)-(10), (30)-(31), and its exact Jacobian."""
    A_az, _ = dynamics.azimuth_linear(params, relative_emf=relative_emf)
    if current:
        A_az[:, [IW, ID]] = 0.0
        A_az[[IW, ID], :] = 0.0
    F = dynamics.spring_residual_map(params)
    kk = np.array([params.k_BD, params.k_GBH])
    S = dynamics.twist_matrix()

    def rhs(t, x, u):
        if not current:
            return dynamics.azimuth_rhs(params, x, u, relative_emf=relative_emf)
        qdd = dynamics.absolute_accelerations(params, x[:5], x[5:10], params.K_D * u[UD], params.K_W * u[UW])
        return np.concatenate([x[5:10], qdd, [0.0, 0.0]])

    def jac(t, x, u):  # exact: the linear part plus the springs' cos terms
        tw = S @ x
        return A_az + F @ ((kk * (np.cos(tw) - 1.0))[:, None] * S)
    return rhs, jac


def simulate_reference(lp: ClosedLoop, params: BalloonParams, t_final: float, dt: float, *,
                       rtol: float = 1e-10, atol: float = 1e-12, relative_emf: bool = True,
                       method: str = "Radau") -> SimResult:
    """The sampled loop (one plant) integrated by ``scipy.integrate.solve_ivp``, interval by interval.

    A slow, independent reference for checking
    :func:`balloonlqr.sim.engine.simulate`: it calls the nonlinear right-hand
    side :func:`balloonlqr.model.dynamics.azimuth_rhs` (or
    :func:`~balloonlqr.model.dynamics.elevation_rhs`) directly, with the
    controller of :func:`reference_controller` applied at the samples: the
    outputs are set from x and ξ, then ξ advances by ``Δt ξ̇`` (rectangle
    rule).  With ``lp.drive == "current"`` the amplifier outputs are the motor
    torques' currents, Eq. (30), fed to the mechanics of Eqs. (6)-(10) (or
    (21)), and the recorded currents are the commanded ones.

    Raises
    ------
    ValueError
        If the loop holds more than one plant, or for invalid times.
    SimulationError
        If the solver fails, naming the time.

    Examples
    --------
    >>> from balloonlqr.sim import closed_loop as cl
    >>> lp = cl.elevation_loop(None, [[-0.3, -1.3, 1.4]], command_deg=10.0)
    >>> r = simulate_reference(lp, None, 1.0, 0.5)
    >>> r.t.tolist(), r.sampling
    ([0.0, 0.5, 1.0], 'sampled')
    """
    if lp.n_plants != 1:
        raise ValueError("simulate_reference runs one plant")
    params = BalloonParams() if params is None else params
    t_final, dt, nsteps = check_times(t_final, dt, 1)
    n, m = lp.B.shape[1:]
    current = lp.drive == "current"
    if lp.name == "elevation":
        rhs, jac = _elevation_rhs(params, current)
    else:
        rhs, jac = _azimuth_rhs(params, current, relative_emf)
    law, rates = reference_controller(lp)
    x = lp.x0[0].copy()
    xi = np.zeros_like(rates(x))
    X = np.empty((1, nsteps + 1, n))
    U = np.empty((1, nsteps + 1, m))
    currents = list(lp.currents)
    for step in range(nsteps + 1):
        u = law(x, xi)
        if current:
            x[currents] = u
        X[0, step] = x
        xi = xi + dt * rates(x)
        U[0, step] = u
        if step == nsteps:
            break
        sol = solve_ivp(rhs, (step * dt, (step + 1) * dt), x, method=method, args=(u,),
                        rtol=rtol, atol=atol, jac=jac if method in ("Radau", "BDF", "LSODA") else None)
        if not sol.success:
            raise SimulationError(f"reference solver failed at t = {step * dt:.6g} s: {sol.message}")
        x = sol.y[:, -1]
    return SimResult(np.arange(nsteps + 1) * dt, X, U, lp, "sampled", dt)
