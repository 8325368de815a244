"""The round-off check's perturbation δ, read from ``$BALLOONLQR_PERTURB``: light, with no side effect.

:mod:`balloonlqr.model.params` applies δ to every default plant value when it is imported (the
round-off check); the command checks the variable with :func:`check_perturbation` before it
imports anything that reads it, so that a bad value is one line, not a traceback.
"""

from __future__ import annotations

import math
import os

__all__ = ["PERTURB_ENV", "MAX_PERTURBATION", "perturbation_from_env", "check_perturbation"]

#: Name of the environment variable of the round-off check (see the module docstring).
PERTURB_ENV = "BALLOONLQR_PERTURB"


def perturbation_from_env() -> float:
    """The relative perturbation δ of the round-off check; 0 when it is not set.

    Raises
    ------
    ValueError
        If ``BALLOONLQR_PERTURB`` is set but is not a finite number with
        ``|δ| < 1e-3`` (a perturbation, not a new parameter set).
    """
    text = os.environ.get(PERTURB_ENV, "").strip()
    if not text:
        return 0.0
    return check_perturbation(text, PERTURB_ENV)


#: Largest relative perturbation the round-off check accepts: a perturbation, not a new parameter set.
MAX_PERTURBATION = 1e-3


def check_perturbation(text: str, name: str) -> float:
    """``text`` as a relative perturbation δ, finite with ``|δ| <`` :data:`MAX_PERTURBATION`.

    Raises
    ------
    ValueError
        Naming ``name`` and the text.
    """
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and abs(value) < MAX_PERTURBATION):
        raise ValueError(f"{name} must be a finite number with |value| < {MAX_PERTURBATION:g}, got {text!r}")
    return value


