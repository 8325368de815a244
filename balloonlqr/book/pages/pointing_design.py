"""The design chapter's tables, figure and verdict clauses (notebook ``08_pointing_design``).

Each function takes the chapter's :class:`~balloonlqr.chapters.pointing_design.Params` (for its provenance
line, ``P.source``) and the comparison the notebook computed: ``res``, design name -> ``design``,
``envelope``, ``monte_carlo`` and ``margins`` (see :mod:`balloonlqr.studies.pointing_design`).
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ...studies import pointing as pt
from ...studies import pointing_design as pd_
from ...studies import uncertainty as un
from ...studies.montecarlo import binomial_ci
from ...studies.pointing import envelope as pe
from .. import plotting, report

__all__ = ["share", "designs_table", "results_table", "envelope_maps", "verdict", "glue_numbers", "dither_table",
           "race_limits_maps", "bounds_table", "ripple_figure", "budget_table", "backup_table", "reference_table",
           "glue_limits", "limits_verdict"]


def share(k: int, n: int) -> str:
    """A count of runs that meet 0.1°, to the digits round-off cannot move: ``all``, ``none``, or the percentage
    to the nearest 10 % (a run whose peak lies near 0.1° can cross it when its stick/slip statistics move).

    >>> share(175, 175), share(0, 175), share(21, 175), share(66, 175)
    ('all', 'none', '≈ 10 %', '≈ 40 %')
    """
    if k == n:
        return "all"
    if k == 0:
        return "none"
    return f"≈ {10 * round(10 * k / n):g} %"


def _env_share(r: dict) -> str:
    peaks = np.asarray(r["envelope"]["map"]["peak_error_arcsec"])
    return share(int((peaks <= pt.REQUIREMENT_ARCSEC).sum()), peaks.size)


def _interval(mc: dict) -> str:
    """``k of n (lo–hi %)`` with the Clopper-Pearson interval; where samples' peaks lie within the statistical
    tolerance of 0.1° (round-off can carry them across it), the range of counts they allow instead, from the
    samples sure to meet it to those that may, with the interval over both."""
    req, rt = pt.REQUIREMENT_ARCSEC, pt.STATISTICAL_RTOL
    peaks = np.array([np.inf if h is None else h["peak_error_arcsec"] for h in mc["holds"]])
    sure, may = int(np.sum(peaks <= (1 - rt) * req)), int(np.sum(peaks <= (1 + rt) * req))
    if sure == may:
        lo, hi = mc["interval"]
        return f"{mc['meets']} of {mc['n']} ({report.sig(100 * lo, 3)}–{report.sig(100 * hi, 3)} %)"
    lo, hi = binomial_ci(sure, mc["n"])[0], binomial_ci(may, mc["n"])[1]
    return (f"{sure}–{may} of {mc['n']} ({report.sig(100 * lo, 3)}–{report.sig(100 * hi, 3)} %; the peaks of "
            f"{may - sure} lie within {100 * rt:g} % of 0.1°, where round-off moves them across it)")


def designs_table(P, designs: dict) -> None:
    """Show the designs (:func:`balloonlqr.studies.pointing_design.designs`) and what each changes."""
    rows = [[f"`{n}`", d.title, d.remedy] for n, d in designs.items()]
    report.show(report.markdown_table(["design", "label", "what it changes"], rows), P.source)


def results_table(P, res: dict) -> None:
    """Show one row per design: envelope yield, Monte Carlo yield with its Clopper-Pearson interval, disk
    margins, flywheel and voltage budgets."""
    head = ["design", "envelope runs within 0.1°", "Monte Carlo: meets 0.1° (95 % interval)", "disk margin (dB, °)",
            "flywheel (rpm)", "max |V|"]
    rows = []
    for r in res.values():
        mc, b, m = r["monte_carlo"], r["monte_carlo"]["budgets"], r["margins"]
        rows.append([r["design"].title, _env_share(r), _interval(mc),
                     f"{report.sig(m['disk_margin_db'], 3)}, {report.sig(m['disk_margin_deg'], 3)}",
                     f"{report.sig(b['flywheel_rpm_min'], 2)}–{report.sig(b['flywheel_rpm_max'], 2)}",
                     f"{report.sig(b['max_abs_voltage'], 2)} V"])
    report.show(report.markdown_table(head, rows), P.source)


def envelope_maps(P, res: dict, config) -> None:
    """Show each design's envelope map (the yield of 0.1° per cell), with the line a = Ω_B P/(2π) at the
    twist's period of ``config`` below which the bearing does not reverse."""
    rates = np.asarray(P.envelope_rates_deg_s, dtype=float)
    with plotting.style():
        plotting.show(plotting.envelope_figure(
            [(r["design"].title, r["envelope"]["map"]["yield"]) for r in res.values()], x=P.envelope_rates_deg_s,
            y=P.envelope_amplitudes_deg, xlabel="balloon rate Ω_B (°/s)", ylabel="torsion amplitude a (°)",
            lines={"a = Ω_B P/(2π)": (rates, pe.boundary_amplitude_deg(rates, config.torsion_period_s))}), P.source)


def glue_numbers(P, config) -> None:
    """Glue the prose's numbers: the criterion (%), the samples, the hold's window and length, each Monte Carlo
    distribution's range (``pd_mc_<name>_lo``, ``_hi``), the plants' range of torsion periods, the twist's rate
    swing a 2π/P at the largest amplitude drawn and the period of ``config``, and the statistical tolerance (%)."""
    report.glue("pd_criterion_pct", 100 * pd_.CRITERION_YIELD)
    report.glue("pd_mc_samples", P.mc_samples)
    report.glue("pd_window_s", pt.HOLD_WINDOW_S)
    report.glue("pd_hold_s", P.design_hold_duration_s)
    for name in ("amplitude_deg", "balloon_rate_deg_s", "coulomb_factor", "torsion_period_s"):
        lo, hi = getattr(P, f"mc_{name}")
        report.glue(f"pd_mc_{name}_lo", lo)
        report.glue(f"pd_mc_{name}_hi", hi)
    report.glue("pd_plant_period_lo_s", un.TORSION_PERIOD_RANGE_S[0])
    report.glue("pd_plant_period_hi_s", un.TORSION_PERIOD_RANGE_S[1])
    report.glue("pd_period_s", config.torsion_period_s)
    report.glue("pd_swing_deg_s", P.mc_amplitude_deg[1] * 2 * np.pi / config.torsion_period_s)
    report.glue("pd_statistical_pct", 100 * pt.STATISTICAL_RTOL)


def verdict(P, res: dict, recommended: str | None) -> None:
    """Show whether each design meets the criterion (:data:`~balloonlqr.studies.pointing_design.CRITERION_YIELD`)
    and the recommended one, with its envelope share against the paper's design as designed."""
    lines = [f"* **{r['design'].title}** {'meets' if r['monte_carlo']['yield'] >= pd_.CRITERION_YIELD else 'misses'}"
             f" it: {_interval(r['monte_carlo'])} of the samples." for r in res.values()]
    if recommended is None:
        last = "No design meets the criterion."
    else:
        r, same = res[recommended], res[recommended]["margins"] == res["as_designed"]["margins"]
        last = (f"**Recommended: {r['design'].title}** ({r['design'].remedy}). Of the envelope map's runs it holds "
                f"{_env_share(r)} within 0.1°, against {_env_share(res['as_designed'])} for the paper's design as "
                "designed" + (" (the same linear loop, so the same margins)." if same else "."))
    report.show("\n".join(lines) + "\n\n" + last, P.source)


def _arcsec(v) -> str:
    return f"{report.sig(v, 2)}″"


def dither_table(P, search: dict) -> None:
    """Show the dither search: the median peak error (over the seeds) of each amplitude × frequency at the search's
    cell, the settings beyond the amplifier's headroom struck out and the chosen one in bold."""
    ch = search["chosen"]
    rows = []
    for i, a in enumerate(P.dither_search_amplitudes_A):
        cells = []
        for j, f in enumerate(P.dither_search_frequencies_hz):
            t = _arcsec(search["peak_median_arcsec"][i][j])
            if not search["within_limit"][i]:
                t = f"~~{t}~~"
            elif ch and ch["amplitude_A"] == a and ch["frequency_hz"] == f:
                t = f"**{t}**"
            cells.append(t)
        rows.append([f"{a:g} A"] + cells)
    report.show(report.markdown_table(["amplitude"] + [f"{f:g} Hz" for f in P.dither_search_frequencies_hz], rows),
                P.source)


def race_limits_maps(P, rl: dict) -> None:
    """Show the race's map, one panel per twist period: the yield of 0.1° per cell (amplitude × balloon rate), with
    the race's line a = (Ω_B + r) P/(2π) and the unraced bearing's a = |Ω_B| P/(2π)."""
    rates = np.asarray(P.race_limits_rates_deg_s, dtype=float)
    panels, lines = [], []
    for j, per in enumerate(P.race_limits_periods_s):
        panels.append((f"race {P.race_rate_deg_s:g} °/s, P = {per:g} s", np.asarray(rl["yield"])[:, j, :]))
        lines.append({"race's line": (rates, np.asarray(rl["boundary_amplitude_deg"])[j]),
                      "as designed: a = |Ω_B| P/(2π)": (rates, np.asarray(rl["as_designed_boundary_amplitude_deg"])[j])})
    with plotting.style():
        plotting.show(plotting.envelope_figure(panels, x=P.race_limits_rates_deg_s, y=P.race_limits_amplitudes_deg,
                                               xlabel="balloon rate Ω_B (°/s)", ylabel="torsion amplitude a (°)",
                                               lines=lines), P.source)


def bounds_table(P, bounds: dict) -> None:
    """Show each design's Monte Carlo yield under each bound on the twist's amplitude, with its interval."""
    head = ["design"] + [f"a ≤ {b:g}° (n = {n})" for b, n in
                         zip(bounds["amplitude_max_deg"], next(iter(bounds["designs"].values()))["n"])]
    rows = []
    for name, d in bounds["designs"].items():
        rows.append([f"`{name}`"] + [f"{report.sig(100 * v, 3)} % ({report.sig(100 * lo, 3)}–{report.sig(100 * hi, 3)})"
                                     for v, (lo, hi) in zip(d["value"], d["interval"])])
    report.show(report.markdown_table(head, rows), P.source)


def ripple_figure(P, sweep: dict) -> None:
    """Show the ripple sweep: the median peak error against the race's rate, one curve per ripple ε, with 0.1°."""
    rates = np.asarray(P.ripple_race_rates_deg_s, dtype=float)
    x = np.where(rates > 0, rates, np.nan)
    with plotting.style():
        fig, ax = plt.subplots(figsize=(plotting.WIDTH, 3.4))
        for k, (e, ls) in enumerate(zip(P.ripple_fractions, ("-", "--", ":", "-.", (0, (5, 1, 1, 1))))):
            ax.plot(x, np.asarray(sweep["peak_median_arcsec"])[:, k], ls=ls, marker="o", ms=3, label=f"ε = {100 * e:g} %")
        ax.axhline(pt.REQUIREMENT_ARCSEC, color="0.4", ls=":", lw=1.0, label="0.1°")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("race rate r (°/s)")
        ax.set_ylabel("peak error, median over seeds (″)")
        ax.legend(fontsize=8, ncol=2)
        fig.tight_layout()
        plotting.show(fig, P.source)


def budget_table(P, budget: dict, res: dict) -> None:
    """Show what the race costs at each race rate and Coulomb factor
    (:func:`~balloonlqr.studies.pointing_design.race_budget`)."""
    head = ["race rate", "Coulomb torque", "decoupler current", "copper loss", "race servo torque",
            "race servo power", "current margin to the limit"]
    keys = ("race_rate_deg_s", "coulomb_factor", "decoupler_current_A", "copper_loss_W", "servo_torque_lbf_ft",
            "servo_power_W", "current_margin_A")
    rows = [[f"{r:g} °/s", f"×{f:g}", f"{report.sig(i, 3)} A", f"{report.sig(w, 3)} W", f"{report.sig(t, 3)} lbf·ft",
             f"{report.sig(pw, 2)} W", f"{report.sig(m, 3)} A"]
            for r, f, i, w, t, pw, m in zip(*(budget[k] for k in keys))]
    report.show(report.markdown_table(head, rows), P.source)


def backup_table(P, backup: dict) -> None:
    """Show the backup loop's median peak error per cell (amplitude × balloon rate) for each design."""
    head = ["design", "amplitude"] + [f"Ω_B = {w:g} °/s" for w in P.backup_rates_deg_s]
    rows = []
    for name, d in backup.items():
        for i, a in enumerate(P.backup_amplitudes_deg):
            rows.append([f"`{name}`" if i == 0 else "", f"{a:g}°"] + [_arcsec(v) for v in d["peak_median_arcsec"][i]])
    report.show(report.markdown_table(head, rows), P.source)


def reference_table(P, rows: list, designs: dict) -> None:
    """Show the engine against the event-based reference: per design (its title, from ``designs``) and cell, the
    largest difference of the pointing error relative to its largest value, and whether it is within the
    criterion."""
    head = ["design", "cell (a, Ω_B, P)", "largest difference", "relative", "within the criterion"]
    report.show(report.markdown_table(head, [[designs[r["design"]].title, r["cell"], _arcsec(r["max_difference_arcsec"]),
                                               f"{report.sig(r['max_difference_relative'], 2)}",
                                               "yes" if r["matched"] else "**no**"] for r in rows]), P.source)


def glue_limits(P, limits: dict, res: dict) -> None:
    """Glue the numbers of the limits' prose: the race's line at the corner, the budget, the chosen settings, the
    twist bound the recommendation holds to."""
    c, rec, b = limits["corner"], limits["recommendation"], limits["budget"]
    report.glue("pd_corner_a_deg", c.torsion_amplitude_deg)
    report.glue("pd_corner_rate_deg_s", c.balloon_rate_deg_s)
    report.glue("pd_corner_period_s", c.torsion_period_s)
    report.glue("pd_race_line_corner_deg", pd_.race_boundary_amplitude_deg(c.balloon_rate_deg_s, P.race_rate_deg_s,
                                                                          c.torsion_period_s))
    ch = limits["dither_search"]["chosen"]
    report.glue("pd_dither_A", ch["amplitude_A"])
    report.glue("pd_dither_hz", ch["frequency_hz"])
    report.glue("pd_dither_peak_arcsec", float(report.sig(ch["peak_median_arcsec"], 2)))
    report.glue("pd_headroom_A", float(report.sig(limits["dither_search"]["headroom_A"], 3)))
    report.glue("pd_breakaway_A", float(report.sig(pd_.breakaway_current_A(limits["params"], c), 3)))
    report.glue("pd_race_current_A", float(report.sig(b["decoupler_current_A"][0], 3)))
    report.glue("pd_race_loss_W", float(report.sig(b["copper_loss_W"][0], 2)))
    report.glue("pd_design_ripple_pct", 100 * P.ripple_design_fraction)


def limits_verdict(P, limits: dict, res: dict) -> None:
    """Show the recommendation from the numbers of the limits: the design and its settings, the twist bound up to
    which its yield meets the criterion, the race rate the ripple sweep supports, and the dither's best."""
    rec, bounds = limits["recommendation"], limits["bounds"]
    name = rec["design"]
    if name is None:
        report.show("No design meets the criterion, so none is recommended.", P.source)
        return
    d, row = res[name]["design"], rec["bound_design"]
    title = f"the race at {rec['race_rate_deg_s']:g} °/s" if d.race_rate_deg_s else d.title
    lines = [f"* **Fly {title}** (`{name}`): it is the design that meets the criterion (above)"
             + (f", at the rate the ripple sweep chose (above) instead of the comparison's {d.race_rate_deg_s:g} °/s."
                if row != name else ".")]
    h = rec["holds_to_amplitude_deg"]
    vals = dict(zip(bounds["amplitude_max_deg"], bounds["designs"][row]["value"]))
    if h is None:
        lines.append(f"* Under the bound study's wider periods (down to {P.bound_period_min_s:g} s) it misses the "
                     f"criterion already at a ≤ {bounds['amplitude_max_deg'][0]:g}°.")
    else:
        beyond = [b for b in bounds["amplitude_max_deg"] if b > h]
        tail = (f"; at a ≤ {beyond[0]:g}° its yield falls to {report.sig(100 * vals[beyond[0]], 3)} %" if beyond
                else ", the largest bound tried")
        lines.append(f"* It holds for a twist bounded by **a ≤ {h:g}°** with periods from {P.bound_period_min_s:g} s"
                     f"{tail}.")
    if row != name:
        h0 = rec["holds_to_amplitude_deg_at_design_rate"]
        lines.append(f"* At the comparison's {d.race_rate_deg_s:g} °/s it holds "
                     + (f"only to a ≤ {h0:g}°" if h0 is not None else
                        f"for none of the bounds (from a ≤ {bounds['amplitude_max_deg'][0]:g}°)")
                     + ": the faster race buys the margin against the shorter periods as well as the ripple.")
    r = rec["race_rate_for_ripple_deg_s"]
    if d.race_rate_deg_s:
        lines.append(f"* If its bearing's friction ripples by up to {100 * P.ripple_design_fraction:g} % once a "
                     "revolution, " + (f"**run the race at {r:g} °/s**, the slowest rate of the sweep at which every "
                                       "run at the worst corner meets 0.1° for every ripple up to that"
                                       if r is not None else "no rate of the sweep holds 0.1° at the worst corner")
                     + ".")
    ch = limits["dither_search"]["chosen"]
    dres = res.get("dither")
    if dres is not None:
        ok = dres["monte_carlo"]["yield"] >= pd_.CRITERION_YIELD
        lines.append(f"* The dither, at its best within the amplifier's limit ({ch['amplitude_A']:g} A, "
                     f"{ch['frequency_hz']:g} Hz), leaves {_arcsec(ch['peak_median_arcsec'])} at the worst corner and "
                     f"{'meets' if ok else 'misses'} the criterion: {_interval(dres['monte_carlo'])} of the samples.")
    report.show("\n".join(lines), P.source)
