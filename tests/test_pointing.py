"""The pointing-accuracy study: the engine, the friction model, and what each error source does."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from balloonlqr.studies import pointing as pt
from balloonlqr.sim import simulate as sm
from balloonlqr.design import study
from balloonlqr.book import verify
from balloonlqr.model.params import BalloonParams

REPO = Path(__file__).resolve().parents[1]
P = BalloonParams()
G = pt.mode_gains(P, {loop: study.weights(loop) for loop in ("mimo", "siso", "elevation")}, 0.1)


def hold(mode, sources, **kw):
    kw.setdefault("duration_s", 600.0)
    return pt.run(pt.setup(mode, P, G[mode], sources=sources, **kw))


@pytest.mark.parametrize("mode", pt.MODES)
def test_the_ideal_loop_holds_with_zero_error(mode):
    r = hold(mode, [], duration_s=3600.0)
    assert np.abs(r.error_arcsec).max() < 1e-8          # round-off: the MIMO wheel spins at 2π rad/s


@pytest.mark.parametrize("mode, loop", [("mimo", "mimo"), ("decoupler_only", "siso"), ("elevation", "elevation")])
def test_the_engine_without_sources_is_the_sampled_simulation(mode, loop):
    r = pt.run(pt.setup(mode, P, G[mode], sources=[], scenario="slew", duration_s=300.0))
    if loop == "elevation":
        lp = sm.elevation_loop(P, G[mode], command_deg=10.0)
    else:
        lp = sm.azimuth_loop(loop, P, G[mode], command_deg=10.0, flywheel_rpm=60.0 if loop == "mimo" else 0.0)
    ref = sm.simulate(lp, 300.0, dt=0.1, mode="sampled")
    angle = 10.0 - r.error_arcsec / 3600
    assert np.abs(angle - ref.angle_deg[0]).max() < 1e-8   # deg; the springs' residual is held, not RK4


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


def test_saturation_without_antiwindup_overshoots_more():
    over = {}
    for aw in (True, False):
        cfg = pt.PointingConfig(antiwindup=aw)
        r = pt.run(pt.setup("mimo", P, G["mimo"], sources=["saturation"], scenario="slew", duration_s=300.0,
                            config=cfg))
        assert r.saturated.any()
        over[aw] = pt.slew_metrics(r)["overshoot_deg"]
    assert over[False] > over[True] + 0.1


@pytest.mark.parametrize("mode", pt.MODES)
def test_the_error_grows_with_the_sensor_noise(mode):
    rms = [pt.hold_metrics(hold(mode, ["sensor_noise"], noise_scale=k))["rms_error_arcsec"] for k in (1, 2, 4)]
    assert rms[0] > 0 and rms[0] < rms[1] < rms[2]
    assert rms[1] / rms[0] == pytest.approx(2.0, rel=1e-9)         # a linear loop: the error scales with it


def test_the_stiction_engine_matches_the_event_based_reference():
    src = ["stiction", "flight_train_torsion", "balloon_rotation"]
    diffs = []
    for n in (40, 80):
        s = pt.setup("decoupler_only", P, G["decoupler_only"], sources=src, duration_s=30.0, substeps=n)
        if n == 40:
            ref = pt.simulate_events(s, rtol=1e-10, atol=1e-13)
            assert ref.stick_events[0] > 0                         # the reference sticks too
        diffs.append(np.abs(pt.run(s).error_arcsec - ref.error_arcsec).max())
    peak = np.abs(ref.error_arcsec).max()
    assert diffs[0] <= pt.REFERENCE_TOLERANCE * peak
    assert diffs[1] < 0.75 * diffs[0]                               # and converges as the substep shrinks


def test_a_stuck_bearing_holds_under_sub_breakaway_torque():
    drift = pt.holding_drift(P, G)
    assert drift["decoupler"] < 1e-12 and drift["elevation"] < 1e-12
    # above breakaway it moves at once
    moved = pt.holding_drift(P, G, fraction=1.1, duration_s=10.0)
    assert moved["decoupler"] > 1e-3 and moved["elevation"] > 1e-3


def test_the_same_seed_gives_identical_runs_and_another_seed_does_not():
    a, b = (hold("mimo", pt.SOURCES, seed=7) for _ in range(2))
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    c = hold("mimo", pt.SOURCES, seed=8)
    assert not np.array_equal(a.x, c.x)


def test_sources_without_a_path_to_the_elevation_axis_do_nothing_there():
    base = hold("elevation", ["sensor_noise"], seed=3)
    more = hold("elevation", ["sensor_noise", "wind", "balloon_rotation", "flight_train_torsion"], seed=3)
    assert np.array_equal(base.x, more.x)


def test_balloon_rotation_is_isolated_and_the_wheel_stays_bounded():
    r = hold("mimo", ["balloon_rotation"], duration_s=3600.0)
    m = pt.hold_metrics(r)
    assert m["peak_error_arcsec"] < 1e-3                            # started in its steady state
    assert r.x[-1, dynamics_VB()] == pytest.approx(np.radians(0.4), rel=1e-3)
    assert 59.9 < m["flywheel_rpm_min"] and m["flywheel_rpm_max"] < 60.1


def dynamics_VB():
    from balloonlqr.model.dynamics import VB
    return VB


def test_bad_setup_arguments_are_refused():
    with pytest.raises(ValueError, match="sources: unknown source"):
        pt.setup("mimo", P, G["mimo"], sources=["gremlins"])
    with pytest.raises(ValueError, match="mode must be one of"):
        pt.setup("roll", P, G["mimo"])
    with pytest.raises(ValueError, match="names a source twice"):
        pt.setup("mimo", P, G["mimo"], sources=["wind", "wind"])


def test_verify_compares_chaotic_statistics_with_the_statistical_tolerance():
    ref = {"modes": {"mimo": {"rms_error_arcsec": 100.0, "meets_0p1_deg": True}}, "other": 1.0,
           "statistical": pt.statistical_spec()}
    near = json.loads(json.dumps(ref))
    near["modes"]["mimo"]["rms_error_arcsec"] = 108.0
    assert verify.compare(ref, near, path="06_pointing_accuracy") == []
    far = json.loads(json.dumps(near))
    far["modes"]["mimo"]["rms_error_arcsec"] = 112.0
    far["other"] = 1.001
    paths = [d.path for d in verify.compare(ref, far, path="06_pointing_accuracy")]
    assert paths == ["06_pointing_accuracy.modes.mimo.rms_error_arcsec", "06_pointing_accuracy.other"]


def test_the_chapter_runs_in_seconds_and_the_same_seed_gives_identical_json(tmp_path):
    texts = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        r = subprocess.run([sys.executable, "-m", "balloonlqr", "run", "pointing_accuracy", "-p", "duration_s",
                            "600", "--out", str(out), "--no-progress"], capture_output=True, text=True, cwd=REPO,
                           timeout=300)
        assert r.returncode == 0, r.stdout + r.stderr
        texts.append((out / "06_pointing_accuracy.json").read_text())
    assert texts[0] == texts[1]
    res = json.loads(texts[0])
    assert set(res["modes"]) == set(pt.MODES)
    for mode, m in res["modes"].items():
        assert {"rms_error_arcsec", "peak_error_arcsec", "p95_error_arcsec", "meets_0p1_deg", "max_abs_voltage",
                "saturated_fraction"} <= set(m)
    assert {"flywheel_rpm_min", "flywheel_rpm_max"} <= set(res["modes"]["mimo"])
    assert {"source", "mode", "rms_arcsec"} <= set(res["error_budget"][0])
    assert res["parameters"]["notebook"]["duration_s"] == 600.0


@pytest.mark.parametrize("args, message", [
    (["-p", "sources", "[gremlins]"], "sources = ['gremlins']: unknown source(s) 'gremlins'"),
    (["-p", "duration_s", "30"], "duration_s = 30: must be longer than the first 60 s"),
    (["-p", "static_ratio", "0.5"], "static_ratio = 0.5: must be >= 1"),
    (["-p", "seed", "-1"], "seed = -1: must be an integer >= 0"),
])
def test_the_chapter_refuses_bad_parameters(tmp_path, args, message):
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "balloonlqr", "run", "pointing_accuracy", *args, "--out", str(out)],
                       capture_output=True, text=True, cwd=REPO, timeout=120)
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_the_engine_is_called_with_its_arguments_in_order():
    import inspect
    from balloonlqr.sim import sdengine
    names = list(inspect.signature(sdengine.run_kernel.py_func).parameters)
    assert tuple(names[:len(pt._KERNEL_ARGS)]) == pt._KERNEL_ARGS
    assert names[len(pt._KERNEL_ARGS):] == ["out_err", "out_x", "out_u", "out_uc", "out_sat", "out_events"]


def test_round_off_sized_statistics_are_stored_as_bounds():
    assert pt.record(2e-8) == "< 0.001" and pt.record(0.5) == 0.5 and pt.record(None) is None
    res = pt._bounded({"a": {"rms_arcsec": 1e-9, "peak_arcsec": 3.0, "k_BD": 1e-9}})
    assert res == {"a": {"rms_arcsec": "< 0.001", "peak_arcsec": 3.0, "k_BD": 1e-9}}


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
    from balloonlqr.model import friction
    assert friction.kinetic(0.0, 0.5, 0.75, 1e-3) == 0.75
    assert friction.kinetic(1.0, 0.5, 0.75, 1e-3) == 0.5
    assert friction.stribeck(0.0, 0.5, 0.75, 1e-3) == 0.0
    assert friction.stribeck(-2e-3, 0.5, 0.75, 1e-3) == pytest.approx(-(0.5 + 0.25 * np.exp(-4.0)))
    with pytest.raises(ValueError, match="static_ratio must be a finite number >= 1"):
        friction.Bearing("decoupler", 0.5, 0.9, 1e-3)
