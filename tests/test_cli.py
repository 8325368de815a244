"""The balloonlqr command: parameter parsing, refusal of bad input, atomic outputs."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from balloonlqr.cli import main as cli

REPO = Path(__file__).resolve().parents[1]
STEM = "03_lqr_synthesis"


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "balloonlqr", *args], capture_output=True,
                          text=True, cwd=cwd or REPO, timeout=600)


@pytest.mark.parametrize("name", ["lqr_synthesis", "03_lqr_synthesis", "03_lqr_synthesis.ipynb",
                                  "notebooks/03_lqr_synthesis.ipynb"])
def test_resolve_notebook(name):
    assert cli.resolve_notebook(name) == REPO / "notebooks" / f"{STEM}.ipynb"


def test_resolve_unknown_notebook():
    with pytest.raises(cli.UsageError, match="no notebook named 'nope'; the notebooks are: summary, dynamics, state_spaces, lqr_synthesis, singular_values, time_responses, pointing_accuracy, monte_carlo, errata, reproducing"):
        cli.resolve_notebook("nope")


def test_values_are_yaml(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("dt: 0.2\nmimo_R_diag: [1, 5]\n")
    vals = cli.parse_overrides([["mimo_R_diag", "[1, 3]"], ["plant", "{g: 32.2}"], ["dt", "0.05"]], [str(f)])
    assert vals == {"dt": 0.05, "mimo_R_diag": [1, 3], "plant": {"g": 32.2}}
    with pytest.raises(cli.UsageError, match="must hold a mapping"):
        f.write_text("- 1\n- 2\n")
        cli.parse_overrides([], [str(f)])


def test_parameters_declared():
    spec = cli.notebook_parameters(cli.resolve_notebook("lqr_synthesis"))
    assert spec["mimo_Q_diag"]["default"] == [1, 0, 50, 1000, 0]
    assert spec["mimo_R_diag"]["default"] == [1, 10]
    assert spec["siso_Q_diag"]["default"] == [2, 20, 0]
    assert spec["siso_R_diag"]["default"] == [1]
    assert spec["dt"]["default"] == 0.1
    assert {"elevation_Q_diag", "elevation_R_diag", "plant"} <= set(spec)


@pytest.mark.parametrize("args, message", [
    (["-p", "no_such_name", "1"], "unknown parameter 'no_such_name'"),
    (["-p", "dt", "fast"], "parameter 'dt' must be a float, got 'fast' (str)"),
    (["-p", "mimo_R_diag", "3"], "parameter 'mimo_R_diag' must be a list of numbers, got 3 (int)"),
    (["-p", "mimo_R_diag", "[1, x]"], "must be a list of numbers, got [1, 'x']"),
    (["-p", "plant", "[1]"], "parameter 'plant' must be a mapping"),
    (["-p", "dt", "[1"], "value of -p dt is not valid YAML"),
])
def test_bad_parameters_exit_2_and_write_nothing(tmp_path, args, message):
    out = tmp_path / "out"
    r = run_cli("run", "lqr_synthesis", *args, "--out", str(out))
    assert r.returncode == 2, r.stderr
    assert message in r.stderr
    if "YAML" not in message:
        assert "The parameters of 03_lqr_synthesis are:" in r.stderr
        assert "mimo_Q_diag" in r.stderr and "= [1, 0, 50, 1000, 0]" in r.stderr
    assert not out.exists()


def test_list():
    r = run_cli("list")
    assert r.returncode == 0
    assert "lqr_synthesis  (notebooks/03_lqr_synthesis.ipynb)" in r.stdout
    assert "mimo_R_diag      = [1, 10]  # MIMO control weights" in r.stdout


@pytest.fixture(scope="module")
def default_runs(tmp_path_factory):
    """Every notebook executed once with its defaults, into one directory."""
    out = tmp_path_factory.mktemp("default")
    for path in cli.notebooks():
        r = run_cli("run", path.stem, "--out", str(out), "--no-progress")
        assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def default_run(default_runs):
    return default_runs


def test_run_writes_notebook_and_json(default_run):
    files = sorted(p.name for p in default_run.iterdir())
    assert files == sorted([f"{p.stem}{ext}" for p in cli.notebooks() for ext in (".ipynb", ".json")]
                           + ["07_monte_carlo_samples.parquet"])   # the table the Monte Carlo results name
    res = json.loads((default_run / f"{STEM}.json").read_text())
    for loop, shape in (("mimo", (2, 5)), ("siso", (1, 3)), ("elevation", (1, 3))):
        for key in ("K_continuous", "K_discrete_zoh", "K_discrete_lqrd"):
            assert np.array(res[loop][key]).shape == shape, (loop, key)
        assert res[loop]["dt"] == 0.1
        ev = np.array(res[loop]["closed_loop_eigenvalues"])
        assert ev.shape == (shape[1], 2)  # [re, im] pairs
        assert np.array(res[loop]["open_loop_eigenvalues"]).shape == (shape[1], 2)
    assert res["parameters"]["plant"]["g"] == 32.174
    assert res["parameters"]["notebook"]["mimo_R_diag"] == [1, 10]
    nb = json.loads((default_run / f"{STEM}.ipynb").read_text())
    text = json.dumps(nb)
    for key in ('"start_time"', '"end_time"', '"duration"', '"iopub.execute_input"'):
        assert key not in text


def test_committed_results_are_what_the_code_produces(default_runs):
    """A fresh run reproduces the committed book/ results, by verify's tolerances (not by bytes)."""
    r = run_cli("verify", str(default_runs))
    assert r.returncode == 0, r.stdout + r.stderr
    n = len(cli.notebooks())
    assert f"reproduced: {n} results files of {default_runs} agree with book/ (|a - b| <= 1e-09 + 1e-06 |b|)" in r.stdout


def test_results_files_are_ordinary_files(default_runs):
    for path in default_runs.iterdir():
        assert path.stat().st_mode & 0o777 == 0o644, path.name


@pytest.mark.parametrize("args, message", [
    (["/no/such/dir"], "verify: DIR '/no/such/dir' is not a directory"),
    (["tests"], "verify: tests holds no results JSON (<stem>.json)"),
    (["book", "--perturb", "1e-12"], "verify: --perturb applies only without DIR"),
    (["book", "--rtol", "-1"], "argument --rtol: must be a finite number >= 0, got '-1'"),
])
def test_verify_usage_errors_exit_2(args, message):
    r = run_cli("verify", *args)
    assert r.returncode == 2
    assert message in r.stderr
    assert "Traceback" not in r.stderr


def test_verify_lists_each_difference(tmp_path):
    res = json.loads((REPO / "book" / "05_time_responses.json").read_text())
    res["mimo"]["nominal"]["overshoot_deg"] += 1e-3
    res["mode"] = "continuous"
    del res["siso"]["P"]
    (tmp_path / "05_time_responses.json").write_text(json.dumps(res))
    (tmp_path / "99_nothing.json").write_text("{}")
    r = run_cli("verify", str(tmp_path))
    assert r.returncode == 1
    out = r.stdout
    assert "NOT reproduced: 4 values of" in out
    assert "05_time_responses.mimo.nominal.overshoot_deg: book " in out
    assert "05_time_responses.mode: book continuous" not in out and "05_time_responses.mode: book sampled, this run continuous (exact)" in out
    assert "05_time_responses.siso.P: book {" in out and "this run (missing) (exact)" in out
    assert "99_nothing: book (no such chapter in the book), this run 99_nothing.json (exact)" in out


def test_singular_values_for_another_variation(tmp_path, default_runs):
    out = tmp_path / "z"
    r = run_cli("run", "singular_values", "-p", "friction_variation", "0.5", "-p", "motor_constant_variation",
                "-0.3", "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    new = json.loads((out / "04_singular_values.json").read_text())
    old = json.loads((default_runs / "04_singular_values.json").read_text())
    assert new["variation"] == {"friction": 0.5, "motor_constant": -0.3}
    assert new["robustness_test_passed"] is True
    assert new["min_gap_db"] != old["min_gap_db"]
    assert new["min_sv_return_difference_db"] == old["min_sv_return_difference_db"]  # nominal loop unchanged


def test_singular_values_rejects_bad_loop_model(tmp_path):
    out = tmp_path / "w"
    r = run_cli("run", "singular_values", "-p", "loop_model", "rigid", "--out", str(out), "--no-progress")
    assert r.returncode == 2  # decided before the kernel starts
    assert "loop_model must be one of ('design', 'motor', 'design_gains_on_motor'), got 'rigid'" in r.stderr
    assert not out.exists()
    r = run_cli("run", "singular_values", "-p", "omega_min", "0", "--out", str(out), "--no-progress")
    assert r.returncode == 2 and "omega_min must be a finite frequency > 0 rad/s, got 0" in r.stderr
    assert not out.exists()


def test_run_with_new_weights(tmp_path, default_run):
    out = tmp_path / "x"
    r = run_cli("run", "lqr_synthesis", "-p", "mimo_R_diag", "[1, 3]", "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    new = json.loads((out / f"{STEM}.json").read_text())
    old = json.loads((default_run / f"{STEM}.json").read_text())
    assert new["parameters"]["notebook"]["mimo_R_diag"] == [1, 3]
    Kn, Ko = np.array(new["mimo"]["K_continuous"]), np.array(old["mimo"]["K_continuous"])
    assert np.max(np.abs(Kn - Ko) / np.abs(Ko)) > 0.05
    assert new["siso"] == old["siso"]
    nb = json.loads((out / f"{STEM}.ipynb").read_text())
    assert nb["metadata"]["balloonlqr"]["parameters"] == {"mimo_R_diag": [1, 3]}
    injected = [c for c in nb["cells"] if "injected-parameters" in c["metadata"].get("tags", [])]
    assert len(injected) == 1 and "mimo_R_diag = [1, 3]" in "".join(injected[0]["source"])


def test_failing_notebook_keeps_previous_output(tmp_path, default_run, monkeypatch, capsys):
    out = tmp_path / "keep"
    out.mkdir()
    for name in (f"{STEM}.ipynb", f"{STEM}.json"):
        (out / name).write_bytes((default_run / name).read_bytes())
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    r = run_cli("run", "lqr_synthesis", "-p", "mimo_Q_diag", "[1, 2]", "--out", str(out), "--no-progress")
    assert r.returncode == 2  # refused before the kernel starts
    assert "mimo_Q_diag = [1, 2]: must have 5 entries, one per state of the MIMO loop" in r.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # the same value reaching the notebook (as with papermill directly) fails in its setup cell
    monkeypatch.setattr(cli, "check_values", lambda path, values: None)
    assert cli.main(["run", "lqr_synthesis", "-p", "mimo_Q_diag", "[1, 2]", "--out", str(out),
                     "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "failed with ValueError: mimo_Q_diag = [1, 2]: must have 5 entries" in err
    assert "cell 3" in err and "check_notebook" in err  # cell 3: papermill injects the parameters cell
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_plant_overrides_are_validated(tmp_path):
    out = tmp_path / "bad"
    r = run_cli("run", "lqr_synthesis", "-p", "plant", "{K_D: -1}", "--out", str(out), "--no-progress")
    assert r.returncode == 2
    assert "BalloonParams.K_D (decoupler motor constant) must be finite and > 0, got -1.0" in r.stderr
    assert not out.exists()


def test_time_responses_for_a_20_degree_step(tmp_path, default_runs):
    out = tmp_path / "y"
    r = run_cli("run", "time_responses", "-p", "command_deg", "20", "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    new = json.loads((out / "05_time_responses.json").read_text())
    old = json.loads((default_runs / "05_time_responses.json").read_text())
    assert new["parameters"]["notebook"]["command_deg"] == 20
    assert abs(new["mimo"]["nominal"]["final_error_deg"]) < 1e-2
    # a linear loop would double every angle; the sine springs make it nearly so
    assert new["mimo"]["nominal"]["overshoot_deg"] == pytest.approx(2 * old["mimo"]["nominal"]["overshoot_deg"], rel=0.02)
    for loop in ("mimo", "siso"):
        assert set(new[loop]) == {"nominal", "P", "M"}
        for case in new[loop].values():
            assert {"overshoot_deg", "settling_time_s", "final_error_deg", "max_abs_voltage"} <= set(case)
    assert {"min_flywheel_rpm", "max_flywheel_rpm", "final_flywheel_rpm"} <= set(new["mimo"]["P"])


@pytest.mark.parametrize("entry", ["integral", "error"])
def test_time_responses_for_each_command_entry(tmp_path, default_runs, entry):
    """-p command_entry runs both structures; the results record it, the budget and the robust metrics."""
    out = tmp_path / entry
    r = run_cli("run", "time_responses", "-p", "command_entry", entry, "--out", str(out), "--no-progress")
    assert r.returncode == 0, r.stderr
    new = json.loads((out / "05_time_responses.json").read_text())
    assert new["command_entry"] == new["parameters"]["notebook"]["command_entry"] == entry
    assert new["drive"] == new["parameters"]["notebook"]["drive"] == "voltage"
    other = "error" if entry == "integral" else "integral"
    assert new["other_command_entry"]["command_entry"] == other
    steps = [row["step"] for row in new["overshoot_budget"]["mimo"]]
    assert steps == ["design model", "command entry", "motor drive", "sampling", "nonlinear plant"]
    assert (new["overshoot_budget"]["mimo"][1]["change_deg"] == 0.0) == (entry == "integral")
    for key in ("iae_deg_s", "settling_time_5pct_s", "settling_time_2pct_spread_s", "undershoot_deg"):
        assert key in new["mimo"]["nominal"]
    default = json.loads((default_runs / "05_time_responses.json").read_text())
    same = new if entry == "error" else new["other_command_entry"]
    assert same["mimo"]["nominal"]["overshoot_deg"] == pytest.approx(default["mimo"]["nominal"]["overshoot_deg"],
                                                                     rel=1e-12)
    if entry == "integral":                                  # no kick: near the design model's 0.2 deg
        assert new["mimo"]["nominal"]["overshoot_deg"] < 1.0


# ----------------------------------------------------------------------------
# Bad input: one clear message, exit status 2 before the kernel starts, nothing written


def assert_refused(r, out, *messages):
    assert r.returncode == 2, r.stderr
    for m in messages:
        assert m in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists()


@pytest.mark.parametrize("notebook, args, messages", [
    ("time_responses", ["-p", "siso_t_final", "-400"],
     ["siso_t_final = -400: must be > 0 (the length of the decoupler-only runs, s)"]),
    ("dynamics", ["-p", "conservation_t_final", "-1000"],
     ["conservation_t_final = -1000: must be > 0 (the length of the frictionless run, s)"]),
    ("lqr_synthesis", ["-p", "siso_R_diag", "[0]"],
     ["siso_R_diag = [0]: control weights must be > 0 (R must be positive definite)"]),
    ("lqr_synthesis", ["-p", "mimo_R_diag", "[0, 1]"],
     ["mimo_R_diag = [0, 1]: control weights must be > 0"]),
    ("lqr_synthesis", ["-p", "elevation_R_diag", "[0]"],
     ["elevation_R_diag = [0]: control weights must be > 0"]),
    ("lqr_synthesis", ["-p", "mimo_R_diag", "[1]"],
     ["mimo_R_diag = [1]: must have 2 entries, one per control of the MIMO loop [di_W, di_D], got 1"]),
    ("lqr_synthesis", ["-p", "dt", "1.0e+6"],
     ["dt = 1000000.0: the MIMO design model sampled every 1e+06 s (zero-order hold) is not controllable",
      "so no discrete gain exists"]),
    ("lqr_synthesis", ["-p", "mimo_Q_diag", "[0,0,0,0,0]"],
     ["mimo_Q_diag = [0, 0, 0, 0, 0]: on [E_thetadot, thetaddot, E_psi, E_psidot, psiddot]: Q leaves "
      "the mode of A at λ = 0 unweighted ((A, Q) is not detectable)"]),
    ("lqr_synthesis", ["-p", "mimo_R_diag", "[1, 1.0e+300]"],
     ["mimo_R_diag = [1, 1e+300]: the ratio of the largest to the smallest control weight, 1e+300, "
      "exceeds 1e+12"]),
    ("time_responses", ["-p", "command_deg", "0"],
     ["command_deg = 0: must be a nonzero step, deg"]),
    ("time_responses", ["-p", "command_entry", "setpoint"],
     ["command_entry = 'setpoint': must be 'error' (the step enters the proportional term too) or "
      "'integral' (through the integrators only, I-PD)"]),
    ("time_responses", ["-p", "drive", "torque"],
     ["drive = 'torque': must be 'voltage' (the gains drive motor voltages) or 'current'"]),
    ("time_responses", ["-p", "t_final", "0.1", "-p", "siso_t_final", "0.1"],
     ["t_final = 0.1: the nominal MIMO step has not settled", "use a longer run (the paper's: 300 s)"]),
    ("lqr_synthesis", ["-p", "plant", "{bogus: 1}"],
     ["plant = {'bogus': 1}: unknown Table 1 field(s) 'bogus'; the fields are: W_gondola"]),
    ("singular_values", ["-p", "n_omega", "2"],
     ["n_omega = 2: too coarse a grid: at least 351 frequencies are needed from 0.0001 to 1000 rad/s "
      "(50 per decade over 7 decades)"]),
    ("singular_values", ["-p", "mu_complex_fraction", "2"],
     ["mu_complex_fraction = 2: must be in [0, 1] (0: purely real blocks"]),
    ("singular_values", ["-p", "map_motor_constant", "[-1, 2, 61]"],
     ["map_motor_constant = [-1, 2, 61]: start must be > -1"]),
    ("dynamics", ["-p", "I_B", "1e6", "-p", "plant", "{I_B: 5e7}"],
     ["plant['I_B'] = 50000000.0 conflicts with the notebook parameter I_B = 1000000.0"]),
    ("lqr_synthesis", ["-p", "dt", "0.1", "-p", "dt", "0.2"],
     ["-p dt is given twice ('0.1' and '0.2'); give each parameter once"]),
])
def test_bad_values_are_refused_before_execution(tmp_path, notebook, args, messages):
    out = tmp_path / "out"
    assert_refused(run_cli("run", notebook, *args, "--out", str(out), "--no-progress"), out, *messages)


def test_distinct_messages_for_each_weight(tmp_path):
    """The three zero control weights are told apart by the parameter they name."""
    texts = set()
    for name in ("siso_R_diag", "elevation_R_diag"):
        r = run_cli("run", "lqr_synthesis", "-p", name, "[0]", "--out", str(tmp_path / "o"))
        texts.add(r.stderr.strip())
        assert name in r.stderr
    assert len(texts) == 2


def test_conflict_between_file_and_plant(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("I_B: 1e6\n")
    out = tmp_path / "out"
    r = run_cli("run", "time_responses", "-f", str(f), "-p", "plant", "{I_B: 5e7}", "--out", str(out))
    assert_refused(r, out, "plant['I_B'] = 50000000.0 conflicts with the notebook parameter I_B = 1000000.0")


def test_non_utf8_parameter_file(tmp_path):
    f = tmp_path / "latin1.yaml"
    f.write_bytes("dt: 0.1  # Δt\n".encode("utf-16"))
    out = tmp_path / "out"
    r = run_cli("run", "lqr_synthesis", "-f", str(f), "--out", str(out))
    assert_refused(r, out, f"parameter file {f} is not UTF-8 text")


@pytest.mark.parametrize("kind", ["file", "under_file", "proc", "empty"])
def test_bad_out_dir(tmp_path, kind):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    out, message = {
        "file": (str(a_file), f"--out {a_file}: exists and is not a directory"),
        "under_file": (str(a_file / "sub"), f"--out {a_file / 'sub'}: cannot be a directory, because {a_file} is a file"),
        "proc": ("/proc/x", "--out /proc/x: cannot create a directory there (in /proc)"),
        "empty": ("", "--out '' is empty; name an output directory"),
    }[kind]
    r = run_cli("run", "lqr_synthesis", "--out", out, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr
    assert a_file.read_text() == "x"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]  # nothing written, not even in cwd
    assert not Path("/proc/x").exists()


def test_numbers_spelled_with_exponents(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("dt: 1e6\nmimo_R_diag: [1, 1E1]\nsiso_R_diag: [2]\n")
    vals = cli.parse_overrides([["dt", "1e-2"], ["plant", "{I_B: 5e7, g: 32.2}"]], [str(f)])
    assert vals == {"dt": 0.01, "mimo_R_diag": [1.0, 10.0], "siso_R_diag": [2], "plant": {"I_B": 5e7, "g": 32.2}}
    assert isinstance(vals["dt"], float) and isinstance(vals["siso_R_diag"][0], int)
    assert cli.parse_overrides([["x", "1e6"]]) == {"x": 1e6}
    assert cli.parse_overrides([["x", "'1e6'"]]) == {"x": "1e6"}  # quoted stays a string
    cli.check_values(cli.resolve_notebook("lqr_synthesis"), {"dt": 0.01})  # accepted
    with pytest.raises(cli.UsageError, match="found the key 'dt' twice"):
        f.write_text("dt: 0.1\ndt: 0.2\n")
        cli.parse_overrides([], [str(f)])


def _children(pid):
    try:
        return Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        return []


def _start_run(tmp_path, out):
    """``balloonlqr run time_responses`` in its own session, once its kernel has started."""
    env = dict(os.environ, TMPDIR=str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    p = subprocess.Popen([sys.executable, "-m", "balloonlqr", "run", "time_responses", "--out", str(out),
                          "--no-progress"], cwd=REPO, env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 60
    while not _children(p.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _children(p.pid), "the kernel did not start"
    time.sleep(3)  # the kernel is executing cells
    assert p.poll() is None
    return p


@pytest.mark.parametrize("to_group", [True, False], ids=["ctrl-c", "sigint-to-pid"])
def test_sigint_prints_one_line_and_exits_130(tmp_path, to_group):
    out = tmp_path / "out"
    p = _start_run(tmp_path, out)
    if to_group:  # as Ctrl-C in a terminal: the kernel gets it too
        os.killpg(p.pid, signal.SIGINT)
    else:
        os.kill(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130
    assert err == "balloonlqr: interrupted; nothing was written\n"
    assert not out.exists()
    left = sorted(x.name for x in (tmp_path / "tmp").iterdir())
    assert not [x for x in left if x.startswith("balloonlqr-")], left  # the execution folder is gone too


def test_sigkill_leaves_nothing_in_out(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("earlier")
    p = _start_run(tmp_path, out)
    assert not any(n.startswith(".") for n in os.listdir(out))
    os.killpg(p.pid, signal.SIGKILL)
    p.communicate(timeout=60)
    assert sorted(os.listdir(out)) == ["keep.txt"]
    assert any(d.name.startswith("balloonlqr-05_time_responses-") for d in (tmp_path / "tmp").iterdir())


def test_sigkill_leaves_no_out_dir(tmp_path):
    out = tmp_path / "new"
    p = _start_run(tmp_path, out)
    os.killpg(p.pid, signal.SIGKILL)
    p.communicate(timeout=60)
    assert not out.exists()


@pytest.mark.parametrize("path", cli.notebooks(), ids=lambda p: p.stem)
def test_every_notebook_parameter_is_checked(path):
    """The check of each chapter takes exactly its parameters, and accepts the defaults."""
    from balloonlqr.chapters import checks

    spec = cli.notebook_parameters(path)
    assert checks.parameter_names(path.stem) == tuple(spec)
    checks.check_notebook(path.stem, {name: info["default"] for name, info in spec.items()})


def test_singular_values_stability_results(default_runs):
    """The stability keys of the results, against eigenvalues computed here from the design models."""
    from balloonlqr.design import loops, robustness as rb, study
    from balloonlqr.model import design_models as models
    from balloonlqr.model.params import BalloonParams

    res = json.loads((default_runs / "04_singular_values.json").read_text())
    p = BalloonParams()
    lp = loops.build_loop("mimo", res["loop_model"], p, *study.weights("mimo"))

    def max_real(f, k):
        sys_ = models.design_model("mimo", p.varied(friction=f, motor_constant=k), motor=True)
        return np.linalg.eigvals(np.asarray(sys_.A) - np.asarray(sys_.B) @ lp.K).real.max()

    lam = max_real(res["variation"]["friction"], res["variation"]["motor_constant"])
    assert res["perturbed_max_real_eigenvalue"] == pytest.approx(lam, rel=1e-9)
    assert res["perturbed_closed_loop_stable"] is bool(lam < 0) is True
    m = res["stability_map"]
    assert list(m) == ["friction_variation", "motor_constant_variation", "max_real_eigenvalue", "eq46_passed"]
    f, k = m["friction_variation"], m["motor_constant_variation"]
    assert f[0] == -1.0 and f[-1] >= 4.0 and k[0] == -0.99 and k[-1] >= 2.0
    eig = np.array(m["max_real_eigenvalue"])
    assert eig.shape == (len(f), len(k)) == np.array(m["eq46_passed"]).shape
    for i in range(0, len(f), 3):
        for j in range(0, len(k), 3):
            assert eig[i, j] == pytest.approx(max_real(f[i], k[j]), rel=1e-9, abs=1e-12)
    w = rb.frequency_grid(res["parameters"]["notebook"]["omega_min"], res["parameters"]["notebook"]["omega_max"],
                          res["parameters"]["notebook"]["n_omega"])
    for i, j in ((0, 0), (4, 6), (10, 3)):
        t = loops.analyse(lp, w, p.varied(friction=f[i], motor_constant=k[j]))["test"]
        assert m["eq46_passed"][i][j] is t.passed
    mu = res["mu"]
    assert mu["k_mu"] <= mu["k_exact"] and mu["k_eq46"] < mu["k_exact"] < 1
    assert mu["k_mu"] <= 1 / mu["peak_upper_bound"] + 1e-3
    # k_exact by bisection on the eigenvalues: the box is stable, a box 2 tolerances larger is not
    for kk, stable in ((mu["k_exact"], True), (mu["k_exact"] + 2 * mu["bisection_tol"], False)):
        axis = np.linspace(-kk, kk, 41)
        assert all(max_real(a, b) < 0 for a in axis for b in axis) is stable
