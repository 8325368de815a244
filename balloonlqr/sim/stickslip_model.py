"""The inputs and outputs of the stick/slip engine (:mod:`balloonlqr.sim.stickslip`), grouped by concern.

One :class:`typing.NamedTuple` per concern, which numba passes to the compiled
code as it is: :class:`Plant` (the plant stepped exactly for every set of
stuck bearings), :class:`Friction`, :class:`Springs`, :class:`Controller`,
:class:`Amplifiers`, :class:`Sensors`, :class:`Disturbances`; :class:`Model`
holds the seven, :class:`Outputs` the arrays a run fills.  The layout of the
held inputs is ``w = [u, τ, r, d]``: amplifier outputs, the bearings'
dry-friction torques, the springs' residual torques, the disturbances.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Plant", "Friction", "Springs", "Controller", "Amplifiers", "Sensors", "Disturbances", "Model",
           "Outputs", "Batch", "new_outputs", "contiguous", "open_loop"]


class Plant(NamedTuple):
    """The plant, stepped exactly over one substep for every set c of stuck bearings.

    Attributes
    ----------
    Phi : ndarray (nc, n, n)
        ``Φ_c = e^{P_c A h}``.
    Gam : ndarray (nc, n, nw)
        ``Γ_c``: the held inputs ``w = [u, τ, r, d]`` over the substep.
    x0 : ndarray (n,)
        Initial state.
    angle : int
        Index of the pointing angle in x.
    command : float
        Its commanded value, rad.
    nsamples, n_sub : int
        Controller intervals of the run, and substeps per interval.
    PhiM, GamM : ndarray (nc, n, n), (nc, n, nw)
        ``Φ_c``, ``Γ_c`` over a ``1/n_micro`` of a substep: a substep in which a stuck bearing breaks away is
        stepped again in ``n_micro`` of them, so that the breakaway falls within ``h/n_micro`` of its time.
    n_micro : int
        1: no such refinement (``PhiM``, ``GamM`` unused).
    """

    Phi: np.ndarray
    Gam: np.ndarray
    x0: np.ndarray
    angle: int
    command: float
    nsamples: int
    n_sub: int
    PhiM: np.ndarray
    GamM: np.ndarray
    n_micro: int


class Friction(NamedTuple):
    """The bearings' stick/slip friction (nb bearings; nc = 2^nb stuck sets).

    Attributes
    ----------
    on : bool
        False: the bearings never stick and carry no dry friction.
    Sv : ndarray (nb, n)
        Each bearing's relative rate ``v_b = S_b x``.
    Tc, Ts, vs : ndarray (nb,)
        Kinetic and breakaway torques (lbf·ft) and Stribeck velocity (rad/s).
    stuck0 : ndarray (nb,) of bool
        Which bearings are stuck at the start.
    Lx, Lw : ndarray (nc, nb, n), (nc, nb, nw)
        The constraint torques ``λ = Lx_c x + Lw_c w`` of the stuck bearings.
    Pimp : ndarray (nc, n, n)
        The impulse ``Π_c`` that sets the stuck bearings' rates to 0 ...
    bias : ndarray (nb,)
        A bearing's rate is ``v_b = S_b x + bias_b``: a race between its two sides driven at a
        constant rate (0: an ordinary bearing) ...
    tau_bias : ndarray (nb,)
        ... which adds the constant viscous torque ``μ_b bias_b`` while it slips ...
    Pbias : ndarray (nc, n)
        ... and the impulse's constant part: ``x ← Π_c x + Pbias_c`` sets ``v_b = 0`` for the stuck b.
        While b is stuck, the constraint torque that holds it is also computed with ``τ_b = μ_b bias_b``
        (the viscous torque at its true relative rate, 0).
    Sa : ndarray (nb, n)
        Each bearing's relative angle ``θ_b = S_a,b x + bias_b t`` (its rate is ``v_b``) ...
    ripple, harmonic, phase : ndarray (nb,)
        ... on which its torques ripple: ``T_C,b`` and ``T_S,b`` are multiplied by
        ``1 + ripple_b sin(harmonic_b θ_b + phase_b)`` (0: constant friction), evaluated at each substep's
        start and held over it.
    """

    on: bool
    Sv: np.ndarray
    Tc: np.ndarray
    Ts: np.ndarray
    vs: np.ndarray
    stuck0: np.ndarray
    Lx: np.ndarray
    Lw: np.ndarray
    Pimp: np.ndarray
    bias: np.ndarray
    tau_bias: np.ndarray
    Pbias: np.ndarray
    Sa: np.ndarray
    ripple: np.ndarray
    harmonic: np.ndarray
    phase: np.ndarray


class Springs(NamedTuple):
    """The springs' residual torques ``r = k (sin σ - σ)`` with twists ``σ = S_tw x - T_wd d``.

    Attributes
    ----------
    k : ndarray (nr,)
        Torsional stiffnesses, lbf·ft/rad.
    twist : ndarray (nr, n)
        The twists in the state.
    offset : ndarray (nr, nd)
        How the disturbance inputs shift them (the flight train's imposed twist).
    """

    k: np.ndarray
    twist: np.ndarray
    offset: np.ndarray


class Controller(NamedTuple):
    """The sampled controller ``u = u0 - K_i ξ - K_p p`` on the measurements y.

    Attributes
    ----------
    dt : float
        Sample interval, s.
    ctrl : ndarray (mc,) of int64
        The inputs it drives (the others hold ``u0``).
    u0 : ndarray (m,)
        The amplifier outputs of the steady state.
    Ki, Kp : ndarray (mc, ni), (mc, np)
        Integral and proportional gains.
    Ce, ce : ndarray (ni, ny), (ni,)
        The integrated error ``e = Ce y + ce``.
    Cp, cp, p0 : ndarray (np, ny), (np,), (np,)
        The proportional signals ``p = Cp y + cp - p0``.
    antiwindup : bool
        Back-calculation: ``ξ += Kaw (u_unlimited - u_limited)``.
    Kaw : ndarray (ni, mc)
    delay : bool
        Apply the output one sample late.
    ff_row, ff_volts : ndarray (m, n), (m,)
        Friction feed-forward on a measured bearing angle: the encoder reads ``q(ff_row x)``
        (quantised to ``ff_lsb``), its rate is the difference of two readings over ``dt``, and
        ``u += ff_volts sgn(rate)`` ...
    ff_band : float
        ... outside the dead band ``|rate| ≤ ff_band`` (rad/s).
    ff_lsb : float
        The encoder's step, rad (0: not quantised).
    ff_prev0 : ndarray (m,)
        Its reading one sample before the start.
    dither_volts : ndarray (m,)
        A dither added to each driven output before the limits, ``u += dither_volts sin(dither_omega t_k)``
        at the sample times ``t_k`` (0: none) ...
    dither_omega : float
        ... at this angular frequency, rad/s.
    """

    dt: float
    ctrl: np.ndarray
    u0: np.ndarray
    Ki: np.ndarray
    Kp: np.ndarray
    Ce: np.ndarray
    ce: np.ndarray
    Cp: np.ndarray
    cp: np.ndarray
    p0: np.ndarray
    antiwindup: bool
    Kaw: np.ndarray
    delay: bool
    ff_row: np.ndarray
    ff_volts: np.ndarray
    ff_band: float
    ff_lsb: float
    ff_prev0: np.ndarray
    dither_volts: np.ndarray
    dither_omega: float


class Amplifiers(NamedTuple):
    """Voltage and current limits: ``max(-V, e_b - R I) ≤ u ≤ min(V, e_b + R I)``, ``e_b = emf · x``.

    Attributes
    ----------
    on : bool
        False: the outputs are not limited.
    vmax, imax, R : ndarray (m,)
        Voltage limit (V), current limit (A), winding resistance (Ω).
    emf : ndarray (m, n)
        Each motor's back-emf in the state.
    """

    on: bool
    vmax: np.ndarray
    imax: np.ndarray
    R: np.ndarray
    emf: np.ndarray


class Sensors(NamedTuple):
    """The measurements ``y = q(C x + noise)``, quantised to steps ``lsb`` (0: not quantised).

    Attributes
    ----------
    C : ndarray (ny, n)
    noise : ndarray (nsamples, ny)
    lsb : ndarray (ny,)
    """

    C: np.ndarray
    noise: np.ndarray
    lsb: np.ndarray


class Disturbances(NamedTuple):
    """The disturbance inputs d of every substep.

    Attributes
    ----------
    d : ndarray (nsamples · n_sub, nd)
    """

    d: np.ndarray


class Model(NamedTuple):
    """Everything one run steps, by concern."""

    plant: Plant
    friction: Friction
    springs: Springs
    controller: Controller
    amplifiers: Amplifiers
    sensors: Sensors
    disturbances: Disturbances


class Outputs(NamedTuple):
    """What a run records.

    Attributes
    ----------
    error : ndarray (nsamples + 1,)
        ``command - x[angle]`` at the samples, rad.
    x : ndarray (nsamples + 1, n)
        The state at the samples.
    u : ndarray (nsamples, m)
        The amplifier outputs applied over each interval.
    u_unlimited : ndarray (nsamples, mc)
        The controller's outputs before the limits.
    saturated : ndarray (nsamples,) of bool
        Whether an output was limited.
    stick_events : ndarray (nb,) of int64
        How many times each bearing stuck.
    """

    error: np.ndarray
    x: np.ndarray
    u: np.ndarray
    u_unlimited: np.ndarray
    saturated: np.ndarray
    stick_events: np.ndarray


class Batch(NamedTuple):
    """What differs between the R runs that :func:`balloonlqr.sim.stickslip.simulate_batch` steps on one model.

    Attributes
    ----------
    x0, stuck0, u0, ff_prev0 : ndarray (R, n), (R, nb), (R, m), (R, m)
        Each run's start: state, stuck bearings, amplifier outputs, the feed-forward encoder's last reading.
    Tc, Ts : ndarray (R, nb)
        Each run's kinetic and breakaway torques.
    seed_of : ndarray (R,) of int64
        Which of the S seeds each run reads.
    noise, d : ndarray (S, nsamples, ny), (S, nsamples · n_sub, nd)
        Each seed's sensor noise and disturbance inputs ...
    amp, unit_twist : ndarray (R,), (nsamples · n_sub,)
        ... whose first input is replaced by ``amp[r] · unit_twist`` (the flight train's imposed twist) ...
    d_bias : ndarray (R, nd)
        ... and whose other inputs are offset by run r's constant ``d_bias[r]`` (where it is not 0; the
        steady wind torque of a damped balloon, which depends on the run's balloon rate).
    ripple, phase : ndarray (R, nb)
        Each run's friction ripple and its phases (:class:`Friction`).
    dither_volts : ndarray (R, m)
        Each run's dither amplitude (:class:`Controller`).
    """

    x0: np.ndarray
    stuck0: np.ndarray
    u0: np.ndarray
    ff_prev0: np.ndarray
    Tc: np.ndarray
    Ts: np.ndarray
    seed_of: np.ndarray
    noise: np.ndarray
    d: np.ndarray
    amp: np.ndarray
    unit_twist: np.ndarray
    d_bias: np.ndarray
    ripple: np.ndarray
    phase: np.ndarray
    dither_volts: np.ndarray

    @classmethod
    def of(cls, model: Model, **changes) -> "Batch":
        """R runs of ``model`` itself (R from the first array given), with ``changes``; one seed, no twist."""
        R = len(next(iter(changes.values()))) if changes else 1
        nsub = model.disturbances.d.shape[0]
        rows = {"x0": model.plant.x0, "stuck0": model.friction.stuck0, "u0": model.controller.u0,
                "ff_prev0": model.controller.ff_prev0, "Tc": model.friction.Tc, "Ts": model.friction.Ts,
                "ripple": model.friction.ripple, "phase": model.friction.phase,
                "dither_volts": model.controller.dither_volts}
        fields = {k: np.repeat(np.asarray(v)[None], R, axis=0) for k, v in rows.items()}
        d = np.array(model.disturbances.d, dtype=float)
        amp = np.zeros(R)
        if d.shape[1]:                                  # keep the model's first input: amp 1 on itself
            amp[:] = 1.0
            unit = d[:, 0].copy()
        else:
            unit = np.zeros(nsub)
        fields.update(seed_of=np.zeros(R, dtype=np.int64), noise=np.asarray(model.sensors.noise)[None], d=d[None],
                      amp=amp, unit_twist=unit, d_bias=np.zeros((R, d.shape[1])))
        fields.update({k: np.asarray(v) for k, v in changes.items()})
        return cls(**fields)


def new_outputs(model: Model) -> Outputs:
    """Empty :class:`Outputs` of the right shapes for ``model``.

    Examples
    --------
    >>> out = new_outputs(open_loop([[0.5]], [[0.0]], [1.0], nsamples=3))
    >>> out.x.shape, out.u.shape, out.stick_events.shape
    ((4, 1), (3, 1), (0,))
    """
    nt, n = model.plant.nsamples + 1, model.plant.x0.shape[0]
    return Outputs(np.empty(nt), np.empty((nt, n)), np.empty((nt - 1, model.controller.u0.shape[0])),
                   np.empty((nt - 1, model.controller.ctrl.shape[0])), np.zeros(nt - 1, dtype=np.bool_),
                   np.zeros(model.friction.Sv.shape[0], dtype=np.int64))


def contiguous(model: Model) -> Model:
    """``model`` with every float array C-contiguous float64 (one compiled specialisation serves all runs).

    Integer and boolean arrays (``ctrl``, ``stuck0``) and scalars are kept as they are.

    Examples
    --------
    >>> m = contiguous(open_loop(np.eye(2)[:, ::-1], [[0.0], [1.0]], [1, 2], nsamples=1))
    >>> m.plant.Phi.flags.c_contiguous, m.plant.x0.dtype
    (True, dtype('float64'))
    """
    def part(t):
        return type(t)(*(np.ascontiguousarray(v, dtype=float) if isinstance(v, np.ndarray) and v.dtype.kind == "f"
                         else v for v in t))
    return Model(*(part(t) for t in model))


def open_loop(Phi, Gam, x0, *, u=None, nsamples: int, n_sub: int = 1, dt: float = 1.0) -> Model:
    """The simplest :class:`Model`: ``x ← Φ x + Γ u`` with u constant, no bearings, feedback or sensors.

    Parameters
    ----------
    Phi, Gam : array_like (n, n), (n, m)
        The substep's transition and input matrices.
    x0 : array_like (n,)
    u : array_like (m,), optional
        The held input (default zeros).
    nsamples, n_sub : int
        Intervals and substeps per interval.
    dt : float
        The sample interval (sets only the times).

    Examples
    --------
    >>> from balloonlqr.sim.stickslip import simulate
    >>> out, _ = simulate(open_loop([[1.0]], [[1.0]], [0.0], u=[2.0], nsamples=3))
    >>> out.x[:, 0].tolist(), out.u[:, 0].tolist()
    ([0.0, 2.0, 4.0, 6.0], [2.0, 2.0, 2.0])
    """
    Phi = np.ascontiguousarray(Phi, dtype=float)[None]
    Gam = np.ascontiguousarray(Gam, dtype=float)[None]
    n, m = Gam.shape[1:]
    u0 = np.zeros(m) if u is None else np.asarray(u, dtype=float)
    z = np.zeros
    plant = Plant(Phi, Gam, np.asarray(x0, dtype=float), 0, 0.0, int(nsamples), int(n_sub), Phi, Gam, 1)
    friction = Friction(False, z((0, n)), z(0), z(0), z(0), z(0, dtype=np.bool_), z((1, 0, n)), z((1, 0, m)),
                        np.eye(n)[None], z(0), z(0), z((1, n)), z((0, n)), z(0), z(0), z(0))
    controller = Controller(float(dt), z(0, dtype=np.int64), u0, z((0, 0)), z((0, 0)), z((0, 0)), z(0), z((0, 0)),
                            z(0), z(0), False, z((0, 0)), False, z((m, n)), z(m), 0.0, 0.0, z(m), z(m), 0.0)
    amplifiers = Amplifiers(False, z(m), z(m), z(m), z((m, n)))
    return Model(plant, friction, Springs(z(0), z((0, n)), z((0, 0))), controller, amplifiers,
                 Sensors(z((0, n)), z((nsamples, 0)), z(0)), Disturbances(z((nsamples * n_sub, 0))))
