"""The pointing chapter's flight-like disturbances section: the torsion released as a mode, the balloon's rate
bounded, and the friction feed-forward on its encoder with its estimate off.

:func:`compute` runs :mod:`balloonlqr.studies.pointing.disturbances` with the chapter's settings;
:func:`show` draws its figures and states what they show; :func:`records` builds the ``torsion_mode``,
``balloon_rate`` and ``friction_feedforward`` results records.  Statistics of runs with stick/slip are
chaotic (:func:`balloonlqr.studies.pointing.chaotic`): the text states only the verdicts far from 0.1°,
the figures and the results file carry their values.
"""

from __future__ import annotations

import numpy as np

from ..book import plotting, report
from ..model.torsion import isolated_period
from ..studies import pointing as pt
from ..studies.pointing import disturbances as di
from ..studies.pointing import envelope as pe
from .pointing_records import record

__all__ = ["TORSION_RUN_S", "compute", "show", "records"]

#: The released twist's holds last at most this long, s (the twist is gone within the first minute).
TORSION_RUN_S = 600.0


def compute(ch) -> dict:
    """The three studies with the chapter's settings (``ch``: the chapter's study)."""
    P = ch.P
    kw = {k: v for k, v in ch.common.items() if k not in ("config", "seed")}
    seeds = pt.spawned_seeds(P.seed, P.envelope_seeds)
    return {
        "torsion": di.released_torsion(ch.params, ch.gains, config=P.config, sources=P.sources,
                                       duration_s=min(P.hold_duration_s, TORSION_RUN_S), seed=P.seed, **kw),
        "balloon": di.balloon_rates(ch.params, ch.gains["mimo"], config=P.config, seeds=seeds,
                                    duration_s=P.hold_duration_s, **kw),
        "feedforward": di.feedforward_errors(ch.params, ch.gains, factors=P.friction_estimate_errors,
                                             sources=P.sources, duration_s=P.hold_duration_s, config=P.config,
                                             seed=P.seed, **kw),
        "boundary_deg": float(pe.boundary_amplitude_deg(P.balloon_rate_deg_s, isolated_period(ch.params))),
        "decay_deg_per_cycle": float(np.degrees(4 * P.coulomb_D / ch.params.k_BD)),
    }


def _torsion_figure(tor: dict, boundary_deg: float):
    curves = [(name, *tor[loop]["series"]) for loop, name in (("mimo", "MIMO"), ("decoupler_only", "decoupler-only"))]
    return plotting.series_figure(
        [("the twist released from its initial amplitude", "twist amplitude (°)", curves,
          {"a = Ω_B P/(2π) of the mode": boundary_deg}, True)], xlabel="t (s)")


def _balloon_figure(bal: dict):
    panels = []
    for model in pt.CHOICES["balloon_rate_model"]:
        t, v = bal[model]["series"]
        panels.append((f"balloon rate, {model.replace('_', '-')} (first seed)", "Ω_B (°/s)", [("rate", t / 3600, v)],
                       {"turn rate": bal["turn_rate_deg_s"], "zero": 0.0}, False))
    return plotting.series_figure(panels, xlabel="t (h)")


def _feedforward_figure(ff: dict):
    curves = [(f"{name} rms", ff["factors"], ff[loop]["rms_error_arcsec"])
              for loop, name in (("mimo", "MIMO"), ("decoupler_only", "decoupler-only"))]
    curves += [(f"{name} peak", ff["factors"], ff[loop]["peak_error_arcsec"])
               for loop, name in (("mimo", "MIMO"), ("decoupler_only", "decoupler-only"))]
    return plotting.series_figure([("friction feed-forward, estimate off", "error (″)", curves,
                                    {"0.1°": pt.REQUIREMENT_ARCSEC}, True)],
                                  xlabel="feed-forward T_C estimate / true T_C")


def _verdict(value: float) -> str:
    """Meets or misses 0.1°: only stated when the value is more than a factor 1.5 from it (chaotic values)."""
    if value <= pt.REQUIREMENT_ARCSEC / 1.5:
        return "meets 0.1°"
    if value >= 1.5 * pt.REQUIREMENT_ARCSEC:
        return "misses 0.1°"
    return "is within a factor 1.5 of 0.1° (see the results file)"


def _size(tor: dict) -> str:
    """How small the twist stays after the first minute, in both loops (robust words, not chaotic digits)."""
    a = max(tor[loop]["amplitude_after_window_deg"] for loop in di.TORSION_LOOPS)
    return "below 1°" if a < 1.0 else "above 1° (in at least one)"


def _side(tor: dict, boundary_deg: float) -> str:
    """Whether the remaining twist lies above the mode's line a = Ω_B P/(2π) (the bearing reverses) in both loops."""
    above = [tor[loop]["amplitude_after_window_deg"] > boundary_deg for loop in di.TORSION_LOOPS]
    if all(above):
        return "yet above"
    if not any(above):
        return "below"
    return "in one loop above, in the other below,"


def torsion_text(P, dist: dict) -> str:
    """What the released twist does, beside the prescribed one and EBEX's free payload."""
    tor = dist["torsion"]
    lines = [
        f"Released as a mode (`torsion_model: mode`), the twist swings with the period the plant gives it: "
        f"{report.sig(tor['period_s'], 4)} s measured on the ideal MIMO loop from a "
        f"{di.PERIOD_CHECK['amplitude_deg']:g}° twist, against {report.sig(tor['period_model_s'], 4)} s for the "
        "decoupler body on k_BD against the balloon (`isolated_period`): they differ by "
        f"{report.sig(100 * abs(tor['period_s'] / tor['period_model_s'] - 1), 1)} %, within the 1 % stated in "
        "advance (a test asserts it). That is the "
        "suspension's own mode above an isolated gondola. The 68 s of the prescribed twist, and EBEX 2013's "
        "79 ± 12 s, are a whole payload swinging on its flight train, which an active decoupler prevents.",
        f"Released from {tor['released_deg']:g}°, with every source on, in holds of "
        f"{min(P.hold_duration_s, TORSION_RUN_S):g} s, the bearing's friction takes the energy "
        f"out (figure): each cycle removes 4 T_C/k_BD = {report.sig(dist['decay_deg_per_cycle'], 2)}° of amplitude. "
        f"After the first minute its amplitude is {_size(tor)} in both loops, and "
        f"{_side(tor, dist['boundary_deg'])} the line a = Ω_B P/(2π) = {report.sig(dist['boundary_deg'], 2)}° "
        "of this mode (below the line the bearing would stop reversing).",
    ]
    for loop, name in (("mimo", "MIMO"), ("decoupler_only", "Decoupler-only")):
        m = tor[loop]
        lines.append(f"* {name}: rms {_verdict(m['rms_error_arcsec'])}, peak {_verdict(m['peak_error_arcsec'])}.")
    lines.append("The prescribed twist stays the chapter's default, as the stated worst case, and the envelope maps "
                 "sweep its amplitude.")
    return "\n\n".join(lines[:2]) + "\n\n" + "\n".join(lines[2:-1]) + "\n\n" + lines[-1]


def balloon_text(P, dist: dict) -> str:
    """The balloon's rate under both models, over the seeds."""
    bal, n = dist["balloon"], len(dist["balloon"]["gauss_markov"]["std_deg_s"])
    gm, rw = bal["gauss_markov"], bal["random_walk"]
    return (f"Over {n} seeds of {P.hold_duration_s / 3600:g} h, the damped (Gauss-Markov) balloon's rate has a "
            f"standard deviation about its turn rate of {report.sig(gm['pooled_std_deg_s'], 2)} °/s (each seed "
            f"{report.sig(min(gm['std_deg_s']), 2)}–{report.sig(max(gm['std_deg_s']), 2)} °/s), against the stated "
            f"σ = {bal['sigma_deg_s']:g} °/s; {gm['reversed']} of {n} balloons turned backwards. The random walk "
            f"(no damping) reaches {report.sig(rw['pooled_std_deg_s'], 2)} °/s, and {rw['reversed']} of {n} "
            f"balloons turned backwards (lowest rate {report.sig(rw['min_deg_s'], 2)} °/s). A test runs 10 h "
            "of 5 seeds and holds the Gauss-Markov σ within 20 % of the stated one.")


def feedforward_text(P, dist: dict) -> str:
    """The feed-forward on the encoder, with its estimate of T_C off."""
    ff = dist["feedforward"]
    cfg = P.config
    lsb = 1296000 / 2**cfg.encoder_bits if cfg.encoder_bits else 0.0
    parts = []
    for loop, name in (("mimo", "MIMO"), ("decoupler_only", "decoupler-only")):
        parts.append(f"{name} peak " + ", ".join(f"×{f:g} {_verdict(v).split(' (')[0]}" for f, v in
                                                zip(ff["factors"], ff[loop]["peak_error_arcsec"])))
    return (f"The feed-forward reads only the bearing's encoder: {cfg.encoder_bits} bits over a turn "
            f"({report.sig(lsb, 3)}″ a count), differenced over the {P.dt:g} s sample, so that a count per sample is "
            f"{report.sig(lsb / P.dt / 3600, 2)} °/s; a reversal is seen a sample late, and not at all while the "
            "bearing creeps below a count per sample. A test perturbs the true state where no sensor sees it and "
            "checks that the command does not change. With the estimate of T_C off by the factors shown "
            "(figure): " + "; ".join(parts) + ". Over-compensated, the feed-forward chatters, and these runs move "
            "with round-off more than the chapter's others: the chapter reruns them on the plant changed by "
            "±1e-12, and `verify` compares them within twice the largest change measured "
            "(`statistical.groups` of the results file).")


def show(ch, dist: dict) -> None:
    """The figures and texts of the section."""
    P = ch.P
    with plotting.style():
        ch.figure(_torsion_figure(dist["torsion"], dist["boundary_deg"]))
    ch.show(torsion_text(P, dist))
    with plotting.style():
        ch.figure(_balloon_figure(dist["balloon"]))
    ch.show(balloon_text(P, dist))
    with plotting.style():
        ch.figure(_feedforward_figure(dist["feedforward"]))
    ch.show(feedforward_text(P, dist))


def _plain(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "series"}


def records(dist: dict) -> dict:
    """The ``torsion_mode``, ``balloon_rate`` and ``friction_feedforward`` results records."""
    tor, bal, ff = dist["torsion"], dist["balloon"], dist["feedforward"]
    return {
        "torsion_mode": {k: (_plain(v) if isinstance(v, dict) else v) for k, v in tor.items()}
        | {"boundary_amplitude_deg": dist["boundary_deg"]},
        "balloon_rate": {k: (_plain(v) if isinstance(v, dict) else v) for k, v in bal.items()},
        "friction_feedforward": {"factors": ff["factors"]} | {     # its round-off spread: under statistical.groups
            loop: {k: [record(x) for x in v] for k, v in ff[loop].items()} for loop in pt.LOOPS},
    }
