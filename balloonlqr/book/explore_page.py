"""The Explore page's interactive figures, drawn with Bokeh when the book is rendered.

The Explore chapter (:mod:`balloonlqr.chapters.explore`) leaves, in its notebook, a place for each
figure (:func:`placeholder`) and writes its grids to ``book/09_explore.json`` and
``book/09_explore_curves.json.gz``; the pointing envelopes come from ``book/06_pointing_accuracy.json``
and ``book/08_pointing_design.json``.  :func:`write_assets` (run by the Sphinx extension
:mod:`balloonlqr.book.sphinx_offline` once the HTML is written) puts BokehJS and one script per figure in
``_static/explore/``: each script stores its figure's precomputed values in
``window.balloonlqrExplore[<figure>]`` and embeds the figure, whose controls (native ``<select>``
elements, reached with Tab and changed with the arrow keys) switch between them.  Nothing is fetched:
the page works from ``file://``.

Why Bokeh: its JavaScript is 1.7 MB (bokeh and its widgets; Plotly's bundle is 4.6 MB), it is
served from the book's own ``_static/``, it needs no require.js under Jupyter Book 1, and its
``Select`` widget is a native ``<select>``, which the keyboard reaches (Plotly's dropdowns and sliders
are drawn in SVG and take no keyboard focus).
"""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np

__all__ = ["ASSET_DIR", "CLASS", "placeholder", "read_curves", "write_assets", "bokeh_files"]

#: The folder of the page's scripts, inside the built HTML.
ASSET_DIR = "_static/explore"

#: The class of a figure's container: a page holding one gets BokehJS.
CLASS = "balloonlqr-explore"

_FIGURES = ("fig6", "fig9", "map", "envelope")


def bokeh_files() -> list[str]:
    """The BokehJS files the page loads, by their names in :data:`ASSET_DIR`."""
    import bokeh
    return [f"bokeh-{bokeh.__version__}.min.js", f"bokeh-widgets-{bokeh.__version__}.min.js"]


def placeholder(figure: str, caption: str) -> str:
    """The HTML the notebook shows for one figure: its container, labelled with its text alternative,
    and the script that draws it (relative to a page in ``book/``; BokehJS is added to the page's head
    by :mod:`balloonlqr.book.sphinx_explore`)."""
    if figure not in _FIGURES:
        raise ValueError(f"figure = {figure!r}: must be one of {_FIGURES}")
    label = caption.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
    return (f'<div class="{CLASS}" id="explore-{figure}" role="figure" aria-label="{label}"></div>'
            f'<script src="../{ASSET_DIR}/{figure}.js"></script>')


def write_assets(book_dir: Path, out_dir: Path) -> list[Path]:
    """Write BokehJS and the four figure scripts into ``out_dir/_static/explore``; returns the files."""
    from bokeh.resources import Resources
    book_dir, target = Path(book_dir), Path(out_dir) / ASSET_DIR
    target.mkdir(parents=True, exist_ok=True)
    written = []
    res = Resources(mode="inline", components=["bokeh", "bokeh-widgets"])
    for name, js in zip(bokeh_files(), res.js_raw):
        (target / name).write_text(js, encoding="utf-8")
        written.append(target / name)
    explore = json.loads((book_dir / "09_explore.json").read_text(encoding="utf-8"))
    curves = read_curves(book_dir / explore["curves_file"])
    pointing = {stem: json.loads((book_dir / f"{stem}.json").read_text(encoding="utf-8"))
                for stem in ("06_pointing_accuracy", "08_pointing_design")}
    from . import explore_figures as ef
    for figure, (state, model) in {"fig6": ef.fig6(explore, curves), "fig9": ef.fig9(explore, curves),
                                   "map": ef.stability_map(explore, curves),
                                   "envelope": ef.envelope(pointing)}.items():
        path = target / f"{figure}.js"
        path.write_text(_script(figure, state, model), encoding="utf-8")
        written.append(path)
    return written


def read_curves(path: Path) -> dict:
    """The Explore chapter's curves file (gzipped JSON)."""
    return json.loads(gzip.decompress(Path(path).read_bytes()).decode("utf-8"))


def _script(figure: str, state: dict, model) -> str:
    """The figure's script: its precomputed values, then the embedded Bokeh document (and, where the state has
    ``aria``, the container's text alternative, known only when the book is rendered)."""
    from bokeh.embed import json_item
    item = json_item(model)
    return ("(function () {\n"
            "  window.balloonlqrExplore = window.balloonlqrExplore || {};\n"
            f"  window.balloonlqrExplore[{json.dumps(figure)}] = {json.dumps(state, separators=(',', ':'))};\n"
            f"  const item = {json.dumps(item, separators=(',', ':'), default=_default)};\n"
            f"  const target = {json.dumps('explore-' + figure)};\n"
            "  const draw = () => {\n"
            f"    const aria = window.balloonlqrExplore[{json.dumps(figure)}].aria;\n"
            "    if (aria) { document.getElementById(target).setAttribute('aria-label', aria); }\n"
            "    Bokeh.embed.embed_item(item, target);\n"
            "  };\n"
            "  // BokehJS is in the page's head, possibly deferred: draw once the document is parsed\n"
            "  if (document.readyState === 'loading') { document.addEventListener('DOMContentLoaded', draw); }\n"
            "  else { draw(); }\n"
            "})();\n")


def _default(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not serialisable: {type(x)}")
