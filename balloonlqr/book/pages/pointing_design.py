"""The design chapter's tables, figure and verdict clauses (notebook ``08_pointing_design``).

Each function takes the chapter's :class:`~balloonlqr.chapters.pointing_design.Params` (for its provenance
line, ``P.source``) and the comparison the notebook computed: ``res``, design name -> ``design``,
``envelope``, ``monte_carlo`` and ``margins`` (see :mod:`balloonlqr.studies.pointing_design`).
"""

from __future__ import annotations

import numpy as np

from ...studies import pointing as pt
from ...studies import pointing_design as pd_
from ...studies import uncertainty as un
from ...studies.pointing import envelope as pe
from .. import plotting, report

__all__ = ["share", "designs_table", "results_table", "envelope_maps", "verdict", "glue_numbers"]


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
    lo, hi = mc["interval"]
    return f"{mc['meets']} of {mc['n']} ({report.sig(100 * lo, 3)}–{report.sig(100 * hi, 3)} %)"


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
