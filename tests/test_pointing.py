"""The pointing-accuracy study: the engine, the friction model, what each error source does, the chapter."""

import dataclasses
import json

import matplotlib
import nbformat
import numpy as np
import pytest

from balloonlqr.book import verify
from balloonlqr.book.pages import pointing_accuracy as page
from balloonlqr.chapters import pointing_accuracy as chapter, pointing_records as records
from balloonlqr.cli import main as cli
from balloonlqr.chapters.base import ParameterError
from balloonlqr.design import study
from balloonlqr.model import friction, torsion
from balloonlqr.model.dynamics import VB
from balloonlqr.model.params import BalloonParams
from balloonlqr.sim import closed_loop as cl, engine, stickslip as ss
from balloonlqr.studies import pointing as pt

matplotlib.use("Agg")

P = BalloonParams()
G = pt.loop_gains(P, {loop: study.weights(loop) for loop in ("mimo", "siso", "elevation")}, 0.1)


def hold(loop, sources, **kw):
    kw.setdefault("duration_s", 600.0)
    return pt.run(pt.setup(loop, P, G[loop], sources=sources, **kw))


# -- the engine ---------------------------------------------------------------------------------


def test_the_compiled_path_equals_the_plain_recursion():
    """x ← Φ x + Γ u stepped by the kernel and by numpy agree to round-off (bound 1e-13 relative)."""
    rng = np.random.default_rng(1)
    Phi = 0.3 * rng.standard_normal((4, 4))
    Gam, x0, u = rng.standard_normal((4, 2)), rng.standard_normal(4), rng.standard_normal(2)
    out, code = ss.simulate(ss.open_loop(Phi, Gam, x0, u=u, nsamples=5, n_sub=3))
    x, plain = x0.copy(), [x0.copy()]
    for _ in range(5):
        for _ in range(3):
            x = Phi @ x + Gam @ u
        plain.append(x.copy())
    assert code == 0
    assert np.max(np.abs(out.x - np.array(plain))) <= 1e-13 * np.max(np.abs(plain))


@pytest.mark.parametrize("loop", pt.LOOPS)
def test_the_ideal_loop_holds_with_zero_error(loop):
    r = hold(loop, [], duration_s=3600.0)
    assert np.abs(r.error_arcsec).max() < 1e-8          # round-off: the MIMO wheel spins at 2π rad/s


@pytest.mark.parametrize("loop, design", [("mimo", "mimo"), ("decoupler_only", "siso"), ("elevation", "elevation")])
def test_the_engine_without_sources_is_the_sampled_simulation(loop, design):
    r = pt.run(pt.setup(loop, P, G[loop], sources=[], scenario="slew", duration_s=300.0))
    if design == "elevation":
        lp = cl.elevation_loop(P, G[loop], command_deg=10.0)
    else:
        lp = cl.azimuth_loop(design, P, G[loop], command_deg=10.0, flywheel_rpm=60.0 if design == "mimo" else 0.0)
    ref = engine.simulate(lp, 300.0, 0.1, sampling="sampled")
    angle = 10.0 - r.error_arcsec / 3600
    assert np.abs(angle - ref.angle_deg[0]).max() < 1e-8   # deg; the springs' residual is held, not RK4


def test_the_same_seed_gives_identical_runs_and_another_seed_does_not():
    a, b = (hold("mimo", pt.SOURCES, seed=7) for _ in range(2))
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    c = hold("mimo", pt.SOURCES, seed=8)
    assert not np.array_equal(a.x, c.x)


def test_a_setup_holds_its_inputs_once_and_opening_the_loop_leaves_it_alone():
    s = pt.setup("decoupler_only", P, G["decoupler_only"], sources=["stiction"], duration_s=10.0)
    assert not hasattr(s, "u0") and not hasattr(s, "arrays_u0")
    u0 = s.model.controller.u0.copy()
    opened = pt.held_open(s, u0 + 1.0)
    assert np.array_equal(s.model.controller.u0, u0) and np.array_equal(opened.model.controller.u0, u0 + 1.0)
    assert not opened.model.controller.Ki.any() and s.model.controller.Ki.any()
    assert opened.model.plant is s.model.plant


# -- the friction model ------------------------------------------------------------------------


def test_stiction_makes_a_stick_slip_limit_cycle_worse_without_the_flywheel():
    src = ["stiction", "flight_train_torsion"]
    smooth = {m: pt.hold_metrics(hold(m, ["flight_train_torsion"])) for m in ("mimo", "decoupler_only")}
    rough = {m: pt.hold_metrics(hold(m, src)) for m in ("mimo", "decoupler_only")}
    for m in rough:
        assert rough[m]["stick_events"]["decoupler"] > 10           # sticks, again and again
        assert rough[m]["rms_error_arcsec"] > 10 * smooth[m]["rms_error_arcsec"]
    assert rough["decoupler_only"]["rms_error_arcsec"] > 2 * rough["mimo"]["rms_error_arcsec"]
    assert rough["mimo"]["stick_events"]["flywheel"] == 0
    assert rough["mimo"]["flywheel_rpm_min"] > 40                  # the wheel never nears zero speed


def test_the_stiction_engine_matches_the_event_based_reference():
    src = ["stiction", "flight_train_torsion", "balloon_rotation"]
    diffs = []
    for n in (40, 80):
        s = pt.setup("decoupler_only", P, G["decoupler_only"], sources=src, duration_s=30.0, substeps=n)
        if n == 40:
            ref = pt.reference_run(s, **pt.REFERENCE_SOLVER)
            assert ref.stick_events[0] > 0                         # the reference sticks too
            # and its own error is far below the criterion: at a tenth of its rtol it moves by
            # less than 1e-6 of the peak error (measured: 1.5e-12), with the same sticks
            finer = pt.reference_run(s, **{**pt.REFERENCE_SOLVER, "rtol": pt.REFERENCE_SOLVER["rtol"] / 10})
            assert np.abs(finer.error_arcsec - ref.error_arcsec).max() <= 1e-6 * np.abs(ref.error_arcsec).max()
            assert list(finer.stick_events) == list(ref.stick_events)
        diffs.append(np.abs(pt.run(s).error_arcsec - ref.error_arcsec).max())
    peak = np.abs(ref.error_arcsec).max()
    assert diffs[0] <= pt.REFERENCE_TOLERANCE * peak
    assert diffs[1] < 0.75 * diffs[0]                               # and converges as the substep shrinks


def test_a_stuck_bearing_holds_under_sub_breakaway_torque():
    drift = pt.holding_drift(P, G)
    assert drift["decoupler"] < 1e-12 and drift["elevation"] < 1e-12
    moved = pt.holding_drift(P, G, fraction=1.1, duration_s=10.0)  # above breakaway it moves at once
    assert moved["decoupler"] > 1e-3 and moved["elevation"] > 1e-3


def test_a_fresh_breakaway_slips_the_way_the_torque_pushes():
    # the feed-forward and the breakaway read the bearing's rate; right after breakaway it is 0 to
    # round-off, and its sign must not decide anything: a 1e-12 change of the plant leaves the
    # stick-slip statistics within the statistical tolerance
    a = pt.hold_metrics(hold("decoupler_only", pt.SOURCES, friction_feedforward=1.0, duration_s=1200.0))
    q = P.replace(I_D=P.I_D * (1 + 1e-12), K_D=P.K_D * (1 - 1e-12))
    b = pt.hold_metrics(pt.run(pt.setup("decoupler_only", q, G["decoupler_only"], sources=pt.SOURCES,
                                        friction_feedforward=1.0, duration_s=1200.0)))
    assert b["rms_error_arcsec"] == pytest.approx(a["rms_error_arcsec"], rel=pt.STATISTICAL_RTOL)


def test_the_stribeck_curve_falls_from_breakaway_to_kinetic():
    assert friction.kinetic(0.0, 0.5, 0.75, 1e-3) == 0.75
    assert friction.kinetic(1.0, 0.5, 0.75, 1e-3) == 0.5
    assert friction.stribeck(0.0, 0.5, 0.75, 1e-3) == 0.0
    assert friction.stribeck(-2e-3, 0.5, 0.75, 1e-3) == pytest.approx(-(0.5 + 0.25 * np.exp(-4.0)))
    with pytest.raises(ValueError, match="static_ratio must be a finite number >= 1"):
        friction.Bearing("decoupler", 0.5, 0.9, 1e-3)


# -- what each source does ---------------------------------------------------------------------


def test_saturation_without_antiwindup_overshoots_more():
    over = {}
    for aw in (True, False):
        r = pt.run(pt.setup("mimo", P, G["mimo"], sources=["saturation"], scenario="slew", duration_s=300.0,
                            config=pt.PointingConfig(antiwindup=aw)))
        assert r.saturated.any()
        over[aw] = pt.slew_metrics(r)["overshoot_deg"]
    assert over[False] > over[True] + 0.1


@pytest.mark.parametrize("loop", pt.LOOPS)
def test_the_error_grows_with_the_sensor_noise(loop):
    rms = [pt.hold_metrics(hold(loop, ["sensor_noise"], noise_scale=k))["rms_error_arcsec"] for k in (1, 2, 4)]
    assert rms[0] > 0 and rms[0] < rms[1] < rms[2]
    assert rms[1] / rms[0] == pytest.approx(2.0, rel=1e-9)         # a linear loop: the error scales with it


def test_sources_without_a_path_to_the_elevation_axis_do_nothing_there():
    base = hold("elevation", ["sensor_noise"], seed=3)
    more = hold("elevation", ["sensor_noise", "wind", "balloon_rotation", "flight_train_torsion"], seed=3)
    assert np.array_equal(base.x, more.x)


def test_balloon_rotation_is_isolated_and_the_wheel_stays_bounded():
    r = hold("mimo", ["balloon_rotation"], duration_s=3600.0)
    m = pt.hold_metrics(r)
    assert m["peak_error_arcsec"] < 1e-3                            # started in its steady state
    assert r.x[-1, VB] == pytest.approx(np.radians(0.4), rel=1e-3)
    assert 59.9 < m["flywheel_rpm_min"] and m["flywheel_rpm_max"] < 60.1


def test_bad_setup_arguments_are_refused():
    with pytest.raises(ValueError, match="sources = \\['gremlins'\\]: unknown source"):
        pt.setup("mimo", P, G["mimo"], sources=["gremlins"])
    with pytest.raises(ValueError, match="loop must be one of"):
        pt.setup("roll", P, G["mimo"])
    with pytest.raises(ValueError, match="names a source twice"):
        pt.setup("mimo", P, G["mimo"], sources=["wind", "wind"])
    with pytest.raises(ValueError, match="whole number of sample intervals"):
        pt.setup("mimo", P, G["mimo"], duration_s=10.05)


def test_the_torsion_period_and_its_inverse():
    k = torsion.k_BD_for_period(P, 68.0)
    assert torsion.torsion_period_locked(P.replace(k_BD=k)) == pytest.approx(68.0, rel=1e-14)
    periods = torsion.locked_period(np.full(2, P.I_D), np.full(2, P.I_G), np.array([P.k_BD, k]), P.g)
    assert periods[0] == torsion.torsion_period_locked(P) and periods[1] == pytest.approx(68.0, rel=1e-14)


# -- the chapter -------------------------------------------------------------------------------


@pytest.mark.parametrize("values, message", [
    ({"sources": ["gremlins"]}, "sources = ['gremlins']: unknown source(s) 'gremlins'"),
    ({"hold_duration_s": 30}, "hold_duration_s = 30: must be longer than the first 60 s"),
    ({"static_ratio": 0.5}, "static_ratio = 0.5: must be >= 1"),
    ({"seed": -1}, "seed = -1: must be an integer from 0 to 2**63 - 1"),
    ({"slew_duration_s": 600.05}, "slew_duration_s = 600.05: must be a whole number of sample intervals"),
    ({"coulomb_D": -0.1}, "coulomb_D = -0.1: must be >= 0"),
    ({"torsion_period_s": 0}, "torsion_period_s = 0: must be > 0"),
    ({"siso_R_diag": [0]}, "siso_R_diag = [0]: control weights must be > 0"),
])
def test_the_chapter_refuses_bad_parameters(values, message):
    with pytest.raises(ParameterError) as exc:
        chapter.Params.from_values(values)
    assert message in str(exc.value)


def test_the_chapter_defaults_are_the_studys():
    P_ = chapter.Params()
    assert P_.config == pt.PointingConfig() and P_.sources == list(pt.SOURCES)
    assert P_.weights == {loop: study.weights(loop) for loop in ("mimo", "siso", "elevation")}
    assert (P_.dt, P_.command_deg, P_.flywheel_rpm) == tuple(study.RUN[k] for k in ("dt", "command_deg",
                                                                                     "flywheel_rpm"))


def test_the_chapter_record_on_short_runs(tmp_path):
    values = {"hold_duration_s": 120.0, "slew_duration_s": 60.0, "reference_duration_s": 2.0,
              "envelope_duration_s": 70.0, "envelope_seeds": 1, "envelope_rates_deg_s": [0.4],
              "envelope_amplitudes_deg": [0.0, 5.0], "envelope_coulomb_factors": [1.0]}
    short = chapter.Params.from_values(values)
    args = [a for k, v in values.items() for a in ("-p", k, json.dumps(v))]
    assert cli.main(["run", "pointing_accuracy", *args, "--out", str(tmp_path), "--no-progress"]) == 0
    rec = json.loads((tmp_path / f"{short.stem}.json").read_text())
    assert set(rec["modes"]) == set(pt.LOOPS)
    for m in rec["modes"].values():
        assert {"rms_error_arcsec", "peak_error_arcsec", "p95_error_arcsec", "meets_0p1_deg", "max_abs_voltage",
                "saturated_fraction", "stick_slip"} <= set(m)
    assert {"flywheel_rpm_min", "flywheel_rpm_max"} <= set(rec["modes"]["mimo"])
    assert {"source", "mode", "rms_arcsec"} <= set(rec["error_budget"][0])
    assert rec["parameters"]["notebook"] == json.loads(json.dumps(short.record()))
    assert rec["torsion"]["locked_period_s"] == pytest.approx(torsion.torsion_period_locked(P), rel=1e-11)
    nb = nbformat.read(tmp_path / f"{short.stem}.ipynb", as_version=4)
    out = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    assert "MIMO: the most helpful change is" in out


def test_verify_compares_chaotic_statistics_with_the_statistical_tolerance():
    ref = {"modes": {"mimo": {"rms_error_arcsec": 100.0, "meets_0p1_deg": True}}, "other": 1.0,
           "statistical": records.statistical_spec()}
    near = json.loads(json.dumps(ref))
    near["modes"]["mimo"]["rms_error_arcsec"] = 108.0
    assert verify.compare(ref, near, path="06_pointing_accuracy") == []
    far = json.loads(json.dumps(near))
    far["modes"]["mimo"]["rms_error_arcsec"] = 112.0
    far["other"] = 1.001
    paths = [d.path for d in verify.compare(ref, far, path="06_pointing_accuracy")]
    assert paths == ["06_pointing_accuracy.modes.mimo.rms_error_arcsec", "06_pointing_accuracy.other"]


def test_round_off_sized_statistics_are_stored_and_shown_as_bounds():
    assert records.bound(2e-8) == {"below": 0.001} and records.bound(0.5) == 0.5 and records.bound(None) is None
    res = records.bounded({"a": {"rms_arcsec": 1e-9, "peak_arcsec": 3.0, "k_BD": 1e-9}})
    assert res == {"a": {"rms_arcsec": {"below": 0.001}, "peak_arcsec": 3.0, "k_BD": 1e-9}}
    assert page.show_arcsec(1e-9, ["stiction", "wind"]) == "< 0.001"
    assert page.show_arcsec(1234.0, ["stiction", "wind"], headline=False) == page.CHAOTIC_MARK
    assert page.show_arcsec(12.345, ["wind"]) == "12.3"


def test_the_budget_rss_is_the_norm_of_the_single_sources():
    b = {"alone": {"a": {"rms_error_arcsec": 3.0}, "b": None, "c": {"rms_error_arcsec": 4.0}}}
    assert pt.rss_alone(b) == 5.0
    assert dataclasses.is_dataclass(pt.Setup)
