"""The errata chapter's page: the errata table and the table of the evidence recomputed in the notebook."""

from __future__ import annotations

from .. import report
from ...model.params import BalloonParams

__all__ = ["EVIDENCE_HEADERS", "errata_table", "evidence_rows", "show_errata", "show_evidence"]

#: The columns of the recomputed evidence as the page heads them.
EVIDENCE_HEADERS = ("where", "computed", "value", "compare", "value")


def errata_table(errata: list[dict]) -> str:
    """Markdown: each erratum of :data:`balloonlqr.model.paper.ERRATA`, with the test that checks it."""
    return report.markdown_table(["where", "printed", "should read", "evidence (test)"],
                                 [[e["location"], e["printed"], e["should_read"], f"`{e['evidence']}`"] for e in errata])


def show_errata(errata: list[dict], source: str) -> None:
    """Display :func:`errata_table`, stamped with ``source``."""
    report.show(errata_table(errata), source)


def _max_gain_error(agreement: dict) -> float:
    return max(agreement["mimo"]["continuous_max_rel_error"], agreement["siso"]["continuous_max_rel_error"])


def evidence_rows(params: BalloonParams, sign: tuple, agreements: tuple, dTD: float, jacobian, lehtomaki) -> list[list]:
    """One row per erratum checked: where, what is computed, its value, what it is compared with, that value.

    Parameters
    ----------
    params : BalloonParams
        The plant of the evidence.
    sign : (float, float)
        The largest real part of the eigenvalues of ``A − BG`` and of ``A + BG``, ``G`` as Table 2 prints it.
    agreements : (dict, dict)
        :func:`balloonlqr.studies.claims.agreement` on ``params`` and on the reconstructed plant.
    dTD : float
        The coefficient of ``T_D`` in Eq. (13), derived.
    jacobian : ndarray
        The Jacobian of Eq. (24) in the paper's coordinates; its ``[3, 3]`` entry multiplies ``δ̇``.
    lehtomaki : robustness margins
        The margins that Ref. 9's bound gives from Sec. V's minimum return difference.
    """
    return [
        ["Table 2, sign", "max Re λ(A − BG) with the printed G", report.num(sign[0], 4), "max Re λ(A + BG)",
         report.num(sign[1], 4)],
        ["Table 1 K_D, g", "max rel. gain error, these parameters", report.pct(_max_gain_error(agreements[0])),
         "with g = 32.2, K_D = 0.3105", report.pct(_max_gain_error(agreements[1]))],
        ["Eq. (13)", "coefficient of T_D, derived", report.sci(dTD, 4), "as printed (with k_D = K_D)",
         report.sci(dTD * params.K_D, 4)],
        ["Eq. (24)", "coefficient of δ̇, Jacobian", report.sci(jacobian[3, 3], 4), "as printed (no μ_D)",
         report.sci(-params.g * (1 / params.I_D + 1 / params.I_G_body), 4)],
        ["Sec. V", "lower gain margin from −0.9 dB (Ref. 9)", f"{lehtomaki.gain_margin_db[0]:.2f} dB", "as printed",
         "−5 dB"],
    ]


def show_evidence(rows: list[list], source: str) -> None:
    """Display the rows of :func:`evidence_rows` as a table, stamped with ``source``."""
    report.show(report.markdown_table(list(EVIDENCE_HEADERS), rows), source)
