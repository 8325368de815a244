"""The event-based reference of the stick/slip engine: ``scipy.integrate.solve_ivp`` with every transition an event.

:func:`simulate_events` flies the same run as :func:`balloonlqr.sim.stickslip.simulate`
and is independent of it in what matters:

* the friction and the springs' residual are evaluated continuously, not
  held over a substep, and the flight train's twist is the exact sine;
* a slipping bearing's rate reaching 0, and a stuck bearing's constraint
  torque reaching its breakaway value, are located as events, and the
  integration restarts there with the new stuck set;
* the projections of the stuck sets, and the constant part of the impulse
  of a driven race, are computed here from ``E``, ``S_v`` and the race rates;
* the controller is written out again, with numpy.

The bearing model it integrates, for bearing b:

* relative rate (the race equation) ``v_b = S_v,b x + β_b``, where ``β_b``
  (``Friction.bias``) is the constant rate at which a race between the
  bearing's two sides is driven (0 for an ordinary bearing);
* relative angle ``θ_b = S_a,b x + β_b t`` and the ripple factor
  ``f_b = 1 + ε_b sin(k_b θ_b + φ_b)`` (``Friction.ripple``, ``harmonic``,
  ``phase``), evaluated at the current (t, x);
* slipping, the torque input (the Stribeck law with ripple)
  ``τ_b = s_b [f_b T_C,b + f_b (T_S,b - T_C,b) exp(-(v_b / v_S,b)²)] + μ_b β_b``,
  s_b the side it slips on and ``μ_b β_b`` (``Friction.tau_bias``) the
  viscous torque of the race's rate, which the plant's A does not see (this
  term is there with the dry friction off too, ``Friction.on`` False);
* stuck, ``τ_b = μ_b β_b`` (the viscous torque at its true rate, 0).  It
  enters the constraint torque λ but not the motion, since ``P_c E_c = 0``;
* it breaks away when ``|λ_b| = f_b T_S,b``, and a slipping bearing whose
  rate reaches 0 sticks if ``|λ_b| ≤ f_b T_S,b`` would hold it (else it
  reverses); on sticking the state jumps to ``x ← P_c x + p_c`` with
  ``p_c = -E_c (S_c E_c)⁻¹ β_c``, so that ``v_c = 0`` exactly.

The controller's dither (``Controller.dither_volts``, ``dither_omega``) is
added to each driven output's unlimited command at sample k,
``u_k += a sin(ω k Δt)``, before the amplifier limits, as the engine does.

What it shares with the engine is the plant's matrices (A, the input map
``B_in`` of ``w = [u, τ, r, d]``, where the friction acts) and the run's
inputs (:class:`balloonlqr.sim.stickslip.Model`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from ..model.friction import kinetic
from .engine import SimulationError
from .stickslip import Model, Outputs, new_outputs

__all__ = ["ContinuousPlant", "simulate_events"]


class ContinuousPlant(NamedTuple):
    """The plant before discretisation: ``ẋ = A x + B_in w``, and the disturbances as functions of time.

    Attributes
    ----------
    A : ndarray (n, n)
    Bin : ndarray (n, nw)
        The input map of ``w = [u, τ, r, d]``.
    E : ndarray (n, nb)
        Where each bearing's friction torque acts (the τ columns of ``B_in``).
    torsion_amplitude, torsion_rate : float
        The flight train's twist ``a sin(ω t)``, rad and rad/s (the first disturbance input).
    wind : ndarray (nsamples,)
        The wind torque of each sample interval, held (the second disturbance input).
    """

    A: np.ndarray
    Bin: np.ndarray
    E: np.ndarray
    torsion_amplitude: float
    torsion_rate: float
    wind: np.ndarray


class _EventRun:
    """One run integrated interval by interval, with the stuck set changed at located events."""

    def __init__(self, model: Model, plant: ContinuousPlant, solver: dict):
        self.md, self.cp, self.solver = model, plant, solver
        self.fr, self.ct = model.friction, model.controller
        self.m = self.ct.u0.shape[0]
        self.nb, self.nr = self.fr.Sv.shape[0], model.springs.k.shape[0]
        self.proj = {}
        self.x = model.plant.x0.copy()
        self.xi = np.zeros(self.ct.Ce.shape[0])
        self.stuck = list(self.fr.stuck0)
        self.dirn = [float(np.sign(self.rate(b, self.x))) for b in range(self.nb)]
        self.u_prev = self.ct.u0.copy()
        self.ff_prev = np.array(self.ct.ff_prev0, dtype=float)

    def rate(self, b, x):
        """Bearing b's relative rate, the race equation ``v_b = S_v,b x + β_b``."""
        return self.fr.Sv[b] @ x + self.fr.bias[b]

    def ripple(self, b, t, x):
        """Bearing b's ripple factor ``f_b = 1 + ε_b sin(k_b θ_b + φ_b)``, ``θ_b = S_a,b x + β_b t``
        (exactly 1.0 without a ripple)."""
        fr = self.fr
        if fr.ripple[b] == 0.0:
            return 1.0
        theta = fr.Sa[b] @ x + fr.bias[b] * t
        return 1.0 + fr.ripple[b] * math.sin(fr.harmonic[b] * theta + fr.phase[b])

    def projector(self, stuck):
        """``(P_c, Lx_c, Lw_c, indices, p_c)`` of a stuck set, cached.

        ``P_c = I - E_c (S_c E_c)⁻¹ S_c`` projects the motion onto the stuck set's constraint,
        ``λ = Lx_c x + Lw_c w`` are its holding torques, and ``p_c = -E_c (S_c E_c)⁻¹ β_c`` is the
        constant part of the impulse ``x ← P_c x + p_c`` that zeroes the stuck rates ``S_c x + β_c``.
        """
        key = tuple(bool(b) for b in stuck)
        if key not in self.proj:
            A, Bin, E, Sv = self.cp.A, self.cp.Bin, self.cp.E, self.fr.Sv
            idx = [b for b in range(self.nb) if key[b]]
            if idx:
                Ec, Sc = E[:, idx], Sv[idx]
                M = np.linalg.solve(Sc @ Ec, Sc)
                pc = -Ec @ np.linalg.solve(Sc @ Ec, np.asarray(self.fr.bias, dtype=float)[idx])
                self.proj[key] = (np.eye(A.shape[0]) - Ec @ M, -M @ A, -M @ Bin, idx, pc)
            else:
                self.proj[key] = (np.eye(A.shape[0]), None, None, idx, np.zeros(A.shape[0]))
        return self.proj[key]

    def inputs(self, t, x, u, k, stuck):
        """``w = [u, τ, r, d]`` at time t: the bearings' torque inputs, the springs' exact residual.

        Every bearing's τ carries its race's viscous torque ``μ_b β_b`` (the plant's A sees only
        ``μ_b S_v,b x``), with the dry friction on or off; a slipping one's adds its rippled Stribeck
        torque at its rate, race included (with the dry friction on).
        """
        fr, sp, cp = self.fr, self.md.springs, self.cp
        w = np.zeros(cp.Bin.shape[1])
        w[:self.m] = u
        o_tau, o_r, o_d = self.m, self.m + self.nb, self.m + self.nb + self.nr
        if self.nr:
            d = np.array([cp.torsion_amplitude * math.sin(cp.torsion_rate * t), cp.wind[min(k, len(cp.wind) - 1)]])
            w[o_d:] = d
            tw = sp.twist @ x - sp.offset @ d
            w[o_r:o_d] = sp.k * (np.sin(tw) - tw)
        w[o_tau:o_r] = fr.tau_bias                    # a race's viscous torque, dry friction or not
        if fr.on:
            for b in range(self.nb):
                if not stuck[b]:                      # the sign is the side it slips on (kept by the events)
                    f = self.ripple(b, t, x)
                    w[o_tau + b] += self.dirn[b] * float(kinetic(self.rate(b, x), fr.Tc[b] * f, fr.Ts[b] * f,
                                                                 fr.vs[b]))
        return w

    def constraint(self, t, x, u, k, stuck, b):
        """The torque that holds bearing b (stuck, with the set ``stuck``)."""
        _, Lxc, Lwc, idx, _ = self.projector(stuck)
        return (Lxc @ x + Lwc @ self.inputs(t, x, u, k, stuck))[idx.index(b)]

    def control(self, k):
        """The controller at sample k: ``(u applied, u unlimited, saturated)``; the integrators advance."""
        ct, am, se, x = self.ct, self.md.amplifiers, self.md.sensors, self.x
        ctrl = list(ct.ctrl)
        y = se.C @ x + se.noise[k]
        q = se.lsb
        y = np.where(q > 0, q * np.round(y / np.where(q > 0, q, 1.0)), y)
        e = ct.Ce @ y + ct.ce
        pp = ct.Cp @ y + ct.cp - ct.p0
        uc = ct.u0[ctrl] - ct.Ki @ self.xi - ct.Kp @ pp
        angle = ct.ff_row[ctrl] @ x                   # the bearing's encoder, differenced over dt
        if ct.ff_lsb > 0:
            angle = ct.ff_lsb * np.round(angle / ct.ff_lsb)
        rate = (angle - self.ff_prev[ctrl]) / ct.dt
        self.ff_prev[ctrl] = angle
        uc = uc + ct.ff_volts[ctrl] * np.where(np.abs(rate) > ct.ff_band, np.sign(rate), 0.0)
        dither = ct.dither_volts[ctrl]
        if np.any(dither):                            # at the sample time k Δt, before the limits
            uc = uc + dither * math.sin(ct.dither_omega * (k * ct.dt))
        us = uc.copy()
        sat = False
        if am.on:
            for j, i_in in enumerate(ctrl):
                back = am.emf[i_in] @ x
                hi = min(am.vmax[i_in], back + am.R[i_in] * am.imax[i_in])
                lo = min(max(-am.vmax[i_in], back - am.R[i_in] * am.imax[i_in]), hi)
                us[j] = min(max(uc[j], lo), hi)
                sat = sat or us[j] != uc[j]
        self.xi = self.xi + ct.dt * e
        if ct.antiwindup:
            self.xi = self.xi + ct.Kaw @ (uc - us)
        u_now = ct.u0.copy()
        u_now[ctrl] = us
        if ct.delay:
            u, self.u_prev = self.u_prev, u_now
        else:
            u = u_now
        return u, uc, sat

    def events(self, st, u, k):
        """The terminal events of a stuck set: a slipping rate reaching 0, a holding torque reaching breakaway."""
        fr, evs = self.fr, []
        if not fr.on:
            return evs
        for b in range(self.nb):
            if not st[b]:                             # slipping: its rate reaches 0 (from the side it moves on)
                ev = (lambda t, xx, b=b, sg=self.dirn[b]: sg * self.rate(b, xx))
                ev.direction = -1
            else:                                     # stuck: the holding torque reaches the (rippled) breakaway
                ev = (lambda t, xx, b=b: abs(self.constraint(t, xx, u, k, st, b)) - fr.Ts[b] * self.ripple(b, t, xx))
                ev.direction = 1
            ev.terminal = True
            evs.append((b, ev))
        return evs

    def transition(self, b, st, u, k, t, out_events):
        """Bearing b's event at t: a stuck one breaks away; a slipping one sticks if it holds, else reverses."""
        fr = self.fr
        if self.stuck[b]:
            self.stuck[b] = False
            self.dirn[b] = 1.0 if self.constraint(t, self.x, u, k, st, b) > 0 else -1.0
            return
        trial = list(self.stuck)
        trial[b] = True
        lam = self.constraint(t, self.x, u, k, tuple(trial), b)
        if abs(lam) <= fr.Ts[b] * self.ripple(b, t, self.x):
            self.stuck[b] = True
            out_events[b] += 1
            P, _, _, _, pc = self.projector(tuple(self.stuck))
            self.x = P @ self.x + pc                  # the impulse: the stuck rates to 0, a race's included
        else:                                         # it passes through 0 and slips the other way
            self.dirn[b] = 1.0 if lam > 0 else -1.0

    def interval(self, k, u, out_events):
        """Integrate over sample interval k with the outputs u, restarting at every event."""
        dt, A, Bin = self.ct.dt, self.cp.A, self.cp.Bin
        t0, t1 = k * dt, (k + 1) * dt
        while t0 < t1 - 1e-12:
            st = tuple(self.stuck)
            P = self.projector(st)[0]

            def rhs(t, xx, st=st, P=P):
                return P @ (A @ xx + Bin @ self.inputs(t, xx, u, k, st))

            evs = self.events(st, u, k)
            jac = {"jac": P @ A} if self.solver["method"] in ("Radau", "BDF", "LSODA") else {}
            sol = solve_ivp(rhs, (t0, t1), self.x, events=[ev for _, ev in evs] or None, **self.solver, **jac)
            if sol.status < 0:
                raise SimulationError(f"solve_ivp failed at t = {sol.t[-1]:.6g} s: {sol.message}")
            self.x = sol.y[:, -1].copy()
            t_end = sol.t[-1]
            if sol.status == 1:
                for (b, _), te in zip(evs, sol.t_events):
                    if len(te) and abs(te[-1] - t_end) < 1e-12:
                        self.transition(b, st, u, k, t_end, out_events)
            t0 = t_end

    def run(self) -> Outputs:
        pl = self.md.plant
        out = new_outputs(self.md)
        for k in range(pl.nsamples + 1):
            out.error[k] = pl.command - self.x[pl.angle]
            out.x[k] = self.x
            if k == pl.nsamples:
                break
            u, uc, sat = self.control(k)
            out.u[k], out.u_unlimited[k], out.saturated[k] = u, uc, sat
            self.interval(k, u, out.stick_events)
        return out


def simulate_events(model: Model, plant: ContinuousPlant, *, rtol: float = 1e-9, atol: float = 1e-12,
                    method: str = "DOP853", max_step: float = np.inf) -> Outputs:
    """The run of :func:`balloonlqr.sim.stickslip.simulate`, integrated by ``solve_ivp`` with events.

    Between events the state follows ``ẋ = P_c (A x + B_in w(t, x))`` for the current stuck set c, with
    the bearings' torques, the springs' residual and the twist evaluated at each (t, x) the integrator
    asks for.  A slipping bearing's rate reaching 0 (its rate including a driven race, ``S_v x + β``)
    and a stuck bearing's holding torque reaching its breakaway ``f T_S`` (with the friction ripple
    ``f`` at that instant) are events; at one the stuck set changes, and on sticking the state takes the
    impulse ``x ← P_c x + p_c`` (the module's docstring gives the model).  The controller runs at the
    samples, its dither included.

    Parameters
    ----------
    model : balloonlqr.sim.stickslip.Model
        The run (its controller, sensors, amplifiers, bearings; its
        discretised plant matrices are not used).
    plant : ContinuousPlant
        The plant and disturbances before discretisation.
    rtol, atol, method, max_step
        Passed to :func:`scipy.integrate.solve_ivp`.

    Returns
    -------
    balloonlqr.sim.stickslip.Outputs

    Raises
    ------
    balloonlqr.sim.engine.SimulationError
        If ``solve_ivp`` fails.

    Examples
    --------
    ``ẋ = -x ln 2`` halves x every second, open loop:

    >>> import math
    >>> from balloonlqr.sim import stickslip as ss
    >>> md = ss.open_loop([[0.5]], [[0.0]], [1.0], nsamples=2)
    >>> out = simulate_events(md, ContinuousPlant(np.array([[-math.log(2)]]), np.zeros((1, 1)),
    ...                                            np.zeros((1, 0)), 0.0, 0.0, np.zeros(2)))
    >>> out.x[:, 0].round(8).tolist()
    [1.0, 0.5, 0.25]
    """
    solver = {"method": method, "rtol": rtol, "atol": atol, "max_step": max_step}
    return _EventRun(model, plant, solver).run()
