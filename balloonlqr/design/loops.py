"""The loops of the singular-value chapter: which model, which gain, and their analysis.

Each loop of Eqs. (38)-(40) (MIMO, decoupler-only, elevation) is built in one
of three ways, :data:`LOOP_MODELS`, as a :class:`LoopTransfer`: the plant
``(A, B)`` and the LQR gain K whose loop transfer matrix, broken at the plant
input, is ``L(s) = K (sI - A)⁻¹ B``.  :func:`analyse` applies the
Sec. IV analysis of :mod:`balloonlqr.design.robustness` to it (Eqs. (44)-(46),
(51), the margins of Lehtomaki et al.), :func:`analyse_models` to the loop
built each way, :func:`disk_margins` the modern disk margins, and
:func:`summary` gives the results-JSON scalars.

A loop transfer is called ``transfer`` here, never ``lp``: the closed loops of
the simulations are another thing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import design_models as models
from . import robustness as rb, synthesis
from .. import lazy

ct = lazy.module("control")  # executed at first use (balloonlqr.lazy)

__all__ = [
    "LOOP_MODELS",
    "LoopTransfer",
    "check_loop_model",
    "build_loop",
    "analyse",
    "analyse_models",
    "disk_margins",
    "summary",
    "voltage_input",
    "without_back_emf",
    "input_units_chain",
]


#: Loop models compared in the singular-value chapter.
#:
#: ``"design"``: the motor-free design model with its own LQR gains (Table 2);
#: ``"motor"``: the model with motor dynamics (Eqs. (38)-(40) as printed) with
#: its own LQR gains (zero weight on the motor states); ``"design_gains_on_motor"``:
#: the Table 2 gains, with zero gain on the motor states, applied to the model
#: with motor dynamics.
LOOP_MODELS = ("design", "motor", "design_gains_on_motor")


@dataclass(frozen=True)
class LoopTransfer:
    """The loop ``L(s) = K (sI - A)⁻¹ B`` of a state-feedback design, broken at the plant input.

    Attributes
    ----------
    loop : {"mimo", "siso", "elevation"}
        Which loop of Eqs. (38)-(40).
    loop_model : str
        How it was built, one of :data:`LOOP_MODELS`.
    A, B : ndarray (n, n), (n, m)
        The plant of the loop model.
    K : ndarray (m, n)
        The LQR gain, ``v = -K x``.
    states, inputs : tuple of str
        Labels of the plant's states and inputs.
    """

    loop: str
    loop_model: str
    A: np.ndarray
    B: np.ndarray
    K: np.ndarray
    states: tuple
    inputs: tuple


def check_loop_model(loop_model: str) -> str:
    """Return ``loop_model`` if it is one of :data:`LOOP_MODELS`, else raise ValueError naming it.

    Examples
    --------
    >>> check_loop_model("motor")
    'motor'
    >>> check_loop_model("rigid")
    Traceback (most recent call last):
    ...
    ValueError: loop_model must be one of ('design', 'motor', 'design_gains_on_motor'), got 'rigid'
    """
    if loop_model not in LOOP_MODELS:
        raise ValueError(f"loop_model must be one of {LOOP_MODELS}, got {loop_model!r}")
    return loop_model


def build_loop(loop: str, loop_model: str, params, Q_diag, R_diag) -> LoopTransfer:
    """Plant and gain of one of :data:`LOOP_MODELS` for a loop of Eqs. (38)-(40).

    Parameters
    ----------
    loop : {"mimo", "siso", "elevation"}
    loop_model : one of :data:`LOOP_MODELS`
    params : BalloonParams
        Plant parameters, for the plant and for the LQR design.
    Q_diag, R_diag : sequence of float
        LQR weights on the motor-free states (the motor states get zero weight).

    Returns
    -------
    LoopTransfer

    Examples
    --------
    The decoupler-only loop on its motor-free model (Eq. (39) without the
    motor) and on the model with the motor, whose gain then acts on the
    voltage rate:

    >>> from balloonlqr.model.params import BalloonParams
    >>> from balloonlqr.design import study
    >>> free = build_loop("siso", "design", BalloonParams(), *study.weights("siso"))
    >>> free.states, free.inputs, free.K.shape
    (('E_psi', 'E_psidot', 'psiddot'), ('di_D',), (1, 3))
    >>> build_loop("siso", "design_gains_on_motor", BalloonParams(), *study.weights("siso")).K[0, -1]
    np.float64(0.0)
    """
    check_loop_model(loop_model)
    free = models.design_model(loop, params, motor=False)
    full = models.design_model(loop, params, motor=True)
    n, nf = free.nstates, full.nstates
    if loop_model == "design":
        K, _, _ = synthesis.lqr(free, Q_diag, R_diag)
        sys_ = free
    else:
        sys_ = full
        if loop_model == "motor":
            K, _, _ = synthesis.padded_lqr(full, synthesis.as_weight("Q", Q_diag, n), R_diag)
        else:
            K5, _, _ = synthesis.lqr(free, Q_diag, R_diag)
            K = np.hstack([K5, np.zeros((K5.shape[0], nf - n))])
    return LoopTransfer(loop, loop_model, np.asarray(sys_.A), np.asarray(sys_.B), np.asarray(K),
                        tuple(sys_.state_labels), tuple(sys_.input_labels))


def analyse(transfer: LoopTransfer, omega, perturbed_params=None) -> dict:
    """Singular values (Eqs. (44)-(45)), margins and (optionally) the Eq. (46) test for one loop.

    Parameters
    ----------
    transfer : LoopTransfer
        From :func:`build_loop`.
    omega : array_like
        Frequency grid, rad/s.
    perturbed_params : BalloonParams, optional
        Off-nominal plant for the error model of Eq. (51); the gain stays
        the nominal one.

    Returns
    -------
    dict
        ``omega``, ``sv_return_difference``, ``sv_inverse_return_difference``,
        ``min_sv``, ``omega_at_min``, ``margins``
        (:class:`~balloonlqr.design.robustness.Margins`) and, with ``perturbed_params``,
        ``sv_error`` and ``test`` (:class:`~balloonlqr.design.robustness.RobustnessTest`).

    Examples
    --------
    A scalar-R LQR loop keeps ``σ(1 + L) >= 1`` (s = 1: -6 dB and 60°), and the
    decoupler-only P case of Sec. V passes the test of Eq. (46):

    >>> from balloonlqr.model.params import BalloonParams
    >>> from balloonlqr.design import study
    >>> p = BalloonParams()
    >>> transfer = build_loop("siso", "design", p, *study.weights("siso"))
    >>> r = analyse(transfer, rb.frequency_grid(1e-3, 1e3, 301), study.case_params(p, "siso", "P"))
    >>> round(r["min_sv"], 9), round(r["margins"].phase_margin_deg, 6), r["test"].passed
    (1.0, 60.0, True)
    """
    w = rb.check_omega(omega)
    L = rb.loop_response(transfer.A, transfer.B, transfer.K, w)
    sv_rd = rb.return_difference_sv(L)
    sv_T = rb.inverse_return_difference_sv(L)
    smin, wmin = rb.min_singular_value(sv_rd, w)
    out = {
        "omega": w,
        "sv_return_difference": sv_rd,
        "sv_inverse_return_difference": sv_T,
        "min_sv": smin,
        "omega_at_min": wmin,
        "margins": rb.lehtomaki_margins(smin),
    }
    if perturbed_params is not None:
        A, B = transfer.A, transfer.B
        star = models.design_model(transfer.loop, perturbed_params, motor=transfer.loop_model != "design")
        sv_Lp = rb.singular_values(rb.multiplicative_error(A, B, transfer.K, A - star.A, B - star.B, w))
        out["sv_error"] = sv_Lp
        out["test"] = rb.robustness_test(sv_T, sv_Lp, w)
    return out


def analyse_models(loop: str, params, Q_diag, R_diag, omega, perturbed_params=None) -> dict:
    """:func:`analyse` of one loop built each way of :data:`LOOP_MODELS`.

    Parameters
    ----------
    loop : {"mimo", "siso", "elevation"}
    params : BalloonParams
        The nominal plant, for the plants and the gains.
    Q_diag, R_diag : sequence of float
        LQR weights on the motor-free states, as for :func:`build_loop`.
    omega : array_like
        Frequency grid, rad/s.
    perturbed_params : BalloonParams, optional
        The off-nominal plant of the Eq. (46) test.

    Returns
    -------
    dict
        ``{loop_model: analyse(...)}`` in the order of :data:`LOOP_MODELS`.

    Examples
    --------
    >>> from balloonlqr.model.params import BalloonParams
    >>> from balloonlqr.design import study
    >>> r = analyse_models("elevation", BalloonParams(), *study.weights("elevation"), [0.1, 1.0, 10.0])
    >>> list(r)
    ['design', 'motor', 'design_gains_on_motor']
    """
    return {m: analyse(build_loop(loop, m, params, Q_diag, R_diag), omega, perturbed_params)
            for m in LOOP_MODELS}


def disk_margins(transfer: LoopTransfer, omega, skew: float = 0.0) -> dict:
    """Disk margins of the loop broken at the plant input, via :func:`control.disk_margins`.

    A less conservative, modern companion to
    :func:`~balloonlqr.design.robustness.lehtomaki_margins`: the disk of
    simultaneous gain and phase changes, in every loop at once, that the loop
    tolerates.  ``skew = 0`` is the balanced disk; ``skew = +1``
    uses the sensitivity and, for one loop, equals the σ-based margins.
    MIMO loops need slycot (a structured singular value).

    Returns
    -------
    dict
        ``alpha`` (disk size), ``gain_margin_db`` as ``[low, high]`` and
        ``phase_margin_deg``, ``skew``, ``control_gain_margin_db`` (python-control's).

    Examples
    --------
    For one loop, skew +1 gives the σ-based margins (:func:`analyse`):

    >>> from balloonlqr.model.params import BalloonParams
    >>> from balloonlqr.design import study
    >>> transfer = build_loop("siso", "design", BalloonParams(), *study.weights("siso"))
    >>> d = disk_margins(transfer, rb.frequency_grid(1e-3, 1e3, 301), skew=1.0)
    >>> round(d["alpha"], 6), round(d["gain_margin_db"][0], 2), round(d["phase_margin_deg"], 4)
    (1.0, -6.02, 60.0)
    """
    w = rb.check_omega(omega)
    alpha, dgm, dpm = ct.disk_margins(ct.ss(transfer.A, transfer.B, transfer.K, 0), w, skew=skew)
    alpha, dgm, dpm = float(alpha), float(dgm), float(dpm)
    # gain interval of the disk: [(1 - a(1-σ)/2) / (1 + a(1+σ)/2), (1 + a(1-σ)/2) / (1 - a(1+σ)/2)]
    lo = (1 - alpha * (1 - skew) / 2) / (1 + alpha * (1 + skew) / 2)
    den = 1 - alpha * (1 + skew) / 2
    hi = (1 + alpha * (1 - skew) / 2) / den if den > 0 else np.inf
    return {"alpha": alpha, "skew": float(skew),
            "gain_margin_db": [float(rb.db(lo)), float(rb.db(hi)) if np.isfinite(hi) else np.inf],
            "phase_margin_deg": dpm, "control_gain_margin_db": dgm}


def summary(result: dict, loop_model: str) -> dict:
    """The scalar results of :func:`analyse`, under the results-JSON key names.

    Examples
    --------
    >>> from balloonlqr.model.params import BalloonParams
    >>> from balloonlqr.design import study
    >>> transfer = build_loop("siso", "design", BalloonParams(), *study.weights("siso"))
    >>> s = summary(analyse(transfer, [0.01, 0.1, 1.0]), "design")
    >>> list(s)[:4]
    ['loop_model', 'min_sv_return_difference', 'min_sv_return_difference_db', 'omega_at_min_rad_s']
    """
    m = result["margins"]
    out = {
        "loop_model": loop_model,
        "min_sv_return_difference": result["min_sv"],
        "min_sv_return_difference_db": float(rb.db(result["min_sv"])),
        "omega_at_min_rad_s": result["omega_at_min"],
        "gain_margin_db": list(m.gain_margin_db),
        "phase_margin_deg": m.phase_margin_deg,
    }
    if "test" in result:
        out.update({
            "robustness_test_passed": result["test"].passed,
            "min_gap_db": result["test"].min_gap_db,
            "omega_at_min_gap_rad_s": result["test"].omega_at_min_gap,
        })
    return out


def voltage_input(transfer: LoopTransfer, params) -> LoopTransfer:
    """A motor-free loop with its inputs in volts per second: ``D L D⁻¹``, ``D = diag(R)``.

    The motor-free models take the current rates ``d/dt(i)`` (A/s) as inputs.
    Without inductance and back-emf a motor's current rate is its voltage rate
    over its resistance, so the same closed loop broken at the voltage rates
    has ``L_V = D L D⁻¹`` with ``D`` the winding resistances: gain ``D K``,
    input matrix ``B D⁻¹``.  The closed loop (and det(I + L)) is unchanged; the
    singular values of ``I + L`` are not, since they depend on the input units.

    Examples
    --------
    >>> from balloonlqr.model.params import BalloonParams
    >>> from balloonlqr.design import study
    >>> p = BalloonParams()
    >>> amps = build_loop("siso", "design", p, *study.weights("siso"))
    >>> volts = voltage_input(amps, p)
    >>> volts.inputs, bool(np.allclose(volts.B @ volts.K, amps.B @ amps.K))
    (('du_D',), True)
    """
    if transfer.loop_model != "design":
        raise ValueError(f"voltage_input needs a motor-free ('design') loop, got {transfer.loop_model!r}")
    motors = {"mimo": ("W", "D"), "siso": ("D",), "elevation": ("E",)}[transfer.loop]
    D = np.diag([getattr(params, f"R_{m}") for m in motors])
    return LoopTransfer(transfer.loop, "design", transfer.A, transfer.B @ np.linalg.inv(D), D @ transfer.K,
                        transfer.states, tuple(i.replace("di_", "du_") for i in transfer.inputs))


def without_back_emf(transfer: LoopTransfer) -> LoopTransfer:
    """The loop with the back-emf terms of Eq. (31) removed from a motor plant.

    In the models with motor dynamics the only entries of the current-rate rows
    that multiply mechanical states are ``∓K_b/L``; they are set to zero, which
    leaves the ``L/R`` lag of each winding.

    Examples
    --------
    >>> from balloonlqr.model.params import BalloonParams
    >>> from balloonlqr.design import study
    >>> motor = build_loop("siso", "motor", BalloonParams(), *study.weights("siso"))
    >>> lag = without_back_emf(motor)
    >>> bool(motor.A[3, 2] != 0), float(lag.A[3, 2]), bool(lag.A[3, 3] == motor.A[3, 3])
    (True, 0.0, True)
    """
    if transfer.loop_model == "design":
        raise ValueError("without_back_emf needs a loop with motor dynamics")
    n = sum(not s.startswith("di_") for s in transfer.states)
    A = transfer.A.copy()
    A[n:, :n] = 0.0
    return LoopTransfer(transfer.loop, transfer.loop_model, A, transfer.B, transfer.K, transfer.states,
                        transfer.inputs)


def input_units_chain(params, Q_diag, R_diag, omega, loop: str = "mimo") -> list[dict]:
    """min σ(I + L) for a chain of loop variants, from the motor-free loop to the motor loops.

    Each row changes one thing from an earlier one:

    1. ``design``: motor-free plant, Table 2 gain, inputs in A/s;
    2. the same closed loop, inputs in V/s (:func:`voltage_input`);
    3. the motor plant without back-emf (:func:`without_back_emf`), gain ``[R K, 0]``: adds the L/R lag;
    4. the full motor plant, gain ``[R K, 0]``: adds the back-emf;
    5. the motor plant without back-emf, gain ``[K, 0]`` (Table 2's numbers applied to the voltage
       rates: the current-rate gain divided by R);
    6. ``design_gains_on_motor``: the full motor plant, gain ``[K, 0]``;
    7. ``motor``: the full motor plant with its own LQR gain.

    Returns
    -------
    list of dict
        ``variant``, ``description``, ``min_sv_db``, ``omega_at_min`` and
        ``max_real_closed_loop`` (the largest real part of the closed-loop
        eigenvalues) per row.

    Examples
    --------
    The change of input units alone leaves the closed loop as it is:

    >>> from balloonlqr.model.params import BalloonParams
    >>> from balloonlqr.design import study
    >>> rows = input_units_chain(BalloonParams(), *study.weights("mimo"), rb.frequency_grid(1e-3, 1e2, 251))
    >>> [r["variant"] for r in rows][:2]
    ['design', 'design, V/s']
    >>> bool(abs(rows[0]["max_real_closed_loop"] - rows[1]["max_real_closed_loop"]) < 1e-12)
    True
    """
    design = build_loop(loop, "design", params, Q_diag, R_diag)
    on_motor = build_loop(loop, "design_gains_on_motor", params, Q_diag, R_diag)
    volts = voltage_input(design, params)
    pad = np.zeros((design.K.shape[0], on_motor.K.shape[1] - design.K.shape[1]))
    scaled = LoopTransfer(loop, "design_gains_on_motor", on_motor.A, on_motor.B,
                          np.hstack([volts.K, pad]), on_motor.states, on_motor.inputs)
    rows = [
        ("design", "motor-free plant, Table 2 gain K, inputs in A/s", design),
        ("design, V/s", "the same closed loop broken at the voltage rates: D L D⁻¹, D = diag(R)", volts),
        ("+ L/R lag", "motor plant without back-emf, gain [D K, 0]", without_back_emf(scaled)),
        ("+ back-emf", "full motor plant, gain [D K, 0]", scaled),
        ("K on V/s, lag only", "motor plant without back-emf, gain [K, 0]", without_back_emf(on_motor)),
        ("design_gains_on_motor", "full motor plant, gain [K, 0]", on_motor),
        ("motor", "full motor plant, its own LQR gain", build_loop(loop, "motor", params, Q_diag, R_diag)),
    ]
    out = []
    for name, text, transfer in rows:
        r = analyse(transfer, omega)
        closed = transfer.A - transfer.B @ transfer.K
        out.append({"variant": name, "description": text, "min_sv_db": float(rb.db(r["min_sv"])),
                    "omega_at_min": r["omega_at_min"],
                    "max_real_closed_loop": float(np.linalg.eigvals(closed).real.max())})
    return out
