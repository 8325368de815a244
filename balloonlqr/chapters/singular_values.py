"""Chapter 04, singular-value robustness (Secs. IV–V, Figs. 9–10): margins, Eq. (46), μ.

:func:`compute` analyses the MIMO, decoupler-only and elevation loops, each built the three
ways of :data:`balloonlqr.design.loops.LOOP_MODELS`, on the chapter's frequency grid;
:class:`SingularValues` holds them and gives every table, figure and printed line of the
notebook, and the results record of ``04_singular_values.json``.  The linear algebra is
:mod:`balloonlqr.design.robustness` (Eqs. (44)–(51)), the loops :mod:`balloonlqr.design.loops`,
the stability maps and μ :mod:`balloonlqr.design.stability`; what is here is which of them the
chapter sets side by side, and how it shows them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property, partial
from typing import ClassVar

import numpy as np

from ..book import plotting, report, results
from ..design import loops, robustness as rb, stability, study, synthesis
from ..model import paper
from ..model.params import BalloonParams
from ..studies import claims
from . import costs
from .base import WeightParams, check_plant, param, plant_params
from .bounds import Size, Sizes, check_design_models
from .. import lazy

plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["Params", "SingularValues", "CertifiedLoop", "compute", "REVIEW_POINTS"]

#: The Sec. V P cases (relative variations), the defaults of the Fig. 10 test.
_MIMO_P, _SISO_P = study.CASES["mimo"]["P"], study.CASES["siso"]["P"]

#: Two variations a review asked about, ``(δ_f, δ_k)``: tried on every loop of the stability maps.
REVIEW_POINTS = ((1.0, -0.8), (0.0, -0.9))

#: How the tables name the loops.
_LOOP_NAMES = {"mimo": "MIMO", "siso": "decoupler-only", "elevation": "elevation"}

#: The certified boxes of the map figures: legend name, key of the boxes, line style.
_BOX_STYLES = (("k_exact", "k_exact", "-"), ("k_μ", "k_mu", "--"), ("k_Eq. (46)", "k_eq46", ":"))

#: Fewest frequencies per decade for which the refinement of the μ peak
#: (:func:`balloonlqr.design.stability.mu_peak`) finds it.
MU_MIN_POINTS_PER_DECADE = 5

#: The grid sizes and their bounds (:func:`balloonlqr.chapters.costs.singular_values`); the stride and the
#: frequency range set their cost too.
SIZES = Sizes(costs.singular_values, (Size("n_omega"), Size("map_friction", "points", index=2),
                                      Size("map_motor_constant", "points", index=2), Size("mu_points_per_decade")),
              costs=("eq46_map_stride", "omega_min", "omega_max"))


# -- validators: the domain checks, as ``check(name, value)`` ---------------------------------


def _named(check):
    """A validator from a domain check of one value: its refusal prefixed ``name = value:``."""
    def validator(name, value):
        try:
            check(value)
        except ValueError as exc:
            raise ValueError(f"{name} = {value!r}: {exc}") from None
    return validator


def _variation(parameter: str):
    """The validator of a relative change of a motor parameter, as :meth:`BalloonParams.varied` takes it."""
    return _named(lambda value: BalloonParams().varied(**{parameter: value}))


def _check_stride(name, value) -> None:
    """The stride of the Eq. (46) points on the stability maps: an integer >= 1."""
    if value < 1:
        raise ValueError(f"{name} = {value!r}: must be an integer >= 1")


def _check_mu_points(name, value) -> None:
    """Frequencies per decade of the μ bound: enough for :func:`~balloonlqr.design.stability.mu_peak`."""
    if value < MU_MIN_POINTS_PER_DECADE:
        raise ValueError(f"{name} = {value!r}: at least {MU_MIN_POINTS_PER_DECADE} frequencies per decade "
                         "are needed for the refinement of the μ peak to find it")


def _check_complex_fraction(name, value) -> None:
    """The complex part given to each real block of the μ bound, in [0, 1]."""
    if not 0 <= value <= 1:
        raise ValueError(f"{name} = {value!r}: must be in [0, 1] (0: purely real blocks, whose peak a "
                         "frequency grid misses)")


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
                                 "an eigensolve)", check=_check_stride)
    mu_points_per_decade: int = param(10, "frequencies per decade of the μ bound (its peak is then refined)",
                                      check=_check_mu_points, limit=SIZES.note("mu_points_per_decade"))
    mu_complex_fraction: float = param(stability.MU_COMPLEX_FRACTION, "complex part of each real parameter "
                                       "in the μ bound; 0: purely real (misses peaks)",
                                       check=_check_complex_fraction)
    plant: dict = param({}, "overrides of Table 1 values by field name, e.g. {g: 32.2}", check=check_plant)

    def validate(self) -> None:
        rb.check_frequency_grid(self.omega_min, self.omega_max, self.n_omega)
        SIZES.check(self)
        params = plant_params(self)
        synthesis.check_loop_weights(params, {loop: self.weights[loop] for loop in _LOOP_NAMES})
        check_design_models(params, self.plant, {loop: self.weights[loop] for loop in _LOOP_NAMES}, motor=(True,))



# -- the computation ------------------------------------------------------------------------


@dataclass(frozen=True)
class CertifiedLoop:
    """One loop's stability region, its Eq. (46) region and the boxes that μ, Eq. (46) and eigenvalues certify.

    Attributes
    ----------
    loop, loop_model : str
        Which loop of Eqs. (38)-(40), built how (:data:`~balloonlqr.design.loops.LOOP_MODELS`).
    transfer : LoopTransfer
        Its plant and gain.
    disk : dict
        Its balanced disk margins (:func:`~balloonlqr.design.loops.disk_margins`).
    max_real : ndarray
        Largest real closed-loop eigenvalue over the map (rows friction, columns motor constant).
    eq46_gap : ndarray
        The Eq. (46) margin in dB on every ``eq46_map_stride``-th point of each axis.
    boxes : dict
        :func:`~balloonlqr.design.stability.certified_boxes`.
    """

    loop: str
    loop_model: str
    transfer: loops.LoopTransfer
    disk: dict
    max_real: np.ndarray
    eq46_gap: np.ndarray
    boxes: dict

    @property
    def name(self) -> str:
        """The loop as the tables name it ("MIMO", "decoupler-only")."""
        return _LOOP_NAMES[self.loop]


def _variation_cases(P: Params, params: BalloonParams) -> dict:
    """The P case, its two changes one at a time, the motor change with the back-emf, and the M case."""
    f, k = P.friction_variation, P.motor_constant_variation
    return {
        "P: both": params.varied(friction=f, motor_constant=k),
        "friction only": params.varied(friction=f),
        "motor constants only": params.varied(motor_constant=k),
        "motor and back-emf constants": params.varied(motor_constant=k, back_emf=k),
        "M: friction −100 %, motor +50 %": study.case_params(params, "mimo", "M"),
    }


@dataclass
class SingularValues:
    """The analyses of the chapter, and what the notebook shows of them.

    ``mimo``, ``siso`` and ``elevation`` map each loop model to
    :func:`~balloonlqr.design.loops.analyse` on the chapter's grid, with the P case of
    the loop (none for elevation).  The rest is computed when first asked for.
    """

    P: Params
    params: BalloonParams
    omega: np.ndarray
    mimo: dict
    siso: dict
    elevation: dict
    _disk_margins: dict = field(default_factory=dict, init=False, repr=False)

    @property
    def chosen(self) -> dict:
        """The MIMO loop of Figs. 9-10 (the ``loop_model`` parameter)."""
        return self.mimo[self.P.loop_model]

    @property
    def source(self) -> str:
        """The provenance line of the chapter's tables and figures."""
        P = self.P
        return plotting.provenance(P.stem, {"loop_model": P.loop_model, "friction_variation": P.friction_variation,
                                            "motor_constant_variation": P.motor_constant_variation,
                                            "n_omega": P.n_omega})

    def _show(self, markdown: str) -> None:
        """Display a table with the provenance line."""
        report.show(markdown, self.source)

    def transfer(self, loop: str, loop_model: str) -> loops.LoopTransfer:
        """The loop ``loop`` built as ``loop_model`` with the chapter's weights."""
        return loops.build_loop(loop, loop_model, self.params, *self.P.weights[loop])

    @cached_property
    def chain(self) -> list[dict]:
        """The input-units chain of the MIMO loop (:func:`~balloonlqr.design.loops.input_units_chain`)."""
        return loops.input_units_chain(self.params, *self.P.weights["mimo"], self.omega)

    @cached_property
    def variation_tests(self) -> dict:
        """``{case: {loop_model: RobustnessTest}}`` of the MIMO loops for each of :func:`_variation_cases`."""
        transfers = {m: self.transfer("mimo", m) for m in loops.LOOP_MODELS}
        return {name: {m: loops.analyse(t, self.omega, p)["test"] for m, t in transfers.items()}
                for name, p in _variation_cases(self.P, self.params).items()}

    @cached_property
    def disks(self) -> dict:
        """Balanced disk margins of the MIMO and the decoupler-only loop (the ``loop_model``)."""
        return {_LOOP_NAMES[loop]: self.disk_margins(loop, self.P.loop_model) for loop in ("mimo", "siso")}

    def disk_margins(self, loop: str, loop_model: str) -> dict:
        """The balanced disk margins of ``loop`` built as ``loop_model`` (computed once for the chapter)."""
        key = (loop, loop_model)
        if key not in self._disk_margins:
            self._disk_margins[key] = loops.disk_margins(self.transfer(loop, loop_model), self.omega)
        return self._disk_margins[key]

    @cached_property
    def map_axes(self) -> tuple[np.ndarray, np.ndarray]:
        """The friction and motor-constant axes of the stability maps."""
        return stability.variation_grid(self.P.map_friction, self.P.map_motor_constant)

    @cached_property
    def mu_omega(self) -> np.ndarray:
        """The frequency grid of the μ bound."""
        return stability.per_decade_grid(self.P.omega_min, self.P.omega_max, self.P.mu_points_per_decade)

    @cached_property
    def certified(self) -> dict:
        """``{(loop, loop_model): CertifiedLoop}``: every MIMO loop model, and the decoupler-only loop."""
        P, (fr, mk) = self.P, self.map_axes
        stride = slice(None, None, P.eq46_map_stride)
        out = {}
        for loop, model in [("mimo", m) for m in loops.LOOP_MODELS] + [("siso", P.loop_model)]:
            transfer = self.transfer(loop, model)
            boxes = stability.certified_boxes(transfer, self.params, self.omega, self.mu_omega,
                                              complex_fraction=P.mu_complex_fraction)
            out[(loop, model)] = CertifiedLoop(
                loop, model, transfer, self.disk_margins(loop, model),
                stability.stability_map(boxes["parametric"], fr, mk),
                stability.eq46_map(transfer, self.params, fr[stride], mk[stride], self.omega), boxes)
        return out

    # -- tables and printed lines, in the order of the notebook --------------------------------

    def show_margins(self, loop: str) -> None:
        """min σ(I + L) and the margins it guarantees, for every model of ``loop`` (MIMO: beside the paper's)."""
        sigma = "I+L" if loop == "mimo" else "1+L"
        headers = [f"{_LOOP_NAMES[loop]} loop", f"min σ({sigma}) (dB)", "at ω (rad/s)", "lower GM (dB)",
                   "upper GM (dB)", "PM (deg)"]
        rows = [["paper, Sec. V", "-0.9", "—", "-5", "+20", "±53"]] if loop == "mimo" else []
        rows += [_margin_row(m, r) for m, r in getattr(self, loop).items()]
        self._show(report.markdown_table(headers, rows))

    def show_paper_rounding(self) -> None:
        """Each MIMO model's minimum and margins against the paper's, at the paper's rounding."""
        for name, r in self.mimo.items():
            m = r["margins"]
            rows = claims.compare_margins(rb.db(r["min_sv"]), m.gain_margin_db, m.phase_margin_deg)
            self._show(f"**{name}**\n\n" + report.markdown_table(
                ["quantity", "paper", "computed", "rounded", "matched"],
                [[x["quantity"], report.num(x["printed"], 1), report.num(x["computed"], 3),
                  report.num(x["rounded"], 1), "yes" if x["matched"] else "**no**"] for x in rows]))

    def show_quoted_margins(self) -> None:
        """The margins that Ref. 9 gives for the paper's own -0.9 dB (glued for the prose), printed."""
        quoted_db = paper.SEC5["min_sv_return_difference_db"]
        quoted = rb.lehtomaki_margins(10 ** (quoted_db / 20))
        report.glue("sv_quoted_low_gm", quoted.gain_margin_db[0])
        report.glue("sv_design_better_db", rb.db(self.mimo["design"]["min_sv"]) - quoted_db)
        low, high = quoted.gain_margin_db
        print(f"margins implied by the quoted -0.9 dB: s = {quoted.s:.4f}, gain margin ({low:.2f}, +{high:.2f}) "
              f"dB, phase margin ±{quoted.phase_margin_deg:.2f} deg")

    def show_units_chain(self) -> None:
        """The input-units chain from the motor-free loop to the motor loops; the two shifts glued."""
        chain = self.chain
        self._show(report.markdown_table(
            ["MIMO loop variant", "what changes", "min σ(I+L) (dB)", "at ω (rad/s)", "max Re λ(A_cl)"],
            [[r["variant"], r["description"], report.num(r["min_sv_db"], 3), report.num(r["omega_at_min"], 3),
              report.sig(r["max_real_closed_loop"], 4)] for r in chain]))
        report.glue("sv_units_shift_db", chain[1]["min_sv_db"] - chain[0]["min_sv_db"])
        report.glue("sv_lag_shift_db", chain[2]["min_sv_db"] - chain[1]["min_sv_db"])

    def show_variation_tests(self) -> None:
        """The smallest Eq. (46) gap of each MIMO model for each variation case."""
        self._show(report.markdown_table(
            ["variation", *loops.LOOP_MODELS],
            [[name, *(f"{report.num(t.min_gap_db, 2)} dB at {report.num(t.omega_at_min_gap, 4)}"
                      for t in tests.values())] for name, tests in self.variation_tests.items()]))

    def show_m_case_edge(self) -> None:
        """The M case on the motor-free loop: the Eq. (46) gap below the grid, and the closed-loop eigenvalues."""
        transfer, omega_min = self.transfer("mimo", "design"), self.P.omega_min
        M_params = study.case_params(self.params, "mimo", "M")
        edge = [omega_min / 100, omega_min / 10, omega_min]
        gaps = [loops.analyse(transfer, [w], M_params)["test"].min_gap_db for w in edge]
        self._show(report.markdown_table(["ω (rad/s)", "Eq. (46) gap, M case, design loop (dB)"],
                                         [[report.sci(w, 0), report.num(g, 2)] for w, g in zip(edge, gaps)]))
        M = study.CASES["mimo"]["M"]
        A_cl = stability.closed_loop_matrix(stability.parametric_loop(transfer, self.params), M.friction,
                                            M.motor_constant)
        eig = sorted(np.linalg.eigvals(A_cl), key=lambda z: (z.real, z.imag))
        print("closed-loop eigenvalues, M case, design loop:", ", ".join(report.cnum(z, 4) for z in eig))

    def show_siso_tests(self) -> None:
        """The Eq. (46) test of the decoupler-only P case on every model."""
        self._show(report.markdown_table(
            ["decoupler-only loop", "Eq. (46) test", "smallest gap"],
            [[m, "passed" if r["test"].passed else "**failed**",
              f"{report.num(r['test'].min_gap_db, 2)} dB at {report.num(r['test'].omega_at_min_gap, 4)} rad/s"]
             for m, r in self.siso.items()]))

    def show_disk_margins(self) -> None:
        """σ-based against disk margins, MIMO and decoupler-only (the ``loop_model``)."""
        rows = []
        for (name, disk), r in zip(self.disks.items(), (self.chosen, self.siso[self.P.loop_model])):
            gm, pm = r["margins"].gain_margin_db, r["margins"].phase_margin_deg
            rows.append([name, f"({_pair(gm)})".replace("inf", "∞"), report.num(pm, 2),
                         f"({_pair(disk['gain_margin_db'])})",
                         report.num(disk["phase_margin_deg"], 2)])
        self._show(report.markdown_table(
            ["loop", "σ-based GM (dB)", "σ-based PM (deg)", "disk GM (dB)", "disk PM (deg)"], rows))

    def show_certified_boxes(self) -> None:
        """μ, the exact boxes and the Eq. (46) box of every loop, with the purely real μ bound beside them."""
        report.glue("mu_bisection_tol", stability.BISECTION_TOL)
        rows = [[c.name, c.loop_model, report.sig(c.boxes["peak_upper_bound"], 4),
                 report.sig(c.boxes["omega_at_peak"], 3),
                 *(report.num(c.boxes[k], 4) for k in ("k_mu", "k_exact_independent", "k_exact", "k_eq46")),
                 f"±{report.num(c.disk['gain_margin_db'][1], 2)}", report.num(c.disk["phase_margin_deg"], 2)]
                for c in self.certified.values()]
        siso = self.certified[("siso", self.P.loop_model)]
        real_only = stability.mu_peak(siso.boxes["parametric"], self.mu_omega, 0.0)[0]
        rows.append(["decoupler-only", f"{self.P.loop_model}, purely real (ε = 0)", report.sig(real_only, 4), "—",
                     report.num(stability.k_mu(real_only), 4), "", "", "", "", ""])
        self._show(report.markdown_table(
            ["loop", "model", "μ peak", "at ω (rad/s)", "k_μ", "k_exact, indep.", "k_exact", "k_Eq. (46)",
             "disk GM (dB)", "disk PM (deg)"], rows))

    def show_review_points(self) -> None:
        """The chapter's variation and the review points on every loop: eigenvalues against Eq. (46)."""
        rows = []
        for c in self.certified.values():
            own = ((self.P.friction_variation, self.P.motor_constant_variation) if c.loop == "mimo"
                   else (0.0, self.P.siso_motor_constant_variation))
            points = [own, *REVIEW_POINTS]
            gaps = stability.eq46_gaps(c.transfer, self.params, points, self.omega)
            for (f, k), g in zip(points, gaps):
                lam = float(stability.max_real_eigenvalue(c.boxes["parametric"], f, k))
                rows.append([c.name, c.loop_model, f"({report.num(f, 2)}, {report.num(k, 2)})", report.sig(lam, 4),
                             "stable" if lam < 0 else "**unstable**",
                             f"{report.num(g, 2)} dB: " + ("passes" if g > 0 else "fails")])
        self._show(report.markdown_table(
            ["loop", "model", "(δ_f, δ_k)", "max Re λ(A_cl)", "closed loop", "Eq. (46)"], rows))

    # -- figures ---------------------------------------------------------------------------------

    def fig9(self) -> None:
        """Fig. 9: the singular values of I + L of the chosen MIMO loop, the smallest of the others."""
        model, chosen = self.P.loop_model, self.chosen
        with plotting.style():
            fig, ax = plt.subplots(figsize=(7.2, 4.2))
            plotting.singular_value_plot(ax, self.omega, chosen["sv_return_difference"],
                                         label=f"σ(I + L), {model}", mark_min=True)
            for name, r in self.mimo.items():
                if name != model:
                    plotting.singular_value_plot(ax, self.omega, r["sv_return_difference"], label=f"σ_min, {name}",
                                                 which="min", ls="--", lw=1.1)
            ax.axhline(0.0, color="0.4", lw=0.8)
            ax.set_ylim(-4, 30)
            ax.set_title(f"Fig. 9: MIMO return difference (loop_model = {model})")
            ax.legend(loc="upper right")
            plotting.show(fig, self.source)
        print(f"{model}: min σ(I + L) = {rb.db(chosen['min_sv']):.3f} dB at {chosen['omega_at_min']:.4f} rad/s")

    def fig10(self) -> None:
        """Fig. 10: σ_min(T) against σ_max(L_p) of Eq. (51) for the P case, and the Eq. (46) verdict."""
        P, chosen = self.P, self.chosen
        with plotting.style():
            fig, ax = plt.subplots(figsize=(7.2, 4.2))
            plotting.singular_value_plot(ax, self.omega, chosen["sv_inverse_return_difference"],
                                         label="σ_min(T), T = I + L⁻¹", which="min")
            plotting.singular_value_plot(ax, self.omega, chosen["sv_error"], label="σ_max(L_p), Eq. (51)",
                                         which="max", ls="--")
            ax.set_title(f"Fig. 10: friction {P.friction_variation:+.0%}, motor constants "
                         f"{P.motor_constant_variation:+.0%} ({P.loop_model})")
            ax.legend(loc="upper left")
            plotting.show(fig, self.source)
        t = chosen["test"]
        print(f"Eq. (46) test {'passed' if t.passed else 'FAILED'}: smallest gap σ_min(T)/σ_max(L_p) = "
              f"{t.min_gap_db:.3f} dB at {t.omega_at_min_gap:.4f} rad/s")

    def map_figures(self) -> None:
        """One figure per certified loop: the stable region, the Eq. (46) tests and the certified boxes."""
        fr, mk = self.map_axes
        stride = slice(None, None, self.P.eq46_map_stride)
        F, K = np.meshgrid(fr, mk, indexing="ij")
        Fe, Ke = np.meshgrid(fr[stride], mk[stride], indexing="ij")
        for c in self.certified.values():
            with plotting.style():
                fig, ax = plt.subplots(figsize=(6.4, 4.4))
                stable = (c.max_real < 0).astype(float)
                ax.contourf(F, K, stable, levels=[0.5, 1.5], colors=["#cfe3f3"])
                ax.contour(F, K, stable, levels=[0.5], colors=["#3b75af"], linewidths=1.0)
                ok = c.eq46_gap > 0
                ax.plot(Fe[ok], Ke[ok], "o", color="#2a7f3f", ms=4, label="Eq. (46) passes")
                ax.plot(Fe[~ok], Ke[~ok], "o", mfc="none", color="0.5", ms=4, label="Eq. (46) fails")
                for name, key, ls in _BOX_STYLES:
                    k = c.boxes[key]
                    ax.plot([-k, k, k, -k, -k], [-k, -k, k, k, -k], ls, color="k", lw=1.2,
                            label=f"{name} = {report.num(k, 4)}")
                ax.plot(*zip(*REVIEW_POINTS), "x", color="#b8312f", ms=7, label="review points")
                ax.set_xlabel("friction variation δ_f")
                ax.set_ylabel("motor-constant variation δ_k")
                ax.set_title(f"{c.name} loop, {c.loop_model}: stable region (shaded), Eq. (46) and μ")
                ax.legend(loc="upper right", fontsize=7)
                plotting.show(fig, self.source)

    # -- the results file ----------------------------------------------------------------------

    def stability_record(self) -> dict:
        """The stability map, on the Eq. (46) points, and the certified boxes of the chosen MIMO loop."""
        P, (fr, mk) = self.P, self.map_axes
        c = self.certified[("mimo", P.loop_model)]
        stride = slice(None, None, P.eq46_map_stride)
        lam = float(stability.max_real_eigenvalue(c.boxes["parametric"], P.friction_variation,
                                                  P.motor_constant_variation))
        b = c.boxes
        return {
            "perturbed_closed_loop_stable": lam < 0,
            "perturbed_max_real_eigenvalue": lam,
            "stability_map": {"friction_variation": fr[stride].tolist(),
                              "motor_constant_variation": mk[stride].tolist(),
                              "max_real_eigenvalue": c.max_real[stride, stride].tolist(),
                              "eq46_passed": (c.eq46_gap > 0).tolist()},
            "mu": {"peak_upper_bound": report.round_sig(b["peak_upper_bound"], 4), "k_mu": b["k_mu"],
                   "k_eq46": b["k_eq46"], "k_exact": b["k_exact"], "k_exact_independent": b["k_exact_independent"],
                   "bisection_tol": stability.BISECTION_TOL, "complex_fraction": P.mu_complex_fraction},
        }

    def record(self) -> dict:
        """The results record of ``04_singular_values.json``."""
        P, disk = self.P, self.disks["MIMO"]
        return {
            **loops.summary(self.chosen, P.loop_model),
            "disk_gain_margin_db": disk["gain_margin_db"],
            "disk_phase_margin_deg": disk["phase_margin_deg"],
            "variation": {"friction": P.friction_variation, "motor_constant": P.motor_constant_variation},
            "all_loop_models": {m: loops.summary(r, m) for m, r in self.mimo.items()},
            "siso": {m: loops.summary(r, m) for m, r in self.siso.items()},
            "siso_disk_margins": self.disks["decoupler-only"],
            "elevation": {m: loops.summary(r, m) for m, r in self.elevation.items()},
            "one_at_a_time_min_gap_db": {name: {m: t.min_gap_db for m, t in tests.items()}
                                         for name, tests in self.variation_tests.items()},
            **self.stability_record(),
            "paper": {"min_sv_return_difference_db": paper.SEC5["min_sv_return_difference_db"],
                      "gain_margin_db": list(paper.SEC5["gain_margin_db"]),
                      "phase_margin_deg": paper.SEC5["phase_margin_deg"]},
            "parameters": {"notebook": P.record(), "plant": self.params.as_dict()},
        }

    def save(self, directory=".") -> None:
        """Write ``04_singular_values.json`` and say whether the Eq. (46) test passed."""
        record = self.record()
        path = results.save(self.P.stem, record, directory)
        print(f"wrote {path.name}: robustness test {'passed' if record['robustness_test_passed'] else 'FAILED'}, "
              f"min gap {record['min_gap_db']:.3f} dB")


def _margin_row(name: str, r: dict) -> list:
    """A row of a margins table: min σ(I + L), where, and the margins of Ref. 9 (∞ when s = 1 as ω → ∞)."""
    m = r["margins"]
    at_infinity = m.gain_margin_db[1] == np.inf
    return [name, report.num(rb.db(r["min_sv"]), 2), "→ ∞" if at_infinity else report.num(r["omega_at_min"], 3),
            report.num(m.gain_margin_db[0], 2), "∞" if at_infinity else report.num(m.gain_margin_db[1], 2),
            report.num(m.phase_margin_deg, 2)]


def _pair(x) -> str:
    """A gain-margin interval ``low, high`` in dB to 2 decimals."""
    return f"{report.num(x[0], 2)}, {report.num(x[1], 2)}"


def compute(P: Params) -> SingularValues:
    """Analyse the three loops, each built the three ways, on the chapter's grid and plant.

    The MIMO loops get the Eq. (46) test of the P case (``friction_variation``,
    ``motor_constant_variation``), the decoupler-only loops that of its own P case
    (``siso_motor_constant_variation`` on the decoupler motor); the elevation loops none.
    """
    params = plant_params(P)
    omega = rb.frequency_grid(P.omega_min, P.omega_max, P.n_omega)
    mimo_case = params.varied(friction=P.friction_variation, motor_constant=P.motor_constant_variation)
    siso_case = params.varied(motor_constant=P.siso_motor_constant_variation, motors=_SISO_P.motors)
    return SingularValues(P, params, omega,
                          loops.analyse_models("mimo", params, *P.weights["mimo"], omega, mimo_case),
                          loops.analyse_models("siso", params, *P.weights["siso"], omega, siso_case),
                          loops.analyse_models("elevation", params, *P.weights["elevation"], omega))
