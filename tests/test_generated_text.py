"""The text the Python writes into the book reads as prose (issue 30, item 15).

Which text
    Every executed chapter ``[0-9][0-9]_*.ipynb`` of the folder named by ``BALLOONLQR_TEST_FRESH``
    (set by ``make test``), else of ``book/``: the outputs of its code cells, i.e. ``text/markdown``,
    stream text and ``text/plain`` (not an object's ``<...>`` repr, nor a Python value's repr
    ``{...}``/``[...]``, which is code), nor a command's transcript (stream text opening with
    ``$ ``, also code).  Removed before the checks: fenced code, inline code spans (backticks), math
    (``$...$``), the provenance stamp line (``*balloonlqr · notebooks/...*``), lines of a parameter
    listing (``name = value  # ...``), and table cells that are numbers.  Also the captions of the landing page's figures
    (:data:`balloonlqr.book.bookpages.LANDING_FIGURES`), as Sphinx numbers them.

Units
    *Prose*: each paragraph and list item of Markdown, split into sentences.  *Cells*: each
    table cell and header.  *Log lines*: each line of stream or plain text (the terminal's log).

Rules
    (a) A prose sentence of 4 words or more (a word has a letter) ends with ``. : ; ? !``,
        optionally followed by closing brackets, quotes or emphasis marks.  Cells and log lines
        are labels and records, not sentences: (a) does not apply to them.  A paragraph that is
        only bold or italic is a heading.
    (b) No raw Python identifier where a word belongs, in any unit: no token of two or more
        parts of two or more characters joined by underscores (``rms_error_arcsec``,
        ``STATIC_RATIO_RANGE``; ``k_GBH``, ``K_lqrd`` and ``S_1`` are symbols with a subscript and
        pass) outside backticks, unless it is a file name (``x_y.json``); and no loop key of
        :data:`RAW_KEYS` (the words are "MIMO" and "decoupler-only").  A key or parameter name is
        written in code formatting.
    (c) No doubled label: "Fig. 1 Fig. 6", "Table 2 Table 3".
    (d) No prose sentence, and no cell or log line of 6 words or more, ends with a word that needs a
        continuation ("... its envelope maps where"): see :data:`DANGLING`.  (A short header such as
        "where" or "scaled by" labels a column.)

Allowlist (each with its reason): :data:`ALLOWED`.
"""

import json
import os
import re
from pathlib import Path

import pytest

from balloonlqr.book import bookpages

REPO = Path(__file__).resolve().parents[1]
FOLDER = Path(os.environ.get("BALLOONLQR_TEST_FRESH") or REPO / "book")

#: Loop keys that are not snake_case but are identifiers all the same; the book's words are
#: "MIMO" and "decoupler-only".
RAW_KEYS = ("mimo", "siso")
#: Words after which a sentence, cell or line cannot stop.
DANGLING = ("where", "which", "that", "whose", "the", "an", "of", "and", "or", "to", "with", "by", "for",
            "from", "than", "its", "their", "is", "are")
#: (regular expression on a log line, reason): units that may hold identifiers.
ALLOWED = (
    (r"^wrote \S+\.json: keys ", "the log of a results file written names its top-level JSON keys: code, "
                                 "as the terminal prints it"),
)

_FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)
_MATH = re.compile(r"\$\$.*?\$\$|\$[^$\n]+\$", re.S)
_CODE = re.compile(r"``.+?``|`[^`\n]+`")
_PROVENANCE = re.compile(r"^\*?balloonlqr · notebooks/\S+ · .*$", re.M)
_ASSIGNMENT = re.compile(r"^\s*\w+\s*[=≈]\s")
_NUMBER = re.compile(r"^[\s\d.,:;+\-−–…×/%()<>=≤≥≈±^⁰¹²³⁴⁵⁶⁷⁸⁹⁻e′″°*|†—]*$|^n/a$")
_IDENT = re.compile(r"(?<![\w])[A-Za-z][A-Za-z0-9]*(?:_[A-Za-z0-9]+)+(?![\w])(?!\.[a-z]{2,})")
_RAW = re.compile(r"(?<![\w-])(" + "|".join(RAW_KEYS) + r")(?![\w-])")
_DOUBLED = re.compile(r"\b(Figs?|Tables?|Eqs?|Secs?)\.?\s*[\dIVX]+[a-z]?\.?\s+\1\.?\s*[\d(IVX]")
_END = re.compile(r"[.:;?!][)\]\"'”’*_]*$")
#: A sentence ends at . ? ! before a capital, unless the dot closes an abbreviation ("Eq. (46)", "Fig. 6").
_SENTENCE = re.compile(r"(?<!\bEq\.)(?<!\bEqs\.)(?<!\bFig\.)(?<!\bFigs\.)(?<!\bSec\.)(?<!\bSecs\.)(?<!\bRef\.)"
                       r"(?<!\be\.g\.)(?<!\bi\.e\.)(?<!\bvs\.)(?<=[.?!])\s+(?=[A-Z*(])")


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else value


def _outputs(nb: dict):
    """(cell index, kind, text) of every text output: kind "markdown" or "log"."""
    for i, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "code":
            continue
        for out in cell.get("outputs", []):
            if out["output_type"] == "stream":
                if not _text(out["text"]).startswith("$ "):
                    yield i, "log", _text(out["text"])
            elif "data" in out and "text/markdown" in out["data"]:
                yield i, "markdown", _text(out["data"]["text/markdown"])
            elif "data" in out and "text/plain" in out["data"] and "text/html" not in out["data"]:
                text = _text(out["data"]["text/plain"])
                if not text.lstrip().startswith(("<", "{", "[", "(", "'")):
                    yield i, "log", text


def _cells(row: str) -> list[str]:
    return [c.strip() for c in re.split(r"(?<!\\)\|", row.strip().strip("|"))]


def _units(kind: str, text: str):
    """(unit kind, text) of one output: "prose" (a sentence), "cell" or "log"."""
    if kind == "log":
        for line in text.splitlines():
            if line.strip() and not _ASSIGNMENT.match(line):
                yield "log", line.strip()
        return
    text = _PROVENANCE.sub("", _CODE.sub("code", _MATH.sub("0", _FENCE.sub("", text))))
    block = []
    for line in text.splitlines() + [""]:
        if line.lstrip().startswith("|"):
            cells = _cells(line)
            if not all(re.fullmatch(r":?-+:?", c) for c in cells):
                yield from (("cell", c) for c in cells if c and not _NUMBER.match(c))
            continue
        if re.match(r"\s*([-*+]|\d+\.)\s", line) or not line.strip() or line.lstrip().startswith("#"):
            yield from _prose(" ".join(block))
            block = []
        if line.strip() and not line.lstrip().startswith("#"):
            block.append(re.sub(r"^\s*([-*+]|\d+\.)\s+", "", line).strip())
    yield from _prose(" ".join(block))


def _prose(paragraph: str):
    paragraph = paragraph.strip()
    if not paragraph or re.fullmatch(r"(\*\*|\*|_)[^*_]+\1", paragraph):      # a heading in bold or italics
        return
    for sentence in _SENTENCE.split(paragraph):
        yield "prose", sentence


def _words(text: str) -> int:
    return sum(1 for w in text.split() if re.search(r"[^\W\d_]", w))


def slips(unit: str, text: str) -> list[str]:
    """What is wrong with one unit of text, by rules (a)-(d) of the module docstring."""
    found = []
    if unit == "prose" and _words(text) >= 4 and not _END.search(text.rstrip()):
        found.append("(a) no closing punctuation")
    if not any(re.search(p, text) for p, _ in ALLOWED):
        found += [f"(b) raw identifier {m!r}" for m in _IDENT.findall(text)
                  if sum(len(part) >= 2 for part in m.split("_")) >= 2]
        found += [f"(b) raw key {m!r}" for m in _RAW.findall(text)]
    found += [f"(c) doubled label {m.group(0)!r}" for m in _DOUBLED.finditer(text)]
    last = re.sub(r"[^\w]+$", "", text.strip()).split()
    if (last and last[-1] in DANGLING and not _END.search(text.rstrip())
            and (unit == "prose" or _words(text) >= 6)):
        found.append(f"(d) ends with {last[-1]!r}")
    return found


def _notebooks():
    paths = sorted(FOLDER.glob("[0-9][0-9]_*.ipynb"))
    assert paths, f"no executed chapters in {FOLDER}"
    return paths


@pytest.mark.parametrize("path", _notebooks(), ids=lambda p: p.stem)
def test_every_generated_sentence_reads_as_prose(path):
    nb = json.loads(path.read_text(encoding="utf-8"))
    problems = [f"cell {i} ({unit}): {why}: {text[:160]!r}"
                for i, kind, output in _outputs(nb) for unit, text in _units(kind, output)
                for why in slips(unit, text)]
    assert not problems, f"{path.name}:\n" + "\n".join(problems)


def test_landing_captions_as_sphinx_numbers_them():
    """Sphinx prefixes each figure's caption with its own number ("Fig. 1"), so a caption must
    not open with the paper's figure label, which would read "Fig. 1 Fig. 6 reproduced"."""
    for n, (_, _, caption) in enumerate(bookpages.LANDING_FIGURES, start=1):
        assert not slips("prose", f"Fig. {n} {caption}"), caption


@pytest.mark.parametrize("unit, text, rule", [
    ("prose", "- mimo: the rms error falls by a factor of 10²–10³ without stiction", "(a)"),
    ("prose", "the rms error falls by a factor of mimo without stiction: 10²–10³.", "(b) raw key"),
    ("prose", "10²–10³ without flight_train_torsion.", "(b) raw identifier"),
    ("cell", "friction.STATIC_RATIO_RANGE", "(b) raw identifier"),
    ("prose", "Fig. 1 Fig. 6 reproduced: the step.", "(c)"),
    ("cell", "the azimuth loops meet it; its envelope maps where", "(d)"),
])
def test_the_rules_catch_the_known_slips(unit, text, rule):
    assert any(s.startswith(rule) for s in slips(unit, text)), (text, slips(unit, text))


@pytest.mark.parametrize("unit, text", [
    ("prose", "The μ box (±0.8116) contains 52.18 %."),
    ("cell", "k_GBH / nominal"), ("cell", "max |K_lqrd − K_zoh|"), ("cell", "S_1 0.81"),
    ("log", "wrote 07_monte_carlo.json and 07_monte_carlo_samples.parquet"),
    ("prose", "Started at base 128, top 3 compared:"),
    ("prose", "the rate (μ_D, see code) falls."),
])
def test_the_rules_pass_symbols_files_and_code(unit, text):
    assert not slips(unit, text)


# -- the headers of ``balloonlqr verify`` ----------------------------------------------------------------


def _verify_report(tmp_path, capsys, change) -> list[str]:
    """``balloonlqr verify`` run in-process on a copy of ``book/*.json`` edited by ``change(stem, res)``."""
    from balloonlqr.cli import main as cli

    for path in sorted((REPO / "book").glob("*.json")):
        res = json.loads(path.read_text(encoding="utf-8"))
        change(path.stem, res)
        (tmp_path / path.name).write_text(json.dumps(res), encoding="utf-8")
    cli.main(["verify", str(tmp_path)])
    return capsys.readouterr().out.replace(str(tmp_path), "DIR").splitlines()


def _headers(lines: list[str]) -> list[str]:
    return [x for x in lines if not x.startswith("  ")]  # the differences themselves are indented


def test_verify_names_the_record_that_differs_not_the_environment(tmp_path, capsys):
    """A difference of the chaotic statistics' record is headed as that record: nothing blames the machine's
    environment; a difference of the machine's record is headed as the machine's record."""
    def change(stem, res):
        if "statistical" in res:
            res["statistical"]["why"] += " (measured again)"
        if "environment" in res:
            res["environment"]["python"] = "0.0.0"

    headers = _headers(_verify_report(tmp_path, capsys, change))
    notes = [h for h in headers if h.startswith("note: ")]
    assert any("the record of the chaotic statistics (`statistical`" in h for h in notes), headers
    assert any("the machine's record (`environment`" in h for h in notes), headers
    assert not any("environment differs" in h for h in headers), headers
    for h in headers:                     # a line of the terminal's log; a note's header opens its list
        assert not slips("log", _CODE.sub("code", h)), h
        assert not h.startswith("note: ") or h.endswith(":"), h


def test_verify_headers_read_as_prose_when_results_differ(tmp_path, capsys):
    def change(stem, res):
        if stem == "06_pointing_accuracy":
            res["statistical"]["rtol"] = 0.2
            res["modes"]["mimo"]["rms_error_arcsec"] *= 2

    headers = _headers(_verify_report(tmp_path, capsys, change))
    assert any(h.startswith("NOT reproduced: ") for h in headers), headers
    assert [h for h in headers if h.startswith("note: ")] == [
        "note: the record of the chaotic statistics (`statistical`: which keys they are, their tolerance and the "
        "measured spread it was set from) differs from the book's (a record, not a result: not compared):"]
    for h in headers:                     # a line of the terminal's log; a note's header opens its list
        assert not slips("log", _CODE.sub("code", h)), h
        assert not h.startswith("note: ") or h.endswith(":"), h
