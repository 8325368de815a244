"""The book's API reference cannot vanish silently: its page, its extensions and its toc entry.

Cheap: no book is built.  The build itself (``jupyter-book build . -W -n``) checks the rest.
"""

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("balloonlqr.model", "balloonlqr.design", "balloonlqr.sim", "balloonlqr.studies")
EXTENSIONS = ("sphinx.ext.autodoc", "sphinx.ext.autosummary", "sphinx.ext.viewcode", "sphinx.ext.napoleon",
              "balloonlqr.book.sphinx_api")


def test_the_page_documents_the_four_packages_recursively():
    text = (ROOT / "book" / "api.md").read_text(encoding="utf-8")
    assert ".. autosummary::" in text and ":toctree: _generated" in text and ":recursive:" in text
    for package in PACKAGES:
        assert f"   {package}\n" in text, package


def test_the_book_loads_the_extensions_and_lists_the_page():
    sphinx = yaml.safe_load((ROOT / "_config.yml").read_text(encoding="utf-8"))["sphinx"]
    assert set(EXTENSIONS) <= set(sphinx["extra_extensions"])
    assert sphinx["config"]["autosummary_generate"] is True
    assert sphinx["config"]["intersphinx_mapping"] == {}
    assert "- file: book/api\n" in (ROOT / "_toc.yml").read_text(encoding="utf-8")
