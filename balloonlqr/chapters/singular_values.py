"""Chapter 04, singular-value robustness (Secs. IV–V, Figs. 9–10): the parameters and the results record.

The notebook builds the loops (:mod:`balloonlqr.design.loops`), computes their singular values,
margins and Eq. (46) tests (:mod:`balloonlqr.design.robustness`, Eqs. (44)-(51)), the stability
maps and μ (:mod:`balloonlqr.design.stability`), and shows them
(:mod:`balloonlqr.book.pages.singular_values`); what is here is what it may change, the variation
cases it tries, and what it saves.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import ClassVar

import numpy as np

from ..book import report, results
from ..design import loops, robustness as rb, stability, study, synthesis
from ..model import paper
from ..model.params import BalloonParams
from ..limits import costs
from .base import WeightParams, check_plant, param, plant_params
from ..limits.bounds import Size, Sizes, check_design_models

__all__ = ["Params", "plant_params", "p_cases", "variation_cases", "REVIEW_POINTS", "record", "save"]

#: The Sec. V P cases (relative variations), the defaults of the Fig. 10 test.
_MIMO_P, _SISO_P = study.CASES["mimo"]["P"], study.CASES["siso"]["P"]

#: Two variations a review asked about, ``(δ_f, δ_k)``: tried on every loop of the stability maps.
REVIEW_POINTS = ((1.0, -0.8), (0.0, -0.9))

#: Fewest frequencies per decade for which the refinement of the μ peak
#: (:func:`balloonlqr.design.stability.mu_peak`) finds it.
MU_MIN_POINTS_PER_DECADE = 5

#: The grid sizes and their bounds (:func:`balloonlqr.limits.costs.singular_values`); the stride and the
#: frequency range set their cost too.
SIZES = Sizes(costs.singular_values, (Size("n_omega"), Size("map_friction", "points", index=2),
                                      Size("map_motor_constant", "points", index=2), Size("mu_points_per_decade")),
              costs=("eq46_map_stride", "omega_min", "omega_max"))


def _named(check):
    """A validator ``(name, value)`` from a domain check of one value: its refusal prefixed ``name = value:``."""
    def validator(name, value):
        try:
            check(value)
        except ValueError as exc:
            raise ValueError(f"{name} = {value!r}: {exc}") from None
    return validator


def _variation(parameter: str):
    """The validator of a relative change of a motor parameter, as :meth:`BalloonParams.varied` takes it."""
    return _named(lambda value: BalloonParams().varied(**{parameter: value}))


def _rule(ok, text: str):
    """A validator refusing a value for which ``ok(value)`` is false, saying ``text``."""
    def validator(name, value):
        if not ok(value):
            raise ValueError(f"{name} = {value!r}: {text}")
    return validator


@dataclass(frozen=True)
class Params(WeightParams):
    """The singular-value chapter's parameters."""

    stem: ClassVar[str] = "04_singular_values"
    omega_min: float = param(1e-4, "lowest frequency of the grid", unit="rad/s")
    omega_max: float = param(1e3, "highest frequency of the grid", unit="rad/s")
    n_omega: int = param(4000, "number of log-spaced frequencies", limit=SIZES.note("n_omega"))
    loop_model: str = param("motor", 'loop for Figs. 9-10: "design", "motor" or "design_gains_on_motor"',
                            check=_named(loops.check_loop_model))
    friction_variation: float = param(
        _MIMO_P.friction, "relative change of the friction coefficients for Fig. 10 (paper's P case: +100 %)",
        check=_variation("friction"))
    motor_constant_variation: float = param(
        _MIMO_P.motor_constant, "relative change of the motor constants for Fig. 10 (P case: -50 %)",
        check=_variation("motor_constant"))
    siso_motor_constant_variation: float = param(
        _SISO_P.motor_constant, "decoupler motor constant change of the decoupler-only P case",
        check=_variation("motor_constant"))
    map_friction: list[float] = param(
        [-1.0, 4.0, 51], "friction variations of the stability maps: [start, stop, points]",
        check=partial(stability.check_grid, lower=-1.0, closed=True), limit=SIZES.note("map_friction[2]"))
    map_motor_constant: list[float] = param(
        [-0.99, 2.01, 61], "motor-constant variations of the stability maps: [start, stop, points]",
        check=partial(stability.check_grid, lower=-1.0, closed=False), limit=SIZES.note("map_motor_constant[2]"))
    eq46_map_stride: int = param(5, "Eq. (46) is tested at every n-th point of each map axis (a test costs 100x "
                                 "an eigensolve)", check=_rule(lambda v: v >= 1, "must be an integer >= 1"))
    mu_points_per_decade: int = param(
        10, "frequencies per decade of the μ bound (its peak is then refined)", limit=SIZES.note("mu_points_per_decade"),
        check=_rule(lambda v: v >= MU_MIN_POINTS_PER_DECADE, f"at least {MU_MIN_POINTS_PER_DECADE} frequencies per "
                    "decade are needed for the refinement of the μ peak to find it"))
    mu_complex_fraction: float = param(
        stability.MU_COMPLEX_FRACTION, "complex part of each real parameter in the μ bound; 0: purely real "
        "(misses peaks)", check=_rule(lambda v: 0 <= v <= 1, "must be in [0, 1] (0: purely real blocks, whose "
                                      "peak a frequency grid misses)"))
    plant: dict = param({}, "overrides of Table 1 values by field name, e.g. {g: 32.2}", check=check_plant)

    def validate(self) -> None:
        rb.check_frequency_grid(self.omega_min, self.omega_max, self.n_omega)
        SIZES.check(self)
        params = plant_params(self)
        synthesis.check_loop_weights(params, self.weights)
        check_design_models(params, self.plant, self.weights, motor=(True,))


def p_cases(P: Params, params: BalloonParams) -> dict:
    """The off-nominal plant of each loop's Eq. (46) test: the MIMO P case (``friction_variation``,
    ``motor_constant_variation``), the decoupler-only one (``siso_motor_constant_variation`` on the
    decoupler motor), none for elevation."""
    return {"mimo": params.varied(friction=P.friction_variation, motor_constant=P.motor_constant_variation),
            "siso": params.varied(motor_constant=P.siso_motor_constant_variation, motors=_SISO_P.motors),
            "elevation": None}


def variation_cases(P: Params, params: BalloonParams) -> dict:
    """The MIMO P case, its two changes one at a time, the motor change with the back-emf, and the M case."""
    f, k = P.friction_variation, P.motor_constant_variation
    return {
        "P: both": params.varied(friction=f, motor_constant=k),
        "friction only": params.varied(friction=f),
        "motor constants only": params.varied(motor_constant=k),
        "motor and back-emf constants": params.varied(motor_constant=k, back_emf=k),
        "M: friction −100 %, motor +50 %": study.case_params(params, "mimo", "M"),
    }


def record(P: Params, params: BalloonParams, analyses: dict, variation_tests: dict, disks: dict, boxes: dict,
           maps: dict, eq46: dict) -> dict:
    """The results record of ``04_singular_values.json``.

    ``analyses`` is ``{loop: {loop_model: loops.analyse(...)}}``; ``variation_tests``
    ``{case: {loop_model: RobustnessTest}}``; ``disks``, ``boxes``, ``maps`` and ``eq46`` are keyed by
    ``(loop, loop_model)`` (:func:`~balloonlqr.design.loops.disk_margins`,
    :func:`~balloonlqr.design.stability.certified_boxes`, ``stability_map``, ``eq46_map``).
    """
    key = ("mimo", P.loop_model)
    fr, mk = stability.variation_grid(P.map_friction, P.map_motor_constant)
    stride = slice(None, None, P.eq46_map_stride)
    lam = float(stability.max_real_eigenvalue(boxes[key]["parametric"], P.friction_variation,
                                              P.motor_constant_variation))
    b, disk = boxes[key], disks[key]
    return {
        **loops.summary(analyses["mimo"][P.loop_model], P.loop_model),
        "disk_gain_margin_db": disk["gain_margin_db"],
        "disk_phase_margin_deg": disk["phase_margin_deg"],
        "variation": {"friction": P.friction_variation, "motor_constant": P.motor_constant_variation},
        "all_loop_models": {m: loops.summary(r, m) for m, r in analyses["mimo"].items()},
        "siso": {m: loops.summary(r, m) for m, r in analyses["siso"].items()},
        "siso_disk_margins": disks[("siso", P.loop_model)],
        "elevation": {m: loops.summary(r, m) for m, r in analyses["elevation"].items()},
        "one_at_a_time_min_gap_db": {name: {m: t.min_gap_db for m, t in tests.items()}
                                     for name, tests in variation_tests.items()},
        "perturbed_closed_loop_stable": lam < 0,
        "perturbed_max_real_eigenvalue": lam,
        "stability_map": {"friction_variation": fr[stride].tolist(), "motor_constant_variation": mk[stride].tolist(),
                          "max_real_eigenvalue": maps[key][stride, stride].tolist(),
                          "eq46_passed": (np.asarray(eq46[key]) > 0).tolist()},
        "mu": {"peak_upper_bound": report.round_sig(b["peak_upper_bound"], 4), "k_mu": b["k_mu"],
               "k_eq46": b["k_eq46"], "k_exact": b["k_exact"], "k_exact_independent": b["k_exact_independent"],
               "bisection_tol": stability.BISECTION_TOL, "complex_fraction": P.mu_complex_fraction},
        "paper": {"min_sv_return_difference_db": paper.SEC5["min_sv_return_difference_db"],
                  "gain_margin_db": list(paper.SEC5["gain_margin_db"]),
                  "phase_margin_deg": paper.SEC5["phase_margin_deg"]},
        "parameters": {"notebook": P.record(), "plant": params.as_dict()},
    }


def save(P: Params, out: dict, directory=".") -> None:
    """Write ``04_singular_values.json`` (the :func:`record`) and say whether the Eq. (46) test passed."""
    path = results.save(P.stem, out, directory)
    print(f"wrote {path.name}: robustness test {'passed' if out['robustness_test_passed'] else 'FAILED'}, "
          f"min gap {out['min_gap_db']:.3f} dB")
