"""``balloonlqr verify DIR``: the report names the tolerance used for each class of value (issue 18, defect 11).

Every test works on a copy of ``book/*.json`` in ``tmp_path``; ``book/`` itself is only read.
The expected classes and counts are recomputed here from the JSON files and their
``statistical`` records, independently of :mod:`balloonlqr.book.verify`.
"""

import json
import re
import shutil
from pathlib import Path

import pytest

from balloonlqr.cli import main as cli

REPO = Path(__file__).resolve().parents[1]
BOOK = REPO / "book"
POINTING = "06_pointing_accuracy"
#: The default rule and the pointing chapter's statistical one (its ``statistical.rtol`` is 0.1).
DEFAULT_RULE = "within |a - b| <= 1e-09 + 1e-06 |b|"


@pytest.fixture
def run(tmp_path):
    """A copy of every results file of the book, to be edited by the test."""
    for path in sorted(BOOK.glob("*.json")):
        shutil.copy(path, tmp_path / path.name)
    return tmp_path


def _load(folder: Path, stem: str) -> dict:
    return json.loads((folder / f"{stem}.json").read_text(encoding="utf-8"))


def _save(folder: Path, stem: str, res: dict) -> None:
    (folder / f"{stem}.json").write_text(json.dumps(res), encoding="utf-8")


def _leaves(x, path=""):
    """(path, value) of every value compared: a ``{"below"|"above": b}`` record is one value."""
    if isinstance(x, dict) and len(x) == 1 and next(iter(x)) in ("below", "above", "infinite"):
        yield path, x
    elif isinstance(x, dict):
        for k, v in x.items():
            yield from _leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from _leaves(v, f"{path}[{i}]")
    else:
        yield path, x


def _expected_classes() -> dict:
    """The count of each class over every book file, recomputed from the files alone."""
    counts = dict.fromkeys(["numbers", "statistics", "yields", "bounds", "infinities", "exact", "machine"], 0)
    for path in sorted(BOOK.glob("*.json")):
        res = json.loads(path.read_text(encoding="utf-8"))
        spec = res.get("statistical", {})
        patterns = [re.compile(p) for p in spec.get("keys", []) + [k for g in spec.get("groups", []) for k in g["keys"]]]
        absolute = spec.get("absolute", {})
        yields = [re.compile(p) for p in absolute.get("keys", []) + [k for g in absolute.get("groups", []) for k in g["keys"]]]
        for key, value in _leaves(res):
            if key.split(".")[0].split("[")[0] in ("environment", "statistical"):
                counts["machine"] += 1
            elif value in ({"infinite": 1}, {"infinite": -1}):
                counts["infinities"] += 1
            elif isinstance(value, dict):
                counts["bounds"] += 1
            elif isinstance(value, (int, float)) and not isinstance(value, bool) and any(p.fullmatch(key) for p in yields):
                counts["yields"] += 1
            elif isinstance(value, (int, float)) and not isinstance(value, bool):
                counts["statistics" if any(p.fullmatch(key) for p in patterns) else "numbers"] += 1
            else:
                counts["exact"] += 1
    return counts


#: How the report opens the description of each class.
NOUNS = {"numbers": "numbers ", "statistics": "chaotic statistics ", "yields": "yields over seeds ",
         "bounds": "round-off bounds ",
         "infinities": "infinities ", "exact": "strings, booleans and nulls ", "machine": "values of the machine's"}


def _classes(line: str) -> tuple[int, dict, dict]:
    """The total, the count and the description of each class named in a pass line or a fail header."""
    m = re.search(r"\((\d+) values compared: (.*?)\):( |$)", line)
    assert m, line
    counts, texts = {}, {}
    for part in m.group(2).split("; "):
        n, text = part.split(" ", 1)
        (name,) = [k for k, noun in NOUNS.items() if text.startswith(noun)]
        counts[name] = counts.get(name, 0) + int(n)             # a class may come with several tolerances
        texts[name] = texts[name] + "; " + text if name in texts else text
    return int(m.group(1)), counts, texts


def _verify(folder: Path, capsys) -> tuple[int, list[str]]:
    rc = cli.main(["verify", str(folder)])
    return rc, capsys.readouterr().out.splitlines()


def test_a_statistic_within_10_percent_passes_and_the_line_says_by_which_tolerance(run, capsys):
    res = _load(run, POINTING)
    assert res["statistical"]["rtol"] == 0.1
    book_value = res["modes"]["mimo"]["rms_error_arcsec"]
    assert isinstance(book_value, float) and book_value > 1.0        # a number, not a round-off bound
    res["modes"]["mimo"]["rms_error_arcsec"] = book_value * 1.09    # beyond 1e-6, within 10 %
    _save(run, POINTING, res)
    rc, lines = _verify(run, capsys)
    assert rc == 0, lines
    (line,) = [x for x in lines if x.startswith("reproduced: ")]
    assert line.startswith(f"reproduced: {len(list(BOOK.glob('*.json')))} results files of {run} agree with book/ (")
    _, counts, texts = _classes(line)
    assert texts["statistics"].startswith("chaotic statistics (the reference's `statistical` keys) "
                                          "within |a - b| <= 1e-09 + 0.1 |b| (10 % relative)")
    assert texts["numbers"] == f"numbers {DEFAULT_RULE}"
    expected = _expected_classes()
    assert counts["statistics"] == expected["statistics"] > 50      # 06 and 07 both name theirs


def test_a_statistic_beyond_10_percent_is_named_with_its_tolerance(run, capsys):
    res = _load(run, POINTING)
    book_value = res["modes"]["mimo"]["rms_error_arcsec"]
    res["modes"]["mimo"]["rms_error_arcsec"] = book_value * 1.11
    _save(run, POINTING, res)
    rc, lines = _verify(run, capsys)
    assert rc == 1
    assert lines[0].startswith(f"NOT reproduced: 1 values of {run} differ from book/ (")
    assert "within |a - b| <= 1e-09 + 0.1 |b| (10 % relative)" in lines[0]
    tol = 1e-9 + 0.1 * book_value
    assert lines[1] == (f"  {POINTING}.modes.mimo.rms_error_arcsec: book {book_value!r}, "
                        f"this run {book_value * 1.11!r} (tolerance {tol:.3g}, statistical 10 %)")


def test_the_class_counts_add_up_to_every_value_compared(run, capsys):
    rc, lines = _verify(run, capsys)
    assert rc == 0, lines
    (line,) = [x for x in lines if x.startswith("reproduced: ")]
    total, counts, texts = _classes(line)
    expected = _expected_classes()
    n_values = sum(1 for p in BOOK.glob("*.json") for _ in _leaves(json.loads(p.read_text(encoding="utf-8"))))
    assert sum(counts.values()) == total == n_values == sum(expected.values())
    assert counts == {k: v for k, v in expected.items() if v}
    assert counts["bounds"] >= 60 and counts["numbers"] > 1000       # the book holds both kinds
    assert texts["bounds"] == f'round-off bounds {{"below"|"above": b}} on the same side, b {DEFAULT_RULE}'
    assert texts["machine"] == ("values of the machine's record (environment, statistical) "
                                "compared for information only")


def test_parameter_differences_are_listed_first(run, capsys):
    ordinary = _load(run, "03_lqr_synthesis")
    k = ordinary["mimo"]["K_continuous"][0][0]
    ordinary["mimo"]["K_continuous"][0][0] = k + 1e-3
    _save(run, "03_lqr_synthesis", ordinary)
    stem = "05_time_responses"                    # a later file: in file order it would come second
    res = _load(run, stem)
    name, value = next((n, v) for n, v in res["parameters"]["notebook"].items()
                       if isinstance(v, float) and v > 0)
    res["parameters"]["notebook"][name] = value * 2
    _save(run, stem, res)
    rc, lines = _verify(run, capsys)
    assert rc == 1
    at = {key: next(i for i, x in enumerate(lines) if x.startswith(f"  {key}: "))
          for key in (f"{stem}.parameters.notebook.{name}", "03_lqr_synthesis.mimo.K_continuous[0][0]")}
    assert at[f"{stem}.parameters.notebook.{name}"] < at["03_lqr_synthesis.mimo.K_continuous[0][0]"], lines
    total, counts, _ = _classes(lines[0])
    assert lines[0].startswith(f"NOT reproduced: 2 values of {run} differ from book/ (")
    assert sum(counts.values()) == total == sum(_expected_classes().values())
    assert lines[1] == "1 in the recorded parameters (the inputs: they explain the rest):"
    assert lines[2].startswith(f"  {stem}.parameters.notebook.{name}: book {value!r}, this run {value * 2!r} ")
    assert lines[3] == "1 in the results:"
    assert lines[4].startswith(f"  03_lqr_synthesis.mimo.K_continuous[0][0]: book {k!r}, this run {k + 1e-3!r} ")
    assert len(lines) == 5
