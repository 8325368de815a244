"""Parameters in: YAML values (``-p NAME VALUE``, ``-f FILE``) checked against the chapter's ``Params``.

Values are read by ruamel.yaml in safe mode with the YAML 1.2 core schema
(:class:`CoreSchemaResolver`), and nothing else: ``1e-2`` and ``1e6`` are
floats, ``010`` is the integer 10, ``0o10`` is 8, while ``5:00``, ``yes``,
``1_000`` and ``2026-01-01`` stay strings (YAML 1.1's sexagesimals, booleans
and dates, and ruamel's underscores, are not numbers here), so a numeric or a
boolean parameter refuses them by name.  A mapping that gives a key twice is
refused.

Everything the command knows about a chapter's parameters (names, types,
defaults, help, validators) comes from its ``Params`` dataclass
(:func:`chapter_params`, :mod:`balloonlqr.chapters.base`).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Mapping, Sequence

from ruamel.yaml import YAML
from ruamel.yaml.error import MarkedYAMLError, YAMLError
from ruamel.yaml.resolver import VersionedResolver

from .. import chapters
from ..chapters.base import ChapterParams, ParameterError
from .common import NOTEBOOK_DIR, UsageError

__all__ = ["CoreSchemaResolver", "load_yaml", "parse_overrides", "chapter_params", "check_values", "list_text"]

#: The tags of the YAML 1.2 core schema (YAML 1.2.2, Sec. 10.3.2), in the order they are tried, and the
#: merge key ``<<`` (not in the core schema, but kept by ruamel.yaml's own YAML 1.2 resolver: a file may
#: say ``<<: *base`` to reuse a mapping).
_CORE_SCHEMA = (
    ("tag:yaml.org,2002:merge", r"<<", "<"),
    ("tag:yaml.org,2002:null", r"~|null|Null|NULL|", "~nN"),
    ("tag:yaml.org,2002:bool", r"true|True|TRUE|false|False|FALSE", "tTfF"),
    ("tag:yaml.org,2002:int", r"[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+", "-+0123456789"),
    ("tag:yaml.org,2002:float", r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                                r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN)", "-+.0123456789"),
)


def _core_table() -> dict:
    table: dict = {}
    for tag, pattern, first in _CORE_SCHEMA:
        regexp = re.compile(rf"^(?:{pattern})$")
        for ch in [*first, ""] if tag.endswith("null") else first:
            table.setdefault(ch, []).append((tag, regexp))
    return table


class CoreSchemaResolver(VersionedResolver):
    """ruamel.yaml's resolver restricted to the YAML 1.2 core schema, whatever a ``%YAML`` directive says."""

    _table = _core_table()

    @property
    def processing_version(self):
        return (1, 2)

    @property
    def versioned_resolver(self):
        return self._table


def _yaml_error(exc: YAMLError) -> str:
    if isinstance(exc, MarkedYAMLError):
        where = f" (line {exc.problem_mark.line + 1}, column {exc.problem_mark.column + 1})" \
            if exc.problem_mark is not None else ""
        duplicate = re.match(r'found duplicate key "(.*?)" with value', exc.problem or "")
        problem = f"the key {duplicate[1]!r} is given twice" if duplicate else (exc.problem or exc.context)
        return f"{problem}{where}"
    return str(exc).split("\n")[0]


def load_yaml(text: str, what: str) -> Any:
    """``text`` read as YAML 1.2 (core schema, safe mode, duplicate keys refused).

    Raises
    ------
    UsageError
        Naming ``what`` (e.g. ``value of -p dt``) and the problem.
    """
    yaml = YAML(typ="safe", pure=True)
    yaml.Resolver = CoreSchemaResolver
    try:
        return yaml.load(text)
    except YAMLError as exc:
        raise UsageError(f"{what} is not valid YAML: {_yaml_error(exc)}") from None


#: The largest parameter file read, in bytes: a chapter's parameters fit in a few kB, and a larger or endless file
#: (``-f /dev/zero``) is refused before it fills the memory.
MAX_FILE_BYTES = 1 << 20


def _read_file(f: str) -> str:
    try:
        with open(f, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise UsageError(f"cannot read parameter file {f}: {exc.strerror}") from None
    if len(data) > MAX_FILE_BYTES:
        raise UsageError(f"parameter file {f} is larger than {MAX_FILE_BYTES >> 20} MiB (or endless); a chapter's "
                         "parameters fit in a few kB")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UsageError(f"parameter file {f} is not UTF-8 text (byte 0x{exc.object[exc.start]:02x} "
                         f"at offset {exc.start}); save it as UTF-8") from None


def parse_overrides(pairs: Sequence[Sequence[str]] = (), files: Sequence[str] = ()) -> dict[str, Any]:
    """Collect parameter values from ``-f`` YAML files, then ``-p NAME VALUE`` pairs.

    Each VALUE is parsed as YAML (see :func:`load_yaml`), so ``'[1, 3]'`` is a list and ``0.2``,
    ``1e-2`` and ``1e6`` are floats.  A ``-p`` value overrides a file's, and a later file an
    earlier one; a mapping (``plant``) is merged key by key instead, a later key replacing an
    earlier one, so two files or a file and ``-p`` may each set some Table 1 fields.  The same
    ``-p NAME`` given twice is refused.

    Raises
    ------
    UsageError
        For an unreadable or non-UTF-8 file, invalid YAML, a file that is not a mapping,
        or a ``-p NAME`` given twice.
    """
    values: dict[str, Any] = {}
    for f in files:
        data = load_yaml(_read_file(f), f"parameter file {f}")
        if data is None:
            continue
        if not isinstance(data, dict):
            raise UsageError(f"parameter file {f} must hold a mapping of name: value")
        for k, v in data.items():
            _merge(values, str(k), v)
    given: dict[str, str] = {}
    for name, text in pairs:
        if name in given:
            raise UsageError(f"-p {name} is given twice ({given[name]!r} and {text!r}); give each "
                             "parameter once")
        given[name] = text
        if not text.strip():
            raise UsageError(f"-p {name} {text!r}: the value is empty, which YAML reads as null; give a value "
                             "(a mapping is written {}, a list [])")
        _merge(values, name, load_yaml(text, f"value of -p {name}"))
    return values


def _merge(values: dict, name: str, value: Any) -> None:
    """``values[name] = value``, a mapping over a mapping merged key by key."""
    old = values.get(name)
    values[name] = {**old, **value} if isinstance(old, dict) and isinstance(value, dict) else value


def chapter_params(path: Path) -> type[ChapterParams]:
    """The ``Params`` dataclass of a chapter notebook (:func:`balloonlqr.chapters.params_class`)."""
    return chapters.params_class(path.stem)


def check_values(path: Path, values: Mapping[str, Any]) -> dict[str, Any]:
    """Everything that can be checked before the kernel starts; the values as the notebook gets them.

    Names and types first (:meth:`~balloonlqr.chapters.base.ChapterParams.check_types`; a refusal
    lists the chapter's parameters), then every field's validator and the chapter's cross-field
    rules (:meth:`~balloonlqr.chapters.base.ChapterParams.from_values`): ranges, Table 1 fields
    inside ``plant``, a parameter given again inside ``plant``, whether the designs exist.

    Returns
    -------
    dict
        ``values`` converted to the fields' types (``1e4`` becomes 10000 for an integer).

    Raises
    ------
    UsageError
        Naming the notebook parameter and its value.
    """
    P = chapter_params(path)
    try:
        converted = P.check_types(values)
    except ParameterError as exc:
        raise UsageError(f"{path.name}: {exc}\nThe parameters of {path.stem} are:\n{P.describe()}") from None
    try:
        P.from_values(converted)
    except ValueError as exc:
        raise UsageError(f"{path.name}: {exc}") from None
    return converted


def list_text() -> str:
    """What ``balloonlqr list`` prints: each notebook with its parameters and defaults."""
    return chapters.listing(lambda stem: chapter_params(NOTEBOOK_DIR / f"{stem}.ipynb"))
