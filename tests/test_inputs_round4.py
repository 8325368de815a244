"""Issue 30, every input round four: the environment, verify's edges, messages that blame the right thing.

* 4: junk in the project's environment variables is one line (``BALLOONLQR_PERTURB``), or is ignored
  with a warning where it is only cosmetic (``BALLOONLQR_PROGRESS``);
* 5: ``verify`` on a closed pipe exits quietly; a folder or a stray JSON file is named and not compared;
  the types are shown when they differ (``tests/test_cli.py::test_verify_lists_each_difference``);
* 7: a too-short sample interval asks for a longer one; a step too small to settle blames the step; a list
  names its wrong element; an empty ``-p`` value is named as empty;
* 11: papermill's ``-p`` with a list names the ``-y`` form.
"""

import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from balloonlqr.chapters import lqr_synthesis, time_responses
from balloonlqr.chapters.base import ParameterError
from balloonlqr.cli.common import UsageError
from balloonlqr.cli import params_io
from balloonlqr.studies import progress

REPO = Path(__file__).resolve().parents[1]
HANG_GUARD_S = 3600      # a guard against a hang, never a verdict


def _cli(*args, env=None):
    import os
    return subprocess.run([sys.executable, "-m", "balloonlqr", *args], cwd=REPO, capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=HANG_GUARD_S)


@pytest.mark.parametrize("args", [["list"], ["verify", "book"], ["run", "lqr_synthesis"]])
def test_junk_in_balloonlqr_perturb_is_one_line(args):
    r = _cli(*args, env={"BALLOONLQR_PERTURB": "junk"})
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.splitlines() == ["balloonlqr: error: environment variable BALLOONLQR_PERTURB must be a finite "
                                     "number with |value| < 0.001, got 'junk'; unset it (balloonlqr run --perturb "
                                     "DELTA sets it for a run's kernel)"]


def test_a_progress_file_that_cannot_be_written_draws_no_bar_and_warns(monkeypatch, tmp_path):
    monkeypatch.setenv(progress.PROGRESS_ENV, str(tmp_path / "missing" / "p.txt"))
    items = [1, 2]
    with pytest.warns(UserWarning, match=r"BALLOONLQR_PROGRESS = .*No such file or directory; the progress bars"):
        assert progress.bar(items, "runs") is items
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert progress.bar(items, "runs") is items          # once: the variable is dropped


def test_verify_on_a_closed_pipe_exits_quietly():
    r = subprocess.run(f"{sys.executable} -m balloonlqr verify book | head -c 10", shell=True, cwd=REPO,
                       capture_output=True, text=True, timeout=HANG_GUARD_S)
    assert "Traceback" not in r.stderr and "BrokenPipe" not in r.stderr


def test_a_folder_and_a_stray_file_are_named_and_not_compared(tmp_path, capsys):
    from balloonlqr.cli.main import main
    (tmp_path / "03_lqr_synthesis.json").mkdir()
    (tmp_path / "notes.json").write_text("{}")
    (tmp_path / "02_state_spaces.json").write_bytes((REPO / "book" / "02_state_spaces.json").read_bytes())
    assert main(["verify", str(tmp_path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[:2] == ["not compared: 03_lqr_synthesis.json: a folder, not a results file",
                       f"not compared: notes.json: not a chapter's results file (the reference {REPO / 'book'} has "
                       "none of that name)"]


def test_a_sample_interval_too_short_asks_for_a_longer_one():
    with pytest.raises(ParameterError, match=r"dt = 1e-09: .* use a longer sample interval \(Table 2: 0.1 s\)"):
        lqr_synthesis.Params.from_values({"dt": 1e-9})


def test_a_step_too_small_to_settle_blames_the_step_not_the_run():
    with pytest.raises(ParameterError) as exc:
        time_responses.Params.from_values({"command_deg": 1e-300})
    assert str(exc.value).startswith("command_deg = 1e-300: the nominal MIMO step has not settled by the end of the "
                                     "run, where a 10° step settles in 69.4 s: its ±2 % band, ±2e-302°, is finer "
                                     "than the simulation resolves; use a larger step")
    with pytest.raises(ParameterError, match=r"mimo_duration_s = 1.0: the nominal MIMO step has not settled"):
        time_responses.Params.from_values({"mimo_duration_s": 1.0})          # a run too short is still the run


def test_a_list_names_its_wrong_element_and_an_empty_value_is_named_empty():
    with pytest.raises(ParameterError, match=r"mimo_R_diag = \[True, 10\]: must be a list of numbers, but element 0 "
                                             r"is True, a bool"):
        lqr_synthesis.Params.from_values({"mimo_R_diag": [True, 10]})
    with pytest.raises(UsageError, match=r"-p plant '': the value is empty, which YAML reads as null"):
        params_io.parse_overrides([["plant", ""]])


def test_papermills_text_for_a_list_names_the_yaml_form():
    with pytest.raises(ParameterError, match=r"mimo_R_diag = '\[1, 20\]': must be a list of numbers, got a string; "
                                             r"papermill's -p passes its value as text: .* -y 'mimo_R_diag: \[1, 20\]'"):
        lqr_synthesis.Params.from_namespace({"mimo_R_diag": "[1, 20]"})
