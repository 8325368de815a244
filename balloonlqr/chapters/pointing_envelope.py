"""The pointing chapter's envelope section (issue 19, A): where the verdict on 0.1° flips, as two maps.

:func:`compute` runs the two maps of :mod:`balloonlqr.studies.pointing.envelope` for the MIMO and the
decoupler-only loops with the chapter's settings; :func:`figures` draws them with the analytic boundary
``a = Ω_B P/(2π)`` and the amplifier's breakaway limit; :func:`envelope_text` states the conditional
verdict; :func:`envelope_records` builds the ``envelope`` and ``coulomb_envelope`` results records.
"""

from __future__ import annotations

import numpy as np

from ..book import plotting, report
from ..studies import pointing as pt
from ..studies.pointing import envelope as pe

__all__ = ["ENVELOPE_LOOPS", "LOOP_TITLES", "sources", "run_settings", "compute", "figures", "envelope_text", "headline", "envelope_records", "yield_tolerance"]

#: The loops the maps cover: the azimuth loops (the elevation axis sees neither the twist nor the balloon).
ENVELOPE_LOOPS = ("mimo", "decoupler_only")
LOOP_TITLES = {"mimo": "MIMO", "decoupler_only": "decoupler-only"}


def sources(P) -> list:
    """The envelope's error sources: the chapter's, without the wind unless ``envelope_wind`` (the wind
    random-walks the balloon's rate, which is the map's axis)."""
    return [s for s in P.sources if P.envelope_wind or s != "wind"]


def run_settings(ch) -> dict:
    """The keywords of every envelope hold: the chapter's shared settings (``ch.common``) but the configuration
    and the seed, which each cell and seed sets, with the envelope's sources and length."""
    common = {k: v for k, v in ch.common.items() if k not in ("config", "seed")}
    return {**common, "sources": sources(ch.P), "duration_s": ch.P.envelope_duration_s}


def compute(ch) -> dict:
    """Both maps for both azimuth loops, with the chapter's settings (``ch``: the chapter's study)."""
    P, cfg = ch.P, ch.P.config.replace(torsion_model="prescribed")     # the maps sweep the prescribed twist
    seeds = pt.spawned_seeds(P.seed, P.envelope_seeds)
    kw = dict(seeds=seeds, **run_settings(ch))
    rate_map = {loop: pe.envelope(loop, ch.params, ch.gains[loop], cfg, amplitudes_deg=P.envelope_amplitudes_deg,
                                  rates_deg_s=P.envelope_rates_deg_s, **kw) for loop in ENVELOPE_LOOPS}
    coulomb_map = {loop: pe.coulomb_envelope(loop, ch.params, ch.gains[loop], cfg, factors=P.envelope_coulomb_factors,
                                             amplitudes_deg=P.envelope_amplitudes_deg, **kw)
                   for loop in ENVELOPE_LOOPS}
    return {"rate": rate_map, "coulomb": coulomb_map, "seeds": seeds,
            "boundary_deg": pe.boundary_amplitude_deg(np.asarray(P.envelope_rates_deg_s, dtype=float),
                                                     P.torsion_period_s),
            "default_boundary_deg": float(pe.boundary_amplitude_deg(P.balloon_rate_deg_s, P.torsion_period_s)),
            "limit_factor": pe.breakaway_limit_factor(ch.params, cfg)}


def figures(P, env: dict) -> list:
    """The two map figures (yield of 0.1° per cell, one panel per azimuth loop)."""
    names = LOOP_TITLES
    rates, amps, factors = P.envelope_rates_deg_s, P.envelope_amplitudes_deg, P.envelope_coulomb_factors
    first = plotting.envelope_figure(
        [(names[loop], env["rate"][loop]["yield"]) for loop in ENVELOPE_LOOPS], x=rates, y=amps,
        xlabel="balloon rate Ω_B (°/s)", ylabel="torsion amplitude a (°)",
        lines={"a = Ω_B P/(2π)": (np.asarray(rates, dtype=float), env["boundary_deg"])})
    second = plotting.envelope_figure(
        [(names[loop], env["coulomb"][loop]["yield"]) for loop in ENVELOPE_LOOPS], x=amps, y=factors,
        xlabel="torsion amplitude a (°)", ylabel="factor on the Coulomb torques",
        lines={"breakaway = 5 A · K_D": ([amps[0], amps[-1]], [env["limit_factor"]] * 2),
               f"a = Ω_B P/(2π) at {P.balloon_rate_deg_s:g}°/s": ([env["default_boundary_deg"]] * 2,
                                                                   [factors[0], factors[-1]])})
    return [first, second]


def _met_everywhere_below(yld, amps) -> float | None:
    """The largest amplitude up to which every cell of one rate meets 0.1° in every seed (None: not even a = first)."""
    ok = None
    for a, y in zip(amps, yld):
        if y < 1.0:
            break
        ok = a
    return ok


def _where(yld, amps) -> str:
    a = _met_everywhere_below(yld, amps)
    if a is None:
        return "at no amplitude"
    return "only without twist" if a == 0 else f"up to a = {a:g}°"


def envelope_text(P, env: dict) -> str:
    """Where each azimuth loop meets 0.1° in every seed, at each balloon rate, against the boundary."""
    amps, rates = P.envelope_amplitudes_deg, P.envelope_rates_deg_s
    lines = []
    for loop in ENVELOPE_LOOPS:
        y = np.asarray(env["rate"][loop]["yield"])
        parts = [f"{w:g}°/s: {_where(y[:, j], amps)} (boundary {report.sig(env['boundary_deg'][j], 3)}°)"
                 for j, w in enumerate(rates)]
        lines.append(f"- **{LOOP_TITLES[loop]}** meets 0.1° in all {len(env['seeds'])} seeds at " + "; ".join(parts))
    return "\n".join(lines)


def headline(P, env: dict) -> str:
    """The conditional verdict at the chapter's balloon rate (when it is a column of the map), for the verdict."""
    if P.balloon_rate_deg_s not in P.envelope_rates_deg_s:
        return ""
    j = P.envelope_rates_deg_s.index(P.balloon_rate_deg_s)
    wind = "with" if P.envelope_wind else "without"
    parts = [f"{LOOP_TITLES[loop]} {_where(np.asarray(env['rate'][loop]['yield'])[:, j], P.envelope_amplitudes_deg)}"
             for loop in ENVELOPE_LOOPS]
    side = "above" if P.torsion_amplitude_deg > env["default_boundary_deg"] else "below"
    return (f"**The verdict depends on the twist.** {wind.capitalize()} wind, at Ω_B = {P.balloon_rate_deg_s:g}°/s, "
            f"the loops meet 0.1° in every seed: {'; '.join(parts)}. The boundary Ω_B P/(2π) is "
            f"{report.sig(env['default_boundary_deg'], 3)}°, and this chapter's a = {P.torsion_amplitude_deg:g}° "
            f"lies {side} it.")


def yield_tolerance(env: dict) -> float:
    """How far round-off can move a cell's yield: the largest fraction of one cell's seeds whose peak lies
    within :data:`~balloonlqr.studies.pointing.STATISTICAL_RTOL` of the 0.1° requirement (those seeds
    can cross it when the stick/slip statistics move by that much)."""
    req, rt = pt.REQUIREMENT_ARCSEC, pt.STATISTICAL_RTOL
    worst = 0.0
    for grid in (env["rate"], env["coulomb"]):
        for m in grid.values():
            near = np.abs(np.asarray(m["peak_error_arcsec"]) - req) <= rt * req
            worst = max(worst, float(near.mean(axis=-1).max()))
    return worst


def envelope_records(P, env: dict) -> dict:
    """The ``envelope`` and ``coulomb_envelope`` results records (yields per cell, and the first map's median rms
    and peak error over the seeds per cell; the analytic lines)."""
    def yields(grid):
        return {f"{loop}_yield": np.asarray(grid[loop]["yield"]).tolist() for loop in ENVELOPE_LOOPS}

    def medians(grid):          # each cell's median over its seeds (the Explore page shows them)
        return {f"{loop}_{stat}_arcsec_median": np.median(grid[loop][f"{stat}_error_arcsec"], axis=-1).tolist()
                for loop in ENVELOPE_LOOPS for stat in ("rms", "peak")}
    common = {"n_seeds": len(env["seeds"]), "duration_s": P.envelope_duration_s, "sources": sources(P)}
    return {
        "envelope": {"amplitude_deg": list(P.envelope_amplitudes_deg), "balloon_rate_deg_s": list(P.envelope_rates_deg_s),
                     **yields(env["rate"]), **medians(env["rate"]),
                     "boundary_amplitude_deg": np.asarray(env["boundary_deg"]).tolist(),
                     **common},
        "coulomb_envelope": {"coulomb_factor": list(P.envelope_coulomb_factors),
                             "amplitude_deg": list(P.envelope_amplitudes_deg), **yields(env["coulomb"]),
                             "breakaway_limit_factor": env["limit_factor"],
                             "boundary_amplitude_deg": env["default_boundary_deg"], **common},
    }
