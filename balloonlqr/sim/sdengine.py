"""The compiled sampled-data engine of the pointing-accuracy study (hand-written, numba).

One run is a plant with bearings that can stick, a sampled controller and
its sensors, stepped over ``nsamples`` controller intervals of ``n_sub``
substeps each.  Everything physical is set up by :mod:`balloonlqr.studies.pointing`;
this module only steps it.  The method:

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
* A slipping bearing's friction is the Stribeck curve at its rate; when its
  rate changes sign over a substep, the bearing sticks if the constraint
  torque that would hold it is within the breakaway torque (the relative
  rate is then set to 0 by the momentum-conserving impulse ``Π_c``), and
  otherwise it reverses.
* While stuck, ``Π_c`` is applied after every substep, so that the relative
  rate is 0 to round-off and the relative angle cannot drift.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["run_kernel"]


@njit(cache=True)
def _combo(stuck):
    c = 0
    for b in range(stuck.shape[0]):
        if stuck[b]:
            c += 1 << b
    return c


@njit(cache=True)
def run_kernel(Phi, Gam, Lx, Lw, Pimp, Sv, Tc, Ts, vs, stiction, stuck0,
               x0, ctrl, u0, Ki, Kp, Kaw, Ce, ce, Cp, cp, p0, Cm, noise, qstep,
               vmax, imax, Rw, emf, sat_on, aw_on, delay_on, ffrow, ffV, ff_band,
               spring_k, Stw, Twd, dsub, n_sub, nsamples, dt, angle, command,
               out_err, out_x, out_u, out_uc, out_sat, out_events):
    """Step one run; fill the output arrays; return 0, or the sample index where it diverged plus one.

    Shapes: ``Phi (nc, n, n)``, ``Gam (nc, n, nw)``, ``Lx (nc, nb, n)``,
    ``Lw (nc, nb, nw)``, ``Pimp (nc, n, n)``, ``Sv (nb, n)``; ``Cm (ny, n)``
    the sensors, ``noise (nsamples, ny)``, ``qstep (ny)`` their quantisation
    steps (0: none); ``Ce (ni, ny)``, ``Cp (np, ny)`` the controller's
    integrated and proportional signals in the measurements, ``Ki (mc, ni)``,
    ``Kp (mc, np)``, ``Kaw (ni, mc)`` the anti-windup map; ``emf (m, n)`` the
    back-emf of each motor; ``ffrow (m, n)``, ``ffV (m)`` the friction
    feed-forward ``u += ffV sgn(ffrow x)`` outside the dead band ``|ffrow x| ≤ ff_band``; ``Stw (nr, n)``, ``Twd (nr, nd)`` the spring
    twists and the disturbances' offsets of them; ``dsub (nsamples·n_sub, nd)``
    the disturbance inputs per substep.  Outputs at the samples 0..nsamples:
    ``out_err``, ``out_x``; per interval: ``out_u`` (applied), ``out_uc``
    (before saturation), ``out_sat``; ``out_events (nb)`` stick events.
    """
    n = x0.shape[0]
    m = u0.shape[0]
    nb = Sv.shape[0]
    nr = Stw.shape[0]
    nd = dsub.shape[1]
    ny = Cm.shape[0]
    ni = Ce.shape[0]
    npp = Cp.shape[0]
    mc = ctrl.shape[0]
    x = x0.copy()
    xn = np.empty(n)
    xi = np.zeros(ni)
    y = np.empty(ny)
    e = np.empty(ni)
    p = np.empty(npp)
    uc = np.empty(mc)
    us = np.empty(mc)
    u_apply = u0.copy()
    u_prev = u0.copy()
    u_now = u0.copy()
    stuck = stuck0.copy()
    dirn = np.zeros(nb)
    fresh = np.zeros(nb, dtype=np.bool_)
    w = np.zeros(Gam.shape[2])
    o_tau = m
    o_r = m + nb
    o_d = m + nb + nr
    for k in range(nsamples + 1):
        out_err[k] = command - x[angle]
        for i in range(n):
            out_x[k, i] = x[i]
        if k == nsamples:
            break
        # ---- the controller at sample k: sensors, integrators, law, limits
        for j in range(ny):
            v = noise[k, j]
            for i in range(n):
                v += Cm[j, i] * x[i]
            if qstep[j] > 0.0:
                v = qstep[j] * np.round(v / qstep[j])
            y[j] = v
        for a in range(ni):
            v = ce[a]
            for j in range(ny):
                v += Ce[a, j] * y[j]
            e[a] = v
        for a in range(npp):
            v = cp[a] - p0[a]
            for j in range(ny):
                v += Cp[a, j] * y[j]
            p[a] = v
        saturated = False
        for a in range(mc):
            v = u0[ctrl[a]]
            for b in range(ni):
                v -= Ki[a, b] * xi[b]
            for b in range(npp):
                v -= Kp[a, b] * p[b]
            i_in = ctrl[a]
            if ffV[i_in] != 0.0:                          # friction feed-forward: sgn of the bearing rate
                rate = 0.0
                for i in range(n):
                    rate += ffrow[i_in, i] * x[i]
                if rate > ff_band:
                    v += ffV[i_in]
                elif rate < -ff_band:
                    v -= ffV[i_in]
            uc[a] = v
            us[a] = v
            if sat_on:
                i_in = ctrl[a]
                back = 0.0
                for i in range(n):
                    back += emf[i_in, i] * x[i]
                hi = min(vmax[i_in], back + Rw[i_in] * imax[i_in])
                lo = max(-vmax[i_in], back - Rw[i_in] * imax[i_in])
                if lo > hi:
                    lo = hi
                if v > hi:
                    us[a] = hi
                    saturated = True
                elif v < lo:
                    us[a] = lo
                    saturated = True
        for a in range(ni):
            xi[a] += dt * e[a]
        if aw_on:
            for a in range(ni):
                for b in range(mc):
                    xi[a] += Kaw[a, b] * (uc[b] - us[b])
        for i in range(m):
            u_now[i] = u0[i]
        for a in range(mc):
            u_now[ctrl[a]] = us[a]
        if delay_on:
            for i in range(m):
                u_apply[i] = u_prev[i]
                u_prev[i] = u_now[i]
        else:
            for i in range(m):
                u_apply[i] = u_now[i]
        for i in range(m):
            out_u[k, i] = u_apply[i]
        for a in range(mc):
            out_uc[k, a] = uc[a]
        out_sat[k] = saturated
        # ---- the plant over the interval
        for s in range(n_sub):
            isub = k * n_sub + s
            for i in range(m):
                w[i] = u_apply[i]
            for j in range(nd):
                w[o_d + j] = dsub[isub, j]
            for a in range(nr):
                tw = 0.0
                for i in range(n):
                    tw += Stw[a, i] * x[i]
                for j in range(nd):
                    tw -= Twd[a, j] * dsub[isub, j]
                w[o_r + a] = spring_k[a] * (np.sin(tw) - tw)
            c = 0
            if stiction:
                for b in range(nb):
                    w[o_tau + b] = 0.0
                c = _combo(stuck)
                if c != 0:
                    released = False
                    for b in range(nb):
                        if stuck[b]:
                            lam = 0.0
                            for i in range(n):
                                lam += Lx[c, b, i] * x[i]
                            for i in range(w.shape[0]):
                                lam += Lw[c, b, i] * w[i]
                            if abs(lam) > Ts[b]:
                                stuck[b] = False
                                dirn[b] = 1.0 if lam > 0.0 else -1.0
                                fresh[b] = True
                                released = True
                    if released:
                        c = _combo(stuck)
                for b in range(nb):
                    if not stuck[b]:
                        v = 0.0
                        for i in range(n):
                            v += Sv[b, i] * x[i]
                        if fresh[b]:                      # just broken away: its rate is 0 (to round-off),
                            fresh[b] = False              # it slips the way the torque pushes it
                        elif v > 0.0:
                            dirn[b] = 1.0
                        elif v < 0.0:
                            dirn[b] = -1.0
                        z = v / vs[b]
                        w[o_tau + b] = dirn[b] * (Tc[b] + (Ts[b] - Tc[b]) * np.exp(-z * z))
            for i in range(n):
                v = 0.0
                for j in range(n):
                    v += Phi[c, i, j] * x[j]
                for j in range(w.shape[0]):
                    v += Gam[c, i, j] * w[j]
                xn[i] = v
            if stiction:
                for b in range(nb):
                    if stuck[b]:
                        continue
                    v = 0.0
                    for i in range(n):
                        v += Sv[b, i] * xn[i]
                    if v * dirn[b] > 0.0:
                        continue
                    c2 = c + (1 << b)                      # would it hold if stuck now?
                    wb = w[o_tau + b]
                    w[o_tau + b] = 0.0
                    lam = 0.0
                    for i in range(n):
                        lam += Lx[c2, b, i] * xn[i]
                    for i in range(w.shape[0]):
                        lam += Lw[c2, b, i] * w[i]
                    if abs(lam) <= Ts[b]:
                        stuck[b] = True
                        out_events[b] += 1
                        c = c2
                    else:
                        w[o_tau + b] = wb
                        dirn[b] = 1.0 if v > 0.0 else -1.0
                if c != 0:                                # the impulse that holds the stuck rates at 0
                    for i in range(n):
                        v = 0.0
                        for j in range(n):
                            v += Pimp[c, i, j] * xn[j]
                        x[i] = v
                else:
                    for i in range(n):
                        x[i] = xn[i]
            else:
                for i in range(n):
                    x[i] = xn[i]
        for i in range(n):
            if not np.isfinite(x[i]) or abs(x[i]) > 1e9:
                return k + 1
    return 0
