"""The stick/slip engine against the event-based reference on the engine's newer features.

The three features are a driven race in the decoupler bearing, a friction torque that ripples with
the bearing's angle, and a dither on the decoupler's command.  Each case is a 30 s hold of the
``mimo`` loop with stiction, the flight train's torsion and the balloon's rotation, so that the
bearings slip, reverse and stick.  The criterion is the one of the existing check
(:data:`balloonlqr.studies.pointing.REFERENCE_TOLERANCE`): the largest difference in the pointing
error below that fraction of the reference's peak ``|error|``.  Convergence is checked by halving
the engine's substep (the difference must shrink below 3/4 of itself, as in ``tests/test_pointing.py``).
"""

import functools
import math

import numpy as np
import pytest

from balloonlqr.design import study
from balloonlqr.model.params import BalloonParams
from balloonlqr.studies import pointing as pt

P = BalloonParams()
G = pt.loop_gains(P, {loop: study.weights(loop) for loop in ("mimo", "siso", "elevation")}, 0.1)
SOURCES = ("stiction", "flight_train_torsion", "balloon_rotation")
RACE = 4.0                                                  # deg/s

#: case -> (PointingConfig changes, setup keywords, the same with the feature switched off)
CASES = {
    "race inside its line": ({}, {"race_rate_deg_s": RACE}, {}),
    "race past its line": ({"torsion_amplitude_deg": 60.0, "torsion_period_s": 40.0},
                           {"race_rate_deg_s": RACE}, {}),
    "ripple with the race": ({"friction_ripple": 0.1}, {"race_rate_deg_s": RACE}, {"race_rate_deg_s": RACE}),
    "ripple without the race": ({"friction_ripple": 0.1}, {}, {}),
    "dither": ({}, {"dither_amplitude_A": 2.5, "dither_frequency_hz": 1.5}, {}),
    "weak dither": ({}, {"dither_amplitude_A": 1.5, "dither_frequency_hz": 2.0}, {}),
}
#: the cases that meet the criterion at the study's 40 substeps and converge as the substep halves (the
#: dithers: their own tests, below)
AT_40 = [c for c in CASES if "dither" not in c]


def make(case, *, substeps=40, feature=True, **kw_run):
    """The case's setup (``feature=False``: the same run with its feature switched off)."""
    changes, kw, off = CASES[case]
    if not feature and "ripple" in case:
        changes = {k: v for k, v in changes.items() if k != "friction_ripple"}
    return pt.setup("mimo", P, G["mimo"], sources=list(SOURCES), config=pt.PointingConfig().replace(**changes),
                    duration_s=30.0, substeps=substeps, **(kw if feature else off), **kw_run)


@functools.lru_cache(maxsize=None)
def reference(case):
    """The reference run of a case (one per session: they take seconds each)."""
    return pt.reference_run(make(case), **pt.REFERENCE_SOLVER)


def peak(case):
    return float(np.abs(reference(case).error_arcsec).max())


def difference(case, **kw):
    """The largest difference between the engine's pointing error and the reference's, arcsec."""
    return float(np.abs(pt.run(make(case, **kw)).error_arcsec - reference(case).error_arcsec).max())


@pytest.mark.parametrize("case", AT_40)
def test_the_engine_matches_the_reference_and_converges(case):
    d40, d80 = difference(case, substeps=40), difference(case, substeps=80)
    assert d40 <= pt.REFERENCE_TOLERANCE * peak(case)
    assert d80 < 0.75 * d40                                 # the engine's substep error shrinks as h does


@pytest.mark.parametrize("case", list(CASES))
def test_each_feature_changes_the_run_far_beyond_the_criterion(case):
    # else the comparison would not test the feature: the engine's run without it must miss the
    # reference's with it by more than ten times the criterion
    off = pt.run(make(case, feature=False)).error_arcsec
    assert np.abs(off - reference(case).error_arcsec).max() > 10 * pt.REFERENCE_TOLERANCE * peak(case)


def test_the_race_reverses_and_sticks_only_past_its_line():
    # the raced bearing's relative rate is -(Ω_B + r + a ω cos ω t) to first order: it reverses
    # when the twist's swing a ω exceeds Ω_B + r, i.e. past a = (Ω_B + r) P / (2π)
    cfg = pt.PointingConfig()
    for case, inside in (("race inside its line", True), ("race past its line", False)):
        changes = CASES[case][0]
        a = changes.get("torsion_amplitude_deg", cfg.torsion_amplitude_deg)
        period = changes.get("torsion_period_s", cfg.torsion_period_s)
        line = (cfg.balloon_rate_deg_s + RACE) * period / (2 * math.pi)
        assert (a < line) == inside
        s, ref = make(case), reference(case)
        fr = s.model.friction
        rate = ref.x @ fr.Sv[0] + fr.bias[0]
        if inside:
            assert ref.stick_events[0] == 0 and np.all(rate < 0)   # it slips one way throughout
        else:
            assert ref.stick_events[0] > 0                          # it reverses and sticks


def test_the_reference_is_converged_where_the_race_sticks():
    # at a tenth of its rtol it moves by less than 1e-6 of the peak error, with the same sticks
    case = "race past its line"
    finer = pt.reference_run(make(case), **{**pt.REFERENCE_SOLVER, "rtol": pt.REFERENCE_SOLVER["rtol"] / 10})
    assert np.abs(finer.error_arcsec - reference(case).error_arcsec).max() <= 1e-6 * peak(case)
    assert list(finer.stick_events) == list(reference(case).stick_events)


def test_the_dither_meets_the_criterion_by_the_engine_stepping_its_breakaways_again():
    # the design chapter's dither (2.5 A at 1.5 Hz).  Its voltage steps at the samples break the bearing
    # away within a winding time constant (L/R ≈ 2 ms, about a substep) of the sample.  Without the
    # refinement (breakaway_refinement = 1) the engine places each breakaway, stick and reversal at a
    # substep's end, late by up to a substep all the same way, and misses the criterion at 40 substeps;
    # stepping those substeps again in 8 parts meets it.  What is left still shrinks with the substep
    coarse = difference("dither", breakaway_refinement=1)
    d40, d160 = difference("dither"), difference("dither", substeps=160)
    assert coarse > pt.REFERENCE_TOLERANCE * peak("dither") >= d40
    assert d160 < 0.75 * d40


def test_a_weak_dither_grazes_and_its_peak_error_converges_to_the_reference():
    # 1.5 A, below the breakaway current: the bearing sticks and slips near zero rate, and some of its
    # sticks graze (the integrators count 54 and 55-61 of them over 30 s, by substep), so the two
    # trajectories part at a grazing stick and the point-wise criterion does not apply.  The peak error,
    # the statistic the design chapter's dither search and Monte Carlo use, converges to the reference's
    # as the substep shrinks, and at the study's 40 substeps it is within the statistical tolerance with
    # which verify compares the stick/slip statistics
    ref = float(np.abs(reference("weak dither").error_arcsec).max())
    errs = [abs(float(np.abs(pt.run(make("weak dither", substeps=n)).error_arcsec).max()) / ref - 1)
            for n in (40, 80, 160)]
    assert errs[1] < 0.75 * errs[0] and errs[2] < 0.75 * errs[1]
    assert errs[0] <= pt.STATISTICAL_RTOL
    assert pt.run(make("weak dither")).stick_events[0] != reference("weak dither").stick_events[0]


def test_a_race_without_the_dry_friction_matches_the_reference():
    """The race's viscous correction μ β is the plant's, not the dry friction's: it acts with stiction off too."""
    s = pt.setup("mimo", P, G["mimo"], sources=["flight_train_torsion", "balloon_rotation"], duration_s=30.0,
                 race_rate_deg_s=RACE)
    ref = pt.reference_run(s, **pt.REFERENCE_SOLVER)
    diff = np.abs(pt.run(s).error_arcsec - ref.error_arcsec).max()
    assert diff <= pt.REFERENCE_TOLERANCE * np.abs(ref.error_arcsec).max()
