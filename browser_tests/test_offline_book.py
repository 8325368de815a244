"""The built book, read offline in a real browser (headless Debian Chromium, driven by Playwright).

For every HTML page of ``_build/html`` served on localhost: MathJax typesets every equation
(no raw ``$$`` and no untypeset math element left), every image loads, no request leaves
localhost, and the console shows no errors.  As a reader sees it: no paragraph holds raw
Markdown table syntax, every Markdown table that a notebook output emits arrives as an HTML
table, code cells are folded away except the parameters cell, which stays visible, and no
code or output line, unfolded, is wider than the text column.  One full-page screenshot per page
goes to ``_build/screenshots/``.  Run by ``make browser-test`` after ``make book``.
"""

import functools
import http.server
import json
import os
import re
import threading
from pathlib import Path
from urllib.parse import urlparse

import pytest

REPO = Path(__file__).resolve().parents[1]
HTML = REPO / "_build" / "html"
SHOTS = REPO / "_build" / "screenshots"
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
# every page of the book; _static/ holds theme template fragments, not pages
PAGES = sorted(p.relative_to(HTML).as_posix() for p in HTML.rglob("*.html")
               if not p.relative_to(HTML).as_posix().startswith(("_static/", "_sources/"))) if HTML.exists() else []
LOCAL = {"127.0.0.1", "localhost"}
TABLE_RULE = re.compile(r"^\|(?:\s*:?-{3,}:?\s*\|)+\s*$", re.M)


def markdown_tables_in_outputs(page_path):
    """Number of Markdown tables in the text/markdown outputs of the page's executed notebook."""
    nb_path = REPO / page_path.replace(".html", ".ipynb")
    if not nb_path.exists():
        return 0
    nb = json.loads(nb_path.read_text(encoding="utf-8"))
    n = 0
    for cell in nb["cells"]:
        for o in cell.get("outputs", []):
            md = o.get("data", {}).get("text/markdown")
            if md:
                n += len(TABLE_RULE.findall("".join(md)))
    return n


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def server():
    if not (HTML / "index.html").exists():
        pytest.fail("no built book: run `make book` first")
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(_Quiet, directory=str(HTML)))
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    if not Path(CHROMIUM).exists():
        pytest.fail(f"Chromium not found at {CHROMIUM} (install Debian's chromium package)")
    with sync_playwright() as pw:
        b = pw.chromium.launch(
            executable_path=CHROMIUM, headless=True,
            args=["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"])
        yield b
        b.close()


def test_there_are_pages():
    assert "index.html" in PAGES and len(PAGES) >= 5


@pytest.mark.parametrize("page_path", PAGES)
def test_page_reads_offline(server, browser, page_path):
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    external, errors = [], []

    def route(r):
        if urlparse(r.request.url).hostname in LOCAL:
            r.continue_()
        else:
            external.append(r.request.url)
            r.abort()

    context.route("**/*", route)
    page = context.new_page()
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(f"{server}/{page_path}", wait_until="networkidle")
    page.evaluate("async () => { if (window.MathJax && MathJax.startup) { await MathJax.startup.promise; } }")
    page.wait_for_load_state("networkidle")
    untypeset = page.evaluate(
        "() => Array.from(document.querySelectorAll('.math')).filter(e => !e.querySelector('mjx-container')).length")
    # the page's prose and outputs, without code listings (which may contain "$$" legitimately)
    text = page.evaluate("""() => { const b = document.body.cloneNode(true);
        b.querySelectorAll('pre, code, .highlight, .cell_input').forEach(e => e.remove());
        return b.innerText; }""")
    broken = page.evaluate("() => Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)")
    n_math = page.evaluate("() => document.querySelectorAll('mjx-container').length")
    raw_tables = page.evaluate(r"""() => Array.from(document.querySelectorAll('p, li, dd'))
        .map(e => e.innerText).filter(t => /\|\s*:?-{3,}:?\s*\|/.test(t) || /^\s*\|.*\|.*\|\s*$/m.test(t))""")
    n_output_tables = page.evaluate("() => document.querySelectorAll('.cell_output table').length")
    # code a reader sees without a click: only the parameters cell
    visible_code = page.evaluate("""() => Array.from(document.querySelectorAll('div.cell'))
        .filter(c => { const i = c.querySelector('.cell_input');
            return i && !i.closest('details:not([open])') && i.getClientRects().length > 0; })
        .map(c => c.className)""")
    n_code_cells = page.evaluate("() => document.querySelectorAll('div.cell').length")
    # the page as a reader first sees it, folded
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / (page_path.replace("/", "__").removesuffix(".html") + ".png")), full_page=True)
    # unfold everything, then look for lines wider than their box
    page.evaluate("() => document.querySelectorAll('details').forEach(d => { d.open = true; })")
    too_wide = page.evaluate("""() => Array.from(document.querySelectorAll('article pre'))
        .filter(p => p.offsetParent !== null && p.scrollWidth > p.clientWidth + 1)
        .map(p => p.innerText.split('\\n').reduce((a, b) => a.length > b.length ? a : b).slice(0, 80))""")
    # a table wider than the column must scroll inside its container, not be cut off
    too_wide += page.evaluate("""() => Array.from(document.querySelectorAll('article table'))
        .filter(t => t.offsetParent !== null && t.scrollWidth > t.parentElement.clientWidth + 1
                     && !['auto', 'scroll'].includes(getComputedStyle(t.parentElement).overflowX))
        .map(t => 'table: ' + t.innerText.slice(0, 60))""")
    context.close()
    assert external == [], f"requests left localhost: {external}"
    assert errors == [], f"console errors: {errors}"
    assert broken == [], f"images that did not load: {broken}"
    assert untypeset == 0, f"{untypeset} math elements were not typeset by MathJax"
    assert "$$" not in text, "raw $$ left in the page text (outside code)"
    raw_roles = re.findall(r"\{(?:glue|download|ref|doc|numref|eq|math|cite)(?::[a-z]+)?\}", text)
    assert raw_roles == [], f"MyST roles left unparsed in the page text: {raw_roles[:3]}"
    assert raw_tables == [], f"raw Markdown table text in the page: {raw_tables[:3]}"
    assert n_output_tables == markdown_tables_in_outputs(page_path), \
        "a Markdown table of a notebook output did not arrive as an HTML table"
    assert all("tag_parameters" in c or "tag_injected-parameters" in c for c in visible_code), \
        f"code cells shown unfolded: {[c for c in visible_code if 'tag_parameters' not in c]}"
    if n_code_cells:
        assert any("tag_parameters" in c for c in visible_code), "the parameters cell is not visible"
    assert too_wide == [], f"lines wider than the text column: {too_wide[:3]}"
    if page_path == "book/03_lqr_synthesis.html":   # a page known to be full of math
        assert n_math > 50, f"only {n_math} typeset formulas on the Table 2 page: is MathJax loading?"
