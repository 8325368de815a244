"""A design that meets 0.1° (issue 19, C): the driven race in the engine, the designs, the samples, the verdict."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from balloonlqr.book import results
from balloonlqr.chapters import pointing_design as chapter
from balloonlqr.model.params import BalloonParams
from balloonlqr.sim import stickslip as ss
from balloonlqr.studies import pointing as pt
from balloonlqr.studies import pointing_design as pdz
from balloonlqr.studies.pointing_design import evaluate as ev

P = BalloonParams()
CP = chapter.Params()
DESIGNS = CP.designs(1.5, 2.0)
BOOK = Path(__file__).resolve().parents[1] / "book"


@pytest.fixture(scope="module")
def gains():
    return {n: d.gains(P, CP.weights, 0.1) for n, d in DESIGNS.items()}


def test_the_race_keeps_the_bearing_turning_one_way(gains):
    """A race faster than the twist's swing: the decoupler bearing never sticks and 0.1° holds at 20°; without it
    the bearing sticks hundreds of times and the hold misses by more than a factor 10."""
    kw = dict(sources=list(pt.SOURCES), duration_s=300.0)
    race = pt.run(pt.setup("mimo", P, gains["race"]["mimo"], race_rate_deg_s=4.0, **kw))
    plain = pt.run(pt.setup("mimo", P, gains["as_designed"]["mimo"], **kw))
    swing = math.degrees(math.radians(20.0) * 2 * math.pi / 68.0)
    assert 4.0 > swing + 0.4                                # the race outruns the swing plus the balloon's rate
    assert race.stick_events[0] == 0 and plain.stick_events[0] > 100
    assert pt.hold_metrics(race)["peak_error_arcsec"] < pt.REQUIREMENT_ARCSEC / 2
    assert pt.hold_metrics(plain)["peak_error_arcsec"] > 10 * pt.REQUIREMENT_ARCSEC
    v = race.x @ race.setup.model.friction.Sv[0] + race.setup.model.friction.bias[0]
    assert (v < 0).all()                                    # the biased rate keeps one sign


def test_a_stuck_race_bearing_holds_its_biased_rate_at_zero(gains):
    """A race slower than the swing: the bearing sticks, and while stuck its biased rate S x + bias is 0 to
    round-off (the impulse's constant part), not S x."""
    s = pt.setup("mimo", P, gains["race"]["mimo"], race_rate_deg_s=0.5, sources=["stiction", "balloon_rotation",
                                                                                   "flight_train_torsion"],
                 duration_s=120.0)
    out, code = ss.simulate(s.model)
    assert code == 0 and out.stick_events[0] > 0
    fr = s.model.friction
    v = out.x @ fr.Sv[0] + fr.bias[0]
    assert np.sum(np.abs(v) < 1e-12) > 10                  # samples taken while stuck
    assert fr.Pbias[1].any() and not fr.Pbias[2].any()       # only the decoupler bearing has a race


def test_a_race_with_the_feedforward_or_on_elevation_is_refused(gains):
    with pytest.raises(ValueError, match="race_rate_deg_s = 4.0"):
        pt.setup("mimo", P, gains["race"]["mimo"], race_rate_deg_s=4.0, friction_feedforward=1.0, duration_s=1.0)
    with pytest.raises(ValueError, match="race_rate_deg_s = 1.0"):
        pt.setup("elevation", P, gains["race"]["elevation"], race_rate_deg_s=1.0, duration_s=1.0)


def test_the_margins_follow_the_linear_loop():
    """The race and the feed-forward leave the linear loop as designed: the same disk margins; re-weighting
    changes them.  The balanced disk's gain margin is symmetric in dB: low = -high."""
    m = {n: ev.design_margins(d, P, CP.weights) for n, d in DESIGNS.items()}
    assert m["race"] == m["as_designed"] == m["feedforward"] == m["dither"]
    assert m["reweighted"]["disk_margin_db"] != pytest.approx(m["as_designed"]["disk_margin_db"], rel=1e-3)
    assert 6.0 < m["as_designed"]["disk_margin_db"] < 20.0 and 30.0 < m["as_designed"]["disk_margin_deg"] < 90.0


def test_the_samples_follow_their_distributions():
    spec = pdz.DisturbanceSpec()
    s = pdz.draw_samples(400, 11, config=pt.PointingConfig(), nominal=P, disturbances=spec)
    a = np.array([x.magnitudes["amplitude_deg"] for x in s])
    f = np.array([x.magnitudes["coulomb_factor"] for x in s])
    assert a.min() >= 0 and a.max() <= 30 and abs(a.mean() - 15) < 1.5
    assert f.min() >= 0.5 and f.max() <= 2.0 and abs(np.mean(np.log(f))) < 0.1      # log-uniform about ×1
    assert [x.seed for x in s[:3]] == [x.seed for x in pdz.draw_samples(3, 11, config=pt.PointingConfig(), nominal=P)]
    assert len({x.params.k_BD for x in s}) == 400                                    # the plants vary
    with pytest.raises(ValueError, match=r"coulomb_factor = \(2.0, 0.5\)"):
        pdz.DisturbanceSpec(coulomb_factor=(2.0, 0.5))


def test_the_recommendation_takes_the_surest_design_that_meets_the_criterion():
    def r(y, lo, env, v):
        return {"monte_carlo": {"yield": y, "interval": [lo, 1.0], "budgets": {"max_abs_voltage": v}},
                "envelope": {"yield": env}}
    assert ev.recommend({"a": r(0.9, 0.8, 1.0, 1), "b": r(0.96, 0.9, 0.5, 1), "c": r(1.0, 0.96, 0.4, 9)}) == "c"
    assert ev.recommend({"a": r(0.99, 0.9, 0.6, 5), "b": r(0.99, 0.9, 0.6, 2)}) == "b"
    assert ev.recommend({"a": r(0.94, 0.9, 1.0, 1)}) is None


def test_the_committed_book_recommends_a_design_that_meets_0p1_deg():
    """Issue 19, Done: at least one design meets 0.1° in >= 95 % of the Monte Carlo samples at the defaults."""
    res = json.loads((BOOK / "08_pointing_design.json").read_text(encoding="utf-8"))
    best = res["recommended"]
    assert best in res["designs"]
    mc = res["designs"][best]["monte_carlo_yield"]
    assert mc["value"] >= pdz.CRITERION_YIELD and mc["n"] == CP.mc_samples
    lo, hi = mc["interval"]
    assert lo <= mc["value"] <= hi and lo > 0.9
    assert res["designs"]["as_designed"]["monte_carlo_yield"]["value"] < pdz.CRITERION_YIELD
    for d in res["designs"].values():
        assert set(d) >= {"envelope_yield", "monte_carlo_yield", "disk_margin_db", "disk_margin_deg",
                          "flywheel_rpm_min", "flywheel_rpm_max", "max_abs_voltage"}


@pytest.mark.parametrize("name, value", [("mc_amplitude_deg", [30.0, 0.0]), ("mc_samples", 0),
                                         ("race_rate_deg_s", -1.0), ("weights_factor", "big")])
def test_bad_parameters_are_refused_naming_them(name, value):
    with pytest.raises(ValueError, match=name):
        chapter.Params.from_values({name: value})


def _book():
    return json.loads((BOOK / "08_pointing_design.json").read_text(encoding="utf-8"))


def test_the_race_map_extends_past_its_own_line_and_shows_misses():
    """Issue 31, A: the race's map reaches beyond a = (Ω_B + r) P/(2π); every cell well inside it meets 0.1° and
    every cell well past it misses (the race's own failure line, in both senses of the balloon's turn)."""
    rl = _book()["race_limits"]
    a = np.array(rl["amplitude_deg"])[:, None, None]
    line = np.array(rl["boundary_amplitude_deg"])[None]
    yld = np.array(rl["yield"])
    assert min(rl["balloon_rate_deg_s"]) < 0 < max(rl["balloon_rate_deg_s"])      # against the race, and with it
    assert max(rl["amplitude_deg"]) >= 60 and min(rl["period_s"]) <= 40 and max(rl["period_s"]) >= 80
    assert (a > line).any() and (yld[np.broadcast_to(a > 1.1 * line, yld.shape)] == 0).all()
    assert (yld[np.broadcast_to(a < 0.9 * line, yld.shape)] == 1).all()
    np.testing.assert_allclose(line[0], pdz.race_boundary_amplitude_deg(
        np.array(rl["balloon_rate_deg_s"])[None], rl["race_rate_deg_s"], np.array(rl["period_s"])[:, None]))


def test_the_results_hold_the_limits_shaped_as_the_issue_asks():
    r = _book()
    yb = r["yield_by_amplitude_bound"]
    assert yb["amplitude_max_deg"] == CP.bound_amplitudes_deg and yb["period_min_s"] == CP.bound_period_min_s
    for d in yb["designs"].values():
        assert len(d["value"]) == len(d["interval"]) == len(d["n"]) == len(yb["amplitude_max_deg"])
        assert all(lo <= v <= hi for v, (lo, hi) in zip(d["value"], d["interval"]))
        assert d["n"] == sorted(d["n"]) and d["n"][-1] == yb["n_samples"]
    fr = r["friction_ripple"]
    assert np.shape(fr["peak_arcsec"]) == np.shape(fr["yield"]) == (len(fr["race_rate_deg_s"]), len(fr["ripple_fraction"]))
    assert 0.1 in fr["ripple_fraction"] and 0.0 in fr["race_rate_deg_s"]    # the audit's unraced ±10 % case
    rb = r["race_budget"]
    chosen = fr["chosen_race_rate_deg_s"]
    rates = [4.0] + ([chosen] if chosen not in (None, 4.0) else [])
    assert rb["coulomb_factor"] == [1.0, 2.0] * len(rates)
    assert rb["race_rate_deg_s"] == [r_ for r_ in rates for _ in (1.0, 2.0)]
    # the file holds 12 significant digits (results.SIGNIFICANT_DIGITS): each value is within half a unit of its
    # 12th digit, up to 5e-12 relative, so a relation between three of them holds to 1.5e-11
    stored = 1.5 * 10.0 ** (1 - results.SIGNIFICANT_DIGITS)
    np.testing.assert_allclose(rb["servo_power_W"], np.multiply(rb["servo_torque_lbf_ft"],
                                                                np.radians(rb["race_rate_deg_s"])) * pdz.race.LBF_FT_RAD_S_W,
                               rtol=stored)
    np.testing.assert_allclose(rb["copper_loss_W"], np.square(rb["decoupler_current_A"]) * P.R_D, rtol=stored)
    np.testing.assert_allclose(np.add(rb["current_margin_A"], rb["decoupler_current_A"]), 5.0, rtol=stored)
    d = r["designs"]["dither"]
    ch = r["dither_search"]["chosen"]
    assert (d["dither_amplitude_A"], d["dither_frequency_hz"]) == (ch["amplitude_A"], ch["frequency_hz"])
    assert ch["amplitude_A"] <= r["dither_search"]["headroom_A"]
    rec = r["recommendation"]
    assert rec["design"] == r["recommended"]
    assert rec["holds_to_amplitude_deg"] in yb["amplitude_max_deg"] + [None]
    if rec["design"] == "race" and chosen not in (None, 4.0):      # the race recommended at the ripple's rate
        assert rec["bound_design"] == pdz.RACE_AT_CHOSEN_RATE and rec["race_rate_deg_s"] == chosen
        assert yb["designs"][pdz.RACE_AT_CHOSEN_RATE]["n"] == yb["designs"]["race"]["n"]


def test_a_ripple_of_zero_leaves_every_run_as_it_was(gains):
    """Issue 31, C: ``friction_ripple`` 0 (the default) changes no bit of a run; a ripple changes it."""
    kw = dict(sources=list(pt.SOURCES), duration_s=30.0, race_rate_deg_s=4.0)
    base = pt.run(pt.setup("mimo", P, gains["race"]["mimo"], **kw)).error_arcsec
    zero = pt.run(pt.setup("mimo", P, gains["race"]["mimo"], config=pt.PointingConfig(friction_ripple=0.0,
                                                                                      friction_ripple_harmonic=3),
                           **kw)).error_arcsec
    ripple = pt.run(pt.setup("mimo", P, gains["race"]["mimo"], config=pt.PointingConfig(friction_ripple=0.1),
                             **kw)).error_arcsec
    assert np.array_equal(base, zero) and not np.array_equal(base, ripple)


def test_the_dither_search_keeps_to_the_amplifiers_headroom():
    cfg = pt.PointingConfig()
    head = cfg.current_limit_D_A - pdz.breakaway_current_A(P, cfg)
    assert head == pytest.approx(5.0 - 0.75 / P.K_D, rel=1e-12)
    with pytest.raises(ValueError, match="dither_search_amplitudes_A"):
        chapter.Params.from_values({"dither_search_amplitudes_A": [3.0, 4.0]})
    with pytest.raises(ValueError, match="dither_search_frequencies_hz"):
        chapter.Params.from_values({"dither_search_frequencies_hz": [1.0, 5.0]})
