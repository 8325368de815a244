"""A small Sphinx extension that keeps the book offline and its pages free of console errors.

Jupyter Book 1 always loads ``sphinx_thebe``, which adds, on every page, an inline script
naming a CDN (unpkg.com) and, through a doubled event hook, declares it twice, a JavaScript
error.  The book has no live-code buttons, so the thebe scripts are dropped.  The theme's
colour mode is also left empty by Jupyter Book's configuration, which its JavaScript reports
as an error; it is set to ``auto``.
"""

__all__ = ["setup"]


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
    return {"parallel_read_safe": True, "parallel_write_safe": True}
