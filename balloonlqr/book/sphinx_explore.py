"""A Sphinx extension that draws the Explore page's figures once the HTML is written.

A page that holds an Explore figure gets BokehJS in its head; after a successful HTML build the
extension runs :func:`balloonlqr.book.explore_page.write_assets`: BokehJS and
one script per figure go into ``_static/explore/`` of the output, from the committed results files in
``book/``.  The notebooks are not executed here (papermill executes, the book only renders).
"""

from pathlib import Path

__all__ = ["setup"]


def _build_finished(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    from .explore_page import write_assets
    write_assets(Path(app.srcdir) / "book", Path(app.outdir))


def _page_context(app, pagename, templatename, context, doctree):
    """A page that holds an Explore figure loads BokehJS from ``_static/explore/``."""
    from .explore_page import ASSET_DIR, CLASS, bokeh_files
    if CLASS in (context.get("body") or "") and "script_files" in context:
        context["script_files"] = [*context["script_files"], *(f"{ASSET_DIR}/{name}" for name in bokeh_files())]


def setup(app):
    """Register the page-context and build-finished hooks."""
    app.connect("html-page-context", _page_context, priority=950)
    app.connect("build-finished", _build_finished)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
