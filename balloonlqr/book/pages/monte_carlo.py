"""The Monte Carlo chapter's page (``notebooks/07_monte_carlo.ipynb``): its tables, figures and the clauses
whose content depends on the results.

The notebook computes with :mod:`balloonlqr.studies.montecarlo` and :mod:`balloonlqr.studies.uncertainty`;
each function here only formats what it is given and shows it, stamped with the chapter's provenance line
(``P.source``).  The fixed prose around them is the notebook's Markdown.
"""

from __future__ import annotations

import numpy as np

from .. import plotting, report
from ...design import study
from ...model.params import BalloonParams
from ...sim import metrics
from ...studies import montecarlo as mc, pointing, uncertainty as uq

__all__ = ["NM_PER_LBF_FT", "spec_rows", "show_spec", "glue_back_emf", "show_nominal", "show_run", "yield_rows",
           "show_yields", "ecdf_panels", "show_ecdf", "show_settling", "certification_rows", "show_certification",
           "show_stress", "show_modes", "worst_rows", "show_worst", "show_rerun", "sensitivity_rows",
           "sensitivity_text", "show_sensitivity", "verdict_text", "show_verdict"]

#: N·m per lbf·ft: the motor constants in SI units, where torque and back-emf constants are one.
NM_PER_LBF_FT = 1.3558179483314


def _table(head_rows: tuple, source: str) -> None:
    report.show(report.markdown_table(*head_rows), source)


def _figure(fig_maker, source: str, *args, **kw) -> None:
    with plotting.style():
        plotting.show(fig_maker(*args, **kw), source)


# -- what is not known ----------------------------------------------------------------------


def _corner(factor: float, lo: float, hi: float) -> str:
    if factor == 1.0:
        return "—"
    return f"×{report.sig(factor, 3)} ({'inside' if lo <= factor <= hi else 'outside'})"


def spec_rows(spec: uq.Spec, nominal: BalloonParams, loop: str = "mimo") -> tuple[list, list]:
    """Rows (parameter, nominal, distribution, range, Sec. V's corners, reason) of the spec.

    The corners are Sec. V's P and M cases for ``loop`` (:data:`balloonlqr.design.study.CASES`) as factors of
    each parameter, marked inside or outside the distribution's support.
    """
    corners = {k: v.apply(nominal) for k, v in study.CASES[loop].items()}
    rows = []
    for name, d in spec.distributions.items():
        lo, hi = d.support
        v = getattr(nominal, name)
        unit = BalloonParams.__dataclass_fields__[name].metadata["unit"]
        marks = "; ".join(f"{k} {_corner(getattr(c, name) / v, lo, hi)}" for k, c in corners.items())
        rows.append([name, f"{report.sig(v)} {unit}", d.describe(), f"{report.sig(lo * v)} … {report.sig(hi * v)}",
                     marks, uq.REASONS.get(name, "given by the user")])
    return ["parameter", "nominal", "distribution of the factor", "range", "Sec. V's corners", "why"], rows


def show_spec(spec: uq.Spec, nominal: BalloonParams, loop: str, source: str) -> None:
    """The table of the distributions drawn (:func:`spec_rows`)."""
    _table(spec_rows(spec, nominal, loop), source)


def glue_back_emf(params: BalloonParams) -> dict:
    """Glue the motors' torque and back-emf constants in SI units (``mc_K_D_si``, ``mc_Kb_D``, ``mc_K_W_si``,
    ``mc_Kb_W``, and ``mc_Kb_W_gap_pct``, their flywheel's relative difference); return them."""
    si = NM_PER_LBF_FT
    values = {"mc_K_D_si": params.K_D * si, "mc_Kb_D": params.Kb_D, "mc_K_W_si": params.K_W * si,
              "mc_Kb_W": params.Kb_W, "mc_Kb_W_gap_pct": 100 * abs(params.Kb_W / (params.K_W * si) - 1)}
    for name, value in values.items():
        report.glue(name, value)
    return values


# -- the run ---------------------------------------------------------------------------------


def show_nominal(nominal: dict, population: dict, params: BalloonParams, scenario: mc.Scenario, source: str) -> None:
    """The nominal plant's and the population's median plant's step (overshoot, 2 % settling time, k_BD),
    and the overshoot specification the median sets."""
    rows = [[name, f"{k_BD:.4g}", f"{r['overshoot_deg']:.4f}", report.settling(r["settling_time_s"])]
            for name, k_BD, r in (("nominal plant", params.k_BD, nominal),
                                  ("the population's median plant", population["k_BD"], population))]
    rows.append(["overshoot specification", "", f"≤ {scenario.overshoot_limit_deg:.4g}", ""])
    _table((["", "k_BD (lbf·ft/rad)", "overshoot (deg)", "2 % settling time (s)"], rows), source)


def show_run(table, params: BalloonParams, P, n_diverged: int) -> None:
    """The run's size and the samples' locked-decoupler torsion periods against EBEX 2013's range."""
    periods = mc.torsion_periods(table, params)
    lo, hi = uq.TORSION_PERIOD_RANGE_S
    rows = [["samples; chunks of up to `chunk_size`", f"{P.n_samples}; {-(-P.n_samples // P.chunk_size)} of "
             f"{P.chunk_size}"], ["scheduler", repr(P.scheduler)], ["runs diverged", n_diverged],
            ["locked-decoupler torsion periods (s)", f"{periods.min():.1f}–{periods.max():.1f}"],
            [f"outside EBEX 2013's {lo:g}–{hi:g} s", f"{100 * np.mean((periods < lo) | (periods > hi)):.1f} %"]]
    _table((["the run", ""], rows), P.source)


# -- yields ----------------------------------------------------------------------------------


def yield_rows(summary: dict, scenario: mc.Scenario) -> tuple[list, list]:
    """Rows (specification, criterion, samples, yield, 95 % Clopper-Pearson interval)."""
    crit = {
        "stable": f"linearised sampled loop: growth rate < {scenario.growth_tolerance_per_s:g} /s",
        "overshoot": f"overshoot ≤ {scenario.overshoot_limit_deg:.3g}°",
        "settled": f"inside ±2 % of the step by t = {scenario.t_final:g} s, for good",
        "voltage": f"peak amplifier voltage ≤ {scenario.voltage_limit_V:g} V",
        "all_step": "all four above",
        "pointing": f"hold peak error ≤ 0.1° ({pointing.REQUIREMENT_ARCSEC:g}″), all error sources",
    }
    rows = []
    for name in mc.SPECIFICATIONS:
        if summary["yield"].get(name) is None:
            continue
        lo, hi = summary["yield_ci"][name]
        rows.append([f"`{name}`", crit[name], summary["yield_n"][name], report.pct(summary["yield"][name], 2),
                     f"{report.pct(lo, 2)} … {report.pct(hi, 2)}"])
    return ["specification", "criterion", "samples", "yield", "95 % interval (Clopper-Pearson)"], rows


def show_yields(summary: dict, scenario: mc.Scenario, source: str) -> None:
    """The yield table (:func:`yield_rows`)."""
    _table(yield_rows(summary, scenario), source)


# -- distributions ---------------------------------------------------------------------------


def ecdf_panels(table, scenario: mc.Scenario) -> list:
    """The chapter's ECDF panels: (label, values, specification or None, log x) per metric."""
    return [
        ("overshoot (deg)", table["overshoot_deg"], scenario.overshoot_limit_deg, False),
        ("2 % settling time (s)", table["settling_time_s"], None, False),
        ("5 % settling time (s)", table["settling_time_5pct_s"], None, False),
        ("peak amplifier voltage (V)", mc.peak_drive(table), scenario.voltage_limit_V, False),
        ("flywheel speed range, max − min (rpm)", table["max_flywheel_rpm"] - table["min_flywheel_rpm"], None,
         False),
        ("hold peak error (arcsec)", table["hold_peak_arcsec"], pointing.REQUIREMENT_ARCSEC, True),
    ]


def show_ecdf(table, scenario: mc.Scenario, source: str) -> None:
    """The empirical CDFs of the metrics (:func:`ecdf_panels`)."""
    _figure(plotting.ecdf_figure, source, ecdf_panels(table, scenario))


def show_settling(split: dict, command_deg: float, nominal_undershoot_deg: float, source: str) -> None:
    """The nominal undershoot against the 2 % band, and the samples split by it
    (``split``: :func:`balloonlqr.studies.montecarlo.settling_split`)."""
    band = metrics.SETTLING_BANDS[0] * abs(command_deg)
    rows = [["nominal plant's undershoot (deg)", f"{nominal_undershoot_deg:.4f}", ""],
            ["2 % band (deg)", f"{band:.4g}", ""]]
    for where, (n, lo, hi) in (("leaves", split["outside"]), ("stays within", split["inside"])):
        rows.append([f"samples whose undershoot {where} the band", n,
                     f"{lo:.1f}–{hi:.1f}" if lo is not None else "none settles"])
    _table((["", "", "2 % settling time (s)"], rows), source)


# -- stable against certified ----------------------------------------------------------------


def _decay(rate) -> str:
    """A stable loop's slowest decay rate and its time constant."""
    if rate is None:
        return "no stable sample"
    tau = -1.0 / rate
    value, unit = next((tau / u, name) for u, name, at in ((3600.0, "h", 3600.0), (60.0, "min", 120.0),
                                                            (1.0, "s", 0.0)) if tau >= at)
    return f"{rate:.2g} /s (time constant {value:.2g} {unit})"


def certification_rows(summary: dict, boxes: dict) -> tuple[list, list]:
    """Rows (what, fraction of the samples): actually stable against certified."""
    pct = lambda key: report.pct(summary[key], 2)                                     # noqa: E731
    cu, mu = summary["certified_but_unstable"], summary["inside_mu_box_but_unstable"]
    rows = [
        ["stable: the sampled loop on the full nonlinear plant, linearised", pct("stable_fraction")],
        ["stable: the robustness chapter's continuous loop, A* − B*K", pct("design_stable_fraction")],
        ["certified by the Eq. (46) test (on that continuous loop)", pct("eq46_certified_fraction")],
        [f"inside the μ box, every friction and motor constant within ±{boxes['k_mu']:.4f} (μ certifies that "
         "family with everything else nominal; the samples vary more, so inside is not certified)",
         pct("mu_box_fraction")],
        [f"inside the box of the same shape that the eigenvalues show stable (on a grid), "
         f"±{boxes['k_exact_independent']:.4f}", pct("exact_box_fraction")],
        ["certified by Eq. (46), yet unstable: continuous loop; sampled loop",
         f"{cu['eq46']}; {cu['eq46_sampled']} samples"],
        ["inside the μ box, yet unstable: continuous loop; sampled loop",
         f"{mu['continuous']}; {mu['sampled']} samples"],
        ["the slowest decay of a stable sample's sampled loop (its neutral modes aside)",
         _decay(summary.get("slowest_decay_per_s"))],
    ]
    return ["", "fraction of the samples"], rows


def show_certification(summary: dict, boxes: dict, margin_db, variation, table, source: str) -> None:
    """The table of stable against certified (:func:`certification_rows`), and the figure of each sample's
    Eq. (46) margin ``margin_db`` against its largest friction or motor-constant change ``variation``
    (the μ box's coordinate), marked stable or not (``table``'s ``stable`` and ``design_stable``)."""
    _table(certification_rows(summary, boxes), source)
    _figure(plotting.certification_figure, source, variation, margin_db, table["stable"].to_numpy(),
            table["design_stable"].to_numpy(), k_mu=boxes["k_mu"], k_exact=boxes["k_exact_independent"])


def show_stress(table, summary: dict, worst: list, spec: uq.Spec, scenario: mc.Scenario, boxes: dict,
                source: str) -> None:
    """The stress test's yields, stable against certified, worst samples, and its certification figure."""
    _table(yield_rows(summary, scenario), source)
    _table(certification_rows(summary, boxes), source)
    _table(worst_rows(worst, spec.names), source)
    _figure(plotting.certification_figure, source, table["mu_variation"], table["eq46_gap_db"],
            table["stable"].to_numpy(), table["design_stable"].to_numpy(), k_mu=boxes["k_mu"],
            k_exact=boxes["k_exact_independent"])


def show_modes(modes: list, boxes: dict, source: str) -> None:
    """The nominal sampled loop's neutral modes and the μ peak the box comes from."""
    g = boxes["mu_grid"]
    rows = [[f"neutral modes (|growth rate| < {mc.NEUTRAL_RATE_PER_S:g} /s), by their eigenvectors' states",
             "; ".join(", ".join(m) for m in modes)],
            ["μ peak; at ω (rad/s)", f"{boxes['mu_peak']:.4f}; {boxes['omega_at_peak']:.4g}"],
            ["μ grid: ω = 0 and (rad/s); frequencies with the refinement",
             f"{g['omega_min']:g} to {g['omega_max']:g}; {g['points']}"],
            ["μ blocks", ", ".join(b.replace("_", "-") for b in boxes["blocks"])]]
    _table((["the nominal loop", ""], rows), source)


# -- the worst samples -----------------------------------------------------------------------


def _num(x, d):
    return "—" if x is None else report.num(x, d)


def _growth(m):
    if not m["stable"]:
        return f"grows at {m['growth_rate_per_s']:.2e} /s"
    d = m.get("decay_rate_per_s")
    return "stable" if d is None else f"stable, slowest decay {d:.2g} /s"


def worst_rows(worst: list, varied) -> tuple[list, list]:
    """Columns: the worst samples; rows: growth, overshoot, settling, peak voltage, Eq. (46) margin, then every
    varied parameter as its factor of the nominal value."""
    head = ["", *[f"sample {w['sample']}" for w in worst]]
    ms = [w["metrics"] for w in worst]
    rows = [
        ["linearised sampled loop", *[_growth(m) for m in ms]],
        ["overshoot (deg)", *[_num(m["overshoot_deg"], 3) for m in ms]],
        ["2 % settling time (s)", *[report.settling(m["settling_time_s"]) for m in ms]],
        ["peak flywheel voltage (V)", *[_num(m["max_abs_voltage_W"], 2) for m in ms]],
        ["Eq. (46) margin (dB)", *[_num(m["eq46_gap_db"], 3) for m in ms]],
        *[[f"{v} / nominal", *[_num(w["factors"][v], 3) for w in worst]] for v in varied],
    ]
    return head, rows


def show_worst(worst: list, varied, source: str) -> None:
    """The worst samples' table (:func:`worst_rows`)."""
    _table(worst_rows(worst, varied), source)


def show_rerun(run, labels, command_deg: float, source: str) -> None:
    """The plants ``labels`` flown again with their trajectories (``run``: from
    :func:`balloonlqr.studies.montecarlo.rerun`)."""
    labels = list(labels)
    _figure(plotting.rerun_figure, source, run.t, dict(zip(labels, run.angle_deg)),
            dict(zip(labels, run.flywheel_rpm)), command_deg=command_deg)


# -- which parameters matter -----------------------------------------------------------------


def sensitivity_rows(sens: dict, top: int = 5) -> tuple[list, list]:
    """Rows (metric, ΣS_1, the ``top`` parameters by total Sobol index, with S_T ± its 95 % half-width)."""
    rows = []
    for metric, res in sens["metrics"].items():
        if res is None:
            rows.append([f"`{metric}`", "—", "undefined: some runs diverged"])
            continue
        ix = res["indices"]
        parts = [f"{n} {report.num(ix[n]['ST'], 2)} ± {report.num(ix[n]['ST_conf'], 2)} "
                 f"(S_1 {report.num(ix[n]['S1'], 2)})" for n in res["ranking"][:top]]
        name = f"`{metric}` (jumps: not additive)" if res["jumps"] else f"`{metric}`"
        rows.append([name, report.num(res["sum_S1"], 2), "; ".join(parts)])
    return ["metric", "ΣS_1", f"largest total Sobol indices S_T ± 95 % half-width, with S_1 (top {top})"], rows


def _failure(metric: str, check: dict) -> str:
    why = [] if check["top_stable"] else ["its top three changed"]
    if check["outside"]:
        why.append(", ".join(check["outside"][:3]) + (" …" if len(check["outside"]) > 3 else "") + " outside")
    return f"`{metric}`: {' and '.join(why)}"


def sensitivity_text(sens: dict) -> str:
    """The doubling of the Sobol base, one line per step, the verdict on convergence, and each jumping
    metric's sums of indices."""
    lines = [f"- base {h['base_samples'] // 2} → {h['base_samples']}: " + (
        "passed" if h["passed"] else "failed (" + "; ".join(
            _failure(m, c) for m, c in h["metrics"].items() if not (c["top_stable"] and not c["outside"])) + ")") + "."
        for h in sens["history"]] or ["- no doubling (the first base is the largest)."]
    lines.append(f"- converged at base {sens['base_samples']} ({sens['n_runs']} step runs)." if sens["converged"] else
                 f"- **not converged** at the largest base, {sens['max_base_samples']} ({sens['n_runs']} step runs): "
                 "the indices below are not a converged ranking.")
    for m, r in sens["metrics"].items():
        if r is not None and r["jumps"]:
            ix = r["indices"].values()
            lines.append(f"- `{m}` jumps: its S_1 add to {report.num(sum(i['S1'] for i in ix), 2)} and its S_T to "
                         f"{report.num(sum(i['ST'] for i in ix), 2)}.")
    return (f"Started at base {sens['start_base_samples']}, top {sens['top']} compared:\n\n" + "\n".join(lines))


def show_sensitivity(sens: dict | None, source: str) -> None:
    """The convergence of the base (:func:`sensitivity_text`), the table of indices and their figure."""
    if sens is None:
        print("sobol_base_samples = 0: no sensitivity analysis")
        return
    report.show(sensitivity_text(sens), source)
    _table(sensitivity_rows(sens), source)
    _figure(plotting.sobol_figure, source, sens)


# -- the verdict -----------------------------------------------------------------------------


def _ci(ci) -> str:
    return f"{report.pct(ci[0], 2)} … {report.pct(ci[1], 2)}"


def _step(summary: dict) -> str:
    y, n, ci = summary["yield"], summary["yield_n"], summary["yield_ci"]
    text = (f"- **The step.** {round(y['all_step'] * n['all_step'])} of {n['all_step']} samples "
            f"({report.pct(y['all_step'], 2)}, 95 % interval {_ci(ci['all_step'])}) meet all four step "
            "specifications.")
    failing = [s for s in ("stable", "overshoot", "settled", "voltage") if y[s] < 1]
    if failing:
        worst = min(failing, key=lambda s: y[s])
        text += f" The specification missed most often is `{worst}` ({report.pct(1 - y[worst], 2)} of the samples)."
    return text


def _pointing(summary: dict, hold: dict) -> str:
    y, n = summary["yield"], summary["yield_n"]
    lo, hi = hold["peak_arcsec"]["min"], hold["peak_arcsec"]["max"]
    span = report.decade(lo) if report.decade(lo) == report.decade(hi) else \
        f"{report.decade(lo)} to {report.decade(hi)}"
    return (f"- **Pointing.** {round(y['pointing'] * n['pointing'])} of {n['pointing']} samples that ran the hold "
            f"meet 0.1° with every error source: their peak errors lie in {span}″, against the requirement's "
            f"{pointing.REQUIREMENT_ARCSEC:g}″, and their median rms error in "
            f"{report.decade(hold['rms_arcsec']['median'])}″.")


def _certified(summary: dict, boxes: dict) -> str:
    pct = lambda key: report.pct(summary[key], 2)                                     # noqa: E731
    text = (f"- **Stable against certified.** {pct('stable_fraction')} of the samples are stable (sampled loop) "
            f"and {pct('design_stable_fraction')} (continuous loop). Eq. (46) certifies "
            f"{pct('eq46_certified_fraction')}. The μ box (±{boxes['k_mu']:.4f}) contains {pct('mu_box_fraction')}, "
            f"and the box the eigenvalues show stable {pct('exact_box_fraction')}.")
    if summary["stable_fraction"] == 1 and summary["design_stable_fraction"] == 1:
        return text + (" No sample is unstable, so this spread cannot test whether the certificates are sound; "
                       "what they miss is the stable region outside them.")
    return text + (f" Certified by Eq. (46) yet unstable: {summary['certified_but_unstable']}; inside the μ box "
                   f"(not a certificate) yet unstable: {summary['inside_mu_box_but_unstable']}.")


def _stress(stress: dict) -> str:
    pct = lambda key: report.pct(stress[key], 2)                                      # noqa: E731
    cu, mu = stress["certified_but_unstable"], stress["inside_mu_box_but_unstable"]
    return (f"- **The stress test.** {pct('stable_fraction')} of its {stress['n_samples']} samples are stable "
            f"(sampled loop), {pct('design_stable_fraction')} (continuous loop); Eq. (46) certifies "
            f"{pct('eq46_certified_fraction')} and the μ box contains {pct('mu_box_fraction')}. Certified by Eq. (46), "
            f"yet unstable: {cu['eq46']} in the continuous loop, {cu['eq46_sampled']} in the sampled loop. Inside the "
            f"μ box (not a certificate for these samples), yet unstable: {mu['continuous']} and {mu['sampled']}. "
            f"Unstable in the sampled loop but stable in the continuous loop: {stress['unstable_only_sampled']}.")


def verdict_text(summary: dict, hold: dict | None, boxes: dict, stress: dict | None = None) -> str:
    """The chapter's conclusions as Markdown bullets, each written from the numbers."""
    lines = [_step(summary)]
    if hold is not None and summary["yield"].get("pointing") is not None:
        lines.append(_pointing(summary, hold))
    lines.append(_certified(summary, boxes))
    if stress is not None:
        lines.append(_stress(stress))
    return "\n".join(lines)


def show_verdict(summary: dict, hold: dict | None, boxes: dict, stress: dict | None, source: str) -> None:
    """The conclusions (:func:`verdict_text`)."""
    report.show(verdict_text(summary, hold, boxes, stress), source)
