"""The Monte Carlo chapter's results file, from the fresh execution of the default run: issue 21's "Done means".

(The engine, the certificates and the sensitivity search are tested on their own in ``test_montecarlo.py``
and ``test_stability.py``; this module reads what the chapter recorded with its default parameters.)
"""

import json

import pytest

from balloonlqr.chapters import monte_carlo as chapter
from balloonlqr.studies import montecarlo as mc


@pytest.fixture(scope="module")
def record(fresh_runs):
    return json.loads((fresh_runs / "07_monte_carlo.json").read_text())


def test_the_eq46_certificates_are_on_the_whole_frequency_axis(record):
    P = chapter.Params()
    grid = record["certificate_grid"]
    assert (grid["omega_min"], grid["omega_max"], grid["omega_limit"]) == (*mc.OMEGA_RANGE, mc.OMEGA_LIMIT)
    assert grid["points"] == len(mc.eq46_omega(P.eq46_points_per_decade)) == 262
    assert set(grid["refined_minima"]) == {"below_db", "points_per_pass", "passes"}
    # the refined grid's fractions: the audit's bound for the stress test, and the main study's value
    assert record["stress"]["eq46_certified_fraction"] <= 0.5595
    assert 0.99 < record["eq46_certified_fraction"] < 1
    assert record["certified_but_unstable"] == record["stress"]["certified_but_unstable"] == \
        {"eq46": 0, "eq46_sampled": 0}


def test_the_mu_box_is_on_the_same_axis_with_omega_zero(record):
    b = record["boxes"]
    assert b["mu_grid"]["omega_min"] == mc.OMEGA_RANGE[0] and b["mu_grid"]["omega_max"] == mc.OMEGA_RANGE[1]
    assert b["mu_grid"]["with_zero"] and b["k_mu"] == 0.8116


def test_the_sensitivity_records_the_base_it_needed_and_its_check(record):
    s = record["sensitivity"]
    assert s["start_base_samples"] == chapter.Params().sobol_base_samples
    assert s["converged"] and s["history"][-1]["passed"] and not any(h["passed"] for h in s["history"][:-1])
    assert s["base_samples"] == s["history"][-1]["base_samples"] == s["start_base_samples"] * 2 ** len(s["history"])
    assert s["n_runs"] == s["base_samples"] * (len(record["distributions"]) + 2)
    assert s["metrics"]["settling_time_s"]["jumps"] and not s["metrics"]["iae_deg_s"]["jumps"]
    assert all("settling_time_s" not in h["metrics"] for h in s["history"])


def test_the_slowest_decay_of_a_stable_sample_is_recorded(record):
    for part in (record, record["stress"]):
        assert part["slowest_decay_per_s"] < -mc.NEUTRAL_RATE_PER_S
    assert all(w["metrics"]["decay_rate_per_s"] < 0 for w in record["worst"] if w["metrics"]["stable"])
