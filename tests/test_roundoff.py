"""The round-off check: the book's displayed digits and verify's tolerances survive another CPU.

One machine cannot run another CPU's BLAS kernels, but it can move every
result by more than they would.  Every chapter is executed again with every
default plant value (Table 1, the assumed values and g) changed by a relative
±1e-12, alternately (``balloonlqr run --perturb``; the session's
``perturbed_runs``, see ``conftest.py``).  Round-off on another machine
perturbs the computation by a few ulps, about 1e-16 relative per operation;
this perturbation is some four decades larger and goes through the same
conditioning.  Then

* every output that nbval compares must be identical to the committed
  book's, so no displayed digit depends on round-off;
* ``balloonlqr verify`` must accept the run, so its tolerances hold.

The same checks fail when a digit is shown that round-off can move (the
tests at the end prove that they can fail).
"""

import json
import shutil
from pathlib import Path

import pytest

from balloonlqr.book import verify
from balloonlqr.cli import main as cli
from conftest import ONE_EXECUTION, PERTURBATION, STEMS

REPO = Path(__file__).resolve().parents[1]
BOOK = REPO / "book"


def _nb(path):
    return json.loads(Path(path).read_text(encoding="utf-8"))


@pytest.mark.parametrize("stem", STEMS)
def test_displayed_outputs_survive_a_round_off_perturbation(perturbed_runs, stem):
    if ONE_EXECUTION:
        # make test: nbval executed this chapter on the perturbed plant and compared every output with
        # the book's (make test fails when it finds one that differs); here, that the plant it ran was moved
        ref = json.loads((BOOK / f"{stem}.json").read_text(encoding="utf-8"))
        new = json.loads((perturbed_runs / f"{stem}.json").read_text(encoding="utf-8"))
        assert new["parameters"]["plant"] != ref["parameters"]["plant"]
        return
    nb = _nb(perturbed_runs / f"{stem}.ipynb")
    assert nb["metadata"]["balloonlqr"]["perturbation"] == PERTURBATION
    assert verify.compare_displayed(_nb(BOOK / f"{stem}.ipynb"), nb) == []


@pytest.mark.parametrize("stem", STEMS)
def test_results_survive_a_round_off_perturbation(perturbed_runs, stem):
    ref = json.loads((BOOK / f"{stem}.json").read_text(encoding="utf-8"))
    new = json.loads((perturbed_runs / f"{stem}.json").read_text(encoding="utf-8"))
    assert new["parameters"]["plant"] != ref["parameters"]["plant"]  # the perturbation did arrive
    # the statistical record says how the run is judged (its derived tolerances are measured again by the
    # perturbed run): as for `balloonlqr verify`, its differences are notes
    diffs = verify.compare(ref, new, path=stem, provenance=verify.PROVENANCE_KEYS)
    assert [d for d in diffs if d.rule.kind != "provenance"] == []


def test_verify_command_accepts_the_perturbed_run(perturbed_runs, capsys):
    assert cli.main(["verify", str(perturbed_runs)]) == 0, capsys.readouterr().out
    out = capsys.readouterr().out
    assert f"reproduced: {len(STEMS)} results files of {perturbed_runs} agree with book/" in out


# ---------------------------------------------------------------------------
# The checks can fail


def test_a_moved_digit_is_caught():
    ref = _nb(BOOK / "03_lqr_synthesis.ipynb")
    cand = json.loads(json.dumps(ref))
    cell = next(c for c in cand["cells"] if c["cell_type"] == "code" and any(
        "text/markdown" in o.get("data", {}) for o in c.get("outputs", [])))
    out = next(o for o in cell["outputs"] if "text/markdown" in o.get("data", {}))
    text = "".join(out["data"]["text/markdown"])
    digit = next(ch for ch in text if ch.isdigit())
    out["data"]["text/markdown"] = text.replace(digit, str((int(digit) + 1) % 10), 1)
    diffs = verify.compare_displayed(ref, cand)
    assert len(diffs) == 1 and "text/markdown" in diffs[0]


def test_a_gain_changed_by_0p1_percent_is_named(tmp_path, capsys):
    res = json.loads((BOOK / "03_lqr_synthesis.json").read_text(encoding="utf-8"))
    k = res["mimo"]["K_continuous"][0][3]
    res["mimo"]["K_continuous"][0][3] = k * 1.001
    (tmp_path / "03_lqr_synthesis.json").write_text(json.dumps(res), encoding="utf-8")
    shutil.copy(BOOK / "05_time_responses.json", tmp_path)
    assert cli.main(["verify", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "NOT reproduced: 1 values of" in out
    tol = 1e-9 + 1e-6 * abs(k)
    assert (f"03_lqr_synthesis.mimo.K_continuous[0][3]: book {k!r}, this run {k * 1.001!r} "
            f"(tolerance {tol:.3g})") in out
