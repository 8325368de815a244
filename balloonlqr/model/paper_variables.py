"""Sec. II in the paper's variables: Eqs. (12)-(19) and (22)-(29), derived again.

The paper writes the azimuth dynamics in the relative variables ``σ = q_D - q_B``,
``δ = q_G - q_D``, ``β = q_BH - q_G``, ``ψ = q_G``, ``θ = q_W``.  This module writes its
equations out term by term as derived from the torque balances (6)-(10) of
:mod:`balloonlqr.model.dynamics`, with the corrections that the errata list, so that the
tests and :mod:`balloonlqr.model.consistency` can hold them against the absolute form.
"""

from __future__ import annotations

import numpy as np

from .dynamics import ID, IW, QB, QBH, QD, QG, QW, VG, VW
from .params import BalloonParams

__all__ = ["PAPER_STATES", "relative_accelerations", "paper_coordinates", "paper_linear_model"]

#: The azimuth state in the paper's relative variables, in the order of Eqs. (22)-(31).
PAPER_STATES = ("sigma", "sigmad", "delta", "deltad", "beta", "betad", "psi", "psid", "theta", "thetad",
                "i_W", "i_D")


def relative_accelerations(p: BalloonParams, sigma, deltad, beta, psid, thetad, T_D, T_W):
    """``σ̈, δ̈, β̈, ψ̈, θ̈`` in the paper's variables, Eqs. (12), (13), (15), (17), (19), as derived.

    Derived again from Eqs. (6)-(10) with ``σ = q_D - q_B``, ``δ = q_G - q_D``,
    ``β = q_BH - q_G``, ``ψ = q_G``, ``θ = q_W``.  Differences from the
    printed text: Eq. (13) carries no factor ``k_D`` on its ``T_D`` term;
    Eq. (17)'s ``k_GRH`` is ``k_GBH``.  Here ``I_G`` is the gondola body
    (``I_G - I_BH``) and every term carries the factor g.

    Examples
    --------
    A decoupler torque alone turns the gondola by ``-g/I_G'`` (Eq. (17)'s ``T_D`` term):

    >>> p = BalloonParams()
    >>> psi_dd = relative_accelerations(p, 0, 0, 0, 0, 0, 1.0, 0.0)[3]
    >>> bool(np.isclose(psi_dd, -p.g / p.I_G_body))
    True
    """
    g, IG = p.g, p.I_G_body
    sb, sg = np.sin(sigma), np.sin(beta)
    sigma_dd = g * (-p.k_BD * (1 / p.I_B + 1 / p.I_D) * sb + p.mu_D / p.I_D * deltad + T_D / p.I_D)
    delta_dd = g * (p.k_BD / p.I_D * sb - p.mu_D * (1 / p.I_D + 1 / IG) * deltad + p.k_GBH / IG * sg
                    - p.mu_W / IG * psid + p.mu_W / IG * thetad - (1 / IG + 1 / p.I_D) * T_D - T_W / IG)
    beta_dd = g * (p.mu_D / IG * deltad - p.k_GBH * (1 / p.I_BH + 1 / IG) * sg + p.mu_W / IG * psid
                   - p.mu_W / IG * thetad + T_W / IG + T_D / IG)
    psi_dd = g * (-p.mu_D / IG * deltad + p.k_GBH / IG * sg - p.mu_W / IG * psid + p.mu_W / IG * thetad
                  - T_D / IG - T_W / IG)
    theta_dd = g * (p.mu_W / p.I_W * psid - p.mu_W / p.I_W * thetad + T_W / p.I_W)
    return sigma_dd, delta_dd, beta_dd, psi_dd, theta_dd


def paper_coordinates() -> np.ndarray:
    """T (12×12) with ``x_paper = T x``: ``[σ, σ̇, δ, δ̇, β, β̇, ψ, ψ̇, θ, θ̇, i_W, i_D]`` (Eq. (11)).

    Examples
    --------
    The gondola turned by 0.1 rad against a still decoupler: ``δ = ψ = 0.1``.

    >>> x = np.zeros(12)
    >>> x[QG] = 0.1
    >>> (paper_coordinates() @ x)[[2, 6]].tolist()
    [0.1, 0.1]
    """
    T = np.zeros((12, 12))
    rows = {0: (QD, QB), 2: (QG, QD), 4: (QBH, QG)}
    for r, (a, b) in rows.items():
        T[r, a], T[r, b] = 1, -1
        T[r + 1, a + 5], T[r + 1, b + 5] = 1, -1
    T[6, QG] = T[7, VG] = T[8, QW] = T[9, VW] = 1
    T[10, IW] = T[11, ID] = 1
    return T


def paper_linear_model(p: BalloonParams, *, relative_emf: bool = True):
    """Eqs. (22)-(31) as derived, in the paper's variables (:data:`PAPER_STATES`).

    Written out term by term from Eqs. (23), (24), (26), (28) and (29), with
    the corrections listed in the errata: Eq. (24) carries ``μ_D`` on its
    ``δ̇`` term; Eq. (28) is the equation for ``ψ̈`` (printed "ψ̇ ="); Eq. (26)
    is the β̈ equation whose lines the print interleaves with Eq. (28).

    Returns
    -------
    A : ndarray (12, 12)
    B : ndarray (12, 2)

    Examples
    --------
    Eq. (24)'s ``δ̇`` term carries ``μ_D``:

    >>> p = BalloonParams()
    >>> A, _ = paper_linear_model(p)
    >>> bool(np.isclose(A[3, 3], -p.g * p.mu_D * (1 / p.I_D + 1 / p.I_G_body)))
    True
    """
    g, IG, ID_, IB, IBH, IW_ = p.g, p.I_G_body, p.I_D, p.I_B, p.I_BH, p.I_W
    kb, kh, mD, mW = p.k_BD, p.k_GBH, p.mu_D, p.mu_W
    S, Sd, Dd, Be, Bd, Pd, Th, Td, iW, iD = 0, 1, 3, 4, 5, 7, 8, 9, 10, 11
    A = np.zeros((12, 12))
    A[0, 1] = A[2, 3] = A[4, 5] = A[6, 7] = A[8, 9] = 1      # Eqs. (22), (25), (27), ...
    # Eq. (23)
    A[Sd, S] = -g * kb * (1 / IB + 1 / ID_)
    A[Sd, Dd] = g * mD / ID_
    A[Sd, iD] = g * p.K_D / ID_
    # Eq. (24)
    A[Dd, S] = g * kb / ID_
    A[Dd, Dd] = -g * mD * (1 / ID_ + 1 / IG)
    A[Dd, Be] = g * kh / IG
    A[Dd, Pd] = -g * mW / IG
    A[Dd, Td] = g * mW / IG
    A[Dd, iD] = -g * p.K_D * (1 / IG + 1 / ID_)
    A[Dd, iW] = -g * p.K_W / IG
    # Eq. (26)
    A[Bd, Be] = -g * kh * (1 / IBH + 1 / IG)
    A[Bd, Dd] = g * mD / IG
    A[Bd, Td] = -g * mW / IG
    A[Bd, Pd] = g * mW / IG
    A[Bd, iD] = g * p.K_D / IG
    A[Bd, iW] = g * p.K_W / IG
    # Eq. (28)
    A[Pd, Dd] = -g * mD / IG
    A[Pd, Be] = g * kh / IG
    A[Pd, Pd] = -g * mW / IG
    A[Pd, Td] = g * mW / IG
    A[Pd, iW] = -g * p.K_W / IG
    A[Pd, iD] = -g * p.K_D / IG
    # Eq. (29)
    A[Td, Pd] = g * mW / IW_
    A[Td, Td] = -g * mW / IW_
    A[Td, iW] = g * p.K_W / IW_
    # Eqs. (30)-(31): ω_D = -δ̇, ω_W = θ̇ - ψ̇ (or θ̇)
    A[iW, Td] = -p.Kb_W / p.L_W
    if relative_emf:
        A[iW, Pd] = p.Kb_W / p.L_W
    A[iW, iW] = -p.R_W / p.L_W
    A[iD, Dd] = p.Kb_D / p.L_D
    A[iD, iD] = -p.R_D / p.L_D
    B = np.zeros((12, 2))
    B[iW, 0] = 1 / p.L_W
    B[iD, 1] = 1 / p.L_D
    return A, B
