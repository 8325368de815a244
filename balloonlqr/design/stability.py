"""The true stability region of the perturbed loops, the Eq. (46) region, and μ.

Sec. V of the paper judges robustness to the motor parameters by the test of
Eq. (46), a sufficient condition only.  This module computes what the test
approximates, for a loop of :mod:`balloonlqr.design.loops` whose gain ``K`` stays the
nominal one while the plant's friction coefficients and motor constants are
varied by relative amounts ``(δ_f, δ_k)``:

* the perturbed closed loop ``A_cl(δ) = A* - B* K`` and its largest real
  eigenvalue, vectorised over a grid of variations (:func:`max_real_eigenvalue`,
  :func:`stability_map`);
* the Eq. (46) test at each point of a grid (:func:`eq46_map`);
* a linear fractional transformation (LFT) of the loop with the variations as
  real uncertain parameters, and the upper bound of its structured singular
  value μ from SLICOT's AB13MD (``slycot.ab13md``, Fan, Tits and Doyle, 1991)
  over frequency (:func:`mu_upper_bound`);
* the boxes ``|δ_f| <= k, |δ_k| <= k`` that each certifies: ``k_mu`` (μ),
  ``k_eq46`` (Eq. (46) on a grid of the box) and ``k_exact`` (eigenvalues on a
  grid of the box), :func:`certified_boxes`.

The Table 1 parameters enter the design models linearly (``g μ / I`` and
``g K / I``), and ``B`` only through the motor constants of the motor-free
models, so the perturbed closed loop is affine in the variations:

``A_cl(δ) = A_0 + Σ_j δ_j E_j``, ``A_0 = A - B K``, ``E_j = ΔA_j - ΔB_j K``,

where ``j`` runs over the parameters of each motor (the friction and the motor
constant of the decoupler, and of the flywheel in the MIMO loop).  Each
``E_j`` has rank one, ``E_j = u_j v_jᵀ``, and the LFT is
``M(s) = V (sI - A_0)⁻¹ U`` with ``Δ = diag(δ_j)``: ``A_cl = A_0 + U Δ V``.

The paper's variations change all motors by the same fraction, so the
friction (or motor-constant) parameter of the decoupler and the flywheel are
one repeated scalar.  AB13MD takes real uncertainty only as 1×1 blocks, so
each motor's parameter is its own block here: μ then certifies the larger set
in which every motor's friction and motor constant vary independently within
``±k``.  What that costs is measured by :func:`k_exact_independent`, the
exact box for that larger set.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ..model import design_models as models
from . import robustness as rb
from .loops import LoopTransfer
from ..model.params import MOTORS, BalloonParams

__all__ = [
    "PARAMETERS",
    "BISECTION_TOL",
    "ParametricLoop",
    "parametric_loop",
    "closed_loop_matrix",
    "max_real_eigenvalue",
    "check_grid",
    "variation_grid",
    "stability_map",
    "eq46_gaps",
    "eq46_map",
    "lft_response",
    "MU_COMPLEX_FRACTION",
    "mu_upper_bound",
    "mu_peak",
    "bisect_box",
    "k_exact",
    "k_exact_independent",
    "k_eq46",
    "k_mu",
    "certified_boxes",
]

#: The uncertain parameters, as relative variations (see :meth:`BalloonParams.varied`).
PARAMETERS = ("friction", "motor_constant")

#: Width of the final bracket of every box-size bisection: k is known to this
#: absolute accuracy, and is reported as the lower end of the bracket, rounded
#: down to 4 decimals.
BISECTION_TOL = 1e-4


@dataclass(frozen=True)
class ParametricLoop:
    """A loop's perturbed closed loop, affine in the variations: ``A_cl = A_0 + Σ δ_j u_j v_jᵀ``.

    Attributes
    ----------
    loop : LoopTransfer
        The nominal loop (plant and gain).
    A0 : ndarray (n, n)
        Nominal closed loop ``A - B K``.
    E : ndarray (2, n, n)
        ``∂A_cl/∂δ`` for the friction and the motor-constant variation of
        all motors together (the paper's parametrisation).
    U : ndarray (n, q)
        Columns ``u_j`` of the rank-one terms, one per 1×1 block.
    V : ndarray (q, n)
        Rows ``v_jᵀ``.
    blocks : tuple of (str, str)
        ``(parameter, motor)`` of each block, e.g. ``("friction", "D")``.
    """

    loop: LoopTransfer
    A0: np.ndarray
    E: np.ndarray
    U: np.ndarray
    V: np.ndarray
    blocks: tuple

    def block_parameter(self) -> np.ndarray:
        """Index into :data:`PARAMETERS` of each block, shape (q,)."""
        return np.array([PARAMETERS.index(p) for p, _ in self.blocks])


def _closed_loop(lp: LoopTransfer, params: BalloonParams) -> np.ndarray:
    """``A* - B* K`` of the loop's model built from ``params``, with the loop's nominal gain."""
    sys_ = models.design_model(lp.loop, params, motor=lp.loop_model != "design")
    A, B = np.asarray(sys_.A), np.asarray(sys_.B)
    if A.shape != lp.A.shape or B.shape != lp.B.shape:
        raise ValueError("the loop's plant does not match its design model")
    return A - B @ lp.K


def parametric_loop(lp: LoopTransfer, params: BalloonParams) -> ParametricLoop:
    """The affine form and the LFT factors of a loop's perturbed closed loop.

    The derivative of ``A_cl`` with respect to each motor's relative friction
    and motor-constant variation is the difference between the closed loop at
    variation +1 of that motor alone and the nominal one (exact: the models
    are linear in these parameters).  Each is factored by an SVD into rank-one
    terms; a motor whose parameter does not enter the loop gives none.

    Parameters
    ----------
    lp : LoopTransfer
        From :func:`balloonlqr.design.loops.build_loop`, built with ``params``.
    params : BalloonParams
        The nominal plant.

    Returns
    -------
    ParametricLoop
    """
    if not isinstance(lp, LoopTransfer):
        raise TypeError(f"lp must be a LoopTransfer, got {type(lp).__name__}")
    A0 = _closed_loop(lp, params)
    if not np.allclose(A0, lp.A - lp.B @ lp.K, rtol=1e-12, atol=0):
        raise ValueError("params is not the plant the loop was built with")
    scale = np.linalg.norm(A0)
    E, U, V, blocks = np.zeros((2, *A0.shape)), [], [], []
    for i, name in enumerate(PARAMETERS):
        for m in MOTORS:
            Ej = _closed_loop(lp, params.varied(**{name: 1.0}, motors=m)) - A0
            E[i] += Ej
            u, s, vt = np.linalg.svd(Ej)
            for r in np.flatnonzero(s > 1e-13 * scale):
                U.append(u[:, r] * s[r])
                V.append(vt[r])
                blocks.append((name, m))
    return ParametricLoop(lp, A0, E, np.array(U).T, np.array(V), tuple(blocks))


def closed_loop_matrix(pl: ParametricLoop, friction, motor_constant) -> np.ndarray:
    """``A_cl(δ_f, δ_k) = A_0 + δ_f E_f + δ_k E_k`` for arrays of variations (broadcast), shape (..., n, n)."""
    f = np.asarray(friction, dtype=float)[..., None, None]
    k = np.asarray(motor_constant, dtype=float)[..., None, None]
    return pl.A0 + f * pl.E[0] + k * pl.E[1]


def max_real_eigenvalue(pl: ParametricLoop, friction, motor_constant) -> np.ndarray:
    """Largest real part of the eigenvalues of the perturbed closed loop, one batched eigensolve.

    The loop is stable where it is negative.  Arrays broadcast; the result has
    their broadcast shape.
    """
    return np.linalg.eigvals(closed_loop_matrix(pl, friction, motor_constant)).real.max(axis=-1)


def check_grid(name: str, spec, lower: float, closed: bool) -> np.ndarray:
    """A variation grid ``[start, stop, n]`` validated and expanded (``n`` points, linspace).

    Raises ValueError naming ``name`` unless ``start < stop`` are finite, ``n >= 2``
    is an integer and ``start`` is within the variation's range (``>= lower`` or
    ``> lower``, as ``closed``).
    """
    if not isinstance(spec, (list, tuple)) or len(spec) != 3:
        raise ValueError(f"{name} = {spec!r}: must be [start, stop, number of points]")
    start, stop, n = spec
    for v in (start, stop):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise ValueError(f"{name} = {spec!r}: start and stop must be finite numbers")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError(f"{name} = {spec!r}: the number of points must be an integer >= 2")
    if not stop > start:
        raise ValueError(f"{name} = {spec!r}: stop must exceed start")
    if start < lower or (start == lower and not closed):
        bound = f">= {lower:g}" if closed else f"> {lower:g}"
        raise ValueError(f"{name} = {spec!r}: start must be {bound} (a relative variation)")
    return np.linspace(float(start), float(stop), int(n))


def variation_grid(friction_spec, motor_constant_spec) -> tuple[np.ndarray, np.ndarray]:
    """The friction and motor-constant axes of a stability map, from ``[start, stop, n]`` each."""
    return (check_grid("friction grid", friction_spec, -1.0, True),
            check_grid("motor-constant grid", motor_constant_spec, -1.0, False))


def stability_map(pl: ParametricLoop, friction, motor_constant) -> np.ndarray:
    """Largest real eigenvalue over a grid: rows by friction, columns by motor constant."""
    f = np.asarray(friction, dtype=float)
    k = np.asarray(motor_constant, dtype=float)
    return max_real_eigenvalue(pl, f[:, None], k[None, :])


def _error_model_gap(lp: LoopTransfer, params: BalloonParams, points, omega, sv_T_min):
    """Smallest Eq. (46) gap in dB at each ``(δ_f, δ_k)`` of ``points``.

    ``L_p`` is computed as ``G_p⁻¹ G_p* - I`` (Eqs. (48)-(49)), with both loop
    responses from the Hessenberg solve of
    :func:`~balloonlqr.design.robustness.loop_response`: the same matrix as Eq. (51)
    (``tests/test_robustness.py`` checks the two against each other), ten
    times faster than the dense solves of
    :func:`~balloonlqr.design.robustness.multiplicative_error`.
    """
    motor = lp.loop_model != "design"
    G = rb.loop_response(lp.A, lp.B, lp.K, omega)
    gaps = np.empty(len(points))
    for i, (f, k) in enumerate(points):
        star = models.design_model(lp.loop, params.varied(friction=float(f), motor_constant=float(k)),
                                   motor=motor)
        Lp = np.linalg.solve(G, rb.loop_response(np.asarray(star.A), np.asarray(star.B), lp.K, omega))
        Lp -= np.eye(G.shape[-1])
        gaps[i] = np.min(rb.db(sv_T_min) - rb.db(rb.singular_values(Lp)[:, 0]))
    return gaps


def eq46_gaps(lp: LoopTransfer, params: BalloonParams, points, omega) -> np.ndarray:
    """The margin of the test of Eq. (46) at each variation of ``points``, in dB.

    ``min_ω 20 log10(σ(T)/σ̄(L_p))`` with ``L_p`` of Eq. (51) for the plant varied
    by ``(δ_f, δ_k)`` (all motors), ``T`` of Eq. (45) of the nominal loop; the
    test passes where it is positive.

    Parameters
    ----------
    points : array_like (p, 2)
        ``(friction, motor_constant)`` variations.
    omega : array_like
        The frequency grid, rad/s.
    """
    w = rb.check_omega(omega)
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    if pts.shape[1] != 2:
        raise ValueError(f"points must be (friction, motor_constant) pairs, got shape {pts.shape}")
    sv_T = rb.inverse_return_difference_sv(rb.loop_response(lp.A, lp.B, lp.K, w))[:, -1]
    return _error_model_gap(lp, params, pts, w, sv_T)


def eq46_map(lp: LoopTransfer, params: BalloonParams, friction, motor_constant, omega) -> np.ndarray:
    """The Eq. (46) margin (dB) over a grid: rows by friction, columns by motor constant."""
    f = np.asarray(friction, dtype=float)
    k = np.asarray(motor_constant, dtype=float)
    F, K = np.meshgrid(f, k, indexing="ij")
    return eq46_gaps(lp, params, np.column_stack([F.ravel(), K.ravel()]), omega).reshape(F.shape)


def lft_response(pl: ParametricLoop, omega) -> np.ndarray:
    """``M(jω) = V (jωI - A_0)⁻¹ U``, the LFT seen by ``Δ = diag(δ_j)``; shape (nω, q, q).

    ``omega`` may include 0 (the nominal closed loop is stable, so
    ``jωI - A_0`` is regular on the whole axis).
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    if w.ndim != 1 or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("omega must be a 1-D array of finite frequencies >= 0")
    if np.max(np.linalg.eigvals(pl.A0).real) >= 0:
        raise ValueError("the nominal closed loop is not stable: μ analysis needs a stable M")
    n = pl.A0.shape[0]
    P = 1j * w[:, None, None] * np.eye(n) - pl.A0
    return pl.V @ np.linalg.solve(P, np.broadcast_to(pl.U.astype(complex), (w.size, *pl.U.shape)))


#: Complex part given to each real parameter for the μ bound, as a fraction of its range.
#: Real μ is discontinuous in frequency: for the decoupler-only loop it is
#: 0.06-1.3 within ±10 % of the crossing frequency, so a frequency grid misses
#: its peak and certifies an unstable box (the chapter shows it).  Giving every
#: real δ_j a complex companion ``ε c_j``, ``|c_j| <= |δ_j|`` bound, makes the
#: bound continuous; it then bounds μ of a set that contains the real one, so
#: it stays a valid bound for the real parameters, at a cost of about ε.
MU_COMPLEX_FRACTION = 0.05


def mu_upper_bound(pl: ParametricLoop, omega, complex_fraction: float = MU_COMPLEX_FRACTION) -> np.ndarray:
    """Upper bound of μ of ``M(jω)`` for real 1×1 blocks ``Δ = diag(δ_j)``, by ``slycot.ab13md``.

    If ``μ(M(jω)) <= β`` at every ω, the loop is stable for every
    ``|δ_j| < 1/β`` (the small-μ theorem).  With ``complex_fraction = ε > 0``
    each real block ``δ_j`` is joined by a complex 1×1 block acting on ``ε``
    times the same channel, ``w_j = (δ_j + ε c_j) z_j``: the LFT becomes
    ``[[M, M], [εM, εM]]`` with q real and q complex blocks (see
    :data:`MU_COMPLEX_FRACTION`).

    Returns
    -------
    ndarray, shape (nω,)
    """
    from slycot import ab13md

    eps = float(complex_fraction)
    if not np.isfinite(eps) or eps < 0:
        raise ValueError(f"complex_fraction must be finite and >= 0, got {complex_fraction!r}")
    M = lft_response(pl, omega)
    q = M.shape[-1]
    itype = np.ones(q, dtype=np.int64)
    if eps > 0:
        M = np.block([[M, M], [eps * M, eps * M]])
        itype = np.concatenate([itype, np.full(q, 2, dtype=np.int64)])
    nblock = np.ones(itype.size, dtype=np.int64)
    if itype.size == 1:  # AB13MD returns 0 for one real scalar
        raise ValueError("one real parameter: μ is |M| at the frequencies where M is real")
    # No warm start (ab13md's x argument): with it, slycot 0.7.1 can fail to return.
    return np.array([ab13md(Z, nblock, itype)[0] for Z in M])


def mu_peak(pl: ParametricLoop, omega, complex_fraction: float = MU_COMPLEX_FRACTION,
            refine: int = 2) -> tuple[float, float, np.ndarray, np.ndarray]:
    """The peak of :func:`mu_upper_bound` over ω = 0 and ``omega``, refined around the grid's maximum.

    Each of ``refine`` passes evaluates 21 frequencies between the neighbours
    of the current maximum.

    Returns
    -------
    peak, omega_at_peak : float
    omega_all, mu_all : ndarray
        Every frequency evaluated (sorted) and the bound there.
    """
    w = np.concatenate([[0.0], rb.check_omega(omega)])
    mu = mu_upper_bound(pl, w, complex_fraction)
    for _ in range(refine):
        order = np.argsort(w)
        w, mu = w[order], mu[order]
        i = int(np.argmax(mu))
        lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
        extra = np.linspace(lo, hi, 23)[1:-1]
        w = np.concatenate([w, extra])
        mu = np.concatenate([mu, mu_upper_bound(pl, extra, complex_fraction)])
    order = np.argsort(w)
    w, mu = w[order], mu[order]
    i = int(np.argmax(mu))
    return float(mu[i]), float(w[i]), w, mu


def bisect_box(stable, upper: float = 1.0, tol: float = BISECTION_TOL) -> float:
    """The largest box size ``k`` in ``[0, upper]`` for which ``stable(k)`` holds, by bisection.

    ``stable`` must be True at 0.  Returns the lower end of the final bracket
    (width <= ``tol``), rounded down to the decimals of ``tol``, so that it
    is the same on any machine unless a bisection decision is within
    round-off of its threshold.
    """
    lo, hi = 0.0, float(upper)
    if stable(hi):
        return hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    digits = int(round(-np.log10(tol)))
    return float(np.floor(lo * 10 ** digits) / 10 ** digits)


def _box_points(k: float, n: int, dim: int = 2) -> np.ndarray:
    """The n^dim points of a regular grid of ``[-k, k]^dim``, corners and edges included."""
    axis = np.linspace(-k, k, n)
    return np.array(list(itertools.product(axis, repeat=dim)))


#: Largest box size searched: at a motor-constant variation of -1 the motors give no torque.
K_UPPER = 1.0 - 1e-9


def k_exact(pl: ParametricLoop, n_box: int = 41, tol: float = BISECTION_TOL) -> float:
    """Largest ``k`` with the closed loop stable on an ``n_box × n_box`` grid of ``|δ_f|, |δ_k| <= k``.

    By bisection (:func:`bisect_box`) on the largest real eigenvalue over the grid.
    """
    def stable(k):
        p = _box_points(k, n_box)
        return bool(np.all(max_real_eigenvalue(pl, p[:, 0], p[:, 1]) < 0))
    return bisect_box(stable, K_UPPER, tol)


def k_exact_independent(pl: ParametricLoop, n_box: int = 7, tol: float = BISECTION_TOL) -> float:
    """Largest ``k`` with the closed loop stable when every block's δ_j varies independently in ``±k``.

    The uncertainty set that μ with 1×1 blocks certifies: each motor's
    friction and motor constant on its own.  Checked on an ``n_box^q`` grid of
    the q-dimensional box, by bisection.
    """
    q = pl.U.shape[1]
    def stable(k):
        d = _box_points(k, n_box, q)
        A = pl.A0 + np.einsum("iq,pq,qj->pij", pl.U, d, pl.V)
        return bool(np.all(np.linalg.eigvals(A).real.max(axis=-1) < 0))
    return bisect_box(stable, K_UPPER, tol)


def k_eq46(lp: LoopTransfer, params: BalloonParams, omega, n_box: int = 3,
           tol: float = BISECTION_TOL) -> float:
    """Largest ``k`` with the Eq. (46) test passing on an ``n_box × n_box`` grid of ``|δ_f|, |δ_k| <= k``."""
    w = rb.check_omega(omega)
    sv_T = rb.inverse_return_difference_sv(rb.loop_response(lp.A, lp.B, lp.K, w))[:, -1]
    def passes(k):
        return bool(np.all(_error_model_gap(lp, params, _box_points(k, n_box), w, sv_T) > 0))
    return bisect_box(passes, K_UPPER, tol)


def k_mu(mu_peak: float) -> float:
    """The box size certified by a μ peak: ``1/μ``, rounded down to 4 decimals (as the bisections)."""
    mu_peak = float(mu_peak)
    if not np.isfinite(mu_peak) or mu_peak < 0:
        raise ValueError(f"mu_peak must be finite and >= 0, got {mu_peak!r}")
    if mu_peak == 0:
        return np.inf
    return float(np.floor(1e4 / mu_peak) / 1e4)


def certified_boxes(lp: LoopTransfer, params: BalloonParams, omega, mu_omega, *,
                    complex_fraction: float = MU_COMPLEX_FRACTION, eq46_box: int = 3) -> dict:
    """μ against the exact stability box and the Eq. (46) box, for one loop.

    Parameters
    ----------
    lp, params
        The loop and its nominal plant.
    omega : array_like
        Frequency grid of the Eq. (46) test, rad/s.
    mu_omega : array_like
        Frequency grid of the μ bound (ω = 0 is added, and the peak refined,
        by :func:`mu_peak`).
    complex_fraction : float
        See :data:`MU_COMPLEX_FRACTION`.
    eq46_box : int
        Grid points per side of the box on which :func:`k_eq46` tests Eq. (46).

    Returns
    -------
    dict
        ``peak_upper_bound``, ``omega_at_peak``, ``k_mu``, ``k_exact``,
        ``k_exact_independent``, ``k_eq46``, ``omega_mu`` and ``mu`` (every
        frequency evaluated and the bound there), ``parametric``
        (:class:`ParametricLoop`).
    """
    pl = parametric_loop(lp, params)
    peak, w_peak, wm, mu = mu_peak(pl, mu_omega, complex_fraction)
    return {
        "peak_upper_bound": peak, "omega_at_peak": w_peak, "k_mu": k_mu(peak),
        "k_exact": k_exact(pl), "k_exact_independent": k_exact_independent(pl),
        "k_eq46": k_eq46(lp, params, omega, eq46_box), "omega_mu": wm, "mu": mu, "parametric": pl,
    }
