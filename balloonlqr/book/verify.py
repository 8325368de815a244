"""Did a run reproduce the book?  Results compared by tolerance, never by bytes.

The results JSON that a chapter writes (see :mod:`balloonlqr.book.results`) holds
floating-point numbers whose last bits depend on the CPU, the BLAS kernels
chosen at run time and the order of operations.  Two runs of the same commit
on different machines therefore agree to a tolerance, not byte for byte.
:func:`compare` walks two results trees side by side and reports every place
where they disagree:

* numbers (at any depth: in lists, in mappings, in the recorded parameters)
  agree when ``|a - b| <= atol + rtol * |b|``, with ``b`` the reference (the
  book's) value.  ``rtol`` (default :data:`RTOL` = 1e-6) is far above the
  round-off of every well-conditioned quantity of the study (the round-off
  check of the test suite moves them by less than 1e-9 relative) and far
  below any change a reader would care about (the book shows at most six
  significant digits).  ``atol`` (default :data:`ATOL` = 1e-9) is the floor
  for quantities that are themselves round-off-sized: conservation drifts,
  Jacobian and rigid-limit errors, Riccati residuals, all of them below
  1e-9, agree whatever their digits;
* integers (counts, ranks) are numbers too, compared the same way;
* strings, booleans and ``null`` must be equal;
* mappings must have the same keys, lists the same length;
* the ``environment`` record (Python and package versions, which the
  Reproducing chapter writes) describes the machine, not the computation:
  its differences are listed as notes and do not fail the comparison;
* chaotic statistics: a reference may name, under ``statistical``, key
  patterns (regular expressions on the key path) and a relative tolerance
  ``rtol`` with the reason.  The pointing chapter does so for the statistics
  of its stick-slip runs, which round-off moves by up to a few per cent
  (measured there); those keys are compared with that tolerance, and the
  ``statistical`` record itself is a note;
* round-off bounds: a reference value ``{"below": b}`` or ``{"above": b}``
  (:func:`balloonlqr.book.results.below`) is one value, which agrees with a
  bound on the same side whose ``b`` agrees by the number rule above.

Every value compared falls in one class of :class:`Rule` (a number, a
statistic, a bound, an infinity, an exact value, a key on one side only, a
value of the machine's record); :func:`compare` counts the classes it applied
when given a ``tally``, and :func:`describe_tally` says them in words, which
is how ``balloonlqr verify`` reports the tolerance actually used.

:func:`verify_dir` applies it to every ``<stem>.json`` of a folder against
``book/<stem>.json``; ``balloonlqr verify`` is its command-line form.

What the book *shows* is held to a stricter rule: every displayed digit must
be one that round-off cannot move (the precision policy of
:mod:`balloonlqr.book.report`).  :func:`displayed_outputs` extracts the text that
nbval compares from an executed notebook, and :func:`compare_displayed` lists
the outputs of two executions that differ; the round-off check of the test
suite requires none for a run whose inputs were changed by 1e-12.
"""

from __future__ import annotations

import json
import math
import re
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Mapping

__all__ = ["RTOL", "ATOL", "PROVENANCE_KEYS", "PARAMETERS_KEY", "BOUND_KEYS", "RULE_KINDS", "Rule",
           "Difference", "compare", "verify_dir", "describe_tally", "split_parameters", "format_differences",
           "displayed_outputs", "compare_displayed"]

#: Default relative tolerance of :func:`compare`.
RTOL = 1e-6
#: Default absolute floor of :func:`compare`, for round-off-sized quantities.
ATOL = 1e-9
#: Top-level keys that record the machine rather than results: compared for information only.
PROVENANCE_KEYS = ("environment", "statistical")
#: Top-level key of a results file that names its chaotic statistics (see :func:`compare`).
STATISTICAL_KEY = "statistical"
#: Top-level key of a results file that records the run's inputs: its differences explain the others.
PARAMETERS_KEY = "parameters"
#: The one key of a mapping that records a round-off-sized quantity by its bound (``{"below": 1e-12}``).
BOUND_KEYS = ("below", "above")
#: The classes of :class:`Rule`, in the order of the report.
RULE_KINDS = ("number", "statistical", "yield", "bound", "infinity", "exact", "one side", "provenance")

#: Per class of :class:`Rule`: the value named in the singular and the plural, and how it is compared.
_RULE_WORDS = {
    "number": ("number", "numbers", "within {rule}"),
    "statistical": ("chaotic statistic (the reference's `statistical` keys)",
                    "chaotic statistics (the reference's `statistical` keys)", "within {rule} ({percent:g} % relative)"),
    "yield": ("yield over seeds (the reference's `statistical.absolute` keys)",
              "yields over seeds (the reference's `statistical.absolute` keys)", "within {rule}"),
    "bound": ('round-off bound {"below"|"above": b}', 'round-off bounds {"below"|"above": b}',
              "on the same side, b within {rule}"),
    "infinity": ('infinity {"infinite": ±1} or NaN', 'infinities {"infinite": ±1} and NaNs', "equal"),
    "exact": ("string, boolean or null", "strings, booleans and nulls", "equal"),
    "one side": ("key or list item", "keys or list items", "on one side only (always a difference)"),
    "provenance": ("value of the machine's record", "values of the machine's record",
                   "(" + ", ".join(PROVENANCE_KEYS) + ") compared for information only"),
}


@dataclass(frozen=True)
class Rule:
    """A class of compared values and the test that :func:`compare` applies to each of them.

    Attributes
    ----------
    kind : str
        One of :data:`RULE_KINDS`: ``"number"`` (``|a - b| <= atol + rtol |b|``, ``b`` the
        reference), ``"statistical"`` (the same with the reference's ``statistical.rtol`` where
        it is the larger), ``"yield"`` (the same with ``statistical.absolute.atol`` where it is the
        larger: a fraction of seeds, which round-off may move by whole seeds), ``"bound"`` (a ``{"below": b}`` or ``{"above": b}`` record: the same
        side, ``b`` by the number rule), ``"infinity"`` (``{"infinite": ±1}`` on either side:
        equal; the strings ``"inf"``/``"-inf"`` of older files are read the same), ``"exact"`` (strings, booleans, ``null``, or values of different types: equal),
        ``"one side"`` (a key or list item the other side lacks: always a difference) and
        ``"provenance"`` (any value under :data:`PROVENANCE_KEYS`, when :func:`compare` is told
        of them: its differences are notes).
    rtol, atol : float or None
        The tolerance of a ``"number"``, ``"statistical"`` or ``"bound"`` comparison; ``None``
        for the other classes.
    """

    kind: str
    rtol: float | None = None
    atol: float | None = None

    def describe(self, count: int) -> str:
        """``count`` values of this class and how they were compared, e.g. ``"12 numbers within ..."``."""
        one, many, how = _RULE_WORDS[self.kind]
        rule = f"|a - b| <= {self.atol:g} + {self.rtol:g} |b|" if self.rtol is not None else ""
        percent = 100 * self.rtol if self.rtol is not None else 0.0
        return f"{count} {one if count == 1 else many} " + how.format(rule=rule, percent=percent)

    def _order(self):
        return RULE_KINDS.index(self.kind), self.rtol or 0.0, self.atol or 0.0


@dataclass(frozen=True)
class Difference:
    """One place where a result differs from the reference.

    Attributes
    ----------
    path : str
        Key path, e.g. ``mimo.K_continuous[0][3]`` (file stem first in
        :func:`verify_dir`).
    reference, candidate : object
        The two values (``"(missing)"`` when a key exists on one side only).
    tolerance : float or None
        The absolute tolerance ``atol + rtol * |reference|`` used for a
        number; ``None`` for an exact comparison.
    rule : Rule or None
        The class of the value and the rule applied (:class:`Rule`); not part
        of the equality of two differences.
    """

    path: str
    reference: Any
    candidate: Any
    tolerance: float | None
    rule: Rule | None = field(default=None, compare=False)


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _number(x):
    """A JSON number, or an encoded infinity as a float: ``{"infinite": ±1}`` (or the strings ``"inf"``/``"-inf"``
    that older results files hold)."""
    if _is_number(x):
        return float(x)
    if isinstance(x, dict) and len(x) == 1 and x.get("infinite") in (1, -1) and not isinstance(x["infinite"], bool):
        return math.inf * x["infinite"]
    if isinstance(x, str) and x in ("inf", "-inf"):
        return float(x)
    return None


def _rtol(where: str, r) -> float:
    if not _is_number(r) or not math.isfinite(r) or r < 0:
        raise ValueError(f"the reference's {where} must be a finite number >= 0, got {r!r}")
    return float(r)


def _statistical(reference: Any) -> tuple[float, list, float, list]:
    """The reference's statistical tolerance, the key patterns it applies to as ``(pattern, rtol)`` (with those of
    ``statistical.groups``: ``[{"rtol", "keys"}]``, keys whose measured round-off spread asks for a tolerance of
    their own), and its absolute tolerance (``statistical.absolute``: ``{"atol", "keys"}``, with those of
    ``statistical.absolute.groups``: ``[{"atol", "keys"}]``, yields whose runs ask for a tolerance of their own) and
    the patterns of that as ``(pattern, atol)`` (none: ``(0, [], 0, [])``)."""
    if not isinstance(reference, dict) or not isinstance(reference.get(STATISTICAL_KEY), dict):
        return 0.0, [], 0.0, []
    spec = reference[STATISTICAL_KEY]
    r = _rtol(f"{STATISTICAL_KEY}.rtol", spec.get("rtol"))
    patterns = [(re.compile(k), r) for k in spec.get("keys", [])]
    for i, g in enumerate(spec.get("groups") or []):
        g_r = _rtol(f"{STATISTICAL_KEY}.groups[{i}].rtol", g.get("rtol"))
        patterns += [(re.compile(k), g_r) for k in g.get("keys", [])]
    absolute = spec.get("absolute") or {}
    def _atol(where, a):
        if not _is_number(a) or not math.isfinite(a) or a < 0:
            raise ValueError(f"the reference's {STATISTICAL_KEY}.{where} must be a finite number >= 0, got {a!r}")
        return float(a)
    a = _atol("absolute.atol", absolute.get("atol", 0.0))
    abs_patterns = [(re.compile(k), a) for k in absolute.get("keys", [])]
    for i, g in enumerate(absolute.get("groups") or []):
        g_a = _atol(f"absolute.groups[{i}].atol", g.get("atol"))
        abs_patterns += [(re.compile(k), g_a) for k in g.get("keys", [])]
    return r, patterns, a, abs_patterns


def _is_bound(x) -> bool:
    """``{"below": b}`` or ``{"above": b}`` with a finite number ``b`` (:data:`BOUND_KEYS`)."""
    return (isinstance(x, dict) and len(x) == 1 and next(iter(x)) in BOUND_KEYS
            and _is_number(next(iter(x.values()))) and math.isfinite(next(iter(x.values()))))


@dataclass
class _Walk:
    """What :func:`_walk` needs at every depth: the tolerances, the statistical keys, the tally."""

    rtol: float
    atol: float
    stat_rtol: float = 0.0
    patterns: list = field(default_factory=list)
    strip_stem: bool = False
    provenance: tuple = ()
    tally: Counter | None = None
    stat_atol: float = 0.0
    abs_patterns: list = field(default_factory=list)

    def rule(self, kind: str, rtol: float | None = None, note: bool = False, atol: float | None = None) -> Rule:
        """The :class:`Rule` applied to one value (``"provenance"`` under a provenance key), counted."""
        atol = self.atol if atol is None else atol
        rule = Rule("provenance") if note else Rule(kind, rtol, None if rtol is None else atol)
        if self.tally is not None:
            self.tally[rule] += 1
        return rule

    def _key(self, path: str) -> str:
        return path.split(".", 1)[1] if self.strip_stem else path

    def statistical(self, path: str, patterns) -> bool:
        """Whether ``path`` matches one of ``patterns`` (compiled)."""
        return any(p.fullmatch(self._key(path)) for p in patterns)

    def yield_atol(self, path: str) -> float | None:
        """The largest absolute tolerance of the yield patterns that ``path`` matches (None: none)."""
        key = self._key(path)
        ats = [a for p, a in self.abs_patterns if p.fullmatch(key)]
        return max(ats) if ats else None

    def statistical_rtol(self, path: str) -> float | None:
        """The largest relative tolerance of the statistical patterns that ``path`` matches (None: none)."""
        key = self._key(path)
        rts = [r for p, r in self.patterns if p.fullmatch(key)]
        return max(rts) if rts else None


def _walk(ref: Any, cand: Any, path: str, ctx: _Walk, top: bool = True, note: bool = False
          ) -> Iterator[Difference]:
    """The differences of ``cand`` from ``ref`` at ``path``; each value compared is counted by its :class:`Rule`."""
    r, c = _number(ref), _number(cand)
    if r is not None and c is not None:        # two numbers, or an infinity or a NaN on either side
        if math.isnan(r) or math.isnan(c):     # NaN is no number: it agrees only with a NaN
            rule = ctx.rule("infinity", note=note)
            if not (math.isnan(r) and math.isnan(c)):
                yield Difference(path, ref, cand, None, rule)
            return
        if math.isinf(r) or math.isinf(c):
            rule = ctx.rule("infinity", note=note)
            if r != c:
                yield Difference(path, ref, cand, None, rule)
            return
        kind, rt, at = "number", ctx.rtol, ctx.atol
        yield_atol = ctx.yield_atol(path)
        if yield_atol is not None:
            kind, at = "yield", max(ctx.atol, yield_atol)
        elif ctx.patterns and (rt_s := ctx.statistical_rtol(path)) is not None:
            kind, rt = "statistical", max(ctx.rtol, rt_s)
        rule = ctx.rule(kind, rt, note, at)
        tol = at + rt * abs(r)
        if abs(r - c) > tol:
            yield Difference(path, ref, cand, tol, rule)
        return
    if _is_bound(ref):
        rule = ctx.rule("bound", ctx.rtol, note)
        (side, b), = ref.items()
        if not (_is_bound(cand) and side in cand):
            yield Difference(path, ref, cand, None, rule)
            return
        tol = ctx.atol + ctx.rtol * abs(b)
        if abs(cand[side] - b) > tol:
            yield Difference(f"{path}.{side}", b, cand[side], tol, rule)
        return
    if isinstance(ref, dict) and isinstance(cand, dict):
        for key in ref:
            sub = f"{path}.{key}" if path else str(key)
            sub_note = note or (top and key in ctx.provenance)
            if key not in cand:
                yield Difference(sub, ref[key], "(missing)", None, ctx.rule("one side", note=sub_note))
            else:
                yield from _walk(ref[key], cand[key], sub, ctx, False, sub_note)
        for key in cand:
            if key not in ref:
                sub_note = note or (top and key in ctx.provenance)
                yield Difference(f"{path}.{key}" if path else str(key), "(missing)", cand[key], None,
                                 ctx.rule("one side", note=sub_note))
        return
    if isinstance(ref, list) and isinstance(cand, list):
        if len(ref) != len(cand):
            yield Difference(f"{path} (length)", len(ref), len(cand), None, ctx.rule("one side", note=note))
            return
        for i, (a, b) in enumerate(zip(ref, cand)):
            yield from _walk(a, b, f"{path}[{i}]", ctx, False, note)
        return
    rule = ctx.rule("exact", note=note)
    if type(ref) is not type(cand) or ref != cand:
        yield Difference(path, ref, cand, None, rule)


def _check_tolerances(rtol: float, atol: float) -> None:
    for name, value in (("rtol", rtol), ("atol", atol)):
        if not _is_number(value) or not math.isfinite(value) or value < 0:
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")


def compare(reference: Any, candidate: Any, *, rtol: float = RTOL, atol: float = ATOL,
            path: str = "", provenance: tuple = (), tally: Counter | None = None) -> list[Difference]:
    """Every place where ``candidate`` differs from ``reference``.

    Parameters
    ----------
    reference, candidate : JSON-like
        Decoded results (mappings, lists, numbers, strings, booleans, None).
    rtol, atol : float
        Numbers agree when ``|c - r| <= atol + rtol * |r|``; see the module
        docstring for the defaults and why.
    path : str
        Prefix of the reported key paths.
    provenance : tuple of str
        Top-level keys that record the machine (:data:`PROVENANCE_KEYS` in
        :func:`verify_dir`): their values are compared the same way, but counted,
        and their differences marked, under the ``"provenance"`` :class:`Rule`.
    tally : collections.Counter, optional
        If given, each value compared adds one to ``tally[rule]``, the
        :class:`Rule` that was applied to it (whether it agreed or not), so that
        a report can say which tolerance was used for how many values
        (:func:`describe_tally`).

    Returns
    -------
    list of Difference
        Empty when the two agree.
    """
    _check_tolerances(rtol, atol)
    r, keys, a, abs_keys = _statistical(reference)
    ctx = _Walk(rtol, atol, r, keys, bool(path), tuple(provenance), tally, a, abs_keys)
    return list(_walk(reference, candidate, path, ctx))


def _load(path: Path) -> Any:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def verify_dir(directory, reference_dir, *, rtol: float = RTOL, atol: float = ATOL,
               tally: Counter | None = None, skipped: list | None = None
               ) -> tuple[list[str], list[Difference], list[Difference]]:
    """Compare every ``directory/<stem>.json`` with ``reference_dir/<stem>.json``.

    Parameters
    ----------
    directory, reference_dir : path-like
        The run's folder and the book's.
    rtol, atol : float
        The number rule of :func:`compare`.
    tally : collections.Counter, optional
        Filled as in :func:`compare`, over every file, with the values under
        :data:`PROVENANCE_KEYS` counted as ``"provenance"``.
    skipped : list, optional
        Given a list, each ``*.json`` entry of ``directory`` that is not a chapter's results
        file (a folder, or a name the reference does not hold) is appended to it as
        ``(name, why)`` and not compared; without it such a file is a difference.

    Returns
    -------
    stems : list of str
        The results files compared, in name order.
    differences : list of Difference
        With the file stem as the first element of each path; those under
        ``parameters`` (the inputs, which explain the other differences) first,
        then the others, each group in file and key order
        (:func:`split_parameters`).  A file with no counterpart in
        ``reference_dir`` is itself a difference.
    notes : list of Difference
        Differences under :data:`PROVENANCE_KEYS` (another Python or package
        version), which do not mean that the results differ.

    Raises
    ------
    FileNotFoundError
        If ``directory`` is not a folder or holds no ``<stem>.json`` whose
        stem names a chapter of the reference.
    """
    directory, reference_dir = Path(directory), Path(reference_dir)
    _check_tolerances(rtol, atol)
    if not directory.is_dir():
        raise FileNotFoundError(f"{directory} is not a directory")
    files = sorted(p for p in directory.glob("*.json") if not p.name.startswith("."))
    if skipped is not None:
        for f in files:
            if not f.is_file():
                skipped.append((f.name, "a folder, not a results file"))
            elif not (reference_dir / f.name).is_file():
                skipped.append((f.name, f"not a chapter's results file (the reference {reference_dir} has none "
                                        "of that name)"))
        files = [f for f in files if f.is_file() and (reference_dir / f.name).is_file()]
    if not files:
        raise FileNotFoundError(f"{directory} holds no results JSON (<stem>.json)"
                                + (f" of a chapter ({', '.join(n for n, _ in skipped)} are not)" if skipped else ""))
    stems, diffs, notes = [], [], []
    for f in files:
        ref = reference_dir / f.name
        stems.append(f.stem)
        if not ref.exists():
            diffs.append(Difference(f.stem, "(no such chapter in the book)", f.name, None))
            continue
        if not f.is_file():
            diffs.append(Difference(f.stem, "(a results file)", "a folder", None))
            continue
        try:
            cand = _load(f)
        except (ValueError, UnicodeDecodeError) as exc:
            diffs.append(Difference(f.stem, "(valid JSON)", f"unreadable: {exc}", None))
            continue
        for d in compare(_load(ref), cand, rtol=rtol, atol=atol, path=f.stem, provenance=PROVENANCE_KEYS,
                         tally=tally):
            (notes if d.rule is not None and d.rule.kind == "provenance" else diffs).append(d)
    inputs, results = split_parameters(diffs)
    return stems, inputs + results, notes


def _top_key(path: str) -> str:
    """The top-level key of a path of :func:`verify_dir` (``stem.key...``); ``""`` for the file itself."""
    if "." not in path:
        return ""
    return re.split(r"[.\[ ]", path.split(".", 1)[1], maxsplit=1)[0]


def split_parameters(diffs: list[Difference]) -> tuple[list[Difference], list[Difference]]:
    """The differences of :func:`verify_dir` under ``<stem>.parameters`` and the others, each in its order.

    The recorded parameters are the run's inputs: a difference there (another
    plant, another seed) explains the differences of the results, so a report
    lists them first.
    """
    inputs = [d for d in diffs if _top_key(d.path) == PARAMETERS_KEY]
    return inputs, [d for d in diffs if _top_key(d.path) != PARAMETERS_KEY]


def describe_tally(tally: Mapping[Rule, int]) -> str:
    """The values a comparison covered, class by class, with the rule applied to each class.

    Parameters
    ----------
    tally : mapping of Rule to int
        As filled by :func:`compare` or :func:`verify_dir`.

    Returns
    -------
    str
        E.g. ``"5210 values compared: 4920 numbers within |a - b| <= 1e-09 + 1e-06 |b|;
        120 chaotic statistics (...) within |a - b| <= 1e-09 + 0.1 |b| (10 % relative); ..."``,
        the classes in the order of :data:`RULE_KINDS`; the counts add up to the total.
    """
    rules = sorted((r for r, n in tally.items() if n), key=Rule._order)
    total = sum(tally[r] for r in rules)
    return (f"{total} {'value' if total == 1 else 'values'} compared: "
            + "; ".join(r.describe(tally[r]) for r in rules))


def _kind(x: Any) -> str:
    """The JSON type of a value, as a difference names it when the two sides' types differ."""
    if _is_bound(x):
        return f"bound {next(iter(x))}"
    if _number(x) is not None and not isinstance(x, str):
        return "number"
    return {bool: "boolean", str: "string", type(None): "null", dict: "mapping", list: "list"}.get(type(x), "number")


def _short(x: Any, width: int = 60) -> str:
    s = json.dumps(x, ensure_ascii=False) if not isinstance(x, str) else x
    return s if len(s) <= width else s[: width - 1] + "…"


def format_differences(diffs: list[Difference]) -> str:
    """One line per difference: key path, book value, this run's value, tolerance."""
    lines = []
    for d in diffs:
        tol = "exact" if d.tolerance is None else f"tolerance {d.tolerance:.3g}"
        if d.rule is not None and d.rule.kind == "statistical":
            tol += f", statistical {100 * d.rule.rtol:g} %"
        ref, cand = _short(d.reference), _short(d.candidate)
        if _kind(d.reference) != _kind(d.candidate) and "(missing)" not in (d.reference, d.candidate):
            ref, cand = f"{ref} ({_kind(d.reference)})", f"{cand} ({_kind(d.candidate)})"
        lines.append(f"  {d.path}: book {ref}, this run {cand} ({tol})")
    return "\n".join(lines)


#: Output types whose text nbval compares (images are not compared).
_TEXT_MIMES = ("text/plain", "text/markdown", "text/html", "text/latex")


def displayed_outputs(nb: Mapping[str, Any]) -> list[tuple[int, str, str]]:
    """The text outputs of an executed notebook, as nbval compares them.

    Parameters
    ----------
    nb : mapping
        The notebook as decoded JSON (``nbformat`` v4).

    Returns
    -------
    list of (cell index, kind, text)
        ``kind`` is ``"stream stdout"``/``"stream stderr"`` (consecutive
        pieces joined), ``"error"``, or a MIME type; glue records
        (``application/papermill.record/…``) are included under their MIME
        type, since nbval compares them too.  The parameters cell that
        papermill injects is skipped: it echoes the inputs.
    """
    out = []
    for i, cell in enumerate(nb.get("cells", [])):
        if cell.get("cell_type") != "code":
            continue
        if "injected-parameters" in cell.get("metadata", {}).get("tags", []):
            continue
        for o in cell.get("outputs", []):
            kind = o.get("output_type")
            if kind == "stream":
                # the kernel splits a stream into outputs at arbitrary points: join them, as nbval does
                label = f"stream {o.get('name', 'stdout')}"
                if out and out[-1][:2] == (i, label):
                    out[-1] = (i, label, out[-1][2] + _text(o.get("text", "")))
                else:
                    out.append((i, label, _text(o.get("text", ""))))
            elif kind == "error":
                out.append((i, "error", f"{o.get('ename')}: {o.get('evalue')}"))
            else:
                for mime, value in o.get("data", {}).items():
                    if mime.endswith(_TEXT_MIMES):
                        out.append((i, mime, _text(value)))
    return out


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else str(value)


def compare_displayed(reference: Mapping[str, Any], candidate: Mapping[str, Any]) -> list[str]:
    """The displayed outputs that differ between two executions of a notebook.

    Returns
    -------
    list of str
        One entry per differing output, naming the cell and showing the first
        differing line on each side; empty when every output is identical.
    """
    ref, cand = displayed_outputs(reference), displayed_outputs(candidate)
    if [(i, k) for i, k, _ in ref] != [(i, k) for i, k, _ in cand]:
        return [f"the outputs differ in number or kind: {[(i, k) for i, k, _ in ref]} against "
                f"{[(i, k) for i, k, _ in cand]}"]
    diffs = []
    for (i, kind, a), (_, _, b) in zip(ref, cand):
        if a != b:
            la, lb = a.splitlines(), b.splitlines()
            j = next((n for n, (x, y) in enumerate(zip(la, lb)) if x != y), min(len(la), len(lb)))
            diffs.append(f"cell {i} ({kind}), line {j + 1}: "
                         f"{la[j] if j < len(la) else '(end)'!r} against {lb[j] if j < len(lb) else '(end)'!r}")
    return diffs
