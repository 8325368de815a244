"""The pointing envelope (issue 19, A): the batch of the compiled engine, the boundary, the maps' cells."""

import json
import math
import re

import numpy as np
import pytest

from balloonlqr.chapters import pointing_accuracy as chapter
from balloonlqr.chapters.base import ParameterError
from balloonlqr.design import study
from balloonlqr.model.params import BalloonParams
from balloonlqr.studies import pointing as pt
from balloonlqr.studies.pointing import envelope as pe

P = BalloonParams()
G = pt.loop_gains(P, {loop: study.weights(loop) for loop in ("mimo", "siso", "elevation")}, 0.1)
CFG = pt.PointingConfig()
NO_WIND = [s for s in pt.SOURCES if s != "wind"]


def test_a_run_of_the_batch_is_the_run_of_its_model_alone():
    """Cells that differ in the balloon's rate, the twist's amplitude and the bearings' torques, over two
    seeds: every error sample of the batch equals the single run's, to the last bit."""
    configs = [CFG.replace(torsion_amplitude_deg=3.0, balloon_rate_deg_s=0.2),
               CFG.replace(torsion_amplitude_deg=12.0, coulomb_D=1.2, coulomb_W=0.03)]
    seeds = [5, 9]
    for loop in ("mimo", "decoupler_only"):
        cells = pe.hold_cells(loop, P, G[loop], configs, seeds, sources=pt.SOURCES, duration_s=90.0)
        for i, c in enumerate(configs):
            for j, s in enumerate(seeds):
                alone = pt.hold_metrics(pt.run(pt.setup(loop, P, G[loop], sources=pt.SOURCES, config=c, seed=s,
                                                        duration_s=90.0)))
                assert cells["rms_error_arcsec"][i, j] == alone["rms_error_arcsec"], (loop, i, j)
                assert cells["peak_error_arcsec"][i, j] == alone["peak_error_arcsec"], (loop, i, j)


def test_a_cell_that_changes_the_plant_is_refused():
    with pytest.raises(ValueError, match="torsion period differs|differs from the first cell"):
        pe.hold_cells("mimo", P, G["mimo"], [CFG, CFG.replace(torsion_period_s=50.0)], [1], sources=pt.SOURCES,
                      duration_s=70.0)


def test_the_boundary_is_the_balloon_rate_times_the_period_over_two_pi():
    assert pe.boundary_amplitude_deg(0.4, 68.0) == pytest.approx(0.4 * 68.0 / (2 * math.pi), rel=1e-15)
    assert pe.boundary_amplitude_deg(0.4, 68.0) == pytest.approx(4.33, abs=0.005)     # the audit's 4.33°
    np.testing.assert_allclose(pe.boundary_amplitude_deg(np.array([0.2, 0.6]), 68.0), [2.16, 6.49], atol=0.005)


def test_the_amplifier_limits_the_breakaway_torque_above_a_factor_of_two():
    """5 A × K_D = 1.55 lbf·ft against T_S = 1.5 × 0.5 lbf·ft: the audit's ×2.07."""
    assert CFG.current_limit_D_A * P.K_D == pytest.approx(1.55, abs=0.005)
    assert pe.breakaway_limit_factor(P, CFG) == pytest.approx(2.067, abs=0.001)


def test_without_wind_at_0p4_deg_s_mimo_meets_at_2_deg_and_misses_at_10_deg():
    """The issue's independent measurement (the audit's RK4 reference, no wind, Ω_B = 0.4°/s): MIMO meets
    0.1° up to a = 4° and misses above 4.33°; so a cell at 2° has yield 1 and one at 10° yield 0."""
    seeds = pt.spawned_seeds(2026, 5)
    env = pe.envelope("mimo", P, G["mimo"], CFG, amplitudes_deg=[2.0, 10.0], rates_deg_s=[0.4], seeds=seeds,
                      sources=NO_WIND, duration_s=300.0)
    assert env["yield"].tolist() == [[1.0], [0.0]]
    assert env["peak_error_arcsec"].shape == (2, 1, 5)


def test_the_chapter_record_holds_both_maps_with_the_analytic_lines(fresh_runs):
    rec = json.loads((fresh_runs / "06_pointing_accuracy.json").read_text())
    Pc = chapter.Params()
    env, cou = rec["envelope"], rec["coulomb_envelope"]
    assert env["amplitude_deg"] == Pc.envelope_amplitudes_deg and env["balloon_rate_deg_s"] == Pc.envelope_rates_deg_s
    np.testing.assert_allclose(env["boundary_amplitude_deg"],
                               np.array(Pc.envelope_rates_deg_s) * Pc.torsion_period_s / (2 * math.pi), rtol=1e-11)  # 12 digits kept
    for key in ("mimo_yield", "decoupler_only_yield"):
        y = np.array(env[key])
        assert y.shape == (len(Pc.envelope_amplitudes_deg), len(Pc.envelope_rates_deg_s))
        assert np.all((0 <= y) & (y <= 1)) and np.allclose(y * env["n_seeds"], np.round(y * env["n_seeds"]))
        assert np.array(cou[key]).shape == (len(Pc.envelope_coulomb_factors), len(Pc.envelope_amplitudes_deg))
    assert env["n_seeds"] == Pc.envelope_seeds >= 5
    assert cou["breakaway_limit_factor"] == pytest.approx(2.067, abs=0.001)


@pytest.mark.parametrize("name, value, message", [
    ("envelope_rates_deg_s", [0.4, 0.1], "envelope_rates_deg_s = [0.4, 0.1]: must be increasing"),
    ("envelope_amplitudes_deg", [-1.0, 2.0], "every value must be >= 0"),
    ("envelope_coulomb_factors", [0.0, 1.0], "every value must be > 0"),
    ("envelope_rates_deg_s", [], "must be a list of 1 to 64 finite numbers"),
    ("envelope_seeds", 0, "envelope_seeds = 0: must be an integer >= 1"),
    ("envelope_duration_s", 30.0, "must be longer than the first 60 s"),
    ("envelope_seeds", 1000, "envelope_seeds = 1000: above the bound 300"),
])
def test_a_bad_envelope_parameter_is_refused_naming_it(name, value, message):
    with pytest.raises(ParameterError, match=re.escape(message)):
        chapter.Params.from_values({name: value})


def test_a_300_s_hold_gives_the_yields_of_a_900_s_hold_at_the_boundary():
    """The chapter's holds last 300 s, not an hour: at 0.4°/s, on both sides of the boundary (4° and 5°) and
    at 30°, MIMO's yields over 5 seeds are those of holds three times longer.  (Over the whole default maps
    the two lengths differ in one cell only: decoupler-only at ×3 Coulomb torque and no twist, above the
    amplifier's limit, where 1 seed of 5 meets 0.1° over 300 s and none over 900 s.)"""
    seeds = pt.spawned_seeds(2026, 5)
    kw = dict(amplitudes_deg=[4.0, 5.0, 30.0], rates_deg_s=[0.4], seeds=seeds, sources=NO_WIND)
    short = pe.envelope("mimo", P, G["mimo"], CFG, duration_s=300.0, **kw)["yield"]
    long = pe.envelope("mimo", P, G["mimo"], CFG, duration_s=900.0, **kw)["yield"]
    assert short.tolist() == long.tolist() == [[1.0], [0.0], [0.0]]
