"""The perturbed design loops as linear fractional transformations (LFTs) of their motor parameters.

A loop of :mod:`balloonlqr.design.loops` keeps its nominal gain ``K`` while the
plant's friction coefficients and motor constants vary by relative amounts
``δ``.  The Table 1 parameters enter the design models of Eqs. (38)-(40)
linearly (``g μ / I`` and ``g K / I``), and ``B`` only through the motor
constants of the motor-free models, so the perturbed closed loop is affine in
the variations:

``A_cl(δ) = A_0 + Σ_j δ_j E_j``, ``A_0 = A - B K``, ``E_j = ΔA_j - ΔB_j K``,

where ``j`` runs over the parameters of each motor (the friction and the motor
constant of the decoupler, and of the flywheel in the MIMO loop).  Each
``E_j`` has rank one, ``E_j = u_j v_jᵀ`` (:func:`parametric_loop`), so
``A_cl = A_0 + U Δ V`` with ``Δ = diag(δ_j)``, and the loop seen by ``Δ`` is the
LFT ``M(s) = V (sI - A_0)⁻¹ U`` (:func:`lft_response`).

This room only builds the loops: :mod:`balloonlqr.design.mu` bounds μ of
``M``, and :mod:`balloonlqr.design.stability` maps where the loops are stable
and which boxes of ``δ`` each test certifies.  Both import it, and it imports
neither.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..model import design_models as models
from ..model.params import MOTORS, BalloonParams
from .loops import LoopTransfer

__all__ = ["PARAMETERS", "ParametricLoop", "closed_loop_matrices", "parametric_loop", "lft_response"]

#: The uncertain parameters, as relative variations (see :meth:`BalloonParams.varied`).
PARAMETERS = ("friction", "motor_constant")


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
        """Index into :data:`PARAMETERS` of each block, shape (q,).

        Examples
        --------
        >>> from balloonlqr.design import loops, study
        >>> p = BalloonParams()
        >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
        >>> parametric_loop(lp, p).block_parameter().tolist()
        [0, 1]
        """
        return np.array([PARAMETERS.index(p) for p, _ in self.blocks])


def closed_loop_matrices(lp: LoopTransfer, plants: Sequence[BalloonParams]) -> np.ndarray:
    """``A* - B* K`` for each plant: the loop's model built from the plant, with the loop's nominal gain.

    The design model (Eqs. (38)-(40)) of the loop's kind, with motors unless
    the loop is the motor-free ``design`` model; shape (N, n, n).

    Examples
    --------
    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> A = closed_loop_matrices(lp, [p, p.varied(friction=1.0)])
    >>> A.shape, bool(np.array_equal(A[0], lp.A - lp.B @ lp.K))
    ((2, 4, 4), True)
    """
    motor = lp.loop_model != "design"
    out = np.empty((len(plants), *lp.A.shape))
    for i, p in enumerate(plants):
        A, B = models.design_matrices(lp.loop, p, motor=motor)
        if A.shape != lp.A.shape or B.shape != lp.B.shape:
            raise ValueError("the loop's plant does not match its design model")
        out[i] = A - B @ lp.K
    return out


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

    Examples
    --------
    The decoupler-only loop has one motor, so two 1×1 blocks:

    >>> from balloonlqr.design import loops, study
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> pl = parametric_loop(lp, p)
    >>> pl.blocks, pl.U.shape
    ((('friction', 'D'), ('motor_constant', 'D')), (4, 2))
    """
    if not isinstance(lp, LoopTransfer):
        raise TypeError(f"lp must be a LoopTransfer, got {type(lp).__name__}")
    A0 = closed_loop_matrices(lp, [params])[0]
    if not np.allclose(A0, lp.A - lp.B @ lp.K, rtol=1e-12, atol=0):
        raise ValueError("params is not the plant the loop was built with")
    scale = np.linalg.norm(A0)
    E, U, V, blocks = np.zeros((2, *A0.shape)), [], [], []
    for i, name in enumerate(PARAMETERS):
        for m in MOTORS:
            Ej = closed_loop_matrices(lp, [params.varied(**{name: 1.0}, motors=m)])[0] - A0
            E[i] += Ej
            u, s, vt = np.linalg.svd(Ej)
            for r in np.flatnonzero(s > 1e-13 * scale):
                U.append(u[:, r] * s[r])
                V.append(vt[r])
                blocks.append((name, m))
    return ParametricLoop(lp, A0, E, np.array(U).T, np.array(V), tuple(blocks))


def lft_response(pl: ParametricLoop, omega) -> np.ndarray:
    """``M(jω) = V (jωI - A_0)⁻¹ U``, the LFT seen by ``Δ = diag(δ_j)``; shape (nω, q, q).

    ``omega`` may include 0 (the nominal closed loop is stable, so
    ``jωI - A_0`` is regular on the whole axis).

    Examples
    --------
    At ω = 0 it is ``-V A_0⁻¹ U``:

    >>> from balloonlqr.design import loops, study
    >>> from balloonlqr.model.params import BalloonParams
    >>> p = BalloonParams()
    >>> lp = loops.build_loop("siso", "motor", p, *study.weights("siso"))
    >>> pl = parametric_loop(lp, p)
    >>> M = lft_response(pl, [0.0, 1.0])
    >>> M.shape, bool(np.allclose(M[0], -pl.V @ np.linalg.solve(pl.A0, pl.U)))
    ((2, 2, 2), True)
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    if w.ndim != 1 or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("omega must be a 1-D array of finite frequencies >= 0")
    if np.max(np.linalg.eigvals(pl.A0).real) >= 0:
        raise ValueError("the nominal closed loop is not stable: μ analysis needs a stable M")
    n = pl.A0.shape[0]
    P = 1j * w[:, None, None] * np.eye(n) - pl.A0
    return pl.V @ np.linalg.solve(P, np.broadcast_to(pl.U.astype(complex), (w.size, *pl.U.shape)))
