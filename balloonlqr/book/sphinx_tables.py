"""A Sphinx extension that lets the book's tables fit their column (issue 30, item 14).

A browser wraps a table cell only at spaces and hyphens, so a cell holding an identifier
(``flight_train_torsion``, ``design_gains_on_motor``, ``friction.STATIC_RATIO_RANGE``, a test's
``path::name``) is as wide as that whole identifier, and a few such columns make the table wider
than the text column.  In every table cell, the long words get a ``<wbr>`` (a break opportunity that
copies as nothing) after each ``_``, ``.``, ``/`` and ``::`` inside them: the word then wraps there
when, and only when, the column is too narrow for it.  Numbers are never split: none gets a
``<wbr>``, and one with a minus inside (``3.132e-04``, ``-6.5839e-01``, where a browser would break
after the hyphen) is kept on one line (``<span class="balloonlqr-nowrap">``).  The rest is CSS
(``_static/balloonlqr.css``): a table of many columns is set in smaller type with tighter cells.
"""

import re

from docutils import nodes
from sphinx.transforms.post_transforms import SphinxPostTransform

__all__ = ["setup", "break_points", "NOWRAP"]

#: Words shorter than this are left alone.
MIN_LENGTH = 10
#: A break after "_", "/" or "::", or after a "." followed by a letter (so never inside a number).
_BREAK = re.compile(r"(?<=_)(?=.)|(?<=/)(?=.)|(?<=::)(?=.)|(?<=\.)(?=[A-Za-z_(])")
_WORD = re.compile(r"\S+")
#: A number with a minus (or hyphen) after its first character: a browser may break after that hyphen.
_HYPHENATED_NUMBER = re.compile(r"(?<![^\s(])[-+−±]?\d[\d.,]*[eE]?[-−]\d+(?:\.\d+)?(?=[,;:)]?(?:\s|$))")
#: The class of a span kept on one line (``_static/balloonlqr.css``).
NOWRAP = "balloonlqr-nowrap"


def break_points(text: str) -> list[str]:
    """``text`` cut where a long word may wrap; ``"".join`` of the result is ``text``."""
    parts, start = [], 0
    for word in _WORD.finditer(text):
        if len(word.group()) < MIN_LENGTH:
            continue
        for cut in _BREAK.finditer(word.group()):
            at = word.start() + cut.start()
            if at > start and at < word.end():
                parts.append(text[start:at])
                start = at
    parts.append(text[start:])
    return parts


class WrapTableWords(SphinxPostTransform):
    """Put a ``<wbr>`` at the break points of the long words of every table cell (HTML output only)."""

    default_priority = 900
    formats = ("html",)

    def run(self, **kwargs) -> None:
        for entry in list(self.document.findall(nodes.entry)):
            for text in list(entry.findall(nodes.Text)):
                if isinstance(text.parent, (nodes.raw, nodes.math, nodes.math_block)):
                    continue
                new = _cell_text(str(text))
                if len(new) > 1 or not isinstance(new[0], nodes.Text):
                    text.parent.replace(text, new)


def _cell_text(text: str) -> list:
    """The nodes of a cell's text: its hyphenated numbers kept whole, its long words with their ``<wbr>``."""
    out, start = [], 0

    def words(chunk: str):
        parts = break_points(chunk)
        out.append(nodes.Text(parts[0]))
        for part in parts[1:]:
            out.extend([nodes.raw("", "<wbr>", format="html"), nodes.Text(part)])

    for m in _HYPHENATED_NUMBER.finditer(text):
        if m.start() > start:
            words(text[start:m.start()])
        out.append(nodes.inline(m.group(), m.group(), classes=[NOWRAP]))
        start = m.end()
    if start < len(text) or not out:
        words(text[start:])
    return [n for n in out if not (isinstance(n, nodes.Text) and not str(n))] or [nodes.Text(text)]


def setup(app):
    """Register the post-transform."""
    app.add_post_transform(WrapTableWords)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
