"""The structured singular value μ of the perturbed loops: the LFT, its upper bound, the box it certifies.

The perturbed closed loop of :mod:`balloonlqr.design.lft` is
``A_cl = A_0 + U Δ V`` with ``Δ = diag(δ_j)``, one real scalar per motor
parameter; the loop seen by ``Δ`` is the linear fractional transformation
(LFT) ``M(s) = V (sI - A_0)⁻¹ U`` (:func:`~balloonlqr.design.lft.lft_response`).  By the small-μ
theorem the loop is stable for every ``|δ_j| < 1/β`` if ``μ(M(jω)) <= β`` at
every frequency, so the upper bound of μ from SLICOT's AB13MD
(``slycot.ab13md``, Fan, Tits and Doyle, 1991; :func:`mu_upper_bound`), at its
peak over frequency (:func:`mu_peak`), certifies the box ``|δ_j| <= 1/β``
(:func:`k_mu`).

The paper's variations change all motors by the same fraction, so the
friction (or motor-constant) parameter of the decoupler and the flywheel are
one repeated scalar.  AB13MD takes real uncertainty only as 1×1 blocks, so
each motor's parameter is its own block here: μ then certifies the larger set
in which every motor's friction and motor constant vary independently within
``±k``.  What that costs is measured by
:func:`~balloonlqr.design.stability.k_exact_independent`, the exact box for
that larger set.
"""

from __future__ import annotations

import numpy as np
from slycot import ab13md

from . import robustness as rb
from .lft import ParametricLoop, lft_response

__all__ = ["MU_COMPLEX_FRACTION", "mu_upper_bound", "mu_peak", "k_mu"]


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

    Examples
    --------
    The decoupler-only loop's bound peaks near 1.43, so μ certifies a box of about ±0.70:

    >>> from balloonlqr.design import lft, loops, stability, study
    >>> from balloonlqr.model.params import BalloonParams
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> mu = mu_upper_bound(lft.parametric_loop(lp, p), stability.per_decade_grid(1e-3, 1e2, 5))
    >>> mu.shape, round(float(mu.max()), 2)
    ((26,), 1.43)
    """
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
    """The peak of :func:`mu_upper_bound` over ω = 0 and ``omega``, refined around the grid's maxima.

    Each of ``refine`` passes evaluates 21 frequencies between the neighbours of every local
    maximum within :data:`MU_REFINE_WITHIN` of the largest, so that a peak the grid samples
    below its top is not missed (a grid ten times finer does not raise it;
    ``tests/test_stability.py``).

    Returns
    -------
    peak, omega_at_peak : float
    omega_all, mu_all : ndarray
        Every frequency evaluated (sorted) and the bound there.

    Examples
    --------
    >>> from balloonlqr.design import lft, loops, stability, study
    >>> from balloonlqr.model.params import BalloonParams
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> peak, w_peak, w, mu = mu_peak(lft.parametric_loop(lp, p), stability.per_decade_grid(1e-3, 1e2, 5))
    >>> round(peak, 3), round(w_peak, 3), bool(peak == mu.max())
    (1.432, 0.063, True)
    """
    w = np.concatenate([[0.0], rb.check_omega(omega)])
    mu = mu_upper_bound(pl, w, complex_fraction)
    for _ in range(refine):
        order = np.argsort(w)
        w, mu = w[order], mu[order]
        extra = np.concatenate([np.linspace(w[max(i - 1, 0)], w[min(i + 1, w.size - 1)], 23)[1:-1]
                                for i in _peaks_to_refine(mu)])
        w = np.concatenate([w, extra])
        mu = np.concatenate([mu, mu_upper_bound(pl, extra, complex_fraction)])
    order = np.argsort(w)
    w, mu = w[order], mu[order]
    i = int(np.argmax(mu))
    return float(mu[i]), float(w[i]), w, mu


#: Every local maximum of the μ bound within this fraction of the largest is refined: a peak that the grid
#: samples below its top could be the true maximum.
MU_REFINE_WITHIN = 0.1


def _peaks_to_refine(mu: np.ndarray) -> list[int]:
    """The grid indices of the local maxima of ``mu`` within :data:`MU_REFINE_WITHIN` of its largest value."""
    top, n = float(mu.max()), mu.size
    return [i for i in range(n) if mu[i] >= (1 - MU_REFINE_WITHIN) * top
            and (i == 0 or mu[i] >= mu[i - 1]) and (i == n - 1 or mu[i] >= mu[i + 1])]


def k_mu(mu_peak: float) -> float:
    """The box size certified by a μ peak: ``1/μ``, rounded down to 4 decimals (as the bisections).

    Examples
    --------
    >>> k_mu(1.2320502), k_mu(0.0)
    (0.8116, inf)
    """
    mu_peak = float(mu_peak)
    if not np.isfinite(mu_peak) or mu_peak < 0:
        raise ValueError(f"mu_peak must be finite and >= 0, got {mu_peak!r}")
    if mu_peak == 0:
        return np.inf
    return float(np.floor(1e4 / mu_peak) / 1e4)
