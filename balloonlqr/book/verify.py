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
  ``statistical`` record itself is a note.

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
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Mapping

__all__ = ["RTOL", "ATOL", "PROVENANCE_KEYS", "Difference", "compare", "verify_dir", "format_differences",
           "displayed_outputs", "compare_displayed"]

#: Default relative tolerance of :func:`compare`.
RTOL = 1e-6
#: Default absolute floor of :func:`compare`, for round-off-sized quantities.
ATOL = 1e-9
#: Top-level keys that record the machine rather than results: compared for information only.
PROVENANCE_KEYS = ("environment", "statistical")
#: Top-level key of a results file that names its chaotic statistics (see :func:`compare`).
STATISTICAL_KEY = "statistical"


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
    """

    path: str
    reference: Any
    candidate: Any
    tolerance: float | None


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _number(x):
    """A JSON number, or the encoded infinities ``"inf"``/``"-inf"`` as floats."""
    if _is_number(x):
        return float(x)
    if x in ("inf", "-inf"):
        return float(x)
    return None


def _statistical(reference: Any) -> tuple[float, list]:
    """The reference's statistical tolerance and the key patterns it applies to (none: ``(0, [])``)."""
    if not isinstance(reference, dict) or not isinstance(reference.get(STATISTICAL_KEY), dict):
        return 0.0, []
    spec = reference[STATISTICAL_KEY]
    r = spec.get("rtol")
    if not _is_number(r) or not math.isfinite(r) or r < 0:
        raise ValueError(f"the reference's {STATISTICAL_KEY}.rtol must be a finite number >= 0, got {r!r}")
    return float(r), [re.compile(k) for k in spec.get("keys", [])]


def _walk(ref: Any, cand: Any, path: str, rtol: float, atol: float, stat=(0.0, [])) -> Iterator[Difference]:
    r, c = _number(ref), _number(cand)
    if r is not None and c is not None and (_is_number(ref) or _is_number(cand)):
        if math.isinf(r) or math.isinf(c):
            if r != c:
                yield Difference(path, ref, cand, None)
            return
        rt = rtol
        if stat[1] and any(p.fullmatch(path.split(".", 1)[1] if stat[2] else path) for p in stat[1]):
            rt = max(rtol, stat[0])
        tol = atol + rt * abs(r)
        if abs(r - c) > tol:
            yield Difference(path, ref, cand, tol)
        return
    if isinstance(ref, dict) and isinstance(cand, dict):
        for key in ref:
            sub = f"{path}.{key}" if path else str(key)
            if key not in cand:
                yield Difference(sub, ref[key], "(missing)", None)
            else:
                yield from _walk(ref[key], cand[key], sub, rtol, atol, stat)
        for key in cand:
            if key not in ref:
                yield Difference(f"{path}.{key}" if path else str(key), "(missing)", cand[key], None)
        return
    if isinstance(ref, list) and isinstance(cand, list):
        if len(ref) != len(cand):
            yield Difference(f"{path} (length)", len(ref), len(cand), None)
            return
        for i, (a, b) in enumerate(zip(ref, cand)):
            yield from _walk(a, b, f"{path}[{i}]", rtol, atol, stat)
        return
    if type(ref) is not type(cand) or ref != cand:
        yield Difference(path, ref, cand, None)


def _check_tolerances(rtol: float, atol: float) -> None:
    for name, value in (("rtol", rtol), ("atol", atol)):
        if not _is_number(value) or not math.isfinite(value) or value < 0:
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")


def compare(reference: Any, candidate: Any, *, rtol: float = RTOL, atol: float = ATOL,
            path: str = "") -> list[Difference]:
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

    Returns
    -------
    list of Difference
        Empty when the two agree.
    """
    _check_tolerances(rtol, atol)
    r, keys = _statistical(reference)
    return list(_walk(reference, candidate, path, rtol, atol, (r, keys, bool(path))))


def _load(path: Path) -> Any:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def verify_dir(directory, reference_dir, *, rtol: float = RTOL, atol: float = ATOL
               ) -> tuple[list[str], list[Difference], list[Difference]]:
    """Compare every ``directory/<stem>.json`` with ``reference_dir/<stem>.json``.

    Returns
    -------
    stems : list of str
        The results files compared, in name order.
    differences : list of Difference
        With the file stem as the first element of each path.  A file with no
        counterpart in ``reference_dir`` is itself a difference.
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
    if not files:
        raise FileNotFoundError(f"{directory} holds no results JSON (<stem>.json)")
    stems, diffs, notes = [], [], []
    for f in files:
        ref = reference_dir / f.name
        stems.append(f.stem)
        if not ref.exists():
            diffs.append(Difference(f.stem, "(no such chapter in the book)", f.name, None))
            continue
        try:
            cand = _load(f)
        except (ValueError, UnicodeDecodeError) as exc:
            diffs.append(Difference(f.stem, "(valid JSON)", f"unreadable: {exc}", None))
            continue
        for d in compare(_load(ref), cand, rtol=rtol, atol=atol, path=f.stem):
            top = d.path[len(f.stem) + 1:].split(".")[0].split("[")[0]
            (notes if top in PROVENANCE_KEYS else diffs).append(d)
    return stems, diffs, notes


def _short(x: Any, width: int = 60) -> str:
    s = json.dumps(x, ensure_ascii=False) if not isinstance(x, str) else x
    return s if len(s) <= width else s[: width - 1] + "…"


def format_differences(diffs: list[Difference]) -> str:
    """One line per difference: key path, book value, this run's value, tolerance."""
    lines = []
    for d in diffs:
        tol = "exact" if d.tolerance is None else f"tolerance {d.tolerance:.3g}"
        lines.append(f"  {d.path}: book {_short(d.reference)}, this run {_short(d.candidate)} ({tol})")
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
