"""The Monte Carlo chapter's Sobol sensitivity, shown: how its base was chosen by convergence, and its table.

The indices come from :func:`balloonlqr.studies.montecarlo.sensitivity`; this module only words them.
"""

from __future__ import annotations

from ..book import report

__all__ = ["sensitivity_table", "sensitivity_text"]


def sensitivity_table(sens: dict, top: int = 5) -> tuple[list, list]:
    """Rows (metric, ΣS_1, the ``top`` parameters by total Sobol index, with ST ± its 95 % half-width)."""
    rows = []
    for metric, res in sens["metrics"].items():
        if res is None:
            rows.append([metric, "—", "undefined: some runs diverged"])
            continue
        ix = res["indices"]
        parts = [f"{n} {report.num(ix[n]['ST'], 2)} ± {report.num(ix[n]['ST_conf'], 2)} "
                 f"(S_1 {report.num(ix[n]['S1'], 2)})" for n in res["ranking"][:top]]
        name = f"{metric} (jumps: not additive)" if res["jumps"] else metric
        rows.append([name, report.num(res["sum_S1"], 2), "; ".join(parts)])
    return ["metric", "ΣS_1", f"largest total Sobol indices S_T ± 95 % half-width, with S_1 (top {top})"], rows


def _failure(metric: str, check: dict) -> str:
    """What failed of one metric's convergence check."""
    why = [] if check["top_stable"] else ["its top three changed"]
    if check["outside"]:
        shown = ", ".join(check["outside"][:3]) + (" …" if len(check["outside"]) > 3 else "")
        why.append(f"{shown} outside")
    return f"{metric}: {' and '.join(why)}"


def _doubling(h: dict) -> str:
    """One doubling of the base and its check, in words."""
    failed = [_failure(m, c) for m, c in h["metrics"].items() if not (c["top_stable"] and not c["outside"])]
    return (f"base {h['base_samples'] // 2} → {h['base_samples']}: "
            + ("passed" if h["passed"] else "failed (" + "; ".join(failed) + ")"))


def sensitivity_text(sens: dict) -> str:
    """How the Sobol base was chosen (issue 21's rule), and what the ranking rests on."""
    jumps = [m for m, r in sens["metrics"].items() if r is not None and r["jumps"]]
    steps = "; ".join(_doubling(h) for h in sens["history"]) or "no doubling (the first base is the largest)"
    verdict = (f"the ranking converged at base {sens['base_samples']}" if sens["converged"] else
               f"the ranking had not converged at the largest base, {sens['max_base_samples']}: the indices below "
               "are not a converged ranking")
    text = (f"The base started at {sens['start_base_samples']} and doubled until, for every metric that does not "
            f"jump, the top {sens['top']} parameters by S_T stayed the same and every index (S_1 and S_T of every "
            f"parameter) lay inside its 95 % interval at the base before: {steps}. So {verdict} "
            f"({sens['n_runs']} step runs).")
    for m in jumps:
        ix = sens["metrics"][m]["indices"].values()
        text += (f" {m} jumps (a threshold crossing moves by whole half-periods when an undershoot grazes the "
                 f"band), so its variance is not a sum of the parameters' shares: its S_1 add to "
                 f"{report.num(sum(i['S1'] for i in ix), 2)} and its S_T to {report.num(sum(i['ST'] for i in ix), 2)} "
                 "(for an additive metric both are 1). Its indices are shown but take no part in the convergence "
                 "check; iae_deg_s, the integral of the step's error, ranks the step's speed instead.")
    return text
