"""Heavy libraries loaded when first used, so that a refused value does not wait for them.

``balloonlqr run`` checks every value against the chapter's ``Params`` before anything runs, and
``Params`` lives in the chapter's module, which imports the numerics it calls.  The libraries
that only a computation or a figure needs (python-control, Matplotlib, pandas) are therefore
bound with :func:`module`: the name is there at import, the library is executed at the first
attribute read.  A refusal of a name, a type or a range reads none of them.
"""

from __future__ import annotations

import importlib.util
import sys
from types import ModuleType

__all__ = ["module"]


def module(name: str) -> ModuleType:
    """``name`` (e.g. ``"control"``, ``"matplotlib.pyplot"``), executed when one of its attributes is first read.

    The module is registered in ``sys.modules`` as Python's :class:`importlib.util.LazyLoader`
    makes it, and a submodule is set on its package as the import system sets it, so that a later
    ``import name`` or ``package.submodule`` anywhere gets the same module; one already imported
    is returned as it is.

    Examples
    --------
    >>> m = module("json")
    >>> m.dumps([1])
    '[1]'
    """
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    if spec is None or spec.loader is None:
        raise ImportError(f"no module named {name!r}")
    loader = importlib.util.LazyLoader(spec.loader)
    spec.loader = loader
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    loader.exec_module(mod)
    parent, _, child = name.rpartition(".")
    if parent:                        # as the import system does: ``matplotlib.pyplot`` is an attribute too
        setattr(sys.modules[parent], child, mod)
    return mod
