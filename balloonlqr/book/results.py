"""Machine-readable results: the ``<stem>.json`` written beside each executed notebook.

Encoding rules, the same for every chapter:

* NumPy arrays become nested lists, states and rows in the paper's order;
* complex numbers become ``[re, im]`` pairs;
* infinities (an infinite gain margin) are written as the records
  ``{"infinite": 1}`` and ``{"infinite": -1}`` (JSON has no infinity, and a
  numeric key never holds a string); NaN is refused, with a message that
  names where it sits;
* ``null`` (Python ``None``) marks a quantity that does not exist, and only
  that: a ``settling_time_s`` of a step response that never entered its ±2 %
  band within the run ("did not settle", see
  :func:`balloonlqr.sim.metrics.step_metrics`).  It is never a stand-in for NaN;
* floats are rounded to 12 significant digits and ``-0.0`` is written as
  ``0.0``.  Round-off on another machine can still move the last of those
  digits, so results are compared by tolerance (:mod:`balloonlqr.book.verify`,
  ``balloonlqr verify``), never by bytes;
* a numeric key holds a number or ``null``, never a string.  A quantity that
  is itself round-off (a drift, a residual, a chaotic statistic below its
  resolution) is recorded as the bound it satisfies, ``{"below": 1e-12}``
  (:func:`below`), and a condition number beyond 1/ε as ``{"above": 4.5e15}``
  (:func:`balloonlqr.book.report.condition_value`): the bound is fixed in
  advance and the same on every machine, while the value is not.  The book's
  tables show the same bounds as text (:func:`balloonlqr.book.report.below`);
* files are written with ordinary permissions (0644 under the usual umask);
* keys keep their insertion order; the file ends with a newline.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

__all__ = ["SIGNIFICANT_DIGITS", "to_jsonable", "dumps", "below", "shown", "atomic_write", "save"]

SIGNIFICANT_DIGITS = 12


def _where(path: str) -> str:
    return f"at {path}" if path else "at the top level"


def _float(x: float, path: str = ""):
    x = float(x)
    if math.isinf(x):
        return {"infinite": 1 if x > 0 else -1}
    if math.isnan(x):
        raise ValueError(f"results must not contain NaN ({_where(path)})")
    x = float(f"{x:.{SIGNIFICANT_DIGITS}g}")
    return 0.0 if x == 0.0 else x


def _encode(obj: Any, path: str) -> Any:
    """:func:`to_jsonable` of ``obj``, which sits at ``path`` (keys and indices) in the results."""
    if isinstance(obj, Mapping):
        return {str(k): _encode(v, f"{path}.{k}" if path else str(k)) for k, v in obj.items()}
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return _float(obj, path)
    if isinstance(obj, (complex, np.complexfloating)):
        return [_float(obj.real, path), _float(obj.imag, path)]
    if isinstance(obj, np.ndarray):
        return _encode(obj.tolist(), path) if obj.ndim else _encode(obj.item(), path)
    if isinstance(obj, (list, tuple)):
        return [_encode(v, f"{path}[{i}]") for i, v in enumerate(obj)]
    if obj is None or isinstance(obj, str):
        return obj
    raise TypeError(f"cannot write {type(obj).__name__} to the results JSON ({_where(path)}): {obj!r}")


def to_jsonable(obj: Any) -> Any:
    """Convert results (arrays, complex numbers, dataclasses' dicts) to JSON types.

    Raises
    ------
    ValueError
        For a NaN, naming where it sits (``metrics.max_abs_voltage.u_W``, ``poles[3]``).
    TypeError
        For a value of a type the encoding does not cover, naming where it sits.
    """
    return _encode(obj, "")


def dumps(results: Mapping[str, Any]) -> str:
    """The results as JSON text, in the encoding described above."""
    return json.dumps(to_jsonable(results), indent=2, ensure_ascii=False) + "\n"


def below(x, bound: float):
    """A round-off-sized quantity for the results file: ``{"below": bound}`` when ``|x| < bound``, else ``x``.

    ``bound`` is fixed in advance from what the computation can achieve (not from ``x``); a value
    that breaks it is recorded as the number, so that ``verify`` sees the change.

    >>> below(3e-15, 1e-12), below(2e-9, 1e-12)
    ({'below': 1e-12}, 2e-09)
    """
    x = float(x)
    return {"below": float(bound)} if abs(x) < bound else x


_NUMBER = re.compile(r"^[-+−]?(\d+\.?\d*|\.\d+)([eE][-+−]?\d+)?$")


def _as_number(text: str):
    t = text.strip()
    return float(t.replace("−", "-")) if _NUMBER.match(t) else None


def shown(record: Mapping[str, Any], keys) -> dict:
    """A row of a displayed table for the results file: its ``keys`` that show numbers hold the numbers.

    A cell that shows one number (``"-0.92"``, ``"−6.5839e-01"``), a list of them (``"0.4927, -0.8538"``),
    or one with a unit after it (``"0.373 %"``, ``"−5 dB"``) becomes the number or the list, and the unit
    goes to ``<key>_unit``; any other text is kept.  The numbers are the digits the page shows, so a numeric
    key never holds a string.

    >>> shown({"ours": "0.4927, -0.8538", "paper": "−5 dB", "claim": "a"}, ["ours", "paper", "claim"])
    {'ours': [0.4927, -0.8538], 'paper': -5.0, 'paper_unit': 'dB', 'claim': 'a'}
    """
    out = {}
    for k, v in record.items():
        out[k] = v
        if k not in keys or not isinstance(v, str):
            continue
        parts = [p.strip() for p in v.split(",")]
        nums = [_as_number(p) for p in parts]
        if len(parts) > 1 and all(n is not None for n in nums):
            out[k] = nums
            continue
        head, _, unit = v.strip().partition(" ")
        n = _as_number(head)
        if n is not None and (not unit or re.fullmatch(r"[%°\w/·]+", unit)):
            out[k] = n
            if unit:
                out[f"{k}_unit"] = unit
    return out


def atomic_write(path: str | os.PathLike, write: Callable[[str], Any]) -> Path:
    """Create ``path`` atomically: ``write(tmp)`` fills a temporary file beside it, which is then moved into place.

    A failure (or an interrupt) never leaves a half-written file behind, and the file gets the
    ordinary permissions of the umask (0644 under the usual one), not ``mkstemp``'s 0600.
    """
    path = Path(path)
    umask = os.umask(0)
    os.umask(umask)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f"{path.suffix}.tmp", dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def save(stem: str, results: Mapping[str, Any], directory: str | os.PathLike = ".") -> Path:
    """Write ``<directory>/<stem>.json`` atomically (:func:`atomic_write`) and return its path."""
    text = dumps(results)
    return atomic_write(Path(directory) / f"{stem}.json", lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))
