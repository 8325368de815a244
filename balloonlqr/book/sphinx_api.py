"""A small Sphinx extension that lets the API reference's generated pages live in a Jupyter Book.

The API reference (``book/api.md``) has autosummary write one page per module of
``balloonlqr.model``, ``design``, ``sim`` and ``studies`` into ``book/_generated/`` at every build,
and list them in its own (hidden) toctree.  Two parts of Jupyter Book's table of contents
(sphinx-external-toc) do not expect pages that are not named in ``_toc.yml``:

* ``only_build_toc_files`` excludes every source file that ``_toc.yml`` does not name, and it makes
  that list when the configuration is read, before autosummary runs.  In a fresh checkout the
  pages do not exist yet; on every later build they do, and they would be excluded.  The pages of
  modules that exist are therefore taken back out of ``exclude_patterns``; a page left behind by a
  module since removed stays excluded.
* It warns about every toctree in a page ("toctree directive not expected with external-toc").
  Autosummary's toctree is the one way it records the pages it generates; it is hidden from that
  check, and only it: a hand-written toctree is still reported.

The page lists every module of the four packages with the directive ``balloonlqr-modules``
(one autosummary table per package, its modules found as autosummary finds them), so that a
module added to a package appears there without an edit.

Three more things make the docstrings read in the reference as they do in the code:

* A package that re-exports a function under its submodule's name (``from .setup import setup``)
  hides the submodule from autosummary, which would document the function in the submodule's
  place.  A name that is a module in ``sys.modules`` is taken as that module.
* A docstring names what its module imports as the module sees it (``:class:`Model``` in
  ``sim.stickslip``, defined in ``sim.stickslip_model``).  Such a reference is resolved to the
  object's documented home, found by identity; what is not documented stays unresolved.
* Autosummary's one-line summaries end at the first period and space unless it ends a "well-known
  abbreviation"; the paper's ("Eqs. (1)-(31)", "Sec. V", "Fig. 6") are added to them.
* Napoleon reads the first line of a constant's or property's docstring as ``type: text``; here
  those docstrings are prose ("Criterion of the check ...: the largest angle ..."), so they are
  left as written.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import pkgutil
import sys
from pathlib import PurePosixPath

from docutils import nodes
from docutils.statemachine import StringList

from sphinx.ext import autosummary
from sphinx.ext.autosummary import autosummary_toc
from sphinx.transforms import SphinxTransform
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

__all__ = ["ABBREVIATIONS", "GENERATED", "package_modules", "setup"]

#: Where ``book/api.md``'s autosummary writes its pages (``:toctree: _generated``), git-ignored.
GENERATED = "book/_generated"


def _module_exists(name: str) -> bool:
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def _keep_generated_pages(app, config) -> None:
    kept = []
    for pattern in config.exclude_patterns:
        path = PurePosixPath(pattern)
        if path.parent.as_posix() == GENERATED and path.suffix == ".rst" and _module_exists(path.stem):
            continue
        kept.append(pattern)
    config.exclude_patterns = kept


class _ParkAutosummaryToctrees(SphinxTransform):
    """Detach autosummary's toctrees just before sphinx-external-toc looks for toctrees (priority 100)."""

    default_priority = 99

    def apply(self, **kwargs) -> None:
        for node in self.document.findall(autosummary_toc):
            node.balloonlqr_parked = list(node.children)
            node.clear()


class _RestoreAutosummaryToctrees(SphinxTransform):
    """Put them back once it has looked."""

    default_priority = 101

    def apply(self, **kwargs) -> None:
        for node in self.document.findall(autosummary_toc):
            parked = getattr(node, "balloonlqr_parked", None)
            if parked is not None:
                node.extend(parked)
                del node.balloonlqr_parked


def package_modules(package: str) -> list[str]:
    """``package`` and all its public modules, recursively, in the order autosummary pages them."""
    root = importlib.import_module(package)
    found = [m.name for m in pkgutil.walk_packages(root.__path__, package + ".")]
    return [package] + sorted(n for n in found if not any(p.startswith("_") for p in n.split(".")))


class ModuleTables(SphinxDirective):
    """``.. balloonlqr-modules:: PACKAGE ...``: for each package, a table of all its modules."""

    required_arguments = 1
    final_argument_whitespace = True

    def run(self):
        lines = []
        for package in self.arguments[0].split():
            lines += [f".. rubric:: {package}", "", ".. autosummary::", ""]
            lines += [f"   {name}" for name in package_modules(package)] + [""]
        content = StringList(lines, source=self.get_source_info()[0])
        node = nodes.container()
        nested_parse_with_titles(self.state, content, node)
        return node.children


#: The paper's abbreviations, which do not end a summary's first sentence.
ABBREVIATIONS = ("Eq.", "Eqs.", "Sec.", "Secs.", "Fig.", "Figs.")

_import_by_name = autosummary._import_by_name


def _modules_first(name, *args, **kwargs):
    obj, parent, modname = _import_by_name(name, *args, **kwargs)
    module = sys.modules.get(name)
    if inspect.ismodule(module) and obj is not module:
        return module, None, name
    return obj, parent, modname


def _python_object(dotted: str):
    """The object ``dotted`` names, through the longest prefix that is an imported module."""
    parts = dotted.split(".")
    for j in range(len(parts), 0, -1):
        obj = sys.modules.get(".".join(parts[:j]))
        if obj is None:
            continue
        try:
            for part in parts[j:]:
                obj = getattr(obj, part)
        except AttributeError:
            return None
        return obj
    return None


def _resolve_imported(app, env, node, contnode):
    if node.get("refdomain") != "py" or not node.get("reftarget"):
        return None
    target = node["reftarget"]
    context = [node.get("py:module"), node.get("py:class")]
    obj = None
    for prefix in (".".join(filter(None, context)), context[0] or "", ""):
        obj = _python_object(f"{prefix}.{target}" if prefix else target)
        if obj is not None:
            break
    if obj is None:
        return None
    last = target.rpartition(".")[2]
    domain = env.get_domain("py")
    homes = [name for name in domain.objects
             if (name == last or name.endswith("." + last)) and _python_object(name) is obj]
    if len(homes) != 1:
        return None
    for role in (node["reftype"], "obj"):
        found = domain.resolve_xref(env, node["refdoc"], app.builder, role, homes[0], node, contnode)
        if found is not None:
            return found
    return None


_VERBATIM = ("attribute", "data", "property")


def _keep_verbatim(app, what, name, obj, options, lines) -> None:
    if what in _VERBATIM:
        _kept[name] = list(lines)


def _restore_verbatim(app, what, name, obj, options, lines) -> None:
    kept = _kept.pop(name, None)
    if what in _VERBATIM and kept is not None:
        lines[:] = kept


_kept: dict[str, list[str]] = {}


def setup(app):
    """Register the hooks; sphinx-external-toc's own configuration hook runs at priority 900."""
    app.setup_extension("sphinx.ext.autosummary")
    app.setup_extension("sphinx.ext.napoleon")
    autosummary._import_by_name = _modules_first
    autosummary.WELL_KNOWN_ABBREVIATIONS = tuple(dict.fromkeys(autosummary.WELL_KNOWN_ABBREVIATIONS + ABBREVIATIONS))
    app.connect("config-inited", _keep_generated_pages, priority=950)
    app.add_transform(_ParkAutosummaryToctrees)
    app.add_transform(_RestoreAutosummaryToctrees)
    # napoleon rewrites docstrings at the default priority (500): before it, and after it.
    app.connect("autodoc-process-docstring", _keep_verbatim, priority=400)
    app.connect("autodoc-process-docstring", _restore_verbatim, priority=600)
    app.connect("missing-reference", _resolve_imported)
    app.add_directive("balloonlqr-modules", ModuleTables)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
