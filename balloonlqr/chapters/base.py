"""The one home of a chapter's parameters: a frozen dataclass per chapter.

Every chapter module defines ``Params``, a subclass of :class:`ChapterParams`
whose fields are declared with :func:`param`.  Each field carries its default
(the only place the default is written), its unit, a one-line meaning and,
where the value can be wrong, its validator: the domain code's own check,
called with ``(name, value)``, raising :class:`ValueError` with a message that
starts ``name = value:``.  Everything else is derived from the dataclass:

* the notebook's parameters cell (:meth:`ChapterParams.cell_source`; a test
  compares it with the notebook);
* ``balloonlqr list`` and the CLI's type check (:meth:`ChapterParams.describe`,
  :meth:`ChapterParams.check_types`);
* the check before execution (:meth:`ChapterParams.from_values`: types, then
  every field's validator, then :meth:`ChapterParams.validate` for the rules
  that join several fields);
* the results file's ``parameters.notebook`` record (:meth:`ChapterParams.record`).

In a notebook the cell after the parameters cell reads
``P = Params.from_namespace(globals())``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import numbers
import re
import typing
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Mapping

from ..book.location import RESULTS_DIR_LINE
from ..book import report
from ..book.report import sig
from ..design import study
from ..model.params import GUARD_FACTOR, BalloonParams, check_guarded

__all__ = ["ChapterParams", "ParameterError", "param", "type_name", "check_type", "check_plant", "check_table1",
           "plant_params", "WeightParams", "ASSUMED_PLANT", "ASSUMED_FIELDS", "assumed_plant"]


class ParameterError(ValueError):
    """A chapter parameter refused: the message starts ``name = value:``."""


def param(default: Any, help: str, *, unit: str = "", check: Callable[[str, Any], Any] | None = None,
          choices: tuple | None = None, limit: str | Callable[[type], str] = ""):
    """A chapter parameter: its default, meaning, unit and validator.

    Parameters
    ----------
    default : object
        The default value (lists and mappings are copied for every instance).
    help : str
        One line: what the parameter is, as the parameters cell and ``balloonlqr list`` show it.
    unit : str, optional
        Its unit, e.g. ``"s"``, ``"deg"``, ``"lbm ft^2"``; empty for a pure number.
    check : callable, optional
        ``check(name, value)`` raises :class:`ValueError` naming ``name = value`` when the value
        cannot work.  Use the domain code's own check.
    choices : tuple, optional
        The allowed values of a string parameter.
    limit : str or callable, optional
        Its bound or rule as ``balloonlqr list`` states it after the meaning (not in the notebook's
        parameters cell); a callable gets the ``Params`` class (a bound derived from its defaults).
    """
    meta = {"help": help, "unit": unit, "check": check, "choices": choices, "limit": limit}
    if isinstance(default, (list, dict)):
        frozen = copy.deepcopy(default)
        return dataclasses.field(default_factory=lambda: copy.deepcopy(frozen), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _is_number(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def type_name(tp) -> str:
    """A readable name of a field's annotated type ("float", "list of numbers", ...)."""
    origin = typing.get_origin(tp)
    if origin is list:
        (arg,) = typing.get_args(tp) or (Any,)
        return {float: "list of numbers", int: "list of integers", str: "list of names"}.get(arg, "list")
    if origin is dict or tp is dict:
        return "mapping"
    return {bool: "boolean (true or false)", int: "integer", float: "number", str: "string"}.get(tp, getattr(tp, "__name__", str(tp)))


def check_type(name: str, tp, value):
    """``value`` as a value of type ``tp``, or :class:`ParameterError` naming ``name``.

    An integral float is accepted for an integer (``1e4`` is 10000), an integer for a float;
    booleans are never numbers.
    """
    def bad():
        return ParameterError(f"{name} = {value!r}: must be {_a(type_name(tp))}, got {_a(_kind(value))}")

    origin = typing.get_origin(tp)
    if tp is bool:
        if not isinstance(value, bool):
            raise bad()
        return value
    if tp is int:
        if isinstance(value, bool) or not _is_number(value):
            raise bad()
        if isinstance(value, float):
            if not (math.isfinite(value) and value == int(value)):
                raise bad()
            return int(value)
        return int(value)
    if tp is float:
        if not _is_number(value):
            raise bad()
        return float(value) if isinstance(value, float) else value
    if tp is str:
        if not isinstance(value, str):
            raise bad()
        return value
    if origin is list:
        if not isinstance(value, (list, tuple)):
            raise bad()
        (arg,) = typing.get_args(tp) or (Any,)
        fits = {float: _is_number, str: lambda v: isinstance(v, str)}.get(arg)
        wrong = [i for i, v in enumerate(value) if fits is not None and not fits(v)]
        if wrong:
            i = wrong[0]
            raise ParameterError(f"{name} = {value!r}: must be {_a(type_name(tp))}, but element {i} is "
                                 f"{value[i]!r}, {_a(_kind(value[i]))}")
        return list(value)
    if origin is dict or tp is dict:
        if not isinstance(value, Mapping):
            raise bad()
        return dict(value)
    return value


def _a(noun: str) -> str:
    """``noun`` with its indefinite article ("an integer", "a number"); "null" stays bare."""
    if noun == "null":
        return noun
    return ("an " if noun[0] in "aeiou" else "a ") + noun


def _kind(x) -> str:
    if x is None:
        return "null"
    if isinstance(x, bool):
        return "bool"
    if isinstance(x, int):
        return "integer"
    if isinstance(x, float):
        return "number"
    if isinstance(x, str):
        return "string"
    if isinstance(x, Mapping):
        return "mapping"
    if isinstance(x, (list, tuple)):
        return "list"
    return type(x).__name__


@dataclass(frozen=True)
class ChapterParams:
    """Base of every chapter's ``Params``.  Subclasses set :attr:`stem` and declare fields with :func:`param`."""

    #: The chapter's notebook stem, e.g. ``"03_lqr_synthesis"``.
    stem: ClassVar[str] = ""
    #: Former parameter names and their new ones: ``balloonlqr run`` refuses an old name naming the new.
    renamed: ClassVar[Mapping[str, str]] = {}
    #: Former parameters that no longer exist, and why: ``balloonlqr run`` refuses them with the reason.
    removed: ClassVar[Mapping[str, str]] = {}
    #: Defaults that follow other parameters: ``{name: rule(values)}``, applied when ``name`` is not
    #: given (in a notebook: when it holds its declared default); ``values`` maps every name to its value.
    coupled: ClassVar[Mapping[str, Callable[[Mapping[str, Any]], Any]]] = {}

    # -- derived descriptions -------------------------------------------------------------

    @classmethod
    def fields_info(cls) -> dict[str, dict]:
        """``{name: {"default", "type", "help", "unit", "check", "choices"}}`` in declaration order."""
        hints = typing.get_type_hints(cls)
        out = {}
        for f in dataclasses.fields(cls):
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            out[f.name] = {"default": default, "type": hints[f.name], **f.metadata}
        return out

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The parameter names, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def comment(cls, name: str) -> str:
        """The one-line comment of a parameter: its meaning, then its unit in brackets."""
        info = cls.fields_info()[name]
        return info["help"] + (f" [{info['unit']}]" if info["unit"] else "")

    @classmethod
    def cell_source(cls) -> str:
        """The source of the notebook's parameters cell, derived from the defaults."""
        short = cls.stem.split("_", 1)[1]
        lines = [f"# Parameters of this chapter. `balloonlqr run {short} -p NAME VALUE` overrides them."]
        for name, info in cls.fields_info().items():
            lines.append(f"{name} = {info['default']!r}  # {cls.comment(name)}")
        lines.append(RESULTS_DIR_LINE)     # where the results file goes: not a parameter of the chapter
        return "\n".join(lines)

    # -- checks ---------------------------------------------------------------------------

    @classmethod
    def check_types(cls, values: Mapping[str, Any]) -> dict[str, Any]:
        """Unknown names and wrong types refused; the values converted (``1e4`` to 10000 for an integer).

        Raises
        ------
        ParameterError
            Naming every unknown parameter, or the first value of the wrong type.
        """
        info = cls.fields_info()
        unknown = [n for n in values if n not in info]
        if unknown:
            raise ParameterError(", ".join(f"unknown parameter {n!r}{cls._elsewhere(n)}" for n in unknown))
        out = {}
        for name, value in values.items():
            value = check_type(name, info[name]["type"], value)
            choices = info[name]["choices"]
            if choices is not None and value not in choices:
                raise ParameterError(f"{name} = {value!r}: must be one of {', '.join(map(repr, choices))}")
            out[name] = value
        return out

    @classmethod
    def _elsewhere(cls, name: str) -> str:
        """Where an unknown ``name`` lives: its new name (:attr:`renamed`), or the chapters that have it."""
        if name in cls.renamed:
            return f" (renamed: it is now {cls.renamed[name]!r})"
        if name in cls.removed:
            return f" (removed: {cls.removed[name]})"
        if name == "results_dir":
            return " (the notebook's results folder: balloonlqr run sets it from --out)"
        from . import MODULES, params_class    # only on this path: it imports every chapter
        short = {stem: stem.split("_", 1)[1] for stem in MODULES}
        owners = [short[s] for s in MODULES if s != cls.stem and name in params_class(s).names()]
        if owners:
            return f" (a parameter of {', '.join(owners)}, not of {short[cls.stem]})"
        former = [f"{short[s]}'s {params_class(s).renamed[name]}" for s in MODULES if name in params_class(s).renamed]
        return f" (the former name of {', '.join(former)})" if former else ""

    @classmethod
    def from_values(cls, values: Mapping[str, Any] = ()) -> "ChapterParams":
        """The parameters with ``values`` over the defaults, every check applied.

        Raises
        ------
        ParameterError
            ``name = value: why`` for the first value found wrong.
        """
        converted = cls.check_types(dict(values))
        info = cls.fields_info()
        for name, rule in cls.coupled.items():
            if name not in converted:
                converted[name] = rule({n: converted.get(n, i["default"]) for n, i in info.items()})
        for name, value in converted.items():
            check = info[name]["check"]
            if check is not None:
                try:
                    check(name, value)
                except ParameterError:
                    raise
                except ValueError as exc:
                    raise ParameterError(str(exc)) from None
        self = cls(**converted)
        try:
            self.validate()
        except ValueError as exc:
            raise ParameterError(self.blame(str(exc))) from None
        return self

    @classmethod
    def from_namespace(cls, namespace: Mapping[str, Any]) -> "ChapterParams":
        """The parameters as a notebook holds them (``globals()``), every check applied.

        A :attr:`coupled` parameter that holds its declared default counts as not given, so that
        it follows the parameters it depends on.
        """
        info = cls.fields_info()
        values = {n: namespace[n] for n in cls.names() if n in namespace
                  and not (n in cls.coupled and namespace[n] == info[n]["default"])}
        for name, value in values.items():
            tp = info[name]["type"]
            if isinstance(value, str) and (typing.get_origin(tp) in (list, dict) or tp is dict):
                raise ParameterError(
                    f"{name} = {value!r}: must be {_a(type_name(tp))}, got a string; papermill's -p passes its value "
                    f"as text: give a list or a mapping as YAML with -y, e.g. papermill ... -y '{name}: {value}'")
        return cls.from_values(values)

    def validate(self) -> None:
        """Rules that join several fields (override); raise :class:`ValueError` naming the parameter."""

    # -- records --------------------------------------------------------------------------

    def record(self) -> dict[str, Any]:
        """The values by name, as the results file's ``parameters.notebook`` holds them."""
        return {n: copy.deepcopy(getattr(self, n)) for n in self.names()}

    def defaults(self) -> "ChapterParams":
        """The defaults, with each :attr:`coupled` default following this run's values."""
        values = self.record()
        return dataclasses.replace(type(self)(), **{n: rule(values) for n, rule in self.coupled.items()})

    def changed(self) -> dict[str, Any]:
        """The values that differ from the defaults (a coupled default from the value it follows).

        Numbers within a relative 1e-9 of their default count as the default: the parameters cell
        holds each default as the literal ``repr`` writes, and the round-off check moves the plant's
        defaults by 1e-12 (:mod:`balloonlqr.model.perturbation`), so the cell's literal is then a hair
        off a default that nobody changed.
        """
        defaults = self.defaults()
        return {n: getattr(self, n) for n in self.names() if not _same(getattr(self, n), getattr(defaults, n))}

    @property
    def source(self) -> str:
        """The provenance line of the chapter's tables and figures: the notebook and every parameter
        that differs from its defaults, ``plant`` entries one by one (``defaults`` when none does).

        Examples
        --------
        >>> from balloonlqr.chapters.lqr_synthesis import Params
        >>> Params().source
        'balloonlqr · notebooks/03_lqr_synthesis.ipynb · defaults'
        >>> Params(mimo_R_diag=[1, 20], plant={"g": 32.2}).source
        'balloonlqr · notebooks/03_lqr_synthesis.ipynb · mimo_R_diag=[1, 20], plant.g=32.2'
        """
        return report.provenance_line(self.stem, self.changed())

    def blame(self, message: str) -> str:
        """A refusal of :meth:`validate` that names the changed parameters it does not name already.

        A cross-field check names what it checks (``mimo_duration_s = 300.0: the nominal MIMO step
        diverges``), which may be a default that the change of another parameter made fail.
        Each changed parameter the message does not name is put in front, with its default.

        Examples
        --------
        The time-response chapter's check of its nominal steps, when the flywheel speed changed:

        >>> from balloonlqr.chapters.time_responses import Params
        >>> Params(flywheel_rpm=1e9).blame("mimo_duration_s = 300.0: the nominal MIMO step diverges")
        'flywheel_rpm = 1000000000.0 (default 60.0) makes this check fail: mimo_duration_s = 300.0: the nominal MIMO step diverges'
        """
        defaults = self.defaults()
        named = lambda n: re.search(rf"(?<![\w.']){re.escape(n)}(\[| =|\.\w|:| \()", message)    # noqa: E731
        unnamed = [n for n in self.changed() if not named(n)]
        if not unnamed:
            return message
        lead = ", ".join(f"{n} = {getattr(self, n)!r} (default {getattr(defaults, n)!r})" for n in unnamed)
        return f"{lead} make{'s' if len(unnamed) == 1 else ''} this check fail: {message}"

    @classmethod
    def describe(cls) -> str:
        """The parameters with their defaults, one a line, as ``balloonlqr list`` prints them."""
        info = cls.fields_info()
        width = max((len(n) for n in info), default=0)
        return "\n".join(f"  {n:<{width}} {_shown(i['default'])}  # {cls.comment(n)}{_limit(cls, i)}"
                         for n, i in info.items())


def _same(a, b) -> bool:
    """``a == b``, numbers (at any depth of lists and mappings) within a relative 1e-9."""
    if _is_number(a) and _is_number(b):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=0.0)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


def _limit(cls, info) -> str:
    """A parameter's bound or rule for ``balloonlqr list``: ``"; at most ..."``, or nothing.

    It is the field's ``limit``, else its validator's ``limit_note`` (the plant's guard range).
    """
    limit = info["limit"] or getattr(info["check"], "limit_note", "")
    text = limit(cls) if callable(limit) else limit
    return f"; {text}" if text else ""


def _shown(default) -> str:
    """``= value``, or ``≈ value`` for a float with more than the six significant digits shown.

    A float within a relative 1e-9 of its six-digit value is shown as that value: the round-off
    check (``--perturb 1e-12``) moves the defaults by far less than a shown digit.
    """
    if type(default) is float:
        shown = float(sig(default))
        if abs(shown - default) > 1e-9 * abs(default):
            return f"≈ {sig(default)}"
        return f"= {shown!r}"
    return f"= {default!r}"


# -- the plant: Table 1 overrides, shared by every chapter --------------------------------


def check_plant(name: str, plant: Any) -> None:
    """``plant`` must map Table 1 field names to finite numbers within their guard ranges (the validator of
    every ``plant`` field; :func:`balloonlqr.model.params.check_guarded`)."""
    if not isinstance(plant, Mapping):
        raise ParameterError(f"{name} = {plant!r}: must be a mapping of Table 1 field name to value, "
                             "e.g. {g: 32.2}")
    fields = BalloonParams.field_names()
    unknown = [k for k in plant if k not in fields]
    if unknown:
        raise ParameterError(f"{name} = {dict(plant)!r}: unknown Table 1 field(s) "
                             f"{', '.join(map(repr, unknown))}; the fields are: {', '.join(fields)}")
    for key, value in plant.items():
        if not _is_number(value) or not math.isfinite(value):
            raise ParameterError(f"{name}['{key}'] = {value!r}: must be a finite number")
        try:
            check_guarded(f"{name}['{key}']", key, value)
        except ValueError as exc:
            raise ParameterError(str(exc)) from None


def check_table1(name: str, value) -> None:
    """The validator of a chapter parameter that is a Table 1 field (``I_B``, ``k_BD``, ...): its guard range.

    See :func:`balloonlqr.model.params.check_guarded`; a value <= 0 is left to :func:`plant_params`.
    """
    check_guarded(name, name, value)


check_plant.limit_note = (f"each value > 0 (a friction coefficient >= 0) and within a factor {GUARD_FACTOR:g} of its "
                          "nominal value: a guard against typos and overflow, not a physical limit")
check_table1.limit_note = (f"> 0 and within a factor {GUARD_FACTOR:g} of its nominal value (a guard, not a "
                           "physical limit)")


#: The Table 1 values that the paper leaves open (Sec. II; :data:`balloonlqr.model.params.ASSUMED` derives
#: them) as the chapter parameters of every chapter whose results they move: ``name: (meaning, unit)``.
ASSUMED_PLANT: Mapping[str, tuple[str, str]] = {
    "I_B": ("balloon inertia (assumed)", "lbm ft^2"),
    "I_D": ("decoupler body inertia (assumed)", "lbm ft^2"),
    "I_BH": ("ballast hopper inertia (assumed)", "lbm ft^2"),
    "k_BD": ("balloon-decoupler suspension stiffness (assumed)", "lbf ft/rad"),
    "k_GBH": ("gondola-hopper suspension stiffness (assumed)", "lbf ft/rad"),
}
#: Their names, in the order the chapters declare them (``plant_params(P, ASSUMED_FIELDS)``).
ASSUMED_FIELDS: tuple[str, ...] = tuple(ASSUMED_PLANT)


def assumed_plant(name: str):
    """The chapter parameter of the assumed Table 1 value ``name`` (a key of :data:`ASSUMED_PLANT`).

    Its default is :class:`~balloonlqr.model.params.BalloonParams`'s value, its validator
    :func:`check_table1`.  Declare it as ``I_B: float = assumed_plant("I_B")``.
    """
    meaning, unit = ASSUMED_PLANT[name]
    return param(getattr(BalloonParams, name), meaning, unit=unit, check=check_table1)


def plant_params(P: ChapterParams, own: tuple[str, ...] = ()):
    """The :class:`~balloonlqr.model.params.BalloonParams` of a chapter: its own Table 1 fields, then ``plant``.

    ``own`` names the chapter's parameters that are Table 1 fields (``I_B``, ``k_BD``, ...); the
    same field given again inside ``plant`` is refused.

    Raises
    ------
    ParameterError
        Naming the parameter (or the ``plant`` entry) whose value Table 1 refuses.
    """
    plant = dict(P.plant)
    mine = {k: getattr(P, k) for k in own}
    for key in plant:
        if key in mine:
            raise ParameterError(
                f"plant['{key}'] = {plant[key]!r} conflicts with the notebook parameter {key} = "
                f"{mine[key]!r}: give {key} once, as the parameter {key} (-p {key} VALUE), not also "
                "inside plant")
    try:
        return BalloonParams.from_overrides({**mine, **plant})
    except ValueError as exc:
        text = str(exc)
        for key in mine:
            if f"BalloonParams.{key} " in text:
                raise ParameterError(f"{key} = {mine[key]!r}: {text}") from None
        raise ParameterError(f"plant = {plant!r}: {text}") from None


# -- the LQR weights of the three loops, shared by the chapters that design --------------


def _weight(loop: str, which: int, help: str):
    return param(list(study.weights(loop)[which]), help)


@dataclass(frozen=True)
class WeightParams(ChapterParams):
    """The diagonal LQR weights of the three loops (defaults: :data:`balloonlqr.design.study.WEIGHTS`).

    A chapter that designs controllers derives its ``Params`` from this class, so the six weight
    parameters, their defaults and their meaning are written once.
    """

    mimo_Q_diag: list[float] = _weight("mimo", 0, "MIMO state weights on [E_thetadot, thetaddot, E_psi, "
                                                  "E_psidot, psiddot] (Table 2)")
    mimo_R_diag: list[float] = _weight("mimo", 1, "MIMO control weights on [flywheel, decoupler] (Table 2)")
    siso_Q_diag: list[float] = _weight("siso", 0, "decoupler-only state weights on [E_psi, E_psidot, psiddot] "
                                                  "(Table 2)")
    siso_R_diag: list[float] = _weight("siso", 1, "decoupler-only control weight (Table 2)")
    elevation_Q_diag: list[float] = _weight("elevation", 0, "elevation state weights on [E_phi, E_phidot, "
                                                            "phiddot] (chosen in the Table 2 chapter)")
    elevation_R_diag: list[float] = _weight("elevation", 1, "elevation control weight (chosen in the Table 2 "
                                                            "chapter)")

    @property
    def weights(self) -> dict:
        """``{design loop: (Q_diag, R_diag)}`` for ``"mimo"``, ``"siso"`` and ``"elevation"``."""
        return {loop: (getattr(self, f"{loop}_Q_diag"), getattr(self, f"{loop}_R_diag")) for loop in study.WEIGHTS}
