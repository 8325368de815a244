"""Issue 18, defects 6, 7, 8 (the plant and the step), 12, and the frictions of coupled defaults and seeds.

* Defect 6: every size parameter has a bound derived from the chapter's cost model
  (:mod:`balloonlqr.limits.costs`), stated by ``balloonlqr list``; above it, or when several sizes
  together exceed a run's budget, the run is refused with the estimate.  A Monte Carlo run on a
  ``tcp://`` or ``tls://`` scheduler keeps a higher bound.
* Defect 7: a refusal names each parameter that moved from its default; Table 1 values have a
  guard range.
* Defect 8: a plant beyond the guard range and a step beyond the sensors' range are refused
  before the kernel starts.
* Defect 12: a sample interval too long for the fastest continuous closed-loop mode is refused.
* Frictions: ``hold_samples`` follows ``n_samples``; every seed has one rule.

The command runs through its entry point (``balloonlqr.cli.main.main``) with the runner's
execution replaced by a stub: a refusal must come before it (exit status 2, one line, nothing
written), an accepted run reaches it, and no test starts a kernel.
"""

import dataclasses
import functools
import subprocess
import sys
from pathlib import Path

import pytest

from balloonlqr.chapters import params_class
from balloonlqr.cli import main as cli
from balloonlqr.cli import runner

REPO = Path(__file__).resolve().parents[1]
#: A guard against a hung subprocess, never a verdict.
HANG_GUARD_S = 3600
CLUSTER = "tcp://10.0.0.5:8786"


class Started(BaseException):
    """Raised by the stub in place of the chapter's execution: the checks before the run passed."""


@pytest.fixture
def stub(monkeypatch):
    """Replace the execution of a notebook; record the values it would have received."""
    calls = []

    def execute(path, values, out_dir, **kw):
        calls.append((Path(path).stem, dict(values)))
        raise Started(Path(path).stem)

    monkeypatch.setattr(runner, "execute", execute)
    monkeypatch.chdir(REPO)
    return calls


def refused(capsys, stub, tmp_path, chapter, *pairs) -> str:
    """The one-line refusal of ``balloonlqr run CHAPTER -p NAME VALUE ...``: status 2, nothing written."""
    out = tmp_path / "out"
    argv = ["run", chapter, *[a for pair in pairs for a in ("-p", *pair)], "--out", str(out), "--no-progress"]
    try:
        rc = cli.main(argv)
    except Started:
        pytest.fail(f"{' '.join(argv)} was accepted: the chapter would have run")
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.startswith("balloonlqr: error: ") and err.count("\n") == 1, err
    assert not out.exists() and stub == []
    return err


def accepted(stub, tmp_path, chapter, *pairs) -> dict:
    """The values ``balloonlqr run CHAPTER -p ...`` hands the notebook: the checks passed, the run would start."""
    with pytest.raises(Started):
        cli.main(["run", chapter, *[a for pair in pairs for a in ("-p", *pair)], "--out", str(tmp_path / "out"),
                  "--no-progress"])
    (stem, values), = stub
    return values


@functools.lru_cache(maxsize=None)
def listing() -> str:
    """The output of ``balloonlqr list`` (run once, as a subprocess, for every test that reads it)."""
    r = subprocess.run([sys.executable, "-m", "balloonlqr", "list"], cwd=REPO, capture_output=True, text=True,
                       timeout=HANG_GUARD_S)
    assert r.returncode == 0, r.stderr
    return r.stdout


def line_of(text: str, chapter: str, name: str) -> str:
    """The line of ``balloonlqr list`` that describes ``name`` in ``chapter``."""
    block = text.split(f"{chapter}  (notebooks/")[1].split("(notebooks/")[0]
    return next(line for line in block.splitlines() if line.strip().startswith(f"{name} "))


# -- defect 6: sizes -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("chapter, name, value, message", [
    ("singular_values", "n_omega", "1000000000", "n_omega = 1000000000: above the bound 800000 (this run would need "
                                                 "about 600 h of one core and 3.5 TiB"),
    ("monte_carlo", "n_samples", "1000000000", "n_samples = 1000000000: above the bound 400000 (this run would need "
                                               "about 1000 h of one core and 1.4 TiB"),
    ("time_responses", "mimo_duration_s", "4.0e+5", "mimo_duration_s = 400000.0: above the bound 300000 s (this run would need "
                                            "about 38 min of one core and 8.1 GiB"),
    ("dynamics", "conservation_duration_s", "1.0e+7", "conservation_duration_s = 10000000.0: above the bound 190000 s"),
    ("pointing_accuracy", "hold_duration_s", "1.0e+6", "hold_duration_s = 1000000.0: above the bound 20000 s (this run would "
                                                  "need about 2.9 h of one core and 260 GiB"),
    ("pointing_accuracy", "substeps", "1000", "substeps = 1000: above the bound 400"),
    ("monte_carlo", "sobol_base_samples", "1048576", "sobol_base_samples = 1048576: above the bound 16384"),
    ("singular_values", "map_friction", "[-1, 4, 100000]", "map_friction = [-1, 4, 100000]: 100000 points, above "
                                                           "the bound 18000 points"),
])
def test_a_size_above_its_bound_is_refused_with_the_estimate(capsys, stub, tmp_path, chapter, name, value, message):
    err = refused(capsys, stub, tmp_path, chapter, (name, value))
    assert message in err
    assert "under 30 min of one core (about 1 h of wall time on the shared cores) and 8 GiB, on 2 cores, 24 GiB" in err


def test_sizes_within_their_bounds_but_too_large_together_are_refused(capsys, stub, tmp_path):
    err = refused(capsys, stub, tmp_path, "monte_carlo", ("n_samples", "400000"), ("step_duration_s", "3000"))
    assert "n_samples = 400000, step_duration_s = 3000: together they would need about 2.6 h of one core" in err
    assert "n_samples <= 400000" in err and "step_duration_s <= 5000 s" in err


def test_a_monte_carlo_run_on_a_cluster_keeps_a_high_bound(capsys, stub, tmp_path):
    err = refused(capsys, stub, tmp_path, "monte_carlo", ("n_samples", "1e9"), ("scheduler", CLUSTER))
    assert f"n_samples = 1000000000: above the bound 5000000 with scheduler = '{CLUSTER}'" in err
    assert "1.4 TiB on this machine, which gathers the cluster's results" in err
    values = accepted(stub, tmp_path, "monte_carlo", ("scheduler", CLUSTER), ("n_samples", "1e6"),
                      ("hold_samples", "2000"))                                 # the README's example
    assert values["n_samples"] == 10**6
    P = params_class("07_monte_carlo")
    with pytest.raises(ValueError, match="n_samples = 1000000: above the bound 400000 "):
        P.from_values({"n_samples": 10**6})                                  # in-process: too long


def test_the_listing_states_each_bound():
    text = listing()
    assert "at most 800000 (a run within 1 h and 8 GiB on 2 cores, 24 GiB" in line_of(text, "singular_values",
                                                                                       "n_omega")
    assert ("at most 400000 in-process or on a LocalCluster, 5000000 on a tcp:// or tls:// cluster"
            in line_of(text, "monte_carlo", "n_samples"))
    assert "at most 300000 s" in line_of(text, "time_responses", "mimo_duration_s")
    for chapter, name in [("dynamics", "friction_duration_s"), ("pointing_accuracy", "reference_duration_s"),
                          ("pointing_accuracy", "slew_duration_s"), ("monte_carlo", "sample_hold_duration_s"),
                          ("monte_carlo", "stress_samples"), ("monte_carlo", "n_workers"),
                          ("singular_values", "mu_points_per_decade"), ("time_responses", "siso_duration_s")]:
        assert "at most " in line_of(text, chapter, name), (chapter, name)


SIZED = ["01_dynamics", "04_singular_values", "05_time_responses", "06_pointing_accuracy", "07_monte_carlo",
         "08_pointing_design"]


@pytest.mark.parametrize("stem", SIZED)
def test_each_bound_is_the_largest_rounded_value_within_the_budget(stem):
    """The defaults fit; each stated bound fits with the others at their defaults; twice it does not."""
    from balloonlqr.chapters import chapter

    P = params_class(stem)
    sizes = chapter(stem).SIZES
    assert sizes.estimate(P()).within
    contexts = sizes.contexts if sizes.keep else (("", {}),)
    for _, context in contexts:
        base = dataclasses.replace(P(), **context)
        for size in sizes.sizes:
            b = sizes.bound(P, size, context)
            if b is None:
                continue
            kind = type(size.get(base))
            assert sizes.estimate(size.put(base, kind(b))).within, (size.label, context, b)
            assert not sizes.estimate(size.put(base, kind(2 * b))).within, (size.label, context, b)


# -- defect 7: the parameter that moved is named; Table 1's guard range ---------------------------------------


def test_a_cross_field_refusal_names_the_parameter_that_moved(capsys, stub, tmp_path):
    err = refused(capsys, stub, tmp_path, "time_responses", ("flywheel_rpm", "1e9"))
    assert err.startswith("balloonlqr: error: 05_time_responses.ipynb: flywheel_rpm = 1000000000.0 (default 60.0) "
                          "makes this check fail: mimo_duration_s = 300.0: the nominal MIMO step diverges")
    err = refused(capsys, stub, tmp_path, "time_responses", ("flywheel_rpm", "1e9"), ("P_friction", "0.5"))
    assert ("flywheel_rpm = 1000000000.0 (default 60.0), P_friction = 0.5 (default 1.0) make this check fail: "
            "mimo_duration_s = 300.0") in err


@pytest.mark.parametrize("chapter, pairs, message", [
    ("time_responses", [("I_B", "1e-300")], "I_B = 1e-300: must be > 0 and within a factor 1000 of its nominal "
                                            "value, 3.92e+07 lbm·ft² (the assumed value): from 39200 to 3.92e+10 "
                                            "(a guard against typos and overflow, not a physical limit)"),
    ("lqr_synthesis", [("plant", "{g: 1e-300}")], "plant['g'] = 1e-300: must be > 0 and within a factor 1000 of its "
                                                  "nominal value, 32.174 lbm·ft/(lbf·s²) (the standard value)"),
    ("dynamics", [("k_BD", "1e6")], "k_BD = 1000000.0: must be > 0 and within a factor 1000"),
    ("monte_carlo", [("plant", "{mu_D: 100}")], "plant['mu_D'] = 100: must be >= 0 and within a factor 1000 of its "
                                                "nominal value, 0.05 lbf·ft·s (Table 1): from 0 to 50"),
])
def test_a_table1_value_beyond_its_guard_range_is_refused(capsys, stub, tmp_path, chapter, pairs, message):
    assert message in refused(capsys, stub, tmp_path, chapter, *pairs)


def test_the_guard_range_is_in_the_listing():
    text = listing()
    assert "within a factor 1000 of its nominal value" in line_of(text, "state_spaces", "plant")
    assert "not a physical limit" in line_of(text, "time_responses", "I_B")


# -- defect 8 (part): refused up front, not at cell 9 or in a diverging simulation ----------------------------


def test_a_plant_no_design_can_hold_is_refused_before_the_run(capsys, stub, tmp_path):
    err = refused(capsys, stub, tmp_path, "state_spaces", ("plant", "{g: 1e300}"))
    assert "plant['g'] = 1e+300: must be > 0 and within a factor 1000" in err
    err = refused(capsys, stub, tmp_path, "state_spaces", ("plant", "{R_D: 1230}"))    # within the guard range
    assert ("plant = {'R_D': 1230}: the MIMO design model (with motor states) has no LQR design with its weights: "
            "(A, B) is not controllable") in err


@pytest.mark.parametrize("chapter", ["time_responses", "pointing_accuracy", "monte_carlo"])
def test_a_step_beyond_the_sensors_range_is_refused(capsys, stub, tmp_path, chapter):
    err = refused(capsys, stub, tmp_path, chapter, ("command_deg", "1e6"))
    assert "command_deg = 1000000.0: the step leaves the model's validity: at most ±180 deg, since the azimuth " \
           "sensor and the elevation encoder read 16 bits over 360°" in err
    assert accepted(stub, tmp_path, chapter, ("command_deg", "-180")) == {"command_deg": -180.0}


# -- defect 12: the sample interval against the closed loop -------------------------------------------------


def test_a_sample_interval_too_long_for_the_closed_loop_is_refused(capsys, stub, tmp_path):
    err = refused(capsys, stub, tmp_path, "lqr_synthesis", ("dt", "100"))
    assert ("dt = 100: too long for the closed loop: dt·|λ|max = 114 for the elevation loop (|λ|max = 1.14 rad/s, "
            "its continuous closed loop), above the bound 0.5 (at least 12.6 samples per period of the fastest "
            "mode); use dt <= 0.439 s (Table 2: 0.1 s)") in err
    assert "dt = 0.44: too long for the closed loop: dt·|λ|max = 0.501" in refused(capsys, stub, tmp_path,
                                                                                 "lqr_synthesis", ("dt", "0.44"))
    assert accepted(stub, tmp_path, "lqr_synthesis", ("dt", "0.43")) == {"dt": 0.43}


@pytest.mark.parametrize("stem", ["03_lqr_synthesis", "05_time_responses", "06_pointing_accuracy", "07_monte_carlo"])
def test_the_papers_interval_is_valid_in_every_chapter_with_dt(stem):
    P = params_class(stem)
    assert P.from_values({"dt": 0.1}).dt == 0.1
    assert "dt·|λ|max of each loop's continuous closed loop at most 0.5" in P.describe()


# -- frictions: coupled defaults, one seed rule ----------------------------------------------------------------


def test_hold_samples_follows_n_samples(stub, tmp_path):
    assert accepted(stub, tmp_path, "monte_carlo", ("n_samples", "20")) == {"n_samples": 20}
    P = params_class("07_monte_carlo")
    cell = {n: i["default"] for n, i in P.fields_info().items()}             # the notebook's parameters cell
    assert P.from_namespace({**cell, "n_samples": 20}).hold_samples == 20
    assert P.from_namespace(cell).hold_samples == 200
    assert P.from_values({"n_samples": 20, "hold_samples": 5}).hold_samples == 5
    assert "default min(200, n_samples), at most n_samples" in line_of(listing(), "monte_carlo", "hold_samples")


@pytest.mark.parametrize("chapter, name", [("pointing_accuracy", "seed"), ("monte_carlo", "seed"),
                                           ("monte_carlo", "hold_seed")])
def test_every_seed_has_one_rule(capsys, stub, tmp_path, chapter, name):
    err = refused(capsys, stub, tmp_path, chapter, (name, str(2**63)))
    assert f"{name} = {2**63}: must be an integer from 0 to 2**63 - 1 (the seed of numpy's SeedSequence)" in err
    assert accepted(stub, tmp_path, chapter, (name, str(2**63 - 1))) == {name: 2**63 - 1}
    assert "an integer from 0 to 2**63 - 1 (balloonlqr.studies.pointing.check_seed, the rule of every seed)" in \
        line_of(listing(), chapter, name)


# -- frictions: one naming rule for durations, the chapter that owns a name ------------------------------------

#: Every duration parameter, by chapter, after the renaming of issue 18: ``old name -> new name``.
RENAMED_DURATIONS = {
    "dynamics": {"conservation_t_final": "conservation_duration_s", "friction_t_final": "friction_duration_s"},
    "time_responses": {"t_final": "mimo_duration_s", "siso_t_final": "siso_duration_s"},
    "pointing_accuracy": {"duration_s": "hold_duration_s", "reference_s": "reference_duration_s"},
    "monte_carlo": {"t_final": "step_duration_s", "hold_duration_s": "sample_hold_duration_s"},
}


def _unknown(capsys, stub, tmp_path, chapter, name, value) -> str:
    """The first line of the refusal of an unknown name (the listing of the chapter's parameters follows)."""
    rc = cli.main(["run", chapter, "-p", name, value, "--out", str(tmp_path / "out"), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and stub == [] and not (tmp_path / "out").exists(), err
    return err.splitlines()[0]


def test_every_duration_is_named_by_one_rule():
    """A parameter in seconds ends in ``_s``; the length of a run is ``<run>_duration_s``; ``dt`` keeps its name."""
    for stem in SIZED + ["00_summary", "02_state_spaces", "03_lqr_synthesis", "10_errata", "11_reproducing"]:
        for name, info in params_class(stem).fields_info().items():
            if info["unit"] == "s" and name != "dt":
                assert name.endswith("_s"), (stem, name)
            assert "t_final" not in name, (stem, name)
            assert not (name.endswith("_s") and "duration" not in name and "length of" in info["help"]), (stem, name)


@pytest.mark.parametrize("chapter", sorted(RENAMED_DURATIONS))
def test_an_old_duration_name_is_refused_naming_the_new_one(capsys, stub, tmp_path, chapter):
    for old, new in RENAMED_DURATIONS[chapter].items():
        line = _unknown(capsys, stub, tmp_path, chapter, old, "100")
        assert line.endswith(f"unknown parameter {old!r} (renamed: it is now {new!r})"), line
        assert accepted(stub, tmp_path, chapter, (new, "600")) == {new: 600.0}
        stub.clear()


@pytest.mark.parametrize("chapter, name, why", [
    ("time_responses", "n_omega", " (a parameter of singular_values, not of time_responses)"),
    ("lqr_synthesis", "seed", " (a parameter of pointing_accuracy, monte_carlo, pointing_design, not of lqr_synthesis)"),
    ("pointing_accuracy", "t_final", " (the former name of time_responses's mimo_duration_s, monte_carlo's "
                                     "step_duration_s)"),
    ("monte_carlo", "progress", " (removed: balloonlqr run shows the chunks' progress itself (--no-progress "
                                "hides it))"),
    ("errata", "results_dir", " (the notebook's results folder: balloonlqr run sets it from --out)"),
    ("errata", "no_such_name", ""),
])
def test_an_unknown_name_says_which_chapter_has_it(capsys, stub, tmp_path, chapter, name, why):
    line = _unknown(capsys, stub, tmp_path, chapter, name, "1")
    assert line.endswith(f"unknown parameter {name!r}{why}"), line


# -- the summary chapter's plant: refused up front, or judged (no division by zero) ---------------------------


def test_a_summary_plant_whose_sensitivity_steps_diverge_is_refused_up_front(capsys, stub, tmp_path):
    err = refused(capsys, stub, tmp_path, "summary", ("plant", "{K_W: 996}"))       # K_W x 1000, inside the guard
    assert ("plant = {'K_W': 996}: the steps of Sec. V's sensitivity claims (both drives, the friction and "
            "motor-constant changes) diverge on this plant: the state of plant 0 diverged") in err


@pytest.mark.parametrize("plant", [{"I_G": 2.0e7}, {"K_D": 0.00031}], ids=["I_G-x1000", "K_D-over-1000"])
def test_a_step_without_overshoot_has_no_relative_overshoot_change(plant):
    """I_G x 1000 and K_D / 1000 gave a ZeroDivisionError: the motor-dynamics claim compares with a step
    that does not overshoot.  The change from zero has no relative size: ``None``, shown as "from 0"."""
    from balloonlqr.book.pages import summary as page
    from balloonlqr.chapters import summary
    from balloonlqr.chapters.base import plant_params
    from balloonlqr.design import study
    from balloonlqr.studies import claim_runs, claims

    params = plant_params(summary.Params(plant=plant))
    cost = claims.motor_dynamics_cost(params, claim_runs.designs(params)["mimo"].K_continuous,
                                      command_deg=study.RUN["command_deg"], flywheel_rpm=study.RUN["flywheel_rpm"],
                                      t_final=study.RUN["t_final"], dt=study.RUN["dt"])
    kept = [c for c in cost.values() if c["kept"]["overshoot_deg"] == 0.0]
    assert kept and all(c["overshoot_change"] is None for c in kept)
    row = page.motor_cost_row(cost, study.RUN["command_entry"])
    assert "(from 0)" in row["ours"]
