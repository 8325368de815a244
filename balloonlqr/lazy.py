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

__all__ = ["module", "skip_unused"]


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


#: Modules that a library imports for a feature this project never uses, at a cost of seconds; the
#: package marks them absent when it is imported (``balloonlqr/__init__.py``).
#: jsonschema (which nbformat, and so myst-nb's ``glue`` and every command, imports) imports
#: ``rfc3987_syntax`` for its "iri" formats, and that module builds some 35 Earley parsers when
#: imported: about 2 s of each command's start and of each kernel's first ``glue`` (jsonschema
#: issue #1428).  No notebook schema names a format, and nbformat checks none.
UNUSED = ("rfc3987_syntax",)


def skip_unused() -> None:
    """Make each module of :data:`UNUSED` absent (its import raises ImportError, which its importer expects),
    unless it is imported already.

    Examples
    --------
    >>> skip_unused()
    >>> all(name in sys.modules for name in UNUSED)
    True
    """
    for name in UNUSED:
        sys.modules.setdefault(name, None)
