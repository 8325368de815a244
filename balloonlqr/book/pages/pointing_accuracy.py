"""The tables, figures and result-dependent clauses of chapter 06 (pointing accuracy, the paper's Sec. VI).

Every function takes the chapter's :class:`~balloonlqr.chapters.pointing_accuracy.Params` first, for its sources
and its provenance line (``P.source``), then the results the notebook computed, and displays them.  The precision
policy of :mod:`balloonlqr.book.report` applies, with one addition for stick-slip: a statistic of a run whose
stick/slip transitions round-off decides (:func:`balloonlqr.studies.pointing.chaotic`) is shown by its decade,
and round-off-sized ones as the bound ``< 0.001`` (:func:`show_arcsec`); the results file stores the values.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

from .. import plotting, report
from ...chapters.pointing_records import DRIFT_BOUND_RAD, ENVELOPE_LOOPS
from ...studies import pointing as pt
from ...studies.pointing import disturbances as di

__all__ = ["CHAOTIC_MARK", "LOOP_TITLES", "show_arcsec", "glue", "config_table", "reference_table", "holding_table",
           "hold_figure", "drive_figure", "hold_table", "glue_flywheel", "spread_table", "budget", "envelope", "envelope_verdict",
           "disturbance_figure", "torsion_table", "balloon_table", "feedforward_table", "noise_table", "slews",
           "improvements", "verdict"]

#: What a table shows for a chaotic statistic that is not a headline value (the figure and the results file
#: carry it).
CHAOTIC_MARK = "†"
LOOP_TITLES = {"mimo": "MIMO", "decoupler_only": "decoupler-only", "elevation": "elevation"}


def _loop(key: str) -> str:
    """A loop as the book names it (its key in the results is code, not a word)."""
    return LOOP_TITLES.get(key, key)


def _source(key: str) -> str:
    """An error source as the book names it: ``sensor_noise`` is "sensor noise"."""
    return key.replace("_", " ")


def _in_words(text: str) -> str:
    """``text`` (a label of the results) with each loop key and error-source key in words."""
    for key in LOOP_TITLES:
        text = re.sub(rf"\b{key}\b", LOOP_TITLES[key], text)
    return re.sub(r"\b[a-z]+(?:_[a-z]+)+\b", lambda m: _source(m.group(0)), text)


def show_arcsec(value, sources, *, headline: bool = True) -> str:
    """An error statistic for the book: a bound if round-off-sized, else 3 digits if not chaotic.

    A chaotic one shows its decade when ``headline`` (the chapter's headline values lie well inside their
    decades), split at the 0.1° requirement where the decade holds it (``10²–360``, ``360–10³``), else
    :data:`CHAOTIC_MARK`.
    """
    if value is None:
        return "n/a"
    if value < pt.ROUND_OFF_ARCSEC:
        return "< 0.001"
    if pt.chaotic(sources):
        return report.decade(value, split=pt.REQUIREMENT_ARCSEC) if headline else CHAOTIC_MARK
    return report.sig(value, 3)


def _yes(x) -> str:
    return "yes" if x else "no"


def _table(P, headers, rows) -> None:
    report.show(report.markdown_table(headers, rows), P.source)


def _figure(P, make, *args, **kw) -> None:
    with plotting.style():
        plotting.show(make(*args, **kw), P.source)


def glue(values: dict, prefix: str = "pa_") -> None:
    """Glue each number of ``values`` for the prose, as ``<prefix><name>``."""
    for name, value in values.items():
        report.glue(prefix + name, value)


# -- the assumptions, the friction checks ---------------------------------------------------------------


def config_table(P) -> None:
    """Every magnitude with its source, unit and reason (:data:`~balloonlqr.studies.pointing.CONFIG_NOTES`)."""
    rows = []
    for f in dataclasses.fields(P.config):
        source, unit, why = pt.CONFIG_NOTES[f.name]
        v = getattr(P.config, f.name)
        value = str(v) if isinstance(v, bool) else f"`{v}`" if isinstance(v, str) else report.sig(v, 6)
        rows.append([_source(source), f"`{f.name}`", value, unit, why])
    _table(P, ["source", "parameter", "value", "unit", "why this value"], rows)


def reference_table(P, check: dict) -> None:
    """The engine against the event-based reference, by the criterion fixed in advance."""
    _table(P, ["run", "max |Δangle| / max |error|", "within 0.1 %"],
           [[_in_words(c["case"]), report.below(c["max_difference_relative"], pt.REFERENCE_TOLERANCE), _yes(c["matched"])]
            for c in check["reference"]])


def holding_table(P, check: dict) -> None:
    """How far each stuck bearing moved under 0.9 T_S in an hour, as a bound."""
    _table(P, ["bearing held", "relative angle moved (rad)"],
           [[k, report.below(v, DRIFT_BOUND_RAD)] for k, v in check["holding_drift_rad"].items()])


# -- the holds -------------------------------------------------------------------------------------------


def hold_figure(P, runs: dict) -> None:
    """The pointing error of each hold against time, and its histogram."""
    _figure(P, plotting.pointing_hold_figure, runs, requirement_arcsec=pt.REQUIREMENT_ARCSEC,
            window_s=pt.HOLD_WINDOW_S)


def drive_figure(P, runs: dict) -> None:
    """The flywheel speed and the amplifier outputs of each hold."""
    _figure(P, plotting.pointing_drive_figure, runs, voltage_limit=P.voltage_limit_V)


def hold_table(P, modes: dict) -> None:
    """The hold statistics of every loop (with ``sources: []``, first what an empty source list means)."""
    if not P.sources:
        report.show("No error source is switched on (`sources: []`): every hold below is the ideal loop, the "
                    "exact-hold check. It holds its target to round-off, so every statistic is the bound < 0.001″, "
                    "the error budget has no source to split, and no change can buy accuracy. The runs that switch "
                    "on a source of their own (the released twist, the balloon's rate, the sensor-noise levels and "
                    "the windup slews) still show it.")
    rows = []
    for loop, m in modes.items():
        src = pt.loop_sources(loop, P.sources)
        rows.append([_loop(loop)] + [show_arcsec(m[k], src) for k in ("rms_error_arcsec", "p95_error_arcsec",
                                                                 "peak_error_arcsec")]
                    + [_yes(m["meets_0p1_deg"]), _yes(m["saturated_fraction"] > 0),
                       ", ".join(f"{b} {_yes(k)}" for b, k in m["stick_events"].items())])
    _table(P, ["mode", "rms (″)", "95 % (″)", "peak (″)", "peak ≤ 0.1°", "at a limit", "stick-slip"], rows)


def glue_flywheel(m: dict) -> None:
    """The MIMO wheel's speed range over the hold, rounded outward to 10 rpm (``pa_rpm_low``, ``pa_rpm_high``)."""
    glue({"rpm_low": 10 * np.floor(m["flywheel_rpm_min"] / 10), "rpm_high": 10 * np.ceil(m["flywheel_rpm_max"] / 10)})


def spread_table(P, spread: dict) -> None:
    """The relative seed-to-seed spread of each loop's rms (max/min − 1), as a decade."""
    _table(P, ["mode", "rms spread over the seeds (max/min − 1)"],
           [[_loop(loop), report.decade(v["max"] / v["min"] - 1) if v["min"] > 0 else "n/a"] for loop, v in spread.items()])


def budget(P, budget: dict) -> None:
    """The error budget: each source alone and all but each, per loop (table), and its bars (figure)."""
    rows, bars = [], []
    for s in P.sources:
        row = [_source(s)]
        for loop in pt.LOOPS:
            a, w = budget[loop]["alone"][s], budget[loop]["without"][s]
            rest = [x for x in pt.loop_sources(loop, P.sources) if x != s]
            row += [show_arcsec(a and a["rms_error_arcsec"], [s]),
                    show_arcsec(w and w["rms_error_arcsec"], rest, headline=False)]
        rows.append(row)
        bars.append((f"{s} alone", {m: budget[m]["alone"][s] and budget[m]["alone"][s]["rms_error_arcsec"]
                                    for m in pt.LOOPS}))
    total, combined = ["all together"], ["RSS of the single sources"]
    for loop in pt.LOOPS:
        total += [show_arcsec(budget[loop]["all"]["rms_error_arcsec"], pt.loop_sources(loop, P.sources)), ""]
        combined += [show_arcsec(pt.rss_alone(budget[loop]), []), ""]
    bars.append(("all together", {m: budget[m]["all"]["rms_error_arcsec"] for m in pt.LOOPS}))
    _table(P, ["source"] + [f"{_loop(loop)} {k} (″ rms)" for loop in pt.LOOPS for k in ("alone", "all but")],
           rows + [total, combined])
    _figure(P, plotting.budget_figure, bars, requirement_arcsec=pt.REQUIREMENT_ARCSEC)


# -- the envelope ----------------------------------------------------------------------------------------


def _where(yld, amps) -> str:
    """Up to which amplitude every cell of one rate meets 0.1° in every seed."""
    ok = None
    for a, y in zip(amps, yld):
        if y < 1.0:
            break
        ok = a
    return "at no amplitude" if ok is None else ("only without twist" if ok == 0 else f"up to a = {ok:g}°")


def envelope(P, env: dict) -> None:
    """The two maps (yield of 0.1° per cell, one panel per azimuth loop), and where each loop meets 0.1° in
    every seed at each balloon rate, against the boundary a = Ω_B P/(2π)."""
    rates, amps, factors = P.envelope_rates_deg_s, P.envelope_amplitudes_deg, P.envelope_coulomb_factors
    _figure(P, plotting.envelope_figure, [(LOOP_TITLES[loop], env["rate"][loop]["yield"]) for loop in ENVELOPE_LOOPS],
            x=rates, y=amps, xlabel="balloon rate Ω_B (°/s)", ylabel="torsion amplitude a (°)",
            lines={"a = Ω_B P/(2π)": (np.asarray(rates, dtype=float), env["boundary_deg"])})
    _figure(P, plotting.envelope_figure, [(LOOP_TITLES[loop], env["coulomb"][loop]["yield"]) for loop in ENVELOPE_LOOPS],
            x=amps, y=factors, xlabel="torsion amplitude a (°)", ylabel="factor on the Coulomb torques",
            lines={"breakaway = 5 A · K_D": ([amps[0], amps[-1]], [env["limit_factor"]] * 2),
                   f"a = Ω_B P/(2π) at {P.balloon_rate_deg_s:g}°/s": ([env["default_boundary_deg"]] * 2,
                                                                       [factors[0], factors[-1]])})
    rows = [[f"{w:g}", report.sig(env["boundary_deg"][j], 3)]
            + [_where(np.asarray(env["rate"][loop]["yield"])[:, j], amps) for loop in ENVELOPE_LOOPS]
            for j, w in enumerate(rates)]
    _table(P, ["Ω_B (°/s)", "boundary a (°)"] + [f"{LOOP_TITLES[loop]} meets 0.1° in all {len(env['seeds'])} seeds"
                                                 for loop in ENVELOPE_LOOPS], rows)


def envelope_verdict(P, env: dict) -> None:
    """The conditional verdict at the chapter's balloon rate, when it is a column of the map."""
    if P.balloon_rate_deg_s not in P.envelope_rates_deg_s:
        return
    j = P.envelope_rates_deg_s.index(P.balloon_rate_deg_s)
    side = "above" if P.torsion_amplitude_deg > env["default_boundary_deg"] else "below"
    lines = [f"- {LOOP_TITLES[loop]}: {_where(np.asarray(env['rate'][loop]['yield'])[:, j], P.envelope_amplitudes_deg)};"
             for loop in ENVELOPE_LOOPS]
    report.show("\n".join(lines + [f"- this chapter's a = {P.torsion_amplitude_deg:g}° lies **{side}** the boundary "
                                   f"{report.sig(env['default_boundary_deg'], 3)}°."]), P.source)


# -- the flight-like disturbances ------------------------------------------------------------------------


def disturbance_figure(P, which: str, data: dict, boundary_deg: float | None = None) -> None:
    """The figure of one disturbance: ``torsion`` (the released twist's amplitude), ``balloon`` (the rate
    under both models) or ``feedforward`` (the errors against the feed-forward's estimate of T_C)."""
    az = (("mimo", "MIMO"), ("decoupler_only", "decoupler-only"))
    if which == "torsion":
        panels = [("the twist released from its initial amplitude", "twist amplitude (°)",
                   [(name, *data[loop]["series"]) for loop, name in az], {"a = Ω_B P/(2π) of the mode": boundary_deg},
                   True)]
        xlabel = "t (s)"
    elif which == "balloon":
        panels = [(f"balloon rate, {model.replace('_', '-')}\n(first seed)", "Ω_B (°/s)",
                   [("rate", data[model]["series"][0] / 3600, data[model]["series"][1])],
                   {"turn rate": data["turn_rate_deg_s"], "zero": 0.0}, False) for model in pt.CHOICES["balloon_rate_model"]]
        xlabel = "t (h)"
    else:
        curves = [(f"{name} {s}", data["factors"], data[loop][f"{s}_error_arcsec"]) for s in ("rms", "peak")
                  for loop, name in az]
        panels = [("friction feed-forward, estimate off", "error (″)", curves, {"0.1°": pt.REQUIREMENT_ARCSEC}, True)]
        xlabel = "feed-forward T_C estimate / true T_C"
    _figure(P, plotting.series_figure, panels, xlabel=xlabel)


def _verdict(value: float) -> str:
    """Meets or misses 0.1°: only stated when the value is more than a factor 1.5 from it (chaotic values)."""
    if value <= pt.REQUIREMENT_ARCSEC / 1.5:
        return "meets 0.1°"
    return "misses 0.1°" if value >= 1.5 * pt.REQUIREMENT_ARCSEC else "within a factor 1.5 of 0.1° (see the results file)"


def torsion_table(P, tor: dict, boundary_deg: float) -> None:
    """The released twist after the first minute against the mode's line, and the verdicts far from 0.1°."""
    rows = []
    for loop in di.TORSION_LOOPS:
        m, a = tor[loop], tor[loop]["amplitude_after_window_deg"]
        rows.append([LOOP_TITLES[loop], "below 1°" if a < 1.0 else "above 1°",
                     "above" if a > boundary_deg else "below", _verdict(m["rms_error_arcsec"]),
                     _verdict(m["peak_error_arcsec"])])
    _table(P, ["loop", "twist after the first minute", "against a = Ω_B P/(2π)", "rms", "peak"], rows)


def balloon_table(P, bal: dict) -> None:
    """The balloon's rate under both models, over the seeds."""
    n = len(bal["gauss_markov"]["std_deg_s"])
    rows = [[model.replace("_", "-"), report.sig(b["pooled_std_deg_s"], 2),
             f"{report.sig(min(b['std_deg_s']), 2)}–{report.sig(max(b['std_deg_s']), 2)}",
             f"{b['reversed']} of {n}", report.sig(b["min_deg_s"], 2)]
            for model, b in ((m, bal[m]) for m in pt.CHOICES["balloon_rate_model"])]
    _table(P, ["rate model", "std about the turn rate (°/s)", "each seed (°/s)", "turned backwards",
               "lowest rate (°/s)"], rows)


def feedforward_table(P, ff: dict) -> None:
    """The verdict on 0.1° of each loop's peak at each estimate factor, where it is far from 0.1°."""
    _table(P, ["loop"] + [f"peak, estimate ×{f:g}" for f in ff["factors"]],
           [[LOOP_TITLES[loop]] + [_verdict(v).split(" (")[0] for v in ff[loop]["peak_error_arcsec"]]
            for loop in di.TORSION_LOOPS])


# -- noise, slews, improvements, the verdict ------------------------------------------------------------


def noise_table(P, levels, noise: dict) -> None:
    """The rms error of each loop at each sensor-noise factor."""
    _table(P, ["mode"] + [f"noise ×{k:g} (″ rms)" for k in levels],
           [[_loop(loop)] + [report.sig(v, 3) for v in vals] for loop, vals in noise.items()])


def slews(P, runs: dict, windup: dict, slew: dict) -> None:
    """The MIMO slew with anti-windup on and off (figure), and every slew's overshoot and settling (table)."""
    _figure(P, plotting.windup_figure, runs, command_deg=P.command_deg)
    rows = [[f"MIMO, saturation only, anti-windup {k}", report.sig(v["overshoot_deg"], 3),
             report.settling(v["time_to_0p1_deg_s"], unit=" s"), report.sig(v["saturated_fraction"], 3)]
            for k, v in windup.items()]
    for loop, v in slew.items():
        c, t_in = pt.chaotic(pt.loop_sources(loop, P.sources)), v["time_to_0p1_deg_s"]
        rows.append([f"{_loop(loop)}, all sources", report.decade(v["overshoot_deg"]) if c else report.sig(v["overshoot_deg"], 3),
                     "never (in the run)" if t_in is None
                     else (report.decade(t_in) + " s" if c else report.settling(t_in, unit=" s")),
                     _yes(v["saturated_fraction"] > 0)])
    _table(P, ["run", "overshoot (deg)", "time to stay within 0.1°", "fraction at a limit"], rows)


def improvements(P, imp: dict) -> None:
    """The four changes against the design as it is: table, bars, and the most helpful two for MIMO."""
    _table(P, ["change"] + [f"{_loop(m)} rms (″)" for m in pt.LOOPS] + ["meets 0.1°"],
           [[name] + [show_arcsec(v[m]["rms_error_arcsec"], pt.loop_sources(m, P.sources)) for m in pt.LOOPS]
            + [", ".join(_loop(m) for m in pt.LOOPS if v[m]["meets_0p1_deg"]) or "none"] for name, v in imp.items()])
    _figure(P, plotting.budget_figure, [(name, {m: v[m]["rms_error_arcsec"] for m in pt.LOOPS})
                                        for name, v in imp.items()], requirement_arcsec=pt.REQUIREMENT_ARCSEC)
    rank = pt.rank_improvements(imp, "mimo")
    if rank[0] == "as designed":
        print("MIMO: no change helps; the design as it is holds best")
    else:
        print(f"MIMO: the most helpful change is {rank[0]}, the next {rank[1]}")


def verdict(P, verdict: dict, modes: dict, imp: dict, budget: dict) -> None:
    """The chapter's answer to Sec. VI from this run's numbers (decades where chaotic): each loop's verdict and
    the anchors its rms reaches, the factor each of stiction and the torsion costs, the most helpful change."""
    lines = []
    for loop, v in verdict.items():
        m, src = modes[loop], pt.loop_sources(loop, P.sources)
        reached = ", ".join(v["anchors_reached"]) or "none of the anchors"
        lines.append(f"- **{_loop(loop)}: {'meets' if v['meets_0p1_deg'] else 'misses'} 0.1°**: peak "
                     f"{show_arcsec(m['peak_error_arcsec'], src)}″, rms {show_arcsec(m['rms_error_arcsec'], src)}″ "
                     f"(within the level of: {reached}); stick-slip: {_yes(any(m['stick_events'].values()))}.")
    az = [m for m in ("mimo", "decoupler_only") if m in imp["as designed"]]
    if set(P.sources) >= {"stiction", "flight_train_torsion"}:
        lines += [f"- {_loop(m)}: the rms error falls by a factor of " + ", ".join(
            f"{report.decade(budget[m]['all']['rms_error_arcsec'] / budget[m]['without'][s]['rms_error_arcsec'])} "
            f"without {_source(s)}" for s in ("stiction", "flight_train_torsion")) + "." for m in az]
    lines.append("- the change that buys the most: " + "; ".join(f"{_loop(m)}: **{pt.rank_improvements(imp, m)[0]}**"
                                                                  for m in az) + ".")
    report.show("\n".join(lines), P.source)
