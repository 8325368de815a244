"""The one discretisation of the simulated loops: the augmented state and its Lawson RK4 step matrices.

The plant is ``ẋ = Ax + Bu + F r(x)``: linear except for the sine springs,
whose small residual ``r = k ⊙ (sin w - w)`` of the two suspension twists
``w = S x`` is all that is not linear.  The controller of a
:class:`~balloonlqr.sim.closed_loop.ClosedLoop` is folded into an *augmented
state* (:class:`Augmented`): in sampled mode ``s = (x, u, ξ, 1)``, the plant
state, the held amplifier outputs, the integrators and a constant 1; in
continuous mode ``s = (x, ξ, 1)``.  One step of length h maps s to the next by
the fourth-order Lawson (integrating-factor) Runge-Kutta scheme, with the
linear part exact: its exponentials ``e^{Lh}`` and ``e^{Lh/2}`` are computed
once per plant.  In sampled mode the propagated part ``z = (x, u)`` has the
generator ``[[A, B], [0, 0]]``, so these are the zero-order-hold block
exponentials of :func:`balloonlqr.design.synthesis.zoh` (:func:`zoh_exponential`).

Because the residual depends on the two twists only, a step reduces to a few
fixed matrices (:class:`LawsonStep`): the stages' twists ``T s``, the maps
``M2``, ``M3``, ``M4`` of the previous stage's residual, and one final
product ``s_next = Big [s, r1, r2 + r3, r4]``.  The plain engine
(:func:`balloonlqr.sim.engine.simulate`) and the compiled Monte Carlo kernel
(:mod:`balloonlqr.sim.mcengine`) step the same matrices.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.linalg as sla

from ..design.synthesis import zoh
from ..model import dynamics
from .closed_loop import check_choice, check_finite

__all__ = [
    "SAMPLINGS",
    "check_sampling",
    "check_times",
    "divides",
    "check_multiple",
    "Augmented",
    "LinearStep",
    "LawsonStep",
    "augmented",
    "controller_matrix",
    "zoh_exponential",
    "step_matrices",
    "initial_state",
    "discretize",
]

#: How the controller acts: every Δt with held outputs (discrete gains), or continuously.
SAMPLINGS = ("sampled", "continuous")


def check_sampling(name: str, value) -> str:
    """``value`` must be one of :data:`SAMPLINGS`.

    Examples
    --------
    >>> check_sampling("sampling", "sampled")
    'sampled'
    """
    return check_choice(name, value, {"sampled": "zero-order-hold outputs every dt, discrete gains",
                                      "continuous": "continuous gains"})


def divides(dt: float, T: float) -> bool:
    """Whether the interval ``dt`` divides the length ``T`` (to a relative 1e-9 of the count).

    Examples
    --------
    >>> divides(0.1, 300.0), divides(0.3, 1.0)
    (True, False)
    """
    n = T / dt
    return abs(n - round(n)) <= 1e-9 * max(1.0, n)


def check_multiple(name: str, T: float, dt: float) -> int:
    """The number of sample intervals ``dt`` in a run of length ``T``; refused unless dt divides T.

    Examples
    --------
    >>> check_multiple("t_final", 300.0, 0.1)
    3000
    >>> check_multiple("t_final", 1.0, 0.3)
    Traceback (most recent call last):
    ...
    ValueError: t_final = 1.0: must be a whole number of sample intervals dt = 0.3 s
    """
    if not divides(dt, T):
        raise ValueError(f"{name} = {T!r}: must be a whole number of sample intervals dt = {dt:g} s")
    return int(round(T / dt))


def check_times(t_final, dt, substeps=1) -> tuple[float, float, int]:
    """A run's length, sample interval and substeps checked; returns ``(t_final, dt, nsamples)``.

    Raises
    ------
    ValueError
        Unless both are finite and > 0, dt divides ``t_final``, and ``substeps`` is an integer >= 1.

    Examples
    --------
    >>> check_times(300.0, 0.1)
    (300.0, 0.1, 3000)
    """
    t_final = check_finite("t_final", t_final)
    dt = check_finite("dt", dt)
    if t_final <= 0:
        raise ValueError(f"t_final must be > 0, got {t_final!r}")
    if dt <= 0:
        raise ValueError(f"sample interval dt must be > 0, got {dt!r}")
    if not divides(dt, t_final):
        raise ValueError(f"the sample interval dt = {dt!r} must divide t_final = {t_final!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
    return t_final, dt, int(round(t_final / dt))


def _mv(M, v):
    return (M @ v[..., None])[..., 0]


@dataclass(frozen=True)
class Augmented:
    """The augmented state ``s = (z, [ξ,] 1)`` of a run and the generator of its propagated part z.

    In sampled mode ``z = (x, u)`` (plant state and held outputs) and ``s =
    (x, u, ξ, 1)``: the integrators jump at the samples only.  In continuous
    mode the whole ``s = z = (x, ξ, 1)`` is propagated.

    Attributes
    ----------
    n, nz, ns : int
        Sizes of the plant state, of z and of s.
    u : slice or None
        Where the held outputs sit in s (sampled mode).
    xi : slice
        Where the integrators sit in s.
    L : ndarray (N, nz, nz)
        ``ż = L z + F r(z)``.
    G : ndarray (N, m, ns)
        The control law, ``u = G s``.
    sampling : {"sampled", "continuous"}
    """

    n: int
    nz: int
    ns: int
    u: slice | None
    xi: slice
    L: np.ndarray
    G: np.ndarray
    sampling: str = "sampled"


class LinearStep(NamedTuple):
    """One step of a linear plant: ``s_next = M s``."""

    M: np.ndarray


class LawsonStep(NamedTuple):
    """One Lawson RK4 step with the springs' residual (shapes per plant of N).

    ``q = T s`` (6 twists: ``a``, ``b``, ``c`` by pairs), ``r1 = r(c)``,
    ``r2 = r(a + M2 r1)``, ``r3 = r(a + M3 r2)``, ``r4 = r(b + M4 r3)``, and
    ``s_next = Big [s, r1, r2 + r3, r4]``, with ``r(w) = k ⊙ (sin w - w)``.
    """

    Big: np.ndarray     # (N, ns, ns + 6)
    T: np.ndarray       # (N, 6, ns)
    M2: np.ndarray      # (N, 2, 2)
    M3: np.ndarray      # (N, 2, 2)
    M4: np.ndarray      # (N, 2, 2)


def controller_matrix(lp, ns: int, xi: slice) -> np.ndarray:
    """G with ``u = G s`` for the augmented state ``s`` of size ns, integrators at ``xi``.

    The control law ``u = u0 - Ki ξ - Kp (Cp x + cp - p0)`` of the loop ``lp``
    as a matrix; the plant state is ``s[:n]`` and the constant 1 is ``s[-1]``.

    Examples
    --------
    >>> from balloonlqr.sim import closed_loop as cl
    >>> lp = cl.elevation_loop(None, [[-0.3, -1.3, 1.4]], command_deg=10.0)
    >>> G = controller_matrix(lp, 5, slice(3, 4))     # s = (φ, φ̇, i_E, ξ, 1)
    >>> G[0, 0].round(6).tolist()        # u = 0.3 ξ + 1.3 (φ_C - φ) - 1.4 φ̇ (error entry)
    [-1.3, -1.4, 0.0, 0.3, 0.226893]
    """
    N, n, m = lp.B.shape
    G = np.zeros((N, m, ns))
    G[:, :, -1] = lp.u0
    ctrl = list(lp.controlled)
    G[:, ctrl, :n] -= lp.Kp @ lp.Cp
    G[:, ctrl, xi] -= lp.Ki
    G[:, ctrl, -1] -= _mv(lp.Kp, np.broadcast_to(lp.cp - lp.p0, (N, len(lp.cp))))
    return G


def augmented(lp, sampling: str) -> Augmented:
    """The augmented state of a run of ``lp``: its layout, generator and control matrix.

    Examples
    --------
    >>> from balloonlqr.sim import closed_loop as cl
    >>> lp = cl.elevation_loop(None, [[-0.3, -1.3, 1.4]])
    >>> a = augmented(lp, "sampled")
    >>> a.n, a.nz, a.ns, a.u, a.xi
    (3, 4, 6, slice(3, 4, None), slice(4, 5, None))
    """
    check_sampling("sampling", sampling)
    N, n, m = lp.B.shape
    ni = lp.Ce.shape[0]
    if sampling == "sampled":
        ns, nz, u, xi = n + m + ni + 1, n + m, slice(n, n + m), slice(n + m, n + m + ni)
        L = np.zeros((N, nz, nz))
        L[:, :n, :n] = lp.A
        L[:, :n, n:] = lp.B
    else:
        ns, u, xi = n + ni + 1, None, slice(n, n + ni)
        nz = ns
        Bc = lp.B[:, :, list(lp.controlled)]
        L = np.zeros((N, nz, nz))
        L[:, :n, :n] = lp.A - Bc @ lp.Kp @ lp.Cp
        L[:, :n, xi] = -Bc @ lp.Ki
        L[:, :n, -1] = _mv(lp.B, lp.u0) - _mv(Bc, _mv(lp.Kp, np.broadcast_to(lp.cp - lp.p0, (N, len(lp.cp)))))
        L[:, xi, :n] = lp.Ce
        L[:, xi, -1] = lp.ce
    return Augmented(n, nz, ns, u, xi, L, controller_matrix(lp, ns, xi), sampling)


def zoh_exponential(A, B, h: float) -> np.ndarray:
    """``e^{[[A, B], [0, 0]] h}`` per plant: ``[[Φ, Γ], [0, I]]`` from :func:`balloonlqr.design.synthesis.zoh`.

    Parameters
    ----------
    A, B : ndarray (N, n, n), (N, n, m)
    h : float

    Returns
    -------
    ndarray (N, n + m, n + m)

    Examples
    --------
    >>> import numpy as np
    >>> E = zoh_exponential(np.zeros((1, 1, 1)), np.ones((1, 1, 1)), 0.5)   # ẋ = u: Φ = 1, Γ = h
    >>> E[0].tolist()
    [[1.0, 0.5], [0.0, 1.0]]
    """
    N, n, m = B.shape
    E = np.zeros((N, n + m, n + m))
    for j in range(N):
        E[j, :n, :n], E[j, :n, n:] = zoh(A[j], B[j], h)
    E[:, n:, n:] = np.eye(m)
    return E


def _exponential(lp, aug: Augmented, h: float) -> np.ndarray:
    """``e^{L h}`` of the propagated part: the ZOH block exponential (sampled) or the closed loop's."""
    if aug.sampling == "sampled":
        return zoh_exponential(lp.A, lp.B, h)
    return sla.expm(aug.L * h)


def _step_map(lp, aug: Augmented, E, pre, sample: bool, dt: float) -> tuple:
    """The linear part of one step, ``s_next = M s`` (residual aside), and ``Zs`` with ``z = Zs s``.

    ``pre`` is applied to s at the start of the step (at a sample: set the
    held outputs from x and ξ); at a sample the integrators then advance by
    the rectangle rule, ``ξ += Δt (Ce x + ce)``, with x at the sample.
    """
    N, ns, nz = lp.n_plants, aug.ns, aug.nz
    Jz = np.zeros((nz, ns))
    Jz[:nz, :nz] = np.eye(nz)
    Zs = Jz @ pre                                     # z from s
    M = np.zeros((N, ns, ns))
    M[:, :nz, :] = E @ Zs
    if aug.u is not None:
        M[:, aug.xi, :] = pre[:, aug.xi, :]
        if sample:
            M[:, aug.xi, :aug.n] += dt * lp.Ce
            M[:, aug.xi, -1] += dt * lp.ce
        M[:, -1, :] = 0.0
        M[:, -1, -1] = 1.0
    return M, Zs


def _lawson(lp, aug: Augmented, M, Zs, E, E2, h: float) -> LawsonStep:
    """The Lawson RK4 matrices of one step whose linear part is ``M`` (see :class:`LawsonStep`)."""
    N, n, ns, nz = lp.n_plants, aug.n, aug.ns, aug.nz
    Fz = np.zeros((N, nz, 2))
    Fz[:, :n] = lp.F
    FE, FE2 = E @ Fz, E2 @ Fz
    S = np.zeros((2, nz))
    S[:, :n] = dynamics.twist_matrix()                # twists q_D - q_B, q_BH - q_G
    T = np.concatenate([S @ E2 @ Zs, S @ E @ Zs, S @ Zs], axis=1)      # (N, 6, ns)
    R = np.zeros((N, ns, 6))
    R[:, :nz, 0:2] = (h / 6) * FE
    R[:, :nz, 2:4] = (h / 3) * FE2
    R[:, :nz, 4:6] = (h / 6) * Fz
    M2 = (h / 2) * (S @ FE2)
    return LawsonStep(np.concatenate([M, R], axis=2), T, M2, (h / 2) * (S @ Fz), 2 * M2)


def step_matrices(lp, aug: Augmented, dt: float, h: float) -> dict:
    """The matrices of one step of length h, for a step that starts at a sample and one that does not.

    Returns
    -------
    dict
        ``{"sample": step, "hold": step}``, each a :class:`LinearStep` (no
        springs: an elevation loop) or a :class:`LawsonStep`.  Either's first
        entry holds the linear map ``s_next = M s`` in its first ns columns.

    Examples
    --------
    >>> from balloonlqr.sim import closed_loop as cl
    >>> lp = cl.elevation_loop(None, [[-0.3, -1.3, 1.4]])
    >>> steps = step_matrices(lp, augmented(lp, "sampled"), 0.1, 0.1)
    >>> type(steps["hold"]).__name__, steps["hold"].M.shape
    ('LinearStep', (1, 6, 6))
    """
    N, ns = lp.n_plants, aug.ns
    E = _exponential(lp, aug, h)
    E2 = _exponential(lp, aug, h / 2)
    identity = np.broadcast_to(np.eye(ns), (N, ns, ns))
    pre_hold = identity.copy()
    if aug.u is not None:
        pre_sample = identity.copy()
        pre_sample[:, aug.u, :] = aug.G               # set the held outputs from x and ξ
    else:
        pre_sample = pre_hold
    steps = {}
    for kind, pre in (("sample", pre_sample), ("hold", pre_hold)):
        M, Zs = _step_map(lp, aug, E, pre, kind == "sample", dt)
        steps[kind] = LinearStep(M) if lp.F is None else _lawson(lp, aug, M, Zs, E, E2, h)
    return steps


def initial_state(lp, aug: Augmented) -> np.ndarray:
    """s at t = 0: the initial plant state, the outputs u0, integrators at 0, and the constant 1.

    Examples
    --------
    >>> from balloonlqr.sim import closed_loop as cl
    >>> lp = cl.elevation_loop(None, [[-0.3, -1.3, 1.4]])
    >>> initial_state(lp, augmented(lp, "sampled")).tolist()
    [[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]]
    """
    s = np.zeros((lp.n_plants, aug.ns))
    s[:, :aug.n] = lp.x0
    if aug.u is not None:
        s[:, aug.u] = lp.u0
    s[:, -1] = 1.0
    return s


def discretize(lp, sampling: str, dt: float, substeps: int = 1) -> tuple[Augmented, dict, np.ndarray]:
    """The whole discretisation of a run: ``(augmented state, step matrices, initial s)``.

    Steps of length ``dt / substeps``; the first of every sample interval is
    the ``"sample"`` step.

    Examples
    --------
    >>> from balloonlqr.sim import closed_loop as cl
    >>> lp = cl.elevation_loop(None, [[-0.3, -1.3, 1.4]])
    >>> aug, steps, s0 = discretize(lp, "continuous", 0.1)
    >>> aug.ns, sorted(steps), s0.shape
    (5, ['hold', 'sample'], (1, 5))
    """
    aug = augmented(lp, sampling)
    return aug, step_matrices(lp, aug, dt, dt / substeps), initial_state(lp, aug)
