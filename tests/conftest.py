"""Shared fixtures: the paper's weights, the nominal designs, and the executions of every chapter.

By hand (``pytest tests``), the suite executes each chapter at most twice (issue 17, Sec. 6):
once with its defaults (:func:`fresh_runs`) and once with every default plant value moved by a
relative ±1e-12 (:func:`perturbed_runs`, the round-off check).  The first test that needs a
folder starts both executions at once, as two ``balloonlqr verify --out`` processes, one per core.

Under ``make test`` each chapter is executed once, and both fixtures are that execution: ``make
test`` runs ``pytest --nbval`` on a copy of ``book/`` in ``_build/nbval``, its chapters split
between the two cores, with ``BALLOONLQR_PERTURB=1e-12`` (nbval's kernels inherit it).  nbval so
compares every displayed output of the perturbed plant with the book's, which is the round-off
check's first half, and the notebooks leave their ``<stem>.json`` in that folder, which the tests
judge by verify's tolerances.  ``make test`` sets ``BALLOONLQR_TEST_FRESH`` and
``BALLOONLQR_TEST_PERTURBED`` both to that folder (:data:`ONE_EXECUTION`), so a test that reads
:func:`fresh_runs` compares by tolerance, never by bytes.  No wall-clock limit decides the outcome.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from balloonlqr.cli.common import REPO, notebooks
from balloonlqr.design import synthesis
from balloonlqr.model import design_models as models, paper
from balloonlqr.model.params import BalloonParams

#: The round-off check's relative perturbation of every default plant value.
PERTURBATION = 1e-12
#: Environment variables naming folders that already hold the two executions (set by ``make test``).
FRESH_ENV, PERTURBED_ENV = "BALLOONLQR_TEST_FRESH", "BALLOONLQR_TEST_PERTURBED"
STEMS = [p.stem for p in notebooks()]
#: Whether both fixtures are the one perturbed execution that nbval made and compared (``make test``).
ONE_EXECUTION = bool(os.environ.get(PERTURBED_ENV)) and os.environ.get(PERTURBED_ENV) == os.environ.get(FRESH_ENV)


@pytest.fixture(scope="session")
def nominal():
    return BalloonParams()


@pytest.fixture(scope="session")
def table2_designs(nominal):
    """Table 2 designs of both azimuth loops on the Table 1 parameters."""
    return {
        loop: synthesis.design(
            models.design_model(loop, nominal, motor=False), t["Q_diag"], t["R_diag"], t["dt"]
        )
        for loop, t in paper.TABLE2.items()
    }


class _Execution:
    """Every chapter executed into one folder: given by the environment, or started here."""

    def __init__(self, variable: str, base: Path, perturb: float):
        given = os.environ.get(variable)
        self.process = None
        if given:
            self.folder, self.log = Path(given), None
            # under make test, core 2 may still be writing it: its exit-status file says when it has ended
            rc = os.environ.get(f"{variable}_RC")
            self.done = Path(rc) if rc else None
            self.pid = int(os.environ.get(f"{variable}_PID") or 0) or None
            return
        self.done = self.pid = None
        self.folder, self.log = base / "runs", base / "verify.log"
        extra = ["--perturb", repr(perturb)] if perturb else []
        with open(self.log, "w", encoding="utf-8") as log:
            self.process = subprocess.Popen([sys.executable, "-m", "balloonlqr", "verify", "--out",
                                             str(self.folder), *extra], cwd=REPO, stdout=log,
                                            stderr=subprocess.STDOUT)

    def wait(self) -> Path:
        """The folder, once the execution has ended.

        A chapter that failed leaves no ``<stem>.json``: the tests that read it fail, the others
        run.  Only a folder without any results fails every test that needs it, with the log.
        """
        if self.process is not None:
            self.process.wait()     # verify's exit status 1 (differences) is for the tests to explain
        while self.done is not None and not (self.done.exists() and self.done.stat().st_size) and _alive(self.pid):
            time.sleep(1)           # no wall-clock limit: it ends when the execution ends
        if not any((self.folder / f"{s}.json").exists() for s in STEMS):
            log = self.log.read_text(encoding="utf-8")[-5000:] if self.log else \
                "(see the log of the run that made the folder; under make test: _build/*.log, nbval's output)"
            pytest.fail(f"no chapter's results in {self.folder}\n{log}", pytrace=False)
        return self.folder

    def stop(self) -> None:
        """Interrupt an execution that no test waited for (as Ctrl-C: its kernel is stopped too)."""
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            self.process.wait()


def _alive(pid) -> bool:
    """Whether process ``pid`` is still running (None: unknown, taken as running)."""
    if pid is None:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@pytest.fixture(scope="session")
def _executions(tmp_path_factory):
    runs = {"fresh": _Execution(FRESH_ENV, tmp_path_factory.mktemp("fresh"), 0.0),
            "perturbed": _Execution(PERTURBED_ENV, tmp_path_factory.mktemp("perturbed"), PERTURBATION)}
    yield runs
    for run in runs.values():
        run.stop()


@pytest.fixture(scope="session")
def fresh_runs(_executions) -> Path:
    """A folder with every chapter's fresh ``<stem>.json``, executed with its defaults."""
    return _executions["fresh"].wait()


@pytest.fixture(scope="session")
def perturbed_runs(_executions) -> Path:
    """A folder with every chapter executed with ``--perturb`` :data:`PERTURBATION` (notebook and JSON)."""
    return _executions["perturbed"].wait()


#: The rerun that issue 29 names, shared by the tests of the command's rerun (tests/test_rerun.py) and of
#: new weights reaching the kernel (tests/test_cli.py): one execution serves both.
RERUN_ARGS = ("lqr_synthesis", "-p", "mimo_R_diag", "[1, 20]")


@pytest.fixture(scope="session")
def lqr_rerun(tmp_path_factory):
    """``balloonlqr run lqr_synthesis -p mimo_R_diag '[1, 20]' --out D --no-progress``: ``(D, its stdout)``."""
    out = tmp_path_factory.mktemp("rerun") / "D"
    r = subprocess.run([sys.executable, "-m", "balloonlqr", "run", *RERUN_ARGS, "--out", str(out), "--no-progress"],
                       cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out, r.stdout
