"""The validators of the Explore page's grid parameters: each takes ``(name, value)``, returns the value
(as a list) and raises a :class:`ValueError` naming the parameter when it refuses it."""

from __future__ import annotations

from ...model.params import BalloonParams
from .grids import check_scales

__all__ = ["subset", "variations", "grid_scales"]


def subset(choices):
    """A validator of a list of distinct values among ``choices``.

    >>> subset(("a", "b"))("x", ["b"])
    ['b']
    """
    def check(name, value):
        v = list(value) if isinstance(value, (list, tuple)) else None
        if not v or any(x not in choices for x in v) or len(set(v)) != len(v):
            raise ValueError(f"{name} = {value!r}: must be a list of distinct values among {list(choices)}")
        return v
    return check


def variations(parameter: str):
    """A validator of 1 to 9 distinct relative changes of ``parameter`` (``"friction"`` or ``"motor_constant"``),
    among them 0, each one that :meth:`BalloonParams.varied` accepts (the singular-value chapter's check)."""
    one = BalloonParams()

    def check(name, value):
        v = list(value) if isinstance(value, (list, tuple)) else None
        if not v or len(v) > 9 or 0.0 not in v or len(set(v)) != len(v):
            raise ValueError(f"{name} = {value!r}: must be 1 to 9 distinct relative changes, among them 0 (nominal)")
        for x in v:
            try:
                one.varied(**{parameter: x})
            except ValueError as exc:
                raise ValueError(f"{name} = {value!r}: {x!r}: {exc}") from None
        return v
    return check


def grid_scales(name, value):
    """Two to nine scales (:func:`~balloonlqr.studies.explore.grids.check_scales`): the Fig. 6 grid is their
    square."""
    v = check_scales(name, value)
    if len(v) > 9:
        raise ValueError(f"{name} = {value!r}: at most 9 scales (the grid is their square)")
    return v
