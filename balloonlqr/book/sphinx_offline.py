"""A small Sphinx extension that keeps the book offline and its pages free of console errors.

Jupyter Book 1 always loads ``sphinx_thebe``, which adds, on every page, an inline script
naming a CDN (unpkg.com) and, through a doubled event hook, declares it twice, a JavaScript
error.  The book has no live-code buttons, so the thebe scripts are dropped.  The theme's
colour mode is also left empty by Jupyter Book's configuration, which its JavaScript reports
as an error; it is set to ``auto``.

Search works from ``file://`` too: Sphinx's index is a script (``searchindex.js``), but for each
result the search page fetches the result's page to show a summary, which a browser refuses on
``file://`` (a CORS error in the console for each result).  There, the page lists the results
without their summaries (:data:`FILE_SEARCH`).
"""

__all__ = ["setup", "FILE_SEARCH"]


#: Run on every page after ``documentation_options.js``: no search summaries on ``file://``.
FILE_SEARCH = ("if (location.protocol === 'file:' && typeof DOCUMENTATION_OPTIONS !== 'undefined') "
               "{ DOCUMENTATION_OPTIONS.SHOW_SEARCH_SUMMARY = false; }")


def _is_thebe(js) -> bool:
    filename = getattr(js, "filename", None) or (js if isinstance(js, str) else "")
    body = getattr(js, "attributes", {}).get("body", "") or ""
    return "THEBE_JS_URL" in body or "sphinx-thebe" in str(filename) or "unpkg.com" in str(filename)


def _page_context(app, pagename, templatename, context, doctree):
    if not context.get("default_mode"):
        context["default_mode"] = "auto"
    scripts = context.get("script_files")
    if scripts:
        context["script_files"] = [js for js in scripts if not _is_thebe(js)]


def setup(app):
    """Register the page-context hook (after the themes' own)."""
    app.connect("html-page-context", _page_context, priority=900)
    app.add_js_file(None, body=FILE_SEARCH)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
