"""The paper's printed numbers, transcribed: Table 2, the Sec. V claims, the errata.

This module holds data only; judging the computation against it is
:mod:`balloonlqr.studies.claims`'s job.

Values are transcribed from Table 2 and Sec. V of White & Etter as decoded in
``shared/paper/README.md`` (the OCR reordered the first gain row of Table 2).

Sign convention
---------------
Table 2 prints a gain matrix G whose every entry has the opposite sign to the
law ``v = -G x`` of Eq. (43): used that way, the printed gains give an
unstable closed loop, while ``v = +G x`` reproduces the printed closed-loop
eigenvalues.  This package reports ``K`` with ``v = -K x`` throughout, so
``K = -G_printed``.  :func:`table2_gain` returns the printed G;
:func:`table2_K` converts it to the package convention.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "PRINTED_SIGN",
    "TABLE2",
    "SEC5",
    "table2_gain",
    "table2_K",
    "table2_eigenvalues",
    "RECONSTRUCTED_PLANT",
    "printed_decimals",
    "ERRATA",
]

#: ``G_printed = PRINTED_SIGN * K`` for K in the convention v = -K x.
PRINTED_SIGN = -1.0

#: Table 2, as printed (gains are the paper's G; the weights as the integers it prints).  Columns follow Eq. (40)
#: ``[E_θ̇, θ̈, E_ψ, Ė_ψ, ψ̈, d/dt(i_W), d/dt(i_D)]`` for the MIMO loop and
#: Eq. (39) ``[E_ψ, Ė_ψ, ψ̈, d/dt(i_D)]`` for the decoupler-only loop.  Rows
#: of the MIMO gains are ``[u̇_W, u̇_D]``.
TABLE2 = {
    "mimo": {
        "Q_diag": [1, 0, 50, 1000, 0],
        "R_diag": [1, 10],
        "G_continuous": [
            [0.4931, -0.8570, -6.1516, -68.8725, 294.7756, 0.0, 0.0],
            [-0.2751, 3.8795, -1.1026, -25.8651, 308.4734, 0.0, 0.0],
        ],
        "G_discrete": [
            [0.48, -0.88, -5.97, -67.03, 287.56, 0.0, 0.0],
            [-0.27, 3.86, -1.09, -25.67, 307.19, 0.0, 0.0],
        ],
        "dt": 0.10,
        "open_loop_eigenvalues": [0.0, 0.0, 0.0, -0.0063, -0.0001],
        "closed_loop_eigenvalues": [
            complex(-0.2547, 0.2616),
            complex(-0.2547, -0.2616),
            complex(-0.0577, 0.0769),
            complex(-0.0577, -0.0769),
            -0.1112,
        ],
    },
    "siso": {
        "Q_diag": [2, 20, 0],
        "R_diag": [1],
        "G_continuous": [[-1.4142, -32.2130, 359.6423, 0.0]],
        "G_discrete": [[-1.40, -32.00, 358.04, 0.0]],
        "dt": 0.10,
        "open_loop_eigenvalues": [0.0, 0.0, -0.00008014],
        "closed_loop_eigenvalues": [
            -0.0878,
            complex(-0.0456, 0.0770),
            complex(-0.0456, -0.0770),
        ],
    },
}

#: Quantitative claims of Sec. V (used by the robustness and time-response chapters).
SEC5 = {
    "min_sv_return_difference_db": -0.9,
    "gain_margin_db": (-5.0, 20.0),
    "phase_margin_deg": 53.0,
    "fig7_speed_axis_rpm": (65.0, 70.1),
    "flywheel_rpm": 60.0,
    "command_deg": 10.0,
}

def _loop(loop):
    try:
        return TABLE2[loop]
    except KeyError:
        raise ValueError(f"Table 2 covers loops {tuple(TABLE2)}, got {loop!r}") from None


def table2_gain(loop: str, kind: str = "continuous", *, motor_states: bool = False) -> np.ndarray:
    """Table 2 gains exactly as printed (the paper's sign).

    Parameters
    ----------
    loop : {"mimo", "siso"}
    kind : {"continuous", "discrete"}
    motor_states : bool
        Keep the printed zero gains on the motor-current-rate states.

    Examples
    --------
    >>> table2_gain("siso").tolist()
    [[-1.4142, -32.213, 359.6423]]
    >>> table2_gain("mimo", "discrete", motor_states=True).shape
    (2, 7)
    """
    if kind not in ("continuous", "discrete"):
        raise ValueError(f"kind must be 'continuous' or 'discrete', got {kind!r}")
    G = np.array(_loop(loop)[f"G_{kind}"], dtype=float)
    if not motor_states:
        n_motor = 2 if loop == "mimo" else 1
        G = G[:, :-n_motor]
    return G


def table2_K(loop: str, kind: str = "continuous", *, motor_states: bool = False) -> np.ndarray:
    """Table 2 gains in this package's convention, ``v = -K x`` of Eq. (43) (``K = -G``).

    Examples
    --------
    >>> table2_K("siso").tolist()
    [[1.4142, 32.213, -359.6423]]
    """
    return PRINTED_SIGN * table2_gain(loop, kind, motor_states=motor_states)


def table2_eigenvalues(loop: str, which: str = "closed") -> np.ndarray:
    """Printed open- or closed-loop s-plane eigenvalues (motor dynamics omitted).

    Examples
    --------
    >>> table2_eigenvalues("siso", "open").real.tolist()
    [0.0, 0.0, -8.014e-05]
    """
    if which not in ("open", "closed"):
        raise ValueError(f"which must be 'open' or 'closed', got {which!r}")
    return np.array(_loop(loop)[f"{which}_loop_eigenvalues"], dtype=complex)


#: Parameter values with which the computation reproduces every printed digit
#: of Table 2 (found in the Table 2 chapter): ``g = 32.2`` — implied by the
#: printed open-loop eigenvalue ``-gμ_D/I_G = -0.00008014`` — and a decoupler
#: motor constant of 0.3105 lbf·ft/A, which Table 1 prints rounded as 0.31.
RECONSTRUCTED_PLANT = {"g": 32.2, "K_D": 0.3105}


def printed_decimals(x: float) -> int:
    """Decimals of an eigenvalue as printed in Table 2: 4, or 8 for -0.00008014.

    Examples
    --------
    >>> printed_decimals(-0.2547), printed_decimals(-0.00008014)
    (4, 8)
    """
    return 8 if x != 0 and abs(x) < 1e-4 else 4


#: Differences between the printed paper and what its equations and numbers
#: require, with the tests that show each (``path::name``, several joined by ``"; "``).
ERRATA = [
    {"location": "Table 2, gains", "printed": "G with the signs shown",
     "should_read": "every sign reversed for v = -Gx of Eq. (43)",
     "evidence": "tests/test_synthesis.py::test_printed_sign_is_opposite_to_eq43"},
    {"location": "Table 2, first gain row", "printed": "entries in a scrambled order (OCR)",
     "should_read": "0.4931, -0.8570, -6.1516, -68.8725, 294.7756, 0, 0",
     "evidence": "tests/test_synthesis.py::test_table2_continuous_gains_within_half_percent"},
    {"location": "Table 1, K_D; Table 2", "printed": "K_D = 0.31 lbf·ft/A, g = 32.174 implied",
     "should_read": "Table 2 was computed with g = 32.2 and K_D ≈ 0.3105",
     "evidence": "tests/test_synthesis.py::test_reconstructed_plant_matches_every_printed_digit"},
    {"location": "Eq. (13)", "printed": "-k_D (1/I_G + 1/I_D) T_D",
     "should_read": "-(1/I_G + 1/I_D) T_D",
     "evidence": "tests/test_dynamics.py::test_errata_eq13_no_kD_on_TD"},
    {"location": "Eq. (17)", "printed": "k_GRH", "should_read": "k_GBH",
     "evidence": "tests/test_dynamics.py::test_relative_form_equals_eqs_6_to_10"},
    {"location": "Eq. (24)", "printed": "-(1/I_D + 1/I_G) δ̇",
     "should_read": "-μ_D (1/I_D + 1/I_G) δ̇",
     "evidence": "tests/test_dynamics.py::test_errata_eq24_mu_D_on_deltadot"},
    {"location": "Eqs. (26), (28)", "printed": "lines of the two equations interleaved",
     "should_read": "β̈ = -k_GBH(1/I_BH + 1/I_G)β + (μ_D/I_G)δ̇ + (μ_W/I_G)ψ̇ - (μ_W/I_G)θ̇ + (1/I_G)T_D + (1/I_G)T_W",
     "evidence": "tests/test_dynamics.py::test_eq26_deinterleaved_matches_derivation"},
    {"location": "Eq. (28)", "printed": "ψ̇ = ...", "should_read": "ψ̈ = ...",
     "evidence": "tests/test_dynamics.py::test_errata_eq28_is_psi_double_dot"},
    {"location": "Eq. (40), state vector", "printed": "[E_θ, θ̇, E_ψ, Ė_ψ, ψ̇, …]",
     "should_read": "[E_θ̇, θ̈, E_ψ, Ė_ψ, ψ̈, d/dt(i_W), d/dt(i_D)]",
     "evidence": "tests/test_dynamics.py::test_rigid_limit_is_the_design_model_eq40; "
                 "tests/test_synthesis.py::test_table2_continuous_gains_within_half_percent"},
    {"location": "Eq. (40), Bᵀ", "printed": "1/L_Z", "should_read": "1/L_D",
     "evidence": "tests/test_models.py::test_eq40_entries"},
    {"location": "Sec. V, gain margin", "printed": "(-5, +20) dB from a minimum of -0.9 dB",
     "should_read": "Ref. 9's formula gives (-5.6, +20.1) dB from -0.9 dB",
     "evidence": "tests/test_robustness.py::test_lehtomaki_formulas"},
]
