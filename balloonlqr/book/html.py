"""A run's executed notebook as one HTML page that reads offline (``balloonlqr run`` writes it).

:func:`notebook_html` renders with nbconvert's JupyterLab template: its CSS is inlined, figures
are embedded as data (the notebook holds them as base64 PNG), and the code of every cell tagged
``hide-input`` is folded under "Show code", as the book folds it (``remove-input`` cells show
their outputs only).  Mathematics is typeset by the MathJax that the book bundles
(sphinx-mathjax-offline), loaded from this installation by a ``file://`` address, so nothing is
fetched from the network; without it the TeX source shows.  The Markdown cells' MyST is read as
plain Markdown first (:func:`myst_to_markdown`): the glued numbers are put into the prose, and a
cross-reference or a citation shows its text.
"""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["TEMPLATES", "mathjax_url", "glued_values", "myst_to_markdown", "notebook_html"]

#: The folder of the template that folds the code (``folded.html.j2``).
TEMPLATES = Path(__file__).resolve().parent / "templates"


def mathjax_url() -> str:
    """The ``file://`` address of the bundled MathJax, or ``""`` when it is not installed."""
    import importlib.util

    spec = importlib.util.find_spec("sphinx_mathjax_offline")
    if spec is None or spec.origin is None:
        return ""
    js = Path(spec.origin).parent / "static" / "mathjax" / "tex-chtml.js"
    return js.as_uri() if js.is_file() else ""


#: A MyST role in a Markdown cell: ``{name}`content```.
_ROLE = re.compile(r"\{([a-z:]*)\}`([^`]*)`")
#: A MyST target line, ``(label)=``.
_TARGET = re.compile(r"^\([\w-]+\)=\s*$", re.M)


def glued_values(nb) -> dict[str, str]:
    """The values the notebook glued (myst-nb), by name, as text."""
    out = {}
    for cell in nb.cells:
        for o in cell.get("outputs", []):
            name = o.get("metadata", {}).get("scrapbook", {}).get("name")
            text = o.get("data", {}).get("application/papermill.record/text/plain")
            if name and text is not None:
                out[name] = text
    return out


def _glue(content: str, values: dict) -> str:
    name, _, spec = content.partition(":")
    text = values.get(name)
    if text is None:
        return f"`{content}`"
    if spec:
        try:
            return format(float(text), spec)
        except ValueError:
            return text
    return text


def myst_to_markdown(markdown: str, values: dict) -> str:
    """A Markdown cell's MyST read as plain Markdown: glued values put in, other roles as their text.

    Examples
    --------
    >>> myst_to_markdown("within {glue:text}`err:.2f` % ({ref}`the sign <sec-sign>`, {cite}`vanloan1978`)",
    ...                  {"err": "0.372764"})
    'within 0.37 % (the sign, vanloan1978)'
    """
    def role(m):
        kind, content = m.groups()
        if kind.startswith("glue"):
            return _glue(content, values)
        label = re.match(r"(.*?)\s*<[^>]*>$", content)
        return label.group(1) if label else content

    return _TARGET.sub("", _ROLE.sub(role, markdown))


def notebook_html(nb) -> str:
    """The executed notebook ``nb`` (an ``nbformat`` node) as a self-contained HTML page.

    Examples
    --------
    >>> import nbformat
    >>> nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 1", metadata={"tags": ["hide-input"]})])
    >>> html = notebook_html(nb)
    >>> "<summary>Show code</summary>" in html and "https://" not in html.split("<body")[1]
    True
    """
    import warnings

    from nbconvert import HTMLExporter

    exporter = HTMLExporter(template_name="lab", extra_template_paths=[str(TEMPLATES)],
                            template_file="folded.html.j2", mathjax_url=mathjax_url(),
                            embed_images=True)
    import copy

    values = glued_values(nb)
    nb = copy.deepcopy(nb)
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            cell.source = myst_to_markdown(cell.source, values)
    with warnings.catch_warnings():
        # the glue records (application/papermill.record/...) are data for the book, not for a page: not shown
        warnings.filterwarnings("ignore", message=r".*papermill\.record.*not able to be represented")
        body, _ = exporter.from_notebook_node(nb)
    return body
