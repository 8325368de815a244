"""balloonlqr.book.verify: results compared by tolerance, displayed outputs compared exactly."""

import json
from pathlib import Path

import pytest

from balloonlqr.book import verify
from conftest import STEMS

BOOK = Path(__file__).resolve().parents[1] / "book"


def test_numbers_within_tolerance_agree():
    assert verify.compare({"a": 1.0}, {"a": 1.0 + 0.9e-6}) == []
    d = verify.compare({"a": 1.0}, {"a": 1.0 + 1.1e-6})
    assert [(x.path, x.reference, x.candidate) for x in d] == [("a", 1.0, 1.0 + 1.1e-6)]
    assert d[0].tolerance == pytest.approx(1e-9 + 1e-6)


def test_absolute_floor_for_round_off_sized_values():
    assert verify.compare([1.4e-14], [3.0e-12]) == []          # both round-off: agree
    assert verify.compare([1.4e-14], [2e-9]) != []             # not round-off any more
    assert verify.compare([0.0], [-0.0]) == []


def test_nested_paths_and_structure():
    ref = {"m": {"K": [[1.0, 2.0]], "ok": True, "name": "x"}, "gone": 1}
    cand = {"m": {"K": [[1.0, 2.1]], "ok": False, "name": "y"}, "new": 1}
    paths = [d.path for d in verify.compare(ref, cand)]
    assert paths == ["m.K[0][1]", "m.ok", "m.name", "gone", "new"]
    assert [d.path for d in verify.compare({"a": [1, 2]}, {"a": [1]})] == ["a (length)"]


def test_exact_types_and_infinities():
    inf = {"infinite": 1}
    assert verify.compare({"a": inf}, {"a": inf}) == []
    assert verify.compare({"a": inf}, {"a": 1e300}) != []
    assert verify.compare({"a": inf}, {"a": {"infinite": -1}}) != []
    assert verify.compare({"a": "inf"}, {"a": inf}) == []                # an older file's string reads the same
    assert verify.compare({"a": True}, {"a": 1}) != []          # a bool is not a number
    assert verify.compare({"a": None}, {"a": 0.0}) != []         # "did not settle" is not 0
    assert verify.compare({"a": 3}, {"a": 3.0}) == []


def test_bad_tolerances_refused():
    with pytest.raises(ValueError, match="rtol must be a finite number >= 0, got -1"):
        verify.compare(1, 1, rtol=-1)


def test_environment_differences_are_notes(tmp_path):
    ref, run = tmp_path / "ref", tmp_path / "run"
    ref.mkdir(), run.mkdir()
    (ref / "07_x.json").write_text('{"environment": {"python": "3.11.9"}, "v": 1.0}')
    (run / "07_x.json").write_text('{"environment": {"python": "3.11.7"}, "v": 1.0}')
    stems, diffs, notes = verify.verify_dir(run, ref)
    assert stems == ["07_x"] and diffs == []
    assert [n.path for n in notes] == ["07_x.environment.python"]


def _nb(*outputs):
    return {"cells": [{"cell_type": "code", "metadata": {}, "outputs": list(outputs)}]}


def test_displayed_outputs_join_streams_and_include_glue():
    a = _nb({"output_type": "stream", "name": "stdout", "text": "x = 1\n"},
            {"output_type": "stream", "name": "stdout", "text": "y = 2\n"},
            {"output_type": "display_data", "data": {"application/papermill.record/text/plain": "0.364958"},
             "metadata": {}})
    b = _nb({"output_type": "stream", "name": "stdout", "text": "x = 1\ny = 2\n"},
            {"output_type": "display_data", "data": {"application/papermill.record/text/plain": "0.364958"},
             "metadata": {}})
    assert verify.compare_displayed(a, b) == []
    c = _nb({"output_type": "stream", "name": "stdout", "text": "x = 1\ny = 3\n"},
            {"output_type": "display_data", "data": {"application/papermill.record/text/plain": "0.364958"},
             "metadata": {}})
    assert verify.compare_displayed(a, c) == ["cell 0 (stream stdout), line 2: 'y = 2' against 'y = 3'"]


# ----------------------------------------------------------------------------
# The session's fresh execution of every chapter (conftest.py) against the committed book


def test_a_fresh_run_reproduces_the_book(fresh_runs):
    """Every chapter's fresh results agree with ``book/<stem>.json`` by verify's tolerances (not by bytes)."""
    stems, diffs, _ = verify.verify_dir(fresh_runs, BOOK)
    assert stems == STEMS
    assert diffs == [], verify.format_differences(diffs)


@pytest.mark.parametrize("stem", STEMS)
def test_a_fresh_run_displays_what_the_book_shows(fresh_runs, stem):
    """The outputs nbval compares are the book's.

    Under ``make test`` the folder is nbval's: its notebooks are the book's copies, which nbval
    has just re-executed on the perturbed plant and compared output by output; by hand, they are
    this session's run with the defaults.
    """
    fresh = json.loads((fresh_runs / f"{stem}.ipynb").read_text(encoding="utf-8"))
    book = json.loads((BOOK / f"{stem}.ipynb").read_text(encoding="utf-8"))
    assert verify.compare_displayed(book, fresh) == []


def test_results_files_are_ordinary_files(fresh_runs):
    for path in fresh_runs.glob("[0-9][0-9]_*.json"):
        assert path.stat().st_mode & 0o777 == 0o644, path.name


def test_a_statistical_group_has_its_own_tolerance():
    """statistical.groups: keys whose measured round-off spread asks for a wider tolerance than the file's."""
    ref = {"a": 100.0, "b": 100.0, "statistical": {"rtol": 0.1, "keys": ["a", "b"],
                                                   "groups": [{"rtol": 0.4, "keys": ["b"]}]}}
    assert verify.compare(ref, {**ref, "a": 109.0, "b": 139.0}) == []
    assert [d.path for d in verify.compare(ref, {**ref, "a": 111.0, "b": 141.0})] == ["a", "b"]


def _first_number_path(tree, path=()):
    """The path of the first finite number outside ``parameters`` in a results tree."""
    if isinstance(tree, dict):
        for k, v in tree.items():
            if not path and k == verify.PARAMETERS_KEY:
                continue
            if (found := _first_number_path(v, path + (k,))) is not None:
                return found
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            if (found := _first_number_path(v, path + (i,))) is not None:
                return found
    elif isinstance(tree, (int, float)) and not isinstance(tree, bool):
        return path
    return None


@pytest.mark.parametrize("replacement, shown", [
    (float("nan"), "NaN"), (float("inf"), "Infinity"), (float("-inf"), "-Infinity"),
    ("STRING", 'STRING (string)'), ({"below": 1e-12}, '{"below": 1e-12} (bound below)'), (None, "null (null)"),
])
def test_a_nan_an_infinity_or_a_type_change_in_a_real_results_file_is_one_difference(tmp_path, replacement, shown):
    """Issue 29, D: a NaN, an infinity or a type change on the run's side fails, one line naming the key."""
    from balloonlqr.cli.main import verify_run
    import io
    ref = json.loads((BOOK / "03_lqr_synthesis.json").read_text())
    path = _first_number_path(ref)
    cand = json.loads(json.dumps(ref))
    node = cand
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = replacement
    (tmp_path / "03_lqr_synthesis.json").write_text(json.dumps(cand))     # json writes NaN and Infinity literally
    out = io.StringIO()
    assert verify_run(str(tmp_path), rtol=1e-6, atol=1e-9, out=out) == 1
    key = "03_lqr_synthesis." + "".join(f"[{k}]" if isinstance(k, int) else f".{k}" for k in path).lstrip(".")
    lines = [line for line in out.getvalue().splitlines() if line.startswith("  03_lqr_synthesis")]
    assert len(lines) == 1 and lines[0].startswith(f"  {key}: book ") and f"this run {shown}" in lines[0], lines
    # the same value on both sides agrees (a NaN only with a NaN)
    assert verify.compare(cand, json.loads(json.dumps(cand))) == []


def test_a_nan_on_the_books_side_is_a_difference_too():
    assert [d.path for d in verify.compare({"a": float("nan")}, {"a": 1.0})] == ["a"]
    assert verify.compare({"a": float("nan")}, {"a": float("nan")}) == []
    assert [d.path for d in verify.compare({"a": 1.0}, {"a": {"below": 1.0}})] == ["a"]
    assert [d.path for d in verify.compare({"a": {"below": 1.0}}, {"a": 1.0})] == ["a"]


def test_a_yield_group_has_a_tolerance_of_its_own():
    """``statistical.absolute.groups``: each group of yields is compared within its own atol."""
    from balloonlqr.book import verify as vf
    ref = {"a": {"yield": 0.5}, "b": {"yield": 0.5},
           "statistical": {"rtol": 0.1, "keys": [], "absolute": {"atol": 0.0, "keys": [r"a\.yield"],
                                                                  "groups": [{"atol": 0.5, "keys": [r"b\.yield"]}]}}}
    cand = {"a": {"yield": 1.0}, "b": {"yield": 1.0}, "statistical": ref["statistical"]}
    paths = [d.path for d in vf.compare(ref, cand)]
    assert any(p.endswith("a.yield") for p in paths) and not any(p.endswith("b.yield") for p in paths)
