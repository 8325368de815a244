"""The results JSON encoding of balloonlqr.book.results, rule by rule (see the module docstring)."""

import json
import math
import os
import re
import stat
from pathlib import Path

import numpy as np
import pytest

from balloonlqr.book import report, results


def test_infinities_are_records_not_strings():
    assert results.to_jsonable(math.inf) == {"infinite": 1}
    assert results.to_jsonable(-np.inf) == {"infinite": -1}
    assert results.to_jsonable(np.float32("inf")) == {"infinite": 1}
    assert results.to_jsonable({"gain_margin_db": [-5.6, np.inf]}) == {"gain_margin_db": [-5.6, {"infinite": 1}]}
    assert json.loads(results.dumps({"x": -math.inf})) == {"x": {"infinite": -1}}


def test_negative_zero_is_written_as_zero():
    for z in (-0.0, np.float64(-0.0), -1e-320 * 1e-10):
        v = results.to_jsonable(z)
        assert v == 0.0 and math.copysign(1.0, v) == 1.0
    assert '"x": 0.0' in results.dumps({"x": -0.0}) and "-0.0" not in results.dumps({"x": -0.0})
    assert results.to_jsonable(np.array([-0.0, 1.0])) == [0.0, 1.0]


def test_floats_are_rounded_to_12_significant_digits():
    assert results.SIGNIFICANT_DIGITS == 12
    assert results.to_jsonable(1 / 3) == 0.333333333333
    assert results.to_jsonable(2 / 3) == 0.666666666667
    assert results.to_jsonable(123456789.123456789) == 123456789.123
    assert results.to_jsonable(-1.23456789012345e-300) == -1.23456789012e-300
    assert results.to_jsonable(6.02214076e23) == 6.02214076e23         # fewer digits are kept as they are
    assert results.to_jsonable(np.float32(0.1)) == 0.100000001490       # the float32 value, to 12 digits
    assert results.dumps({"x": math.pi}) == '{\n  "x": 3.14159265359\n}\n'


@pytest.mark.parametrize("value, where", [
    (math.nan, "the top level"),
    ({"metrics": {"overshoot_deg": np.nan}}, "metrics.overshoot_deg"),
    ({"poles": [1.0, 2.0, float("nan")]}, r"poles\[2\]"),
    ({"K": np.array([[1.0, 2.0], [3.0, np.nan]])}, r"K\[1\]\[1\]"),
    ({"eig": complex(1.0, math.nan)}, "eig"),
])
def test_nan_is_refused_naming_where(value, where):
    with pytest.raises(ValueError, match=rf"^results must not contain NaN \(at {where}\)$"):
        results.dumps(value)


def test_nan_leaves_no_file(tmp_path):
    with pytest.raises(ValueError, match="results must not contain NaN"):
        results.save("bad", {"x": math.nan}, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_none_is_null():
    """None marks a quantity that does not exist (a step that did not settle) and is written as null."""
    text = results.dumps({"settling_time_s": None, "list": [None, 1.0]})
    assert '"settling_time_s": null' in text
    assert json.loads(text) == {"settling_time_s": None, "list": [None, 1.0]}


def test_complex_numbers_are_pairs():
    assert results.to_jsonable(3 - 4j) == [3.0, -4.0]
    assert results.to_jsonable(np.complex128(-0.0 + 1 / 3 * 1j)) == [0.0, 0.333333333333]
    assert results.to_jsonable(complex(math.inf, -1.0)) == [{"infinite": 1}, -1.0]
    assert results.to_jsonable(np.array([1 + 2j, -1j])) == [[1.0, 2.0], [0.0, -1.0]]


def test_numpy_types():
    out = results.to_jsonable({
        "array": np.arange(6.0).reshape(2, 3),
        "ints": np.array([1, 2], dtype=np.int32),
        "int": np.int64(7),
        "bool": np.bool_(True),
        "bools": np.array([True, False]),
        "scalar_array": np.array(2.5),
        "tuple": (1, 2.0, "a"),
    })
    assert out == {"array": [[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]], "ints": [1, 2], "int": 7, "bool": True,
                   "bools": [True, False], "scalar_array": 2.5, "tuple": [1, 2.0, "a"]}
    assert type(out["int"]) is int and type(out["bool"]) is bool and type(out["bools"][0]) is bool
    assert type(out["ints"][0]) is int and type(out["scalar_array"]) is float
    assert results.to_jsonable(True) is True and type(results.to_jsonable(np.bool_(False))) is bool


def test_keys_become_strings_and_other_types_are_refused():
    assert results.to_jsonable({1: "a", 2.5: "b"}) == {"1": "a", "2.5": "b"}
    with pytest.raises(TypeError, match=r"cannot write set to the results JSON \(at runs\.cases\): \{1\}"):
        results.dumps({"runs": {"cases": {1}}})


def test_key_order_is_kept_and_the_text_ends_with_one_newline():
    data = {"z": 1, "a": {"y": 2, "b": 3}, "m": [1, 2]}
    text = results.dumps(data)
    assert list(json.loads(text)) == ["z", "a", "m"]
    assert list(json.loads(text)["a"]) == ["y", "b"]
    assert text.endswith("}\n") and not text.endswith("\n\n")
    assert text == json.dumps(data, indent=2) + "\n"
    assert "é" in results.dumps({"name": "é"})   # UTF-8, not \u escapes


def test_save_writes_the_text_with_mode_0644(tmp_path):
    old = os.umask(0o022)
    try:
        path = results.save("chapter", {"b": 1.0, "a": None}, tmp_path)
    finally:
        os.umask(old)
    assert path == tmp_path / "chapter.json"
    assert path.read_text(encoding="utf-8") == results.dumps({"b": 1.0, "a": None})
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["chapter.json"]


def test_save_follows_the_umask(tmp_path):
    old = os.umask(0o077)
    try:
        path = results.save("private", {"a": 1}, tmp_path)
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600


@pytest.mark.parametrize("failing", ["replace", "chmod"])
@pytest.mark.parametrize("error", [OSError("disk full"), KeyboardInterrupt("interrupted")])
def test_a_failed_save_leaves_no_temporary_file_and_the_old_file(tmp_path, monkeypatch, failing, error):
    path = results.save("chapter", {"version": 1}, tmp_path)
    before = path.read_text()

    def fail(*args, **kwargs):
        raise error

    monkeypatch.setattr(results.os, failing, fail)
    with pytest.raises(type(error), match=f"^{error}$"):
        results.save("chapter", {"version": 2}, tmp_path)
    monkeypatch.undo()
    assert [p.name for p in tmp_path.iterdir()] == ["chapter.json"]
    assert path.read_text() == before


def _strings(obj, path=""):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _strings(v, f"{path}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _strings(v, f"{path}[{i}]")
    elif isinstance(obj, str):
        yield path, obj


@pytest.mark.parametrize("path", sorted((Path(__file__).resolve().parents[1] / "book").glob("*.json")),
                         ids=lambda p: p.stem)
def test_no_committed_result_holds_a_number_as_a_string(path):
    """A round-off-sized quantity is recorded as {"below": bound} or {"above": bound}, an infinity as
    {"infinite": ±1}: never as text, nor as a string that reads as a number ("inf", "1e-3"; issue 19, D)."""
    bad = [(p, s) for p, s in _strings(json.loads(path.read_text())) if re.match(r"\s*[<>≤≥≈]", s)
           or "1/eps" in s or "(not <" in s or _reads_as_number(s)]
    assert bad == [], bad[:5]


def _reads_as_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def test_the_string_check_catches_numbers_as_text():
    found = [s for _, s in _strings({"a": [1.0, "inf", {"b": "1e-3"}], "c": "mimo", "d": "< 0.001"})
             if _reads_as_number(s) or re.match(r"\s*[<>≤≥≈]", s)]
    assert found == ["inf", "1e-3", "< 0.001"]


def test_bounds_are_recorded_as_numbers():
    assert results.below(3e-15, 1e-12) == {"below": 1e-12}
    assert results.below(-2e-9, 1e-12) == -2e-9
    assert report.condition_value(1e17) == {"above": report.round_sig(1 / report.EPS, 3)}
    assert report.condition_value(1234.5678) == 1230.0

