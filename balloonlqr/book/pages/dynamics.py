"""The tables and figure of chapter 01 (Sec. II, the dynamics), formatted from the notebook's results.

Each function displays its table or figure stamped with ``source`` (``P.source``, the run's provenance).
"""

from __future__ import annotations

import numpy as np

from ...chapters.dynamics import COORDINATE_BOUND, DRIFT_BOUNDS, JACOBIAN_BOUND
from ...model.params import parameter_table
from .. import plotting, report
from ... import lazy

plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["errata_table", "assumed_table", "inputs_table", "modes_table", "linearisation_table",
           "rigid_limit_table", "conservation_figure", "drift_table"]

#: The torsional modes of :func:`balloonlqr.model.dynamics.torsional_modes`, in its order (by frequency).
MODE_NAMES = ("gondola-hopper twist", "decoupler-balloon twist")


def errata_table(errata: list, source: str) -> None:
    """The errata of Sec. II's equations, each with the test that shows it.

    Parameters
    ----------
    errata : list of dict
        Rows of :data:`balloonlqr.model.paper.ERRATA` (``location``, ``printed``, ``should_read``, ``evidence``).
    source : str
        The provenance line.
    """
    rows = [[e["location"], e["printed"], e["should_read"], f"`{e['evidence']}`"] for e in errata]
    report.show(report.markdown_table(["where", "printed", "should read", "evidence"], rows), source)


def assumed_table(derivation: list, params, source: str) -> None:
    """The estimates of the five values Table 1 lacks, beside the values the run uses.

    Parameters
    ----------
    derivation : list of dict
        :func:`balloonlqr.model.params.assumed_parameter_derivation` (``name``, ``formula``, ``value``).
    params : BalloonParams
        The run's plant.
    source : str
        The provenance line.
    """
    units = {row["name"]: row["unit"] for row in parameter_table(params)}
    rows = [[r["name"], r["formula"], report.num(r["value"], 2), report.num(getattr(params, r["name"]), 2),
             units[r["name"]]] for r in derivation]
    report.show(report.markdown_table(["parameter", "estimate", "value", "used here", "unit"], rows), source)


def inputs_table(inputs: dict, source: str) -> None:
    """The inputs of the estimates (:data:`balloonlqr.model.params.ASSUMED`), one a row."""
    report.show(report.markdown_table(["input of the estimates", "value"], [[f"`{k}`", f"{v:g}"] for k, v in inputs.items()]),
                source)


def modes_table(modes: list, fastest, source: str) -> None:
    """The torsional modes (frequency, period, damping) and the fastest open-loop eigenvalues.

    Parameters
    ----------
    modes : list of dict
        :func:`balloonlqr.model.dynamics.torsional_modes` (``wn``, ``zeta``).
    fastest : sequence of complex
        The open-loop eigenvalues of the motor circuits.
    source : str
        The provenance line.
    """
    rows = [[name, report.num(m["wn"], 4), report.num(2 * np.pi / m["wn"], 3), report.sci(m["zeta"], 2)]
            for name, m in zip(MODE_NAMES, modes)]
    rows += [["motor circuit", "—", "—", f"λ = {report.cnum(v, 2)} 1/s"] for v in fastest]
    report.show(report.markdown_table(["mode", "ω_n (rad/s)", "period (s)", "ζ"], rows), source)


def linearisation_table(linearisation: dict, source: str) -> None:
    """The Jacobian and change-of-coordinates errors of Eqs. (22)-(29), as the bounds they meet.

    Parameters
    ----------
    linearisation : dict
        ``{back-emf form: (Jacobian error, change-of-coordinates error)}``.
    source : str
        The provenance line.
    """
    rows = [[k, report.below(a, JACOBIAN_BOUND), report.below(b, COORDINATE_BOUND)]
            for k, (a, b) in linearisation.items()]
    report.show(report.markdown_table(
        ["back-emf speed", "max |J − A| / max |A|", "max |T A T⁻¹ − A₍₂₂₋₂₉₎| / max |A|"], rows), source)


def rigid_limit_table(rigid: dict, omegas, source: str) -> None:
    """The rigid-limit errors against Eq. (40) at each stiffening scale, and the largest times the scale.

    Parameters
    ----------
    rigid : dict
        ``{scale: [error at each of omegas]}`` (:func:`balloonlqr.model.consistency.rigid_limit_errors`).
    omegas : sequence of float
        The frequencies, rad/s.
    source : str
        The provenance line.
    """
    rows = [[report.sci(scale, 0), *(report.sci(e, 1) for e in errs), report.sci(max(errs) * scale, 1)]
            for scale, errs in rigid.items()]
    headers = ["k_BD, k_GBH, I_B scaled by", *(f"ω = {w:g} rad/s" for w in omegas), "largest × scale"]
    report.show(report.markdown_table(headers, rows), source)


def conservation_figure(runs: dict, t_f, E_f, source: str) -> None:
    """The relative drifts of the conserved quantities (left) and the energy with friction (right).

    Parameters
    ----------
    runs : dict
        ``{quantity: (t, series)}`` of the conserved quantities.
    t_f, E_f : ndarray
        Time and energy of the run with friction.
    source : str
        The provenance line.
    """
    with plotting.style():
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(plotting.WIDTH, 3.4))
        for label, (t, v) in runs.items():
            ax1.semilogy(t[1:], np.abs(v[1:] / v[0] - 1) + 1e-17, label=label)
        ax1.set(xlabel="time (s)", ylabel="relative drift", title="conservation")
        ax1.legend(loc="upper left")
        ax2.plot(t_f, E_f, label="energy, friction")
        ax2.set(xlabel="time (s)", ylabel="energy (lbf ft)", title="dissipation by bearing friction")
        ax2.legend()
        fig.tight_layout()
        plotting.show(fig, source)


def drift_table(drift: dict, monotone: bool, energy_fall: float, source: str) -> None:
    """The drifts as the bounds they meet (:data:`~balloonlqr.chapters.dynamics.DRIFT_BOUNDS`), and the
    energy with friction: whether it fell monotonically, and by how much.

    Parameters
    ----------
    drift : dict
        ``{quantity: relative drift}``.
    monotone : bool
        :func:`balloonlqr.model.consistency.energy_monotone` of the energy with friction.
    energy_fall : float
        ``1 - E_end / E_start`` of the run with friction.
    source : str
        The provenance line.
    """
    rows = [[k, "relative drift " + report.below(v, DRIFT_BOUNDS[k])] for k, v in drift.items()]
    rows.append(["energy, with friction", f"{'monotone' if monotone else '**not monotone**'}; "
                                          f"falls by {report.pct(energy_fall)}"])
    report.show(report.markdown_table(["quantity", "over the run"], rows), source)
