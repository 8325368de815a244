"""LQR synthesis of Sec. III.B: continuous gains, and discrete gains two ways.

Convention: the control law is ``v = -K x`` (Eq. (43) with ``G = K``).  The
paper's Table 2 prints the gains with the opposite sign; see
:mod:`balloonlqr.model.paper`.

Continuous gains come from :func:`control.lqr`; discrete gains from
:func:`control.dlqr`, either on the zero-order-hold plant with the same
weights (:func:`dlqr_zoh`) or, as MATLAB's ``lqrd`` does, with the cost
integral discretised as well (:func:`lqrd`).  The solver method is always
named, so that results do not depend on whether slycot is installed.

:func:`zoh` is the one home of the zero-order-hold block exponential.  The
checks of a loop's weights and sample interval that the chapters' parameters
use (:func:`check_weights`, :func:`check_sample_interval`) live here; the
matrix-level checks, the Van Loan weights and the Riccati residuals are
:mod:`balloonlqr.design.problem`'s, re-exported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import scipy.linalg as sla

from ..model.design_models import LOOP_NAMES, design_model, pbh_test
from ..model.paper import TABLE2
from .problem import (R_COND_MAX, as_interval, as_matrix, as_weight, care_residual, check_detectable, check_dt,
                      check_problem, dare_residual, vanloan_weights)

from .. import lazy

#: The sample interval of Table 2's discrete gains, s (the same for both azimuth loops).
TABLE2_DT = TABLE2["mimo"]["dt"]

ct = lazy.module("control")  # executed at first use (balloonlqr.lazy)

__all__ = [
    "padded_lqr",
    "METHOD",
    "as_weight",
    "R_COND_MAX",
    "check_problem",
    "check_detectable",
    "check_dt",
    "check_weights",
    "check_sample_interval",
    "check_loop_weights",
    "lqr",
    "dlqr",
    "zoh",
    "dlqr_zoh",
    "vanloan_weights",
    "lqrd",
    "care_residual",
    "dare_residual",
    "LQRDesign",
    "design",
    "design_loops",
    "sort_eigenvalues",
]

#: Riccati solver used by python-control, named explicitly.
METHOD = "scipy"


def _ab(sys_or_A, B):
    if isinstance(sys_or_A, ct.StateSpace):
        if B is not None:
            raise ValueError("pass either a StateSpace or (A, B), not both")
        return sys_or_A.A, sys_or_A.B
    if B is None:
        raise ValueError("B is required when A is given as a matrix")
    return sys_or_A, B


def lqr(sys, Q, R, N=None, *, B=None):
    """Continuous-time LQR gain, Eqs. (41)-(43).

    Minimises ``J = ∫ (xᵀQx + vᵀRv + 2xᵀNv) dt`` subject to ``ẋ = Ax + Bv``
    (Eqs. (41)-(42)); the optimal control is ``v = -Kx`` with
    ``K = R⁻¹(BᵀS + Nᵀ)`` (Eq. (43)) and S the stabilising solution of the
    algebraic Riccati equation.

    Parameters
    ----------
    sys : control.StateSpace or array_like
        The design model, or its A matrix (then pass ``B=``).
    Q, R : array_like
        Weights: matrices, or diagonals given as 1-D sequences.
    N : array_like, optional
        Cross weight.

    Returns
    -------
    K : ndarray
        Gain, ``v = -K x``.
    S : ndarray
        Riccati solution.
    E : ndarray
        Closed-loop eigenvalues of ``A - BK``.

    Examples
    --------
    The integrator ``ẋ = v`` with ``Q = R = 1``: ``S = 1``, ``K = 1``, the closed loop at -1.

    >>> K, S, E = lqr([[0.0]], [1], [1], B=[[1.0]])
    >>> np.allclose([K[0, 0], S[0, 0], E[0]], [1, 1, -1])
    True

    The double integrator with its position weighted: ``K = [1, √2]``.

    >>> K, _, _ = lqr([[0, 1], [0, 0]], [1, 0], [1], B=[[0], [1]])
    >>> np.allclose(K, [[1, np.sqrt(2)]])
    True
    """
    A, B = _ab(sys, B)
    A, B, Q, R, N = check_problem(A, B, Q, R, N)
    check_detectable(A - B @ np.linalg.solve(R, N.T), Q - N @ np.linalg.solve(R, N.T))
    K, S, E = ct.lqr(A, B, Q, R, N, method=METHOD)
    return np.asarray(K), np.asarray(S), np.asarray(E)


def padded_lqr(sys, Q_diag, R):
    """LQR on a model with more states than weights: the extra states get zero weight.

    The 7-state design of Sec. III.B keeps the motor-current states of
    Eq. (40) in the model but, like the 5-state design of Table 2, weights only
    the first five (Q of Table 2 padded with zeros); likewise for Eqs. (38)-(39).

    Parameters
    ----------
    sys : control.StateSpace
        The model with the motor states last.
    Q_diag : sequence of float
        Weights on the leading states (fewer than ``sys.nstates``, or all).
    R : array_like
        Control weight.

    Returns
    -------
    K, S, E : ndarray
        As :func:`lqr`.

    Examples
    --------
    The double integrator with only its position weighted, as :func:`lqr`'s example:

    >>> sys = ct.ss([[0, 1], [0, 0]], [[0], [1]], np.eye(2), 0)
    >>> K, _, _ = padded_lqr(sys, [1], [1])
    >>> np.allclose(K, [[1, np.sqrt(2)]])
    True
    """
    n = sys.nstates
    q = as_weight("Q", Q_diag)
    if q.shape[0] > n:
        raise ValueError(f"Q must have at most {n} diagonal entries for this model, got {q.shape[0]}")
    Q = np.zeros((n, n))
    Q[: q.shape[0], : q.shape[0]] = q
    return lqr(sys, Q, R)


def dlqr(Ad, Bd, Q, R, N=None):
    """Discrete-time LQR gain for ``x[k+1] = Ad x[k] + Bd v[k]``: the discrete form of Eqs. (41)-(43).

    Minimises ``Σ (xᵀQx + vᵀRv + 2xᵀNv)``; ``v[k] = -K x[k]``.  The weights
    are symmetrised before they reach :func:`control.dlqr`, whose symmetry
    check is absolute and rejects round-off asymmetry.

    Returns
    -------
    K, S, E : ndarray
        Gain, Riccati solution, and closed-loop eigenvalues (z-plane).

    Examples
    --------
    ``x[k+1] = x[k] + v[k]`` with ``Q = R = 1``: S is the golden ratio φ, ``K = 1/φ`` and
    the closed loop ``1 - K = 1/φ²``.

    >>> phi = (1 + np.sqrt(5)) / 2
    >>> K, S, E = dlqr([[1.0]], [[1.0]], [1], [1])
    >>> np.allclose([S[0, 0], K[0, 0], E[0]], [phi, 1 / phi, 1 / phi**2])
    True
    """
    Ad, Bd, Q, R, N = check_problem(Ad, Bd, Q, R, N)
    check_detectable(Ad - Bd @ np.linalg.solve(R, N.T), Q - N @ np.linalg.solve(R, N.T), discrete=True)
    K, S, E = ct.dlqr(Ad, Bd, Q, R, N, method=METHOD)
    return np.asarray(K), np.asarray(S), np.asarray(E)


def zoh(A, B, dt):
    """Zero-order-hold discretisation: ``Φ = e^{AΔt}``, ``Γ = ∫₀^Δt e^{As} ds B``.

    Computed from one matrix exponential of ``[[A, B], [0, 0]] Δt``; this is the one
    discretisation of the package (the simulation and the kernels use it too).

    Parameters
    ----------
    A : array_like (n, n)
    B : array_like (n, m)
    dt : float
        Sample interval, s (> 0).

    Returns
    -------
    Phi : ndarray (n, n)
    Gamma : ndarray (n, m)

    Examples
    --------
    The double integrator held for 0.1 s: ``Φ = [[1, Δt], [0, 1]]``, ``Γ = [Δt²/2, Δt]``.

    >>> Phi, Gam = zoh([[0, 1], [0, 0]], [[0], [1]], 0.1)
    >>> np.allclose(Phi, [[1, 0.1], [0, 1]]), np.allclose(Gam, [[0.005], [0.1]])
    (True, True)
    """
    dt = as_interval(dt)
    A = as_matrix("A", A)
    B = as_matrix("B", B)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = sla.expm(M * dt)
    return E[:n, :n], E[:n, n:]


def dlqr_zoh(sys, Q, R, dt, *, B=None):
    """Discrete gain (a): ``dlqr`` on the ZOH plant with the continuous Q and R.

    This is the "discrete form of Eq. (42)" with the same weights that the
    paper's Sec. III.B describes for its simulation gains.

    Returns
    -------
    K, S, E : ndarray
        Gain (``v[k] = -K x[k]``), Riccati solution, z-plane eigenvalues.

    Examples
    --------
    The integrator sampled every second is ``x[k+1] = x[k] + v[k]`` (see :func:`dlqr`):

    >>> K, _, _ = dlqr_zoh([[0.0]], [1], [1], 1.0, B=[[1.0]])
    >>> np.allclose(K, [[2 / (1 + np.sqrt(5))]])
    True
    """
    A, B = _ab(sys, B)
    A, B, Q, R, _ = check_problem(A, B, Q, R)
    Phi, Gam = zoh(A, B, dt)
    return dlqr(Phi, Gam, Q, R)


def lqrd(sys, Q, R, dt, N=None, *, B=None):
    """Discrete gain (b): MATLAB-``lqrd``-style design.

    Discretises the plant by ZOH and the continuous cost of Eq. (41) by
    :func:`vanloan_weights`, then solves the discrete LQR problem with the
    resulting ``Qd``, ``Rd`` and cross term ``Nd``.  The gain minimises the
    continuous cost exactly over sampled-and-held controls.

    Parameters
    ----------
    sys : control.StateSpace or array_like
        Continuous design model, or its A matrix (then pass ``B=``).
    Q, R : array_like
        Continuous weights.
    dt : float
        Sample interval, s (> 0).
    N : array_like, optional
        Continuous cross weight.

    Returns
    -------
    K, S, E : ndarray
        Gain (``v[k] = -K x[k]``), Riccati solution, z-plane eigenvalues.

    Examples
    --------
    The integrator over one-second holds, with the weights of :func:`vanloan_weights`'s
    example: the discrete Riccati equation reduces to ``S² = 13/12`` and
    ``K = (S + 1/2)/(S + 4/3)``.

    >>> K, S, _ = lqrd([[0.0]], [1], [1], 1.0, B=[[1.0]])
    >>> s = np.sqrt(13 / 12)
    >>> np.allclose([S[0, 0], K[0, 0]], [s, (s + 0.5) / (s + 4 / 3)])
    True
    """
    A, B = _ab(sys, B)
    A, B, Q, R, N = check_problem(A, B, Q, R, N)
    Phi, Gam, Qd, Rd, Nd = vanloan_weights(A, B, Q, R, N, dt)
    return dlqr(Phi, Gam, Qd, Rd, Nd)


@dataclass(frozen=True)
class LQRDesign:
    """Everything Table 2 reports for one loop, plus the discrete variants.

    Attributes
    ----------
    model : control.StateSpace
        Continuous design model.
    Q, R : ndarray
        Weights.
    dt : float
        Sample interval of the discrete gains, s.
    K_continuous, K_discrete_zoh, K_discrete_lqrd : ndarray
        Gains, ``v = -K x``.
    open_loop_eigenvalues, closed_loop_eigenvalues : ndarray
        s-plane eigenvalues of A and of ``A - B K_continuous``.
    discrete_closed_loop_zoh, discrete_closed_loop_lqrd : ndarray
        z-plane eigenvalues of the sampled closed loops.
    S_continuous : ndarray
        Continuous Riccati solution.
    care_residual, dare_residual_zoh, dare_residual_lqrd : float
        Relative Riccati residuals.
    """

    model: ct.StateSpace
    Q: np.ndarray
    R: np.ndarray
    dt: float
    K_continuous: np.ndarray
    K_discrete_zoh: np.ndarray
    K_discrete_lqrd: np.ndarray
    open_loop_eigenvalues: np.ndarray
    closed_loop_eigenvalues: np.ndarray
    discrete_closed_loop_zoh: np.ndarray
    discrete_closed_loop_lqrd: np.ndarray
    S_continuous: np.ndarray
    care_residual: float
    dare_residual_zoh: float
    dare_residual_lqrd: float

    def to_dict(self) -> dict:
        """The Table 2 quantities, in the layout of the results JSON."""
        return {
            "states": list(self.model.state_labels),
            "controls": list(self.model.input_labels),
            "Q": self.Q,
            "R": self.R,
            "dt": self.dt,
            "K_continuous": self.K_continuous,
            "K_discrete_zoh": self.K_discrete_zoh,
            "K_discrete_lqrd": self.K_discrete_lqrd,
            "open_loop_eigenvalues": self.open_loop_eigenvalues,
            "closed_loop_eigenvalues": self.closed_loop_eigenvalues,
            "discrete_closed_loop_eigenvalues_zoh": self.discrete_closed_loop_zoh,
            "discrete_closed_loop_eigenvalues_lqrd": self.discrete_closed_loop_lqrd,
            "care_residual": self.care_residual,
            "dare_residual_zoh": self.dare_residual_zoh,
            "dare_residual_lqrd": self.dare_residual_lqrd,
        }


def sort_eigenvalues(E):
    """Eigenvalues in a fixed order: by real part descending, then imaginary part descending.

    Imaginary parts below 1e-14 of the modulus are set to zero.

    Examples
    --------
    >>> sort_eigenvalues([-2 - 1j, -1, -2 + 1j, 0]).tolist()
    [0j, (-1+0j), (-2+1j), (-2-1j)]
    """
    E = np.asarray(E, dtype=complex)
    E = np.where(np.abs(E.imag) < 1e-14 * np.maximum(1.0, np.abs(E)), E.real + 0j, E)
    return E[np.lexsort((-E.imag, -np.round(E.real, 12)))]


def design(model: ct.StateSpace, Q, R, dt: float) -> LQRDesign:
    """Continuous and discrete LQR designs of one loop, as reported in Table 2.

    Parameters
    ----------
    model : control.StateSpace
        Continuous design model (Eqs. (38)-(40)).
    Q, R : array_like
        Weights of Eq. (41): matrices, or diagonals as 1-D sequences.
    dt : float
        Sample interval for the discrete gains, s.

    Returns
    -------
    LQRDesign

    Examples
    --------
    The integrator ``ẋ = v`` with ``Q = R = 1`` sampled every second: the continuous gain 1,
    the ZOH gain ``2/(1 + √5)`` (see :func:`dlqr`), and the ``lqrd`` gain of :func:`lqrd`.

    >>> d = design(ct.ss([[0.0]], [[1.0]], [[1.0]], 0), [1], [1], 1.0)
    >>> np.allclose([d.K_continuous[0, 0], d.K_discrete_zoh[0, 0]], [1, 2 / (1 + np.sqrt(5))])
    True
    >>> bool(np.isclose(d.closed_loop_eigenvalues[0], -1)), d.care_residual < 1e-14
    (True, True)
    """
    if not isinstance(model, ct.StateSpace):
        raise TypeError(f"model must be a control.StateSpace, got {type(model).__name__}")
    dt = as_interval(dt)
    A, B, Q, R, _ = check_problem(model.A, model.B, Q, R)
    K, S, E = lqr(A, Q, R, B=B)
    Phi, Gam = zoh(A, B, dt)
    Kz, Sz, Ez = dlqr(Phi, Gam, Q, R)
    Kl, Sl, El = lqrd(A, Q, R, dt, B=B)
    _, _, Qd, Rd, Nd = vanloan_weights(A, B, Q, R, np.zeros_like(B), dt)
    return LQRDesign(
        model=model,
        Q=Q,
        R=R,
        dt=dt,
        K_continuous=K,
        K_discrete_zoh=Kz,
        K_discrete_lqrd=Kl,
        open_loop_eigenvalues=sort_eigenvalues(np.linalg.eigvals(A)),
        closed_loop_eigenvalues=sort_eigenvalues(E),
        discrete_closed_loop_zoh=sort_eigenvalues(Ez),
        discrete_closed_loop_lqrd=sort_eigenvalues(El),
        S_continuous=S,
        care_residual=care_residual(A, B, Q, R, S),
        dare_residual_zoh=dare_residual(Phi, Gam, Q, R, Sz),
        dare_residual_lqrd=dare_residual(Phi, Gam, Qd, Rd, Sl, Nd),
    )


def design_loops(params, weights, dt: float, *, motor: bool = False) -> dict[str, LQRDesign]:
    """:func:`design` for several loops of :func:`balloonlqr.model.design_models.design_model`.

    Parameters
    ----------
    params : BalloonParams
        Plant parameters.
    weights : mapping
        ``{loop: (Q, R)}`` for loops among ``"mimo"``, ``"siso"``, ``"elevation"``.
    dt : float
        Sample interval, s.
    motor : bool
        Design on the models with (True) or without (False, Table 2) the
        motor electrical dynamics.

    Returns
    -------
    dict of LQRDesign, by loop

    Examples
    --------
    The decoupler-only loop of Table 2: its integral gain is ``√(Q₁₁/R) = √2`` (the
    return-difference identity at s → 0).

    >>> from balloonlqr.model.params import BalloonParams
    >>> d = design_loops(BalloonParams(), {"siso": ([2, 20, 0], [1])}, 0.1)["siso"]
    >>> bool(np.isclose(abs(d.K_continuous[0, 0]), np.sqrt(2)))
    True
    """
    return {
        loop: design(design_model(loop, params, motor=motor), Q, R, dt)
        for loop, (Q, R) in weights.items()
    }


# -- the checks of a loop's weights and sample interval (the chapters' parameter validators) --


def check_weights(loop: str, Q, R, params, *, q_name: str | None = None, r_name: str | None = None):
    """One loop's diagonal LQR weights checked against its motor-free design model, Eq. (41).

    The diagonals must have one finite entry per state and per control of the model of
    Eqs. (38)-(40) without motor states, the state weights must be >= 0 and leave no
    marginal mode unweighted (:func:`check_detectable`), the control weights > 0 with a
    ratio below :data:`R_COND_MAX`, and the continuous design (:func:`lqr`) must exist.

    Parameters
    ----------
    loop : {"mimo", "siso", "elevation"}
        The loop (``"siso"`` is the decoupler-only loop).
    Q, R : list of float
        The diagonals of the state and control weights.
    params : BalloonParams
        The plant.
    q_name, r_name : str, optional
        The parameter names the messages give (default ``{loop}_Q_diag``, ``{loop}_R_diag``).

    Returns
    -------
    control.StateSpace
        The motor-free design model.

    Raises
    ------
    ValueError
        ``name = value: why``, naming the weight that cannot work.

    Examples
    --------
    >>> from balloonlqr.model.params import BalloonParams
    >>> check_weights("siso", [2, 20, 0], [1], BalloonParams()).nstates
    3
    >>> check_weights("siso", [2, 20, 0], [0], BalloonParams())
    Traceback (most recent call last):
    ...
    ValueError: siso_R_diag = [0]: control weights must be > 0 (R must be positive definite)
    """
    q_name = q_name or f"{loop}_Q_diag"
    r_name = r_name or f"{loop}_R_diag"
    model = design_model(loop, params, motor=False)
    for name, value, labels in ((q_name, Q, model.state_labels), (r_name, R, model.input_labels)):
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{name} = {value!r}: must be a list of {len(labels)} numbers")
        if len(value) != len(labels):
            kind = "state" if name == q_name else "control"
            raise ValueError(f"{name} = {value!r}: must have {len(labels)} entries, one per {kind} of the "
                             f"{LOOP_NAMES[loop]} loop [{', '.join(labels)}], got {len(value)}")
        if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in value):
            raise ValueError(f"{name} = {value!r}: must hold finite numbers")
    if any(q < 0 for q in Q):
        raise ValueError(f"{q_name} = {Q!r}: state weights must be >= 0")
    if any(r <= 0 for r in R):
        raise ValueError(f"{r_name} = {R!r}: control weights must be > 0 (R must be positive definite)")
    if max(R) / min(R) > R_COND_MAX:
        raise ValueError(f"{r_name} = {R!r}: the ratio of the largest to the smallest control weight, "
                         f"{max(R) / min(R):.3g}, exceeds {R_COND_MAX:.0e}: beyond it the Riccati equation "
                         "cannot be solved reliably in double precision")
    try:
        check_detectable(model.A, np.diag(np.asarray(Q, dtype=float)))
    except ValueError as exc:
        raise ValueError(f"{q_name} = {Q!r}: on [{', '.join(model.state_labels)}]: {exc}") from None
    try:
        lqr(model, Q, R)
    except ValueError as exc:
        raise ValueError(f"{q_name} = {Q!r}, {r_name} = {R!r}: no {LOOP_NAMES[loop]} LQR design "
                         f"exists: {exc}") from None
    return model


def check_sample_interval(loop: str, Q, R, params, dt, *, name: str = "dt") -> None:
    """The sampled designs of one loop exist at the interval ``dt``: the ZOH model is controllable.

    Call after :func:`check_weights`.  Sampling can make a controllable model uncontrollable
    (an oscillatory mode sampled at a multiple of its half period) or numerically so; then no
    discrete gain exists.

    Raises
    ------
    ValueError
        ``name = dt: why``.

    Examples
    --------
    >>> from balloonlqr.model.params import BalloonParams
    >>> check_sample_interval("siso", [2, 20, 0], [1], BalloonParams(), 0.1)
    >>> check_sample_interval("siso", [2, 20, 0], [1], BalloonParams(), 1e6)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: dt = 1000000.0: the decoupler-only design model sampled every 1e+06 s (zero-order hold) is not controllable to working precision (PBH min σ = ...), so no discrete gain exists; use a shorter sample interval (Table 2: 0.1 s)
    """
    model = design_model(loop, params, motor=False)
    Phi, Gam = zoh(model.A, model.B, dt)
    pbh = pbh_test(Phi, Gam)
    if not pbh.controllable:
        raise ValueError(f"{name} = {dt!r}: the {LOOP_NAMES[loop]} design model sampled every {dt:g} s "
                         f"(zero-order hold) is not controllable to working precision (PBH min "
                         f"σ = {pbh.min_sigma:.3g}), so no discrete gain exists; use a "
                         f"{'longer' if dt < TABLE2_DT else 'shorter'} sample interval (Table 2: {TABLE2_DT:g} s)")
    try:
        design(model, Q, R, dt)
    except ValueError as exc:
        raise ValueError(f"{name} = {dt!r}: the sampled {LOOP_NAMES[loop]} design fails at this "
                         f"interval: {exc}") from None


def check_loop_weights(params, weights: Mapping[str, tuple], dt=None, *, dt_name: str = "dt") -> None:
    """:func:`check_weights` for each loop of ``weights``, then :func:`check_sample_interval` unless ``dt`` is None.

    Parameters
    ----------
    params : BalloonParams
    weights : mapping
        ``{loop: (Q_diag, R_diag)}``; the messages name ``{loop}_Q_diag`` and ``{loop}_R_diag``.
    dt : float, optional
        The sample interval of the discrete designs, s.

    Examples
    --------
    >>> from balloonlqr.model.params import BalloonParams
    >>> check_loop_weights(BalloonParams(), {"mimo": ([1, 0, 50, 1000, 0], [1])})
    Traceback (most recent call last):
    ...
    ValueError: mimo_R_diag = [1]: must have 2 entries, one per control of the MIMO loop [di_W, di_D], got 1
    """
    for loop, (Q, R) in weights.items():
        check_weights(loop, Q, R, params)
        if dt is not None:
            check_sample_interval(loop, Q, R, params, dt, name=dt_name)
