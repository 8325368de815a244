"""The landing page's at-a-glance view, generated from the committed chapters."""

import json
from pathlib import Path

import pytest

from balloonlqr.book import bookpages

BOOK = Path(__file__).resolve().parents[1] / "book"


def test_scoreboard_counts_the_summary():
    summary = json.loads((BOOK / "00_summary.json").read_text(encoding="utf-8"))
    text = bookpages.scoreboard(summary)
    c = summary["counts"]
    assert f"| {sum(c.values())} | {c['matched']} | {c['differs']} | {c['not checkable']} |" in text
    n_differ = sum(x["verdict"].startswith("differs") for x in summary["claims"])
    assert text.count("\n* ") == n_differ


@pytest.mark.parametrize("tag", [t for t, _, _ in bookpages.LANDING_FIGURES])
def test_landing_figures_are_found(tag):
    assert bookpages.tagged_figure(BOOK, tag)[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_missing_figure_is_named(tmp_path):
    with pytest.raises(LookupError, match="expected one cell tagged 'fig-6' in .*, found 0"):
        bookpages.tagged_figure(tmp_path, "fig-6")


def test_write_at_a_glance(tmp_path):
    for f in ["00_summary.json", *(p.name for p in BOOK.glob("[0-9][0-9]_*.ipynb"))]:
        (tmp_path / f).write_bytes((BOOK / f).read_bytes())
    page = bookpages.write_at_a_glance(tmp_path)
    text = page.read_text(encoding="utf-8")
    assert "```{figure} _generated/fig6.png" in text and "```{figure} _generated/fig9.png" in text
    assert (tmp_path / "_generated" / "fig6.png").stat().st_size > 10000


def test_environment_record_names_the_packages_and_the_lock():
    env = bookpages.environment_record()
    assert list(env["versions"]) == list(bookpages.PACKAGES)
    assert env["python"].startswith("3.") and len(env["environment_lock_sha256"]) == 64
