"""The Sec. V claims, rechecked on measures that do not jump (issue 9), and the summary's verdicts."""

import copy

import pytest

from balloonlqr.book.pages import summary as summary_page
from balloonlqr.book.pages.time_responses import sec5_evidence
from balloonlqr.chapters import time_responses as tr
from balloonlqr.design import study, synthesis
from balloonlqr.model import dynamics, design_models as models
from balloonlqr.model.params import BalloonParams
from balloonlqr.sim import closed_loop as cl, metrics
from balloonlqr.sim.engine import simulate
from balloonlqr.studies import claim_runs, claims

P = BalloonParams()
RUN = study.RUN
D = tr.Params()
CHANGES = {"friction": D.P_friction, "motor_constant": D.P_motor_constant,
           "decoupler_constant": D.P_siso_decoupler_constant}
STEP = dict(command_deg=RUN["command_deg"], flywheel_rpm=RUN["flywheel_rpm"], t_final=RUN["t_final"], dt=RUN["dt"])


@pytest.fixture(scope="module")
def gains():
    return {loop: synthesis.design(models.design_model(loop, P, motor=False), *study.weights(loop),
                                   RUN["dt"]).K_discrete_zoh for loop in ("mimo", "siso")}


@pytest.fixture(scope="module")
def sens(gains):
    return claims.sensitivity_runs(P, gains, **CHANGES, **STEP, siso_t_final=RUN["siso_t_final"])


@pytest.fixture(scope="module")
def cases(gains):
    out = {}
    for loop in ("mimo", "siso"):
        cs = study.cases(P, loop)
        res = simulate(cl.azimuth_loop(loop, list(cs.values()), gains[loop], flywheel_rpm=D.loop_rpm(loop)),
                       D.run_length(loop), RUN["dt"])
        out[loop] = dict(zip(cs, metrics.step_metrics(res, RUN["command_deg"])))
    return out


def _claims(cases, sens, drive="voltage"):
    """The judged claims with the chapter's evidence texts, by claim."""
    d = dynamics.back_emf_damping(P)
    figures = claims.sec5_figures(cases["mimo"], cases["siso"], sens, drive)
    evidence = sec5_evidence(figures, CHANGES, {"W": d["W"] / P.mu_W, "D": d["D"] / P.mu_D})
    return {c["claim"]: {**c, "evidence": evidence[c["claim"]]}
            for c in claims.sec5_response_claims(figures, flywheel_rpm=RUN["flywheel_rpm"])}


def test_sensitivity_runs_apply_the_same_perturbation_to_both_loops(gains, sens):
    assert set(sens) == set(cl.DRIVES)
    assert list(sens["voltage"]) == ["nominal", *claims.SHARED_PERTURBATIONS]
    # the decoupler-only P case run on its own equals the shared K_D −20 % run of the decoupler-only loop
    lp = cl.azimuth_loop("siso", study.case_params(P, "siso", "P"), gains["siso"], flywheel_rpm=0.0)
    one = metrics.step_metrics(simulate(lp, RUN["siso_t_final"], RUN["dt"]), RUN["command_deg"])[0]
    assert sens["voltage"]["decoupler_constant"][1]["iae_deg_s"] == pytest.approx(one["iae_deg_s"], rel=1e-12)
    # and the MIMO P case is the shared friction-and-motor-constant run of the MIMO loop
    lp = cl.azimuth_loop("mimo", study.case_params(P, "mimo", "P"), gains["mimo"])
    one = metrics.step_metrics(simulate(lp, RUN["t_final"], RUN["dt"]), RUN["command_deg"])[0]
    assert sens["voltage"]["mimo_P"][0]["iae_deg_s"] == pytest.approx(one["iae_deg_s"], rel=1e-12)


def test_sec5_claims_on_the_robust_measures(cases, sens):
    c = _claims(cases, sens)
    assert all(x["holds"] for x in c.values())
    assert "settling" not in " ".join(x["evidence"] for x in c.values())    # no claim rests on settling
    more = c["decoupler-only is more sensitive, above all to a lower K_D"]["evidence"]
    assert "K_D −20 % on both loops: IAE +26.0 % decoupler-only vs +7.3 % MIMO" in more
    assert "μ +100 % with K −50 % on both loops: IAE +167.4 % decoupler-only vs +36.8 % MIMO" in more
    fr = c["both loops less sensitive to friction than to motor constants"]["evidence"]
    assert "17.5× the flywheel's" in fr and "with current drive the claim holds too" in fr


def test_the_claims_can_fail(cases, sens):
    """Swap the loops' sensitivities: the decoupler-only loop is then the less sensitive one."""
    swapped = copy.deepcopy(sens)
    for drive in swapped.values():
        for k, (m, s) in drive.items():
            drive[k] = (s, m)
    assert not _claims(cases, swapped)["decoupler-only is more sensitive, above all to a lower K_D"]["holds"]
    bad = copy.deepcopy(sens)
    bad["voltage"]["friction"][0]["iae_deg_s"] *= 2                    # friction now matters more
    assert not _claims(cases, bad)["both loops less sensitive to friction than to motor constants"]["holds"]
    worse = copy.deepcopy(cases)
    worse["mimo"]["P"]["iae_deg_s"] = 2.5 * worse["mimo"]["nominal"]["iae_deg_s"]
    assert not _claims(worse, sens)["MIMO not seriously degraded by P or M"]["holds"]


def test_motor_dynamics_cost_and_fig7_overspeed(gains):
    cost = claims.motor_dynamics_cost(P, synthesis.design(models.design_model("mimo", P, motor=False),
                                                          *study.weights("mimo"), RUN["dt"]).K_continuous, **STEP)
    assert cost["error"]["overshoot_change"] == pytest.approx(0.265, abs=0.002)     # the 26 % of issue 9
    assert cost["error"]["iae_change"] == pytest.approx(0.054, abs=0.002)
    over = claims.fig7_overspeed(P, gains["mimo"], **STEP)
    assert over["error"]["nominal"][1] > 65.0 > over["integral"]["nominal"][1] > 60.0


def _summary_rows() -> dict:
    """The summary's rows on the motor dynamics and on Sec. V's responses, computed as its notebook does."""
    designs = claim_runs.designs(P)
    cost = claims.motor_dynamics_cost(P, designs["mimo"].K_continuous, **STEP)
    steps = claim_runs.case_steps(P, designs)
    changes, sens = claim_runs.sensitivity(P, designs)
    d = dynamics.back_emf_damping(P)
    figures = claims.sec5_figures(steps["mimo"], steps["siso"], sens, RUN["drive"])
    evidence = sec5_evidence(figures, changes, {"W": d["W"] / P.mu_W, "D": d["D"] / P.mu_D})
    judged = claims.sec5_response_claims(figures, flywheel_rpm=RUN["flywheel_rpm"])
    over = claims.fig7_overspeed(P, designs["mimo"].K_discrete_zoh, **STEP, drive=RUN["drive"])
    rows = [summary_page.motor_cost_row(cost, RUN["command_entry"]), *summary_page.response_rows(judged, evidence, steps),
            summary_page.overspeed_row(over)]
    return {r["claim"]: r for r in rows}


def test_summary_verdicts_that_issue_9_changed():
    rows = _summary_rows()
    motor = rows["removing the motor dynamics costs little or no performance"]
    assert motor["verdict"].startswith("differs") and "+27 %" in motor["ours"]
    fig7 = rows["Fig. 7 speed axis labels 65.0 and 70.1 rpm"]
    assert fig7["verdict"].startswith("not checkable") and "not diagnostic" in fig7["verdict"]
    assert "integral entry" in fig7["ours"] and "error entry" in fig7["ours"]
    for claim in ("MIMO not seriously degraded by P or M", "decoupler-only is poorer than MIMO",
                  "decoupler-only is more sensitive, above all to a lower K_D",
                  "both loops less sensitive to friction than to motor constants"):
        assert rows[claim]["verdict"] == "matched" and "IAE" in rows[claim]["ours"]
    assert not hasattr(claims, "MOTOR_DYNAMICS_COST_FACTOR")
