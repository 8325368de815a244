"""What a chapter's run may cost, and the checks before a run that keep it within bounds.

A run of a chapter gets about one hour and 8 GiB of this class of machine (2 cores shared with
other work, 24 GiB).  Each chapter with size parameters (frequency counts, sample counts, run
lengths) has a cost model in :mod:`balloonlqr.limits.costs`: one core's CPU seconds and the
peak bytes of the run, from constants measured with small runs.  :class:`Sizes` derives from it
the bound of each size parameter (the largest value whose run, with the other parameters at
their defaults, stays within :data:`CPU_SECONDS` and :data:`PEAK_BYTES`), states it in
``balloonlqr list``, and refuses a value above it, or several changed sizes that together exceed
the budget, with the estimate in the message.

The same module holds the other bounds a chapter states before it runs: the step command
(:func:`check_command`) and the sample interval against the closed loop's speed
(:func:`check_sample_rule`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

__all__ = ["CPU_SECONDS", "PEAK_BYTES", "MACHINE", "Estimate", "Size", "Sizes", "duration_text", "bytes_text",
           "COMMAND_MAX_DEG", "check_command", "DT_RULE", "check_sample_rule", "check_design_models", "DT_NOTE",
           "COMMAND_NOTE",
           "SEED_NOTE", "check_count"]

#: A run's budget of CPU time, one core's seconds: half of the hour, since the two cores are shared
#: (wall time ran 1 to 2.5 times the CPU time while the costs were measured).
CPU_SECONDS = 1800.0
#: A run's budget of memory (peak resident bytes): a third of the machine's 24 GiB.
PEAK_BYTES = 8 * 2**30
#: The class of machine the bounds are set for.
MACHINE = "2 cores, 24 GiB"
_BUDGET = f"30 min of one core (about 1 h of wall time on the shared cores) and 8 GiB, on {MACHINE}"


def _two_digits(x: float) -> str:
    """``x`` to two significant digits, without an exponent: 0.57, 46, 590, 59000."""
    return f"{float(f'{x:.2g}'):f}".rstrip("0").rstrip(".")


def duration_text(seconds: float) -> str:
    """``seconds`` of CPU time, rounded for a message: "40 s", "12 min", "3.5 h", "590 h"."""
    if seconds < 120:
        return f"{_two_digits(seconds)} s"
    if seconds < 7200:
        return f"{_two_digits(seconds / 60)} min"
    return f"{_two_digits(seconds / 3600)} h"


def bytes_text(n: float) -> str:
    """``n`` bytes, rounded for a message: "300 MiB", "3.3 GiB", "520 GiB", "4700 TiB"."""
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= scale:
            return f"{_two_digits(n / scale)} {unit}"
    return f"{_two_digits(max(n, 0) / 2**20)} MiB"


@dataclass(frozen=True)
class Estimate:
    """What a run would take on this machine: one core's CPU seconds and its peak bytes.

    ``cluster``: the samples run on a Dask cluster, so only the memory of this machine (the
    client's, which gathers the results) counts here.
    """

    seconds: float
    bytes: float
    cluster: bool = False

    @property
    def within(self) -> bool:
        """Whether the run stays within :data:`CPU_SECONDS` (unless on a cluster) and :data:`PEAK_BYTES`."""
        return (self.cluster or self.seconds <= CPU_SECONDS) and self.bytes <= PEAK_BYTES

    def __str__(self) -> str:
        if self.cluster:
            return f"about {bytes_text(self.bytes)} on this machine, which gathers the cluster's results"
        return f"about {duration_text(self.seconds)} of one core and {bytes_text(self.bytes)}"


@dataclass(frozen=True)
class Size:
    """A size parameter: the field ``name``, or the entry ``index`` of a list field (``[start, stop, points]``: 2).

    ``unit`` follows the bound in messages ("s"); ``powers_of_two`` rounds the bound down to one.
    """

    name: str
    unit: str = ""
    index: int | None = None
    powers_of_two: bool = False

    @property
    def label(self) -> str:
        return self.name if self.index is None else f"{self.name}[{self.index}]"

    def get(self, P) -> float:
        value = getattr(P, self.name)
        return value if self.index is None else value[self.index]

    def put(self, P, value):
        """``P`` with this size set to ``value`` (no checks: for the estimate only)."""
        if self.index is not None:
            entries = list(getattr(P, self.name))
            entries[self.index] = value
            value = entries
        return dataclasses.replace(P, **{self.name: value})

    def shown(self, value) -> str:
        """``value`` with the unit, without an exponent when it is a whole number (5000000, 30000 s)."""
        text = str(int(value)) if float(value).is_integer() else f"{value:g}"
        return text + (f" {self.unit}" if self.unit else "")


def _round_down(x: float, integer: bool, powers_of_two: bool) -> float:
    """``x`` rounded down to one significant digit (two when the first is 1), or to a power of 2."""
    if powers_of_two:
        return 2 ** math.floor(math.log2(x))
    k = math.floor(math.log10(x))
    if x / 10**k < 2:
        k -= 1
    step = 10.0**k
    out = math.floor(x / step + 1e-9) * step
    return int(round(out)) if integer else float(f"{out:.12g}")


class Sizes:
    """A chapter's size parameters and its cost model: their bounds, their notes, their check.

    Parameters
    ----------
    estimate : callable
        ``estimate(P) -> Estimate`` for a chapter's ``Params`` (pure arithmetic, no run).
    sizes : tuple of Size
        The parameters with an upper bound, in the order they are checked.
    costs : tuple of str
        Further parameters the estimate depends on (``dt``, ``substeps``, ...): named, when
        changed, in a refusal of several sizes together.
    keep : tuple of str
        Parameters whose value a bound takes from the run rather than from the defaults
        (the Monte Carlo scheduler: a cluster's bounds are higher).
    contexts : tuple of (str, dict)
        The settings of ``keep`` under which ``balloonlqr list`` states the bounds, each with its label.
    """

    def __init__(self, estimate: Callable[[Any], Estimate], sizes: tuple[Size, ...], *, costs: tuple[str, ...] = (),
                 keep: tuple[str, ...] = (), contexts: tuple[tuple[str, Mapping], ...] = (("", {}),)):
        self.estimate, self.sizes, self.costs, self.keep, self.contexts = estimate, sizes, costs, keep, contexts

    def _size(self, label: str) -> Size:
        return next(s for s in self.sizes if s.label == label)

    def bound(self, cls, size: Size, context: Mapping = ()) -> float | None:
        """The largest value of ``size`` whose run stays within the budget, the other parameters at their
        defaults but for ``context``; None if no value up to 1e15 exceeds it."""
        base = dataclasses.replace(cls(), **dict(context))
        integer = isinstance(size.get(base), int)
        within = lambda v: self.estimate(size.put(base, int(v) if integer else v)).within    # noqa: E731
        lo = size.get(base)
        if not within(lo):
            return lo
        hi = max(2.0 * lo, 1.0)
        while within(hi):
            if hi > 1e15:
                return None
            lo, hi = hi, 4 * hi
        for _ in range(200):
            mid = (lo + hi) / 2
            if hi - lo <= (1 if integer else 1e-6 * hi):
                break
            lo, hi = (mid, hi) if within(mid) else (lo, mid)
        return _round_down(lo, integer, size.powers_of_two)

    def note(self, label: str) -> Callable[[type], str]:
        """The bound of ``label`` as ``balloonlqr list`` states it, for each of :attr:`contexts`."""
        def text(cls) -> str:
            size = self._size(label)
            where_of: dict = {}
            for where, context in self.contexts:
                b = self.bound(cls, size, context)
                if b is not None:
                    where_of.setdefault(b, []).append(where)
            parts = []
            for b, wheres in where_of.items():
                where = " or ".join(w for w in wheres if w)
                parts.append(size.shown(b) + (f" {where}" if where else ""))
            return (f"at most {', '.join(parts)} (a run within 1 h and 8 GiB on {MACHINE}, the other parameters "
                    "at their defaults)" if parts else "")
        return text

    def check(self, P) -> None:
        """Refuse a size above its bound, then several changed sizes whose run together exceeds the budget.

        Raises
        ------
        ValueError
            ``name = value: above the bound B (this run would need about ...)``, or naming each changed
            size and cost parameter with the estimate.
        """
        cls, estimate = type(P), self.estimate(P)
        context = {k: getattr(P, k) for k in self.keep}
        defaults = cls()
        under = ", ".join(f"{k} = {v!r}" for k, v in context.items() if v != getattr(defaults, k))
        budget = "8 GiB of this machine's memory" if estimate.cluster else _BUDGET
        bounds = {}
        for size in self.sizes:
            b = bounds[size.label] = self.bound(cls, size, context)
            if b is not None and size.get(P) > b:
                head = f"{size.name} = {getattr(P, size.name)!r}:" + (
                    "" if size.index is None else f" {size.shown(size.get(P))},")
                raise ValueError(
                    f"{head} above the bound {size.shown(b)}{' with ' + under if under else ''} (this run would "
                    f"need {estimate}; the bound keeps a run with the other parameters at their defaults under "
                    f"{budget})")
        if estimate.within:
            return
        changed = [n for n in dict.fromkeys([s.name for s in self.sizes] + list(self.costs))
                   if getattr(P, n) != getattr(defaults, n)] or [n for n in P.names()
                                                                 if getattr(P, n) != getattr(defaults, n)]
        own = ", ".join(f"{label} <= {self._size(label).shown(b)}" for label, b in bounds.items() if b is not None)
        raise ValueError(
            f"{', '.join(f'{n} = {getattr(P, n)!r}' for n in changed)}: together they would need {estimate}, "
            f"beyond a run's budget of {budget}; each size's own bound ({own}) holds with the other "
            "parameters at their defaults")


# -- the step command ---------------------------------------------------------------------

#: Largest step command, deg: the azimuth sensor and the elevation encoder read 16 bits over 360°
#: (:data:`balloonlqr.studies.pointing.CONFIG_NOTES`), so a step beyond ±180° is read the short way round.
#: Within it the suspension twists by at most about 0.12 × the step (22° for 180°, measured on the
#: nominal steps), where the sine springs of Eqs. (1)-(2) are within 2.5 % of the linear design's.
COMMAND_MAX_DEG = 180.0


def check_command(name: str, value) -> float:
    """A step command, deg: nonzero, finite, and within ±:data:`COMMAND_MAX_DEG`.

    Raises
    ------
    ValueError
        ``name = value: why``.

    Examples
    --------
    >>> check_command("command_deg", 10)
    10.0
    >>> check_command("command_deg", 1e6)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: command_deg = 1000000.0: the step leaves the model's validity: at most ±180 deg, ...
    """
    from ..sim.metrics import check_step

    value = check_step(name, value)
    if abs(value) > COMMAND_MAX_DEG:
        raise ValueError(
            f"{name} = {value!r}: the step leaves the model's validity: at most ±{COMMAND_MAX_DEG:g} deg, since the "
            "azimuth sensor and the elevation encoder read 16 bits over 360° (a larger step is read the short way "
            "round), and beyond it the suspension's twist (about 0.12 × the step) leaves the small angles of "
            "the linear design (Eqs. (38)-(40))")
    return value


# -- the sample interval against the closed loop --------------------------------------------

#: Largest ``dt · |λ|max`` accepted, with ``|λ|max`` the fastest eigenvalue of a loop's continuous
#: closed loop (motor-free design model with the continuous LQR gain): at least 4π ≈ 12.6 samples per
#: period of the fastest closed-loop mode.  The paper's dt = 0.1 s gives 0.11 (the elevation loop,
#: |λ|max = 1.14 rad/s), 0.036 (MIMO) and 0.009 (decoupler-only).
DT_RULE = 0.5


def check_sample_rule(params, weights: Mapping[str, tuple], dt: float, name: str = "dt") -> None:
    """Refuse a sample interval too long for the fastest continuous closed-loop mode of any loop.

    The rule: ``dt · |λ|max <=`` :data:`DT_RULE` for each loop of ``weights``, where ``λ`` are the
    eigenvalues of ``A - BK`` of the continuous design (Eqs. (41)-(43)).  Beyond it the sampled
    design no longer approximates the continuous one it is compared with (at dt = 100 s the
    discrete gains differ from Table 2's by about 99 %).

    Raises
    ------
    ValueError
        ``dt = value: dt·|λ|max = ... for the ... loop ...``, with the largest interval the rule allows.
    """
    import numpy as np

    from ..design import synthesis
    from ..model.design_models import design_model

    worst = None
    for loop, (Q, R) in weights.items():
        _, _, E = synthesis.lqr(design_model(loop, params, motor=False), Q, R)
        lam = float(np.max(np.abs(E)))
        if worst is None or lam > worst[1]:
            worst = (loop, lam)
    loop, lam = worst
    if dt * lam > DT_RULE:
        raise ValueError(
            f"{name} = {dt!r}: too long for the closed loop: dt·|λ|max = {dt * lam:.3g} for the "
            f"{synthesis.LOOP_NAMES[loop]} loop (|λ|max = {lam:.3g} rad/s, its continuous closed loop), above "
            f"the bound {DT_RULE:g} (at least {2 * math.pi / DT_RULE:.3g} samples per period of the fastest mode); "
            f"use dt <= {DT_RULE / lam:.3g} s (Table 2: 0.1 s)")


def check_design_models(params, plant, weights: Mapping[str, tuple], *, motor=(True, False)) -> None:
    """Refuse a plant on which a design model of ``weights``'s loops has no LQR design (a plant far from
    Table 1's can lose one: R_D × 1000 leaves the 7-state MIMO model uncontrollable).

    Raises
    ------
    ValueError
        ``plant = {...}: the ... design model (with motor states) has no LQR design ...``.
    """
    from ..design import synthesis
    from ..model.design_models import design_model

    for loop, (Q, R) in weights.items():
        for m in motor:
            try:
                synthesis.padded_lqr(design_model(loop, params, motor=m), Q, R)
            except ValueError as exc:
                raise ValueError(f"plant = {dict(plant)!r}: the {synthesis.LOOP_NAMES[loop]} design model "
                                 f"({'with' if m else 'without'} motor states) has no LQR design with its "
                                 f"weights: {exc}") from None


#: What ``balloonlqr list`` says of every sample interval and every step command.
DT_NOTE = (f"dt·|λ|max of each loop's continuous closed loop at most {DT_RULE:g} (0.11 at Table 2's 0.1 s, "
           "the elevation loop's)")
COMMAND_NOTE = f"nonzero, within ±{COMMAND_MAX_DEG:g} deg (the sensors' range, and the linear design's small twists)"
#: What ``balloonlqr list`` says of every seed parameter: the one seed rule.
SEED_NOTE = "an integer from 0 to 2**63 - 1 (balloonlqr.studies.pointing.check_seed, the rule of every seed)"


def check_count(low: int, high: int, what: str = ""):
    """The validator of an integer parameter from ``low`` to ``high`` (its type is the annotation's, checked
    before), whose refusal says what it counts."""
    def check(name, value):
        if not low <= value <= high:
            raise ValueError(f"{name} = {value!r}: must be an integer from {low} to {high}"
                             + (f" ({what})" if what else ""))
    return check
