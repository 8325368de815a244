"""The plain stepping engine: a closed loop run from its initial state, every sample kept.

:func:`simulate` discretises the loop once (:func:`balloonlqr.sim.discretize.discretize`:
the augmented state, the exact exponentials of its linear part, the Lawson
RK4 stages of the springs' residual) and steps every plant of the batch
together (:func:`_step_through`), keeping the state at every sample.  Two
samplings (:data:`~balloonlqr.sim.discretize.SAMPLINGS`):

``sampling="sampled"``
    every Δt the controller reads the plant, updates its integrators
    (rectangle rule) and sets its outputs, which a zero-order hold keeps
    until the next sample (discrete gains), as in the paper's simulations;
``sampling="continuous"``
    the integrators and gains act continuously (continuous gains).

The compiled Monte Carlo kernel (:mod:`balloonlqr.sim.mcengine`) steps the
same matrices without keeping the samples; :mod:`balloonlqr.sim.reference`
checks both against ``scipy.integrate.solve_ivp``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.dynamics import PHI, QG, VW
from .closed_loop import ClosedLoop
from .discretize import _mv, check_sampling, check_times, discretize
from .metrics import step_metrics

__all__ = ["SimulationError", "SimResult", "simulate", "check_settles"]


class SimulationError(RuntimeError):
    """The simulated state became non-finite or diverged; the message gives the time reached."""


@dataclass
class SimResult:
    """A simulated run.

    Attributes
    ----------
    t : ndarray (nt,)
        Sample times, s.
    x : ndarray (N, nt, n)
        Plant state at the sample times.
    u : ndarray (N, nt, m)
        Amplifier outputs applied from each sample time on (held, when
        sampled): voltages, or currents with ``loop.drive == "current"``.
    loop : ClosedLoop
    sampling : {"sampled", "continuous"}
    dt : float
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    loop: ClosedLoop
    sampling: str
    dt: float

    def state(self, name: str) -> np.ndarray:
        """One state by name, (N, nt)."""
        return self.x[:, :, self.loop.states.index(name)]

    @property
    def angle_deg(self) -> np.ndarray:
        """Azimuth ψ (or elevation φ), degrees, (N, nt)."""
        return np.degrees(self.x[:, :, QG if self.loop.name != "elevation" else PHI])

    @property
    def flywheel_rpm(self) -> np.ndarray:
        """Flywheel speed θ̇, absolute (not relative to the gondola), rpm, (N, nt) (azimuth loops)."""
        return self.x[:, :, VW] * 60 / (2 * np.pi)


def _lawson_step(mats, s, k, mv):
    """One step of the augmented state: the Lawson RK4 stages of :class:`~balloonlqr.sim.discretize.LawsonStep`."""
    Big, T, M2, M3, M4 = mats
    q = mv(T, s)
    a, b, c = q[..., 0:2], q[..., 2:4], q[..., 4:6]
    r1 = k * (np.sin(c) - c)
    w = a + mv(M2, r1)
    r2 = k * (np.sin(w) - w)
    w = a + mv(M3, r2)
    r3 = k * (np.sin(w) - w)
    w = b + mv(M4, r3)
    r4 = k * (np.sin(w) - w)
    return mv(Big, np.concatenate([s, r1, r2 + r3, r4], axis=-1))


def _step_through(steps: dict, s: np.ndarray, k, nsamples: int, substeps: int) -> np.ndarray:
    """Step s from t = 0 over ``nsamples`` intervals of ``substeps`` steps each; s at every sample.

    ``steps`` is from :func:`balloonlqr.sim.discretize.step_matrices`, ``s``
    (N, ns) from :func:`~balloonlqr.sim.discretize.initial_state`, and ``k``
    (N, 2) the spring constants of the residual, or None for a linear plant.
    The first step of every interval uses the ``"sample"`` matrices, the
    others the ``"hold"`` ones.

    Returns
    -------
    ndarray (N, nsamples + 1, ns)
    """
    nonlinear = k is not None
    single = s.shape[0] == 1
    if single:                                       # 1-D arrays: least overhead per step
        s = s[0]
        steps = {key: tuple(a[0] for a in val) for key, val in steps.items()}
        k = None if k is None else k[0]
        mv = lambda M, v: M @ v                      # noqa: E731
    else:
        mv = _mv
    S_rec = np.empty((nsamples + 1, *s.shape))
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(nsamples * substeps):
            if i % substeps == 0:
                S_rec[i // substeps] = s
            mats = steps["sample" if i % substeps == 0 else "hold"]
            s = _lawson_step(mats, s, k, mv) if nonlinear else mv(mats[0], s)
        S_rec[nsamples] = s
    if single:
        S_rec = S_rec[:, None, :]
    return np.moveaxis(S_rec, 0, 1)


def _check_bounded(X: np.ndarray, limit: float, dt: float) -> None:
    """Raise :class:`SimulationError` at the first sample where a plant state is non-finite or beyond ``limit``."""
    bad = ~np.isfinite(X) | (np.abs(X) > limit)              # (N, nt, n)
    rows = np.nonzero(bad.any(axis=(0, 2)))[0]
    if rows.size == 0:
        return
    i = int(rows[0])
    j = int(np.nonzero(bad[:, i].any(axis=1))[0][0])
    what = "became non-finite" if not np.all(np.isfinite(X[j, i])) else f"diverged (|x| > {limit:.3g})"
    raise SimulationError(f"the state of plant {j} {what} at t = {i * dt:.6g} s")


def simulate(lp: ClosedLoop, t_final: float, dt: float, *, sampling: str = "sampled", substeps: int = 1,
             divergence_limit: float = 1e8) -> SimResult:
    """Run a closed loop from its initial state, with the step command applied at t = 0.

    Parameters
    ----------
    lp : ClosedLoop
        From :func:`balloonlqr.sim.closed_loop.azimuth_loop` or
        :func:`~balloonlqr.sim.closed_loop.elevation_loop`.
    t_final : float
        Duration, s (> 0).
    dt : float
        Controller sample interval (``sampling="sampled"``) or output interval
        (``"continuous"``), s (> 0, dividing ``t_final``).
    sampling : {"sampled", "continuous"}
    substeps : int
        Integration steps per interval (the linear part is exact whatever
        the step; the steps only resolve the spring nonlinearity).
    divergence_limit : float
        Largest ``|state|`` accepted before the run is declared diverged.

    Returns
    -------
    SimResult

    Raises
    ------
    ValueError
        For invalid arguments.
    SimulationError
        If the state becomes non-finite or exceeds ``divergence_limit``,
        naming the simulated time reached.

    Notes
    -----
    Every step maps the augmented state ``s`` (plant state, held outputs when
    sampled, integrators, and a constant 1) to the next by one Lawson RK4
    step of ``ż = Lz + F r(z)`` (:mod:`balloonlqr.sim.discretize`); the
    controller's arithmetic at a sample is folded into the same matrices.

    Examples
    --------
    The elevation loop with a gain near its design settles on its 10° command:

    >>> from balloonlqr.sim import closed_loop as cl
    >>> lp = cl.elevation_loop(None, [[-0.3, -1.3, 1.4]], command_deg=10.0)
    >>> r = simulate(lp, 30.0, 0.1)
    >>> r.x.shape, r.sampling, round(float(r.angle_deg[0, -1]), 3)
    ((1, 301, 3), 'sampled', 10.0)
    """
    check_sampling("sampling", sampling)
    t_final, dt, nsamples = check_times(t_final, dt, substeps)
    if not (isinstance(divergence_limit, (int, float)) and divergence_limit > 0):
        raise ValueError(f"divergence_limit must be > 0, got {divergence_limit!r}")
    aug, steps, s0 = discretize(lp, sampling, dt, substeps)
    S_rec = _step_through(steps, s0, lp.k, nsamples, substeps)   # (N, nt, ns)
    X = S_rec[:, :, :aug.n]
    _check_bounded(X, divergence_limit, dt)
    U = np.einsum("nms,nts->ntm", aug.G, S_rec)
    if lp.drive == "current":                      # the currents are the commanded ones
        X[:, :, list(lp.currents)] = U
    t = np.arange(nsamples + 1) * dt
    return SimResult(t, np.ascontiguousarray(X), U, lp, sampling, dt)


def check_settles(name: str, lp: ClosedLoop, t_final: float, dt: float, command_deg: float, *,
                  sampling: str = "sampled", what: str = "the step", hint: str = "",
                  command_name: str | None = None, reference: ClosedLoop | None = None,
                  reference_deg: float | None = None) -> None:
    """Refuse a run length ``t_final`` (the parameter ``name``) within which the step of ``lp`` does not settle.

    The step must neither diverge nor end outside its ±2 % band
    (:func:`balloonlqr.sim.metrics.step_metrics`).  With ``reference``, the same loop with a step of
    ``reference_deg`` (the chapter's default), a step that has not settled is blamed on the right
    parameter: if the reference step settles within the same run, the run is long enough and the
    step's size (``command_name``) is to blame: its band is finer than the simulation resolves;
    otherwise the run is too short (``name``, with ``hint``).

    Raises
    ------
    ValueError
        ``name = t_final: what diverges`` or ``... has not settled``, followed by ``hint``; or
        ``command_name = command_deg: ...`` when a step of the reference's size settles in the run.

    Examples
    --------
    >>> from balloonlqr.sim import closed_loop as cl
    >>> lp = cl.elevation_loop(None, [[-0.3, -1.3, 1.4]], command_deg=10.0)
    >>> check_settles("t_final", lp, 30.0, 0.1, 10.0)
    >>> check_settles("t_final", lp, 5.0, 0.1, 10.0, what="the elevation step")
    Traceback (most recent call last):
    ...
    ValueError: t_final = 5.0: the elevation step has not settled (entered its ±2 % band for good) by the end of the run
    """
    try:
        run = simulate(lp, t_final, dt, sampling=sampling)
    except SimulationError as exc:
        raise ValueError(f"{name} = {t_final!r}: {what} diverges: {exc}") from None
    if step_metrics(run, command_deg)[0]["settling_time_s"] is not None:
        return
    if reference is not None and command_name is not None:
        try:
            settles = step_metrics(simulate(reference, t_final, dt, sampling=sampling),
                                   reference_deg)[0]["settling_time_s"]
        except SimulationError:
            settles = None
        if settles is not None:
            raise ValueError(f"{command_name} = {command_deg!r}: {what} has not settled by the end of the run, "
                             f"where a {reference_deg:g}° step settles in {settles:g} s: its ±2 % band, "
                             f"±{0.02 * abs(command_deg):.3g}°, is finer than the simulation resolves; use a "
                             "larger step")
    raise ValueError(f"{name} = {t_final!r}: {what} has not settled (entered its ±2 % band for good) by the "
                     f"end of the run{hint}")
