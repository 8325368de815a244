"""The compiled stick/slip engine of the pointing study: a sampled controller on a plant whose bearings stick.

One run is a plant with bearings that can stick, a sampled controller, its
amplifiers and sensors, and the disturbances, stepped over ``nsamples``
controller intervals of ``n_sub`` substeps each.  The physics is assembled by
:mod:`balloonlqr.studies.pointing`; this module only steps it.  The inputs
come grouped by concern, one :class:`typing.NamedTuple` each
(:mod:`balloonlqr.sim.stickslip_model`: :class:`Plant`, :class:`Friction`,
:class:`Springs`, :class:`Controller`, :class:`Amplifiers`, :class:`Sensors`,
:class:`Disturbances`, held by a :class:`Model`; :class:`Outputs` the arrays a
run fills).  The method:

* The plant is ``ẋ = A x + B_in w``, where ``w = [u, τ, r, d]`` holds the
  amplifier outputs u, the bearings' dry-friction torques τ, the springs'
  residual torques r and the disturbance inputs d.  Over a substep of length
  h, w is held at its value at the substep's start and the step is exact for
  the linear part: ``x ← Φ_c x + Γ_c w`` (zero-order hold).  The stiff motor
  windings therefore cost nothing.
* ``c`` is the set of stuck bearings (a bit mask).  With bearing b stuck
  the relative rate ``v_b = S_b x`` is held at 0 by a constraint torque, and
  the dynamics are the projected ``ẋ = P_c (A x + B_in w)`` with
  ``P_c = I - E_c (S_c E_c)⁻¹ S_c`` (E_c: where the friction torques act).
  ``Φ_c``, ``Γ_c`` are computed for every c once per plant.
* At each substep's start, each stuck bearing's constraint torque
  ``λ = Lx_c x + Lw_c w`` is compared with its breakaway torque; above it
  the bearing slips, with the friction torque at its static value in the
  direction of λ.
* A slipping bearing's friction is the Stribeck curve at its rate
  (:func:`balloonlqr.model.friction.stribeck`); when its rate changes sign
  over a substep, the bearing sticks if the constraint torque that would hold
  it is within the breakaway torque (the relative rate is then set to 0 by
  the momentum-conserving impulse ``Π_c``), and otherwise it reverses.
* While stuck, ``Π_c`` is applied after every substep, so that the relative
  rate is 0 to round-off and the relative angle cannot drift.

The controller is the mechanized law of the sampled loops,
``u = u0 - K_i ξ - K_p (p - p0)`` with ``ξ[k+1] = ξ[k] + Δt e[k]``, read from
quantised, noisy measurements, limited by the amplifiers (with
back-calculation anti-windup), optionally a sample late.

:func:`simulate` runs a :class:`Model`; :func:`open_loop` builds the
simplest one (no bearings, no feedback), which the tests use to check the
compiled path against a plain matrix recursion.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .stickslip_model import (Amplifiers, Batch, Controller, Disturbances, Friction, Model, Outputs, Plant, Sensors,
                              Springs, contiguous, new_outputs, open_loop)

__all__ = ["Plant", "Friction", "Springs", "Controller", "Amplifiers", "Sensors", "Disturbances", "Model",
           "Outputs", "Batch", "simulate", "simulate_batch", "new_outputs", "contiguous", "open_loop", "run_kernel",
           "batch_kernel"]


# -- the controller at a sample --------------------------------------------------------------


@njit(cache=True, error_model="numpy")
def _measure(se, k, x, y):
    """``y = q(C x + noise[k])``."""
    C, noise, lsb = se.C, se.noise[k], se.lsb
    for j in range(y.shape[0]):
        v = noise[j]
        for i in range(x.shape[0]):
            v += C[j, i] * x[i]
        if lsb[j] > 0.0:
            v = lsb[j] * np.round(v / lsb[j])
        y[j] = v


@njit(cache=True, error_model="numpy")
def _signals(ct, y, e, p):
    """The integrated error ``e = Ce y + ce`` and the proportional signals ``p = Cp y + cp - p0``."""
    Ce, ce, Cp, cp, p0 = ct.Ce, ct.ce, ct.Cp, ct.cp, ct.p0
    for a in range(e.shape[0]):
        v = ce[a]
        for j in range(y.shape[0]):
            v += Ce[a, j] * y[j]
        e[a] = v
    for a in range(p.shape[0]):
        v = cp[a] - p0[a]
        for j in range(y.shape[0]):
            v += Cp[a, j] * y[j]
        p[a] = v


@njit(cache=True, error_model="numpy")
def _law(ct, x, xi, p, uc, ff_prev, t):
    """The unlimited outputs ``u0 - K_i ξ - K_p p``, with the friction feed-forward by the sign of the bearing's
    rate as its encoder measures it (two quantised readings of the bearing's angle differenced over ``dt``) and
    the dither ``dither_volts sin(dither_omega t)`` at the sample time t."""
    ctrl, u0, Ki, Kp, ff_row, ff_volts, band = ct.ctrl, ct.u0, ct.Ki, ct.Kp, ct.ff_row, ct.ff_volts, ct.ff_band
    for a in range(uc.shape[0]):
        i_in = ctrl[a]
        v = u0[i_in]
        for b in range(xi.shape[0]):
            v -= Ki[a, b] * xi[b]
        for b in range(p.shape[0]):
            v -= Kp[a, b] * p[b]
        if ff_volts[i_in] != 0.0:
            angle = 0.0
            for i in range(x.shape[0]):
                angle += ff_row[i_in, i] * x[i]
            if ct.ff_lsb > 0.0:
                angle = ct.ff_lsb * np.round(angle / ct.ff_lsb)
            rate = (angle - ff_prev[i_in]) / ct.dt
            ff_prev[i_in] = angle
            if rate > band:
                v += ff_volts[i_in]
            elif rate < -band:
                v -= ff_volts[i_in]
        if ct.dither_volts[i_in] != 0.0:
            v += ct.dither_volts[i_in] * np.sin(ct.dither_omega * t)
        uc[a] = v


@njit(cache=True, error_model="numpy")
def _limit(am, ctrl, x, uc, us):
    """``us`` = ``uc`` within the amplifiers' voltage window; return whether any output was limited."""
    saturated = False
    emf, vmax, R, imax = am.emf, am.vmax, am.R, am.imax
    for a in range(uc.shape[0]):
        v = uc[a]
        us[a] = v
        if am.on:
            i_in = ctrl[a]
            back = 0.0
            for i in range(x.shape[0]):
                back += emf[i_in, i] * x[i]
            hi = min(vmax[i_in], back + R[i_in] * imax[i_in])
            lo = max(-vmax[i_in], back - R[i_in] * imax[i_in])
            if lo > hi:
                lo = hi
            if v > hi:
                us[a] = hi
                saturated = True
            elif v < lo:
                us[a] = lo
                saturated = True
    return saturated


@njit(cache=True, error_model="numpy")
def _integrate(ct, e, uc, us, xi):
    """``ξ += Δt e``, then the back-calculation ``ξ += Kaw (uc - us)``."""
    dt, Kaw = ct.dt, ct.Kaw
    for a in range(xi.shape[0]):
        xi[a] += dt * e[a]
    if ct.antiwindup:
        for a in range(xi.shape[0]):
            for b in range(uc.shape[0]):
                xi[a] += Kaw[a, b] * (uc[b] - us[b])


@njit(cache=True, error_model="numpy")
def _apply(ct, us, u_now, u_prev, u_apply):
    """The outputs applied over the interval: this sample's, or (with the delay) the previous one's."""
    u0, ctrl, delay = ct.u0, ct.ctrl, ct.delay
    for i in range(u_now.shape[0]):
        u_now[i] = u0[i]
    for a in range(us.shape[0]):
        u_now[ctrl[a]] = us[a]
    for i in range(u_now.shape[0]):
        if delay:
            u_apply[i] = u_prev[i]
            u_prev[i] = u_now[i]
        else:
            u_apply[i] = u_now[i]


# -- the plant over a sample interval ----------------------------------------------------------
#
# Notes on speed.  :func:`_interval` takes every array out of its tuple once, and the step (one substep, or the
# ``n_micro`` steps that replace it) is a loop in its body, not a helper called at each substep: numba counts a
# reference each time an array is taken from a tuple or passed to a call, and those counts (atomic operations)
# took two thirds of a hold's run time when they were made at every substep (measured, December 2026).  The step
# matrices are transposed (:func:`_step_matrices`), so that ``Φ_c x`` adds contiguous columns side by side, each
# row's sum still in the order j = 0, 1, ...: the same bits.


@njit(cache=True, error_model="numpy")
def _step_matrices(pl, fr):
    """The step matrices as :func:`_interval` reads them, each ``[c]`` transposed so that a column is contiguous:
    ``Phis[kind, c]``, ``Gams[kind, c]`` (kind 0: a substep, ``Phi``, ``Gam``; kind 1: a ``1/n_micro`` of one,
    ``PhiM``, ``GamM``, or ``Phi``, ``Gam`` again where ``n_micro`` is 1) and ``PimpT[c]``."""
    nc, n, nw = pl.Phi.shape[0], pl.Phi.shape[1], pl.Gam.shape[2]
    micro = pl.n_micro > 1
    Phis, Gams = np.empty((2, nc, n, n)), np.empty((2, nc, nw, n))
    PimpT = np.empty((fr.Pimp.shape[0], n, n))
    for c in range(nc):
        for i in range(n):
            for j in range(n):
                Phis[0, c, j, i] = pl.Phi[c, i, j]
                Phis[1, c, j, i] = pl.PhiM[c, i, j] if micro else pl.Phi[c, i, j]
            for j in range(nw):
                Gams[0, c, j, i] = pl.Gam[c, i, j]
                Gams[1, c, j, i] = pl.GamM[c, i, j] if micro else pl.Gam[c, i, j]
    for c in range(fr.Pimp.shape[0]):
        for i in range(n):
            for j in range(n):
                PimpT[c, j, i] = fr.Pimp[c, i, j]
    return Phis, Gams, PimpT


@njit(cache=True, inline="always", error_model="numpy")
def _combo(stuck):
    """The bit mask of the stuck bearings."""
    c = 0
    for b in range(stuck.shape[0]):
        if stuck[b]:
            c += 1 << b
    return c


@njit(cache=True, inline="always", error_model="numpy")
def _holding(Lx, Lw, c, b, x, w):
    """The constraint torque ``λ = Lx_c x + Lw_c w`` that holds bearing b of the stuck set c."""
    lam = 0.0
    for i in range(x.shape[0]):
        lam += Lx[c, b, i] * x[i]
    for i in range(w.shape[0]):
        lam += Lw[c, b, i] * w[i]
    return lam


@njit(cache=True, error_model="numpy")
def _interval(pl, fr, sp, d, u, x, xn, w, stuck, dirn, fresh, events, t0, h, Tc_s, Ts_s, Phis, Gams, PimpT):
    """The plant over one sample interval: ``n_sub`` substeps with the outputs u held; d (n_sub, nd).

    Each substep: the inputs ``w = [u, τ, r, d]`` at its start (the springs' residual from the twists); the
    stuck bearings whose holding torque exceeds breakaway slip; the slipping bearings' Stribeck torques (a
    rippled bearing's at its relative angle at the step's start, in ``Tc_s``, ``Ts_s``); ``x ← Φ_c x + Γ_c w``;
    a slipping bearing whose rate crossed 0 sticks if it would hold (else it reverses); and the impulse
    ``Π_c`` holds the stuck rates at 0.  With ``pl.n_micro > 1``, a substep in which a bearing changed state
    is stepped again from its start in ``n_micro`` steps of ``h/n_micro`` (``PhiM``, ``GamM``), each with its
    own tests, so that the event falls within ``h/n_micro`` of its time.  The matrices come transposed
    (:func:`_step_matrices`); why every array is taken from its tuple here, once: the notes above.
    """
    Sv, Tc, Ts, vs, Lx, Lw = fr.Sv, fr.Tc, fr.Ts, fr.vs, fr.Lx, fr.Lw
    bias, tau_bias, Pbias = fr.bias, fr.tau_bias, fr.Pbias
    Sa, ripple, harmonic, phase, on = fr.Sa, fr.ripple, fr.harmonic, fr.phase, fr.on
    kk, twist, offset = sp.k, sp.twist, sp.offset
    m, nb, n, nw = u.shape[0], stuck.shape[0], x.shape[0], w.shape[0]
    nr, nd = kk.shape[0], d.shape[1]
    o_tau, o_r, o_d = m, m + nb, m + nb + nr
    M = pl.n_micro
    refine = on and M > 1
    xs, st_s, dn_s = np.empty(n), np.empty(nb, dtype=np.bool_), np.empty(nb)
    fr_s, ev_s = np.empty(nb, dtype=np.bool_), np.empty(nb, dtype=events.dtype)
    rippled = False
    for b in range(nb):
        Tc_s[b], Ts_s[b] = Tc[b], Ts[b]
        if ripple[b] != 0.0:
            rippled = True
    for s in range(pl.n_sub):
        for i in range(m):
            w[i] = u[i]
        for j in range(nd):
            w[o_d + j] = d[s, j]
        for a in range(nr):
            tw = 0.0
            for i in range(n):
                tw += twist[a, i] * x[i]
            for j in range(nd):
                tw -= offset[a, j] * d[s, j]
            w[o_r + a] = kk[a] * (np.sin(tw) - tw)
        t = t0 + s * h
        if refine:                            # the substep's start, to step it again if a bearing breaks away
            for i in range(n):
                xs[i] = x[i]
            for b in range(nb):
                st_s[b], dn_s[b], fr_s[b], ev_s[b] = stuck[b], dirn[b], fresh[b], events[b]
        kind, steps = 0, 1                    # one step of h; then, if refined, n_micro steps of h/n_micro
        while True:
            for q in range(steps):
                tq = t if kind == 0 else t + q * (h / M)
                c, crossed = 0, False
                for b in range(nb):           # a stuck bearing's viscous torque at its true rate, 0 (and
                    w[o_tau + b] = tau_bias[b]  # without dry friction, a driven race's viscous correction only)
                if on:                        # breakaway, then the slipping bearings' friction
                    if rippled:               # the torques at the bearings' angles
                        for b in range(nb):
                            if ripple[b] != 0.0:
                                th = bias[b] * tq
                                for i in range(n):
                                    th += Sa[b, i] * x[i]
                                f = 1.0 + ripple[b] * np.sin(harmonic[b] * th + phase[b])
                                Tc_s[b], Ts_s[b] = Tc[b] * f, Ts[b] * f
                    c = _combo(stuck)
                    if c != 0:
                        released = False
                        for b in range(nb):
                            if stuck[b]:
                                lam = _holding(Lx, Lw, c, b, x, w)
                                if abs(lam) > Ts_s[b]:
                                    stuck[b] = False
                                    dirn[b] = 1.0 if lam > 0.0 else -1.0
                                    fresh[b] = True
                                    released = True
                        if released:
                            c = _combo(stuck)
                    for b in range(nb):
                        if not stuck[b]:
                            v = bias[b]
                            for i in range(n):
                                v += Sv[b, i] * x[i]
                            if fresh[b]:      # just broken away: its rate is 0 (to round-off),
                                fresh[b] = False  # it slips the way the torque pushes it
                            elif v > 0.0:
                                dirn[b] = 1.0
                            elif v < 0.0:
                                dirn[b] = -1.0
                            z = v / vs[b]
                            w[o_tau + b] = dirn[b] * (Tc_s[b] + (Ts_s[b] - Tc_s[b]) * np.exp(-z * z)) + tau_bias[b]
                for i in range(n):            # the exact step of the stuck set c: the columns side by side
                    xn[i] = 0.0
                for j in range(n):
                    xj = x[j]
                    for i in range(n):
                        xn[i] += Phis[kind, c, j, i] * xj
                for j in range(nw):
                    wj = w[j]
                    for i in range(n):
                        xn[i] += Gams[kind, c, j, i] * wj
                if on:                        # a rate through 0: stick, or reverse
                    for b in range(nb):
                        if stuck[b]:
                            continue
                        v = bias[b]
                        for i in range(n):
                            v += Sv[b, i] * xn[i]
                        if v * dirn[b] > 0.0:
                            continue
                        crossed = True
                        c2 = c + (1 << b)     # would it hold if stuck now?
                        wb = w[o_tau + b]
                        w[o_tau + b] = tau_bias[b]
                        lam = _holding(Lx, Lw, c2, b, xn, w)
                        if abs(lam) <= Ts_s[b]:
                            stuck[b] = True
                            events[b] += 1
                            c = c2
                        else:
                            w[o_tau + b] = wb
                            dirn[b] = 1.0 if v > 0.0 else -1.0
                if c != 0:                    # the impulse that holds the stuck rates at 0 (a driven race's
                    for i in range(n):        # constant part)
                        x[i] = Pbias[c, i]
                    for j in range(n):
                        xj = xn[j]
                        for i in range(n):
                            x[i] += PimpT[c, j, i] * xj
                else:
                    for i in range(n):
                        x[i] = xn[i]
            if kind == 1 or not (refine and (crossed or c != 0)):
                break
            broke = crossed
            for b in range(nb):
                if stuck[b]:
                    if abs(_holding(Lx, Lw, c, b, x, w)) > Ts_s[b]:
                        broke = True
            if not broke:
                break
            for i in range(n):
                x[i] = xs[i]
            for b in range(nb):
                stuck[b], dirn[b], fresh[b], events[b] = st_s[b], dn_s[b], fr_s[b], ev_s[b]
            kind, steps = 1, M


@njit(cache=True, nogil=True, error_model="numpy")
def run_kernel(pl, fr, sp, ct, am, se, di, out):
    """Step one run (the seven parts of a :class:`Model`), fill ``out`` (:class:`Outputs`).

    It releases the GIL, so that several runs may step at once on Python threads
    (:func:`balloonlqr.studies.pointing.runs.run_many`).

    Returns 0, or the index of the sample where the state diverged (non-finite
    or beyond 1e9) plus one.

    Examples
    --------
    :func:`simulate` allocates ``out`` and calls this:

    >>> md = open_loop([[0.5]], [[0.0]], [1.0], nsamples=1)
    >>> out = new_outputs(md)
    >>> int(run_kernel(*md, out)), out.x[:, 0].tolist()
    (0, [1.0, 0.5])
    """
    n, m = pl.x0.shape[0], ct.u0.shape[0]
    x, xn, w = pl.x0.copy(), np.empty(n), np.zeros(pl.Gam.shape[2])
    xi, y = np.zeros(ct.Ce.shape[0]), np.empty(se.C.shape[0])
    e, p = np.empty(ct.Ce.shape[0]), np.empty(ct.Cp.shape[0])
    uc, us = np.empty(ct.ctrl.shape[0]), np.empty(ct.ctrl.shape[0])
    u_apply, u_prev, u_now = ct.u0.copy(), ct.u0.copy(), ct.u0.copy()
    ff_prev = ct.ff_prev0.copy()
    stuck = fr.stuck0.copy()
    dirn = np.zeros(stuck.shape[0])
    fresh = np.zeros(stuck.shape[0], dtype=np.bool_)
    Tc_s, Ts_s = np.empty(stuck.shape[0]), np.empty(stuck.shape[0])
    h = ct.dt / pl.n_sub
    Phis, Gams, PimpT = _step_matrices(pl, fr)
    for k in range(pl.nsamples + 1):
        out.error[k] = pl.command - x[pl.angle]
        for i in range(n):
            out.x[k, i] = x[i]
        if k == pl.nsamples:
            break
        _measure(se, k, x, y)
        _signals(ct, y, e, p)
        _law(ct, x, xi, p, uc, ff_prev, k * ct.dt)
        out.saturated[k] = _limit(am, ct.ctrl, x, uc, us)
        _integrate(ct, e, uc, us, xi)
        _apply(ct, us, u_now, u_prev, u_apply)
        for i in range(m):
            out.u[k, i] = u_apply[i]
        for a in range(uc.shape[0]):
            out.u_unlimited[k, a] = uc[a]
        _interval(pl, fr, sp, di.d[k * pl.n_sub:(k + 1) * pl.n_sub], u_apply, x, xn, w, stuck, dirn, fresh,
                  out.stick_events, k * ct.dt, h, Tc_s, Ts_s, Phis, Gams, PimpT)
        for i in range(n):
            if not np.isfinite(x[i]) or abs(x[i]) > 1e9:
                return k + 1
    return 0


def simulate(model: Model) -> tuple[Outputs, int]:
    """Run ``model`` with the compiled engine.

    Returns
    -------
    out : Outputs
    code : int
        0, or the sample index where the state diverged plus one.

    Examples
    --------
    A state halved at every substep, two substeps a sample, from x = 1:

    >>> out, code = simulate(open_loop([[0.5]], [[0.0]], [1.0], nsamples=2, n_sub=2))
    >>> code, out.x[:, 0].tolist()
    (0, [1.0, 0.25, 0.0625])
    """
    out = new_outputs(model)
    return out, int(run_kernel(*model, out))


# -- many runs of one plant at once (the pointing envelope) ---------------------------------------------------


@njit(cache=True, parallel=True)
def batch_kernel(pl, fr, sp, ct, am, se, di, x0, stuck0, u0, ff_prev0, Tc, Ts, seed_of, noise, d, amp, unit_twist,
                 d_bias, ripple, phase, dither_volts, error):
    """Step the runs of a :class:`Batch` on one model: run r is :func:`run_kernel` on its own inputs.

    Fills ``error[r]`` (the pointing error at the samples, rad) and returns each run's code; the runs are
    spread over numba's threads.
    """
    R, nt, n = x0.shape[0], pl.nsamples + 1, x0.shape[1]
    code = np.zeros(R, dtype=np.int64)
    for r in prange(R):
        dr = d[seed_of[r]].copy()
        if dr.shape[1] > 0:
            for s in range(dr.shape[0]):
                dr[s, 0] = amp[r] * unit_twist[s]
            for j in range(1, dr.shape[1]):
                if d_bias[r, j] != 0.0:
                    for s in range(dr.shape[0]):
                        dr[s, j] += d_bias[r, j]
        out = Outputs(error[r], np.empty((nt, n)), np.empty((nt - 1, u0.shape[1])),
                      np.empty((nt - 1, ct.ctrl.shape[0])), np.zeros(nt - 1, dtype=np.bool_),
                      np.zeros(stuck0.shape[1], dtype=np.int64))
        code[r] = run_kernel(
            Plant(pl.Phi, pl.Gam, x0[r], pl.angle, pl.command, pl.nsamples, pl.n_sub, pl.PhiM, pl.GamM, pl.n_micro),
            Friction(fr.on, fr.Sv, Tc[r], Ts[r], fr.vs, stuck0[r], fr.Lx, fr.Lw, fr.Pimp, fr.bias, fr.tau_bias,
                     fr.Pbias, fr.Sa, ripple[r], fr.harmonic, phase[r]), sp,
            Controller(ct.dt, ct.ctrl, u0[r], ct.Ki, ct.Kp, ct.Ce, ct.ce, ct.Cp, ct.cp, ct.p0, ct.antiwindup, ct.Kaw,
                       ct.delay, ct.ff_row, ct.ff_volts, ct.ff_band, ct.ff_lsb, ff_prev0[r], dither_volts[r],
                       ct.dither_omega),
            am, Sensors(se.C, noise[seed_of[r]], se.lsb), Disturbances(dr), out)
    return code


def simulate_batch(model: Model, batch: Batch) -> tuple[np.ndarray, np.ndarray]:
    """Run the R runs of ``batch`` on ``model`` in one call of the compiled engine.

    Run r is ``model`` with its start, its bearings' torques, its seed's noise and disturbances, and its
    twist amplitude taken from ``batch`` (:class:`Batch`): to the last bit the run :func:`simulate` gives
    for that model alone (``tests/test_envelope.py``).

    Returns
    -------
    error : ndarray (R, nsamples + 1)
        Each run's pointing error at the samples, rad.
    code : ndarray (R,)
        0, or the sample where the run diverged plus one.

    Examples
    --------
    Two runs of the halving model of :func:`simulate`, from x = 1 and x = 4:

    >>> md = open_loop([[0.5]], [[0.0]], [1.0], nsamples=2)
    >>> b = Batch.of(md, x0=[[1.0], [4.0]])
    >>> error, code = simulate_batch(md, b)
    >>> code.tolist(), (-error).tolist()
    ([0, 0], [[1.0, 0.5, 0.25], [4.0, 2.0, 1.0]])
    """
    md = contiguous(model)
    f = np.ascontiguousarray
    error = np.empty((batch.x0.shape[0], md.plant.nsamples + 1))
    code = batch_kernel(*md, f(batch.x0, dtype=float), f(batch.stuck0, dtype=np.bool_), f(batch.u0, dtype=float),
                        f(batch.ff_prev0, dtype=float),
                        f(batch.Tc, dtype=float), f(batch.Ts, dtype=float), f(batch.seed_of, dtype=np.int64),
                        f(batch.noise, dtype=float), f(batch.d, dtype=float), f(batch.amp, dtype=float),
                        f(batch.unit_twist, dtype=float), f(batch.d_bias, dtype=float), f(batch.ripple, dtype=float),
                        f(batch.phase, dtype=float), f(batch.dither_volts, dtype=float), error)
    return error, code
