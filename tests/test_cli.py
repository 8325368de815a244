"""The balloonlqr command: YAML values, refusal of bad input before execution, atomic outputs.

The refusals are checked in-process, through :func:`balloonlqr.cli.params_io.check_values`
(which the command calls before the kernel starts); three smoke tests run the command as a
subprocess, and the interrupt tests send signals to one.
"""

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import nbformat
import numpy as np
import pytest

from balloonlqr import chapters
from balloonlqr.chapters.base import ChapterParams, ParameterError, param
from balloonlqr.book import verify
from balloonlqr.cli import build, main as cli, params_io, runner
from balloonlqr.cli.common import NotebookFailed, UsageError, notebooks, resolve_notebook
from balloonlqr.design import loops, robustness as rb, study
from balloonlqr.model import design_models as models
from balloonlqr.model.params import BalloonParams

REPO = Path(__file__).resolve().parents[1]
STEM = "03_lqr_synthesis"
#: A guard against a hung subprocess, never a verdict (issue 17, Sec. 6).
HANG_GUARD_S = 3600
#: The chapter that the interrupt tests stop while it runs (one of the longer ones).
INTERRUPTED = "04_singular_values"


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "balloonlqr", *args], capture_output=True,
                          text=True, cwd=cwd or REPO)


def check(notebook, *args, files=()):
    """What ``balloonlqr run NOTEBOOK -p ...`` checks before the kernel starts."""
    pairs = [args[i:i + 2] for i in range(0, len(args), 2)]
    return params_io.check_values(resolve_notebook(notebook), params_io.parse_overrides(pairs, files))


# ----------------------------------------------------------------------------
# Smoke tests: the command itself, as a subprocess (exactly three)


def test_smoke_list():
    r = run_cli("list")
    assert r.returncode == 0, r.stderr
    assert "summary  (notebooks/00_summary.ipynb)" in r.stdout
    assert chapters.params_class("00_summary").describe() in r.stdout


def test_smoke_run_writes_notebook_and_json(tmp_path):
    out = tmp_path / "out"
    r = run_cli("run", "errata", "--out", str(out))       # with the progress bars (stderr), as a user runs it
    assert r.returncode == 0, r.stderr
    assert "Executing: 100%" in r.stderr and "Traceback" not in r.stderr
    first, second = r.stdout.splitlines()
    assert first == "running errata with every parameter at its default"
    assert second.startswith(f"wrote {out / '10_errata.json'}, {out / '10_errata.ipynb'} and {out / '10_errata.html'} (")
    assert sorted(p.name for p in out.iterdir()) == ["10_errata.html", "10_errata.ipynb", "10_errata.json"]
    for p in out.iterdir():
        assert p.stat().st_mode & 0o777 == 0o644, p.name
    res = json.loads((out / "10_errata.json").read_text())
    assert res["parameters"]["notebook"] == chapters.params_class("10_errata")().record()
    nb = json.loads((out / "10_errata.ipynb").read_text())
    meta = nb["metadata"]["balloonlqr"]
    assert meta["parameters"] == {} and meta["source"] == "notebooks/10_errata.ipynb" and "perturbation" not in meta
    text = json.dumps(nb)
    for key in ('"start_time"', '"end_time"', '"duration"', '"iopub.execute_input"'):
        assert key not in text


def test_smoke_refusal_exits_2_and_writes_nothing(tmp_path):
    out = tmp_path / "out"
    r = run_cli("run", "lqr_synthesis", "-p", "dt", "fast", "--out", str(out))
    assert r.returncode == 2
    assert r.stderr.startswith("balloonlqr: error: 03_lqr_synthesis.ipynb: dt = 'fast': must be a number, got a string")
    assert "The parameters of 03_lqr_synthesis are:" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


# ----------------------------------------------------------------------------
# Notebooks by name


@pytest.mark.parametrize("name", ["lqr_synthesis", "03_lqr_synthesis", f"notebooks/{STEM}.ipynb",
                                  str(REPO / "notebooks" / f"{STEM}.ipynb"), f"./notebooks/../notebooks/{STEM}.ipynb"])
def test_resolve_notebook(name, monkeypatch):
    monkeypatch.chdir(REPO)
    assert resolve_notebook(name) == REPO / "notebooks" / f"{STEM}.ipynb"


def test_resolve_unknown_notebook():
    names = ", ".join(p.stem.split("_", 1)[1] for p in notebooks())
    with pytest.raises(UsageError, match=f"no notebook named 'nope'; the notebooks are: {names}$"):
        resolve_notebook("nope")


def test_every_notebook_is_a_chapter():
    assert [p.stem for p in notebooks()] == list(chapters.MODULES)


def test_list_is_derived_from_each_chapters_params():
    text = params_io.list_text()
    for path in notebooks():
        assert f"{path.stem.split('_', 1)[1]}  (notebooks/{path.name})\n" in text
        assert params_io.chapter_params(path).describe() in text


# ----------------------------------------------------------------------------
# YAML 1.2, core schema


@dataclass(frozen=True)
class Demo(ChapterParams):
    """A chapter's parameters of every type, for the YAML and type rules."""

    stem: ClassVar[str] = "99_demo"
    renamed: ClassVar[dict] = {"mode": "sampling"}
    count: int = param(3, "a count")
    length: float = param(0.5, "a length", unit="s")
    switch: bool = param(False, "a switch")
    name: str = param("a", "a choice", choices=("a", "b"))
    weights: list[float] = param([1.0], "weights")
    table: dict = param({}, "a mapping")


@pytest.mark.parametrize("text, value", [
    ("010", 10), ("0o10", 8), ("0x1f", 31), ("-3", -3), ("1e4", 1e4), ("1e-2", 0.01), ("1E1", 10.0),
    (".5e3", 500.0), ("1.", 1.0), ("-.inf", -np.inf), ("true", True), ("False", False), ("~", None),
    ("null", None), ("", None), ("yes", "yes"), ("no", "no"), ("on", "on"), ("5:00", "5:00"),
    ("1_000", "1_000"), ("2026-01-01", "2026-01-01"), ("'1e6'", "1e6"), ("[1, 1E1]", [1, 10.0]),
    ("{g: 32.2}", {"g": 32.2}),
])
def test_values_are_yaml_1_2_core_schema(text, value):
    got = params_io.load_yaml(text, "the value")
    assert got == value and type(got) is type(value)


def test_a_yaml_1_1_directive_does_not_bring_back_octal_or_sexagesimal():
    assert params_io.load_yaml("%YAML 1.1\n---\n[010, 5:00, yes]\n", "x") == [10, "5:00", "yes"]


@pytest.mark.parametrize("field, text, message", [
    ("length", "5:00", "length = '5:00': must be a number, got a string"),
    ("count", "1_000", "count = '1_000': must be an integer, got a string"),
    ("count", "1.5", "count = 1.5: must be an integer, got a number"),
    ("count", "true", "count = True: must be an integer, got a bool"),
    ("switch", "yes", "switch = 'yes': must be a boolean (true or false), got a string"),
    ("switch", "", "switch = None: must be a boolean (true or false), got null"),
    ("weights", "[1, x]", "weights = [1, 'x']: must be a list of numbers, but element 1 is 'x', a string"),
    ("weights", "3", "weights = 3: must be a list of numbers, got an integer"),
    ("table", "[1]", "table = [1]: must be a mapping, got a list"),
    ("name", "c", "name = 'c': must be one of 'a', 'b'"),
    ("nope", "1", "unknown parameter 'nope'"),
    ("mode", "1", "unknown parameter 'mode' (renamed: it is now 'sampling')"),
])
def test_a_value_of_the_wrong_type_is_refused_naming_the_parameter(field, text, message):
    with pytest.raises(ParameterError) as exc:
        Demo.check_types({field: params_io.load_yaml(text, "x")})
    assert str(exc.value) == message


def test_an_integral_float_is_an_integer():
    assert Demo.check_types({"count": params_io.load_yaml("1e4", "x")}) == {"count": 10000}
    assert type(Demo.from_values({"count": 1e4}).count) is int


def test_files_then_pairs(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("dt: 0.2\nmimo_R_diag: [1, 5]\n")
    vals = params_io.parse_overrides([["mimo_R_diag", "[1, 3]"], ["plant", "{g: 32.2}"], ["dt", "0.05"]], [str(f)])
    assert vals == {"dt": 0.05, "mimo_R_diag": [1, 3], "plant": {"g": 32.2}}
    f.write_text("- 1\n- 2\n")
    with pytest.raises(UsageError, match="must hold a mapping"):
        params_io.parse_overrides([], [str(f)])


def test_a_parameter_file_may_merge_a_mapping_with_an_anchor(tmp_path):
    """Issue 18, defect 1: a YAML merge key (``<<: *b``) failed with "could not determine a constructor"."""
    f = tmp_path / "p.yaml"
    f.write_text("base: &b {g: 32.2, K_D: 0.3105}\nplant:\n  <<: *b\n  K_D: 0.3\n")
    assert params_io.load_yaml(f.read_text(), "f")["plant"] == {"g": 32.2, "K_D": 0.3}


@pytest.mark.parametrize("content, message", [
    ("dt: 0.1\ndt: 0.2\n", "is not valid YAML: the key 'dt' is given twice (line 2, column 1)"),
    ("plant: {g: 1, g: 2}\n", "is not valid YAML: the key 'g' is given twice"),
    ("dt: [1\n", "is not valid YAML"),
    ("x: !!python/object:os.system ls\n", "is not valid YAML"),
])
def test_bad_parameter_files(tmp_path, content, message):
    f = tmp_path / "p.yaml"
    f.write_text(content)
    with pytest.raises(UsageError, match=f"^parameter file {f} ") as exc:
        params_io.parse_overrides([], [str(f)])
    assert message in str(exc.value)


def test_non_utf8_parameter_file(tmp_path):
    f = tmp_path / "utf16.yaml"
    f.write_bytes("dt: 0.1  # Δt\n".encode("utf-16"))
    with pytest.raises(UsageError, match=f"parameter file {f} is not UTF-8 text"):
        params_io.parse_overrides([], [str(f)])


def test_a_parameter_given_twice():
    with pytest.raises(UsageError, match=r"^-p dt is given twice \('0.1' and '0.2'\); give each parameter once$"):
        params_io.parse_overrides([["dt", "0.1"], ["dt", "0.2"]])
    with pytest.raises(UsageError, match="^value of -p dt is not valid YAML"):
        params_io.parse_overrides([["dt", "[1"]])


# ----------------------------------------------------------------------------
# Refusals before execution, in-process: one message naming the parameter


@pytest.mark.parametrize("args, message", [
    (["no_such_name", "1"], "unknown parameter 'no_such_name'"),
    (["dt", "fast"], "dt = 'fast': must be a number, got a string"),
    (["mimo_R_diag", "3"], "mimo_R_diag = 3: must be a list of numbers, got an integer"),
    (["mimo_R_diag", "[1, x]"], "mimo_R_diag = [1, 'x']: must be a list of numbers"),
    (["plant", "[1]"], "plant = [1]: must be a mapping"),
])
def test_a_wrong_name_or_type_lists_the_parameters(args, message):
    with pytest.raises(UsageError) as exc:
        check("lqr_synthesis", *args)
    text = str(exc.value)
    assert text.startswith(f"{STEM}.ipynb: {message}")
    P = params_io.chapter_params(resolve_notebook(STEM))
    assert text.endswith(f"\nThe parameters of {STEM} are:\n{P.describe()}")


@pytest.mark.parametrize("notebook, args, messages", [
    ("time_responses", ["siso_duration_s", "-400"],
     ["siso_duration_s = -400: must be > 0 (the length of the decoupler-only runs, s)"]),
    ("dynamics", ["conservation_duration_s", "-1000"], ["conservation_duration_s = -1000: must be > 0"]),
    ("lqr_synthesis", ["siso_R_diag", "[0]"],
     ["siso_R_diag = [0]: control weights must be > 0 (R must be positive definite)"]),
    ("lqr_synthesis", ["mimo_R_diag", "[0, 1]"], ["mimo_R_diag = [0, 1]: control weights must be > 0"]),
    ("lqr_synthesis", ["elevation_R_diag", "[0]"], ["elevation_R_diag = [0]: control weights must be > 0"]),
    ("lqr_synthesis", ["mimo_R_diag", "[1]"],
     ["mimo_R_diag = [1]: must have 2 entries, one per control of the MIMO loop [di_W, di_D], got 1"]),
    ("lqr_synthesis", ["dt", "1.0e+6"],
     ["dt = 1000000.0: the MIMO design model sampled every 1e+06 s (zero-order hold) is not controllable",
      "so no discrete gain exists"]),
    ("lqr_synthesis", ["mimo_Q_diag", "[0,0,0,0,0]"],
     ["mimo_Q_diag = [0, 0, 0, 0, 0]: on [E_thetadot, thetaddot, E_psi, E_psidot, psiddot]: Q leaves "
      "the mode of A at λ = 0 unweighted ((A, Q) is not detectable)"]),
    ("lqr_synthesis", ["mimo_R_diag", "[1, 1.0e+300]"],
     ["mimo_R_diag = [1, 1e+300]: the ratio of the largest to the smallest control weight, 1e+300, "
      "exceeds 1e+12"]),
    ("lqr_synthesis", ["mimo_Q_diag", "[1, 2]"],
     ["mimo_Q_diag = [1, 2]: must have 5 entries, one per state of the MIMO loop"]),
    ("lqr_synthesis", ["plant", "{K_D: -1}"],
     ["BalloonParams.K_D (decoupler motor constant) must be finite and > 0, got -1.0"]),
    ("lqr_synthesis", ["plant", "{bogus: 1}"],
     ["plant = {'bogus': 1}: unknown Table 1 field(s) 'bogus'; the fields are: W_gondola"]),
    ("time_responses", ["command_deg", "0"], ["command_deg = 0: must be a nonzero step, deg"]),
    ("time_responses", ["command_entry", "setpoint"], ["command_entry = 'setpoint': must be"]),
    ("time_responses", ["drive", "torque"], ["drive = 'torque': must be"]),
    ("time_responses", ["mimo_duration_s", "0.1", "siso_duration_s", "0.1"],
     ["mimo_duration_s = 0.1: the nominal MIMO step has not settled", "use a longer run (the paper's: 300 s)"]),
    ("singular_values", ["n_omega", "2"],
     ["n_omega = 2: too coarse a grid: at least 351 frequencies are needed from 0.0001 to 1000 rad/s "
      "(50 per decade over 7 decades)"]),
    ("singular_values", ["mu_complex_fraction", "2"], ["mu_complex_fraction = 2: must be in [0, 1]"]),
    ("singular_values", ["map_motor_constant", "[-1, 2, 61]"],
     ["map_motor_constant = [-1, 2, 61]: start must be > -1"]),
    ("singular_values", ["loop_model", "rigid"],
     ["loop_model must be one of ('design', 'motor', 'design_gains_on_motor'), got 'rigid'"]),
    ("singular_values", ["omega_min", "0"], ["omega_min must be a finite frequency > 0 rad/s, got 0"]),
    ("dynamics", ["I_B", "1e6", "plant", "{I_B: 5e7}"],
     ["plant['I_B'] = 50000000.0 conflicts with the notebook parameter I_B = 1000000.0"]),
])
def test_bad_values_are_refused_before_execution(notebook, args, messages):
    with pytest.raises(UsageError) as exc:
        check(notebook, *args)
    for m in messages:
        assert m in str(exc.value)


def test_distinct_messages_for_each_weight():
    """The zero control weights are told apart by the parameter they name."""
    texts = set()
    for name in ("siso_R_diag", "elevation_R_diag"):
        with pytest.raises(UsageError, match=name) as exc:
            check("lqr_synthesis", name, "[0]")
        texts.add(str(exc.value))
    assert len(texts) == 2


def test_conflict_between_file_and_plant(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("I_B: 1e6\n")
    with pytest.raises(UsageError, match=r"plant\['I_B'\] = 50000000.0 conflicts with the notebook parameter "
                                         r"I_B = 1000000.0"):
        check("time_responses", "plant", "{I_B: 5e7}", files=[str(f)])


@pytest.mark.parametrize("path", notebooks(), ids=lambda p: p.stem)
def test_the_defaults_pass_every_check(path):
    assert params_io.check_values(path, {}) == {}


def test_values_reach_the_notebook_converted():
    assert check("lqr_synthesis", "dt", "1e-1", "mimo_R_diag", "[1, 3]") == {"dt": 0.1, "mimo_R_diag": [1, 3]}


@pytest.mark.parametrize("kind", ["file", "under_file", "proc", "empty"])
def test_bad_out_dir(tmp_path, monkeypatch, capsys, kind):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    out, message = {
        "file": (str(a_file), f"--out {a_file}: exists and is not a directory"),
        "under_file": (str(a_file / "sub"), f"--out {a_file / 'sub'}: cannot be a directory, because {a_file} is a file"),
        "proc": ("/proc/x", "--out /proc/x: cannot create a directory there (in /proc)"),
        "empty": ("", "--out '' is empty or blank; name an output directory"),
    }[kind]
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", "lqr_synthesis", "--out", out]) == 2
    assert message in capsys.readouterr().err
    assert a_file.read_text() == "x"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]  # nothing written, not even in cwd
    assert not Path("/proc/x").exists()


# ----------------------------------------------------------------------------
# verify


@pytest.mark.parametrize("args, message", [
    (["/no/such/dir"], "verify: DIR '/no/such/dir' is not a directory"),
    (["tests"], "verify: tests holds no results JSON (<stem>.json)"),
    (["book", "--perturb", "1e-12"], "verify: --perturb applies only without DIR"),
    (["book", "--out", "x"], "verify: --out applies only without DIR"),
])
def test_verify_usage_errors_exit_2(monkeypatch, capsys, args, message):
    monkeypatch.chdir(REPO)
    assert cli.main(["verify", *args]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("option, message", [
    ("--rtol", "argument --rtol: must be a finite number >= 0, got '-1'"),
    ("--perturb", "argument --perturb: must be a finite number with |value| < 0.001, got '-1'"),
])
def test_verify_bad_numbers_exit_2(capsys, option, message):
    with pytest.raises(SystemExit) as exc:
        cli.main(["verify", option, "-1"])
    assert exc.value.code == 2 and message in capsys.readouterr().err


def test_verify_lists_each_difference(tmp_path, capsys):
    res = json.loads((REPO / "book" / "03_lqr_synthesis.json").read_text())
    res["mimo"]["K_continuous"][0][0] += 1e-3
    res["mimo"]["dt"] = "fast"
    del res["siso"]
    (tmp_path / "03_lqr_synthesis.json").write_text(json.dumps(res))
    (tmp_path / "99_nothing.json").write_text("{}")
    assert cli.main(["verify", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "NOT reproduced: 3 values of" in out
    assert "03_lqr_synthesis.mimo.K_continuous[0][0]: book " in out
    # issue 30, 5: the types are shown when they differ, and a file that is no chapter's is named, not compared
    assert "03_lqr_synthesis.mimo.dt: book 0.1 (number), this run fast (string) (exact)" in out
    assert "03_lqr_synthesis.siso: book {" in out and "this run (missing) (exact)" in out
    assert "not compared: 99_nothing.json: not a chapter's results file" in out


@pytest.mark.parametrize("entry", ["import balloonlqr.cli.runner",
                                   "from balloonlqr.book import report; report.glue('x', 1.0)"])
def test_the_command_and_a_kernels_glue_skip_the_iri_parsers(entry):
    """The command's start, and a kernel's first glue, do not import rfc3987_syntax (lazy.UNUSED, marked absent when
    the package is imported): jsonschema
    then has no "iri" format, which no notebook schema names, and nbformat still validates a notebook."""
    code = (f"{entry}\nimport sys, jsonschema._format as f, nbformat\n"
            "nbformat.validate(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell('1')]))\n"
            "print(sys.modules['rfc3987_syntax'], 'iri' in f.draft7_format_checker.checkers)")
    r = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.split() == ["None", "False"]


def test_the_input_hash_covers_every_module_of_every_subpackage(tmp_path, monkeypatch):
    (tmp_path / "balloonlqr" / "sim").mkdir(parents=True)
    module = tmp_path / "balloonlqr" / "sim" / "engine.py"
    module.write_text("x = 1\n")
    notebook = tmp_path / "00_x.ipynb"
    notebook.write_text("{}")
    monkeypatch.setattr(build, "REPO", tmp_path)
    before = build.input_hash(notebook, {})
    assert build.input_hash(notebook, {}) == before
    assert build.input_hash(notebook, {"dt": 0.2}) != before
    module.write_text("x = 2\n")
    assert build.input_hash(notebook, {}) != before


# ----------------------------------------------------------------------------
# Execution: parameters reach the kernel; a failure leaves the output folder as it was


def test_run_with_new_weights(lqr_rerun, fresh_runs):
    """New weights reach the kernel: conftest's run of ``lqr_synthesis -p mimo_R_diag '[1, 20]'`` (the rerun
    tests/test_rerun.py reads too) changes the MIMO gain, leaves the decoupler-only loop as it was, and records
    the value in the notebook's metadata and its one injected cell."""
    out, _ = lqr_rerun
    new = json.loads((out / f"{STEM}.json").read_text())
    old = json.loads((fresh_runs / f"{STEM}.json").read_text())
    assert new["parameters"]["notebook"]["mimo_R_diag"] == [1, 20]
    Kn, Ko = np.array(new["mimo"]["K_continuous"]), np.array(old["mimo"]["K_continuous"])
    assert np.max(np.abs(Kn - Ko) / np.abs(Ko)) > 0.05
    assert verify.compare(old["siso"], new["siso"]) == []  # by tolerance: under make test, old is perturbed
    nb = json.loads((out / f"{STEM}.ipynb").read_text())
    assert nb["metadata"]["balloonlqr"]["parameters"] == {"mimo_R_diag": [1, 20]}
    injected = [c for c in nb["cells"] if "injected-parameters" in c["metadata"].get("tags", [])]
    assert len(injected) == 1 and "mimo_R_diag = [1, 20]" in "".join(injected[0]["source"])


def test_a_bad_value_reaching_the_notebook_fails_in_its_params_cell(tmp_path, monkeypatch, capsys):
    """As with papermill directly: the chapter's ``Params.from_namespace`` refuses the value."""
    out = tmp_path / "keep"
    out.mkdir()
    (out / "00_summary.json").write_text("earlier")
    monkeypatch.setattr(params_io, "check_values", lambda path, values: dict(values))
    assert cli.main(["run", "summary", "-p", "plant", "{bogus: 1}", "--out", str(out), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "failed with ParameterError: plant = {'bogus': 1}: unknown Table 1 field(s) 'bogus'" in err
    cells = nbformat.read(resolve_notebook("summary"), as_version=4).cells
    index = next(i for i, c in enumerate(cells) if "Params.from_namespace(globals())" in c.source)
    assert f"cell {index + 1} (" in err  # + 1: papermill's injected cell comes before it
    assert [p.name for p in out.iterdir()] == ["00_summary.json"] and (out / "00_summary.json").read_text() == "earlier"


def test_the_kernel_gets_the_progress_file_only_when_progress_is_shown(tmp_path, monkeypatch):
    """Issue 18, friction "no progress inside cells": ``BALLOONLQR_PROGRESS`` reaches the kernel with
    ``progress`` (the command's default) and never otherwise, whatever the command's own environment."""
    import asyncio
    from jupyter_client.manager import AsyncKernelManager
    from balloonlqr.studies.progress import PROGRESS_ENV

    seen = []

    async def start(self, **kw):  # the kernel is not started: its environment is recorded
        seen.append(kw["env"].get(PROGRESS_ENV))

    monkeypatch.setattr(AsyncKernelManager, "start_kernel", start)
    monkeypatch.setenv(PROGRESS_ENV, "/stray/file")
    for bars in (tmp_path / "progress.txt", None):
        km = runner.kernel_manager(tmp_path / "kernel.log", [], 0.0, bars)
        asyncio.run(km().start_kernel())
    assert seen == [str(tmp_path / "progress.txt"), None]


def test_the_relay_copies_the_kernels_bars_to_stderr_as_they_come(tmp_path):
    import io
    import threading

    stream, path = io.StringIO(), tmp_path / "progress.txt"
    written = threading.Event()
    with runner._relay(path, stream):
        with open(path, "a") as fh:
            fh.write("\rMonte Carlo chunks:  50%|#####     | 1/2")
            fh.flush()
        deadline = time.monotonic() + HANG_GUARD_S     # a guard against a hang, never a verdict
        while "1/2" not in stream.getvalue() and time.monotonic() < deadline:
            written.wait(runner.RELAY_POLL_S)
        with open(path, "a") as fh:
            fh.write("\rMonte Carlo chunks: 100%|##########| 2/2")
    assert stream.getvalue() == ("\rMonte Carlo chunks:  50%|#####     | 1/2"
                                 "\rMonte Carlo chunks: 100%|##########| 2/2")   # the rest copied at the end


def test_a_failing_cell_is_named_and_nothing_is_written(tmp_path):
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1"),
                                         nbformat.v4.new_code_cell("raise ValueError('no design')")])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    path = tmp_path / "98_failing.ipynb"
    nbformat.write(nb, path)
    with pytest.raises(NotebookFailed, match=r"98_failing.ipynb: cell 1 \(execution count 2\) failed with "
                                             r"ValueError: no design\nThe failing cell:\nraise ValueError"):
        runner.execute(path, {}, tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------
# Interrupts and kills (subprocesses by nature; the timeouts only guard against a hang)


def _children(pid):
    try:
        return Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        return []


def _default_sigint():
    """In the child: SIGINT back to its default, so that Python turns it into KeyboardInterrupt.

    A shell that starts the tests in the background (``make test`` runs two pytest processes at
    once) sets SIGINT to "ignored", and a child inherits that.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


#: The interrupt cases: ``id: (signal, sent to the process group, --out exists before the run)``.
INTERRUPTS = {
    "ctrl-c": (signal.SIGINT, True, False),          # as Ctrl-C in a terminal: the kernel gets it too
    "sigint-to-pid": (signal.SIGINT, False, False),
    "sigterm": (signal.SIGTERM, False, False),
    "sighup": (signal.SIGHUP, False, False),
    "sigkill-out-exists": (signal.SIGKILL, True, True),
    "sigkill-no-out": (signal.SIGKILL, True, False),
}


@dataclass
class Interrupted:
    """One interrupted ``balloonlqr run``: its status, its stderr, and its folders."""
    returncode: int
    err: str
    out: Path
    tmp: Path


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """Every case of :data:`INTERRUPTS`, run at once: ``balloonlqr run`` of :data:`INTERRUPTED`, each in
    its own session with its own ``$TMPDIR``, gets its signal once its kernel executes cells.

    The six runs overlap, so the suite waits for one kernel start and one pause, not six.
    """
    procs = {}
    for case, (_, _, existing) in INTERRUPTS.items():
        base = tmp_path_factory.mktemp(case)
        out, tmp = base / "out", base / "tmp"
        tmp.mkdir()
        if existing:
            out.mkdir()
            (out / "keep.txt").write_text("earlier")
        p = subprocess.Popen([sys.executable, "-m", "balloonlqr", "run", INTERRUPTED, "--out", str(out),
                              "--no-progress"], cwd=REPO, env=dict(os.environ, TMPDIR=str(tmp)),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                             preexec_fn=_default_sigint)
        procs[case] = (p, out, tmp)
    guard = time.monotonic() + HANG_GUARD_S
    while time.monotonic() < guard and not all(_children(p.pid) or p.poll() is not None for p, _, _ in procs.values()):
        time.sleep(0.1)
    time.sleep(3)  # the kernels are executing cells
    running = {case: p.poll() is None and bool(_children(p.pid)) for case, (p, _, _) in procs.items()}
    # a case still importing when the others were signalled has its own statement below
    seen = {}
    for case, (p, out, _) in procs.items():
        sig, to_group, existing = INTERRUPTS[case]
        seen[case] = not existing or not any(n.startswith(".") for n in os.listdir(out))
        if running[case]:
            (os.killpg if to_group else os.kill)(p.pid, sig)
    results = {}
    for case, (p, out, tmp) in procs.items():
        _, err = p.communicate(timeout=HANG_GUARD_S)
        results[case] = (running[case], seen[case], Interrupted(p.returncode, err, out, tmp))
    return results


def _case(interrupted, case) -> Interrupted:
    running, seen, r = interrupted[case]
    assert running, f"{case}: the run had ended or its kernel had not started when the signal was due: {r.err}"
    assert seen, f"{case}: a hidden staging entry appeared in the existing --out before the run ended"
    return r


@pytest.mark.parametrize("case", ["ctrl-c", "sigint-to-pid"])
def test_sigint_prints_one_line_and_exits_130(interrupted, case):
    r = _case(interrupted, case)
    assert r.returncode == 130
    assert r.err == "balloonlqr: interrupted; nothing was written\n"
    assert not r.out.exists()
    left = sorted(x.name for x in r.tmp.iterdir())
    assert not [x for x in left if x.startswith("balloonlqr-")], left  # the execution folder is gone too


@pytest.mark.parametrize("case", ["sigterm", "sighup"])
def test_sigterm_and_sighup_clean_up_as_sigint_does(interrupted, case):
    """Issue 18, defect 9: one line, status 128 + the signal's number, and nothing left in $TMPDIR."""
    r = _case(interrupted, case)
    sig = INTERRUPTS[case][0]
    assert r.returncode == 128 + sig
    assert r.err == f"balloonlqr: terminated by {signal.Signals(sig).name}; nothing was written\n"
    assert not r.out.exists()
    assert sorted(x.name for x in r.tmp.iterdir()) == []   # no execution folder, no tmp*.json


@pytest.mark.parametrize("case", ["sigkill-out-exists", "sigkill-no-out"])
def test_sigkill_leaves_out_as_it_was(interrupted, case):
    r = _case(interrupted, case)
    assert r.returncode == -signal.SIGKILL
    if INTERRUPTS[case][2]:
        assert sorted(os.listdir(r.out)) == ["keep.txt"]
    else:
        assert not r.out.exists()
    assert any(d.name.startswith(f"balloonlqr-{INTERRUPTED}-") for d in r.tmp.iterdir())


# ----------------------------------------------------------------------------
# A chapter's results, from the session's fresh run


def test_singular_values_stability_results(fresh_runs):
    """The stability keys of the results, against eigenvalues computed here from the design models."""
    res = json.loads((fresh_runs / "04_singular_values.json").read_text())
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
