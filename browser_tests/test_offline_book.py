"""The built book, read offline in a real browser (headless Debian Chromium, driven by Playwright).

For every HTML page of ``_build/html`` served on localhost: MathJax typesets every equation
(no raw ``$$`` and no untypeset math element left), every image loads, no request leaves
localhost, and the console shows no errors.  As a reader sees it: no paragraph holds raw
Markdown table syntax, every Markdown table that a notebook output emits arrives as an HTML
table, code cells are folded away except the parameters cell, which stays visible, and no
code or output line, unfolded, is wider than the text column.  One full-page screenshot per page
goes to ``_build/screenshots/``.  Run by ``make browser-test`` after ``make book``.

Issue 30: no table is wider than its column at 1280 px, and at 800 px a wider one scrolls inside its
own container; no number in a table is split across lines (item 14).  From ``file://`` as from the
server, the landing page, a chapter and the search page (with a query) log no console error, and the
search finds pages (item 16).

``BALLOONLQR_HTML`` points the tests at another build of the HTML (its screenshots then go beside
it, to ``../screenshots``).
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
HTML = Path(os.environ["BALLOONLQR_HTML"]).resolve() if os.environ.get("BALLOONLQR_HTML") else REPO / "_build" / "html"
SHOTS = HTML.parent / "screenshots"
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
# every page of the book; _static/ holds theme template fragments, not pages
PAGES = sorted(p.relative_to(HTML).as_posix() for p in HTML.rglob("*.html")
               if not p.relative_to(HTML).as_posix().startswith(("_static/", "_sources/"))) if HTML.exists() else []
LOCAL = {"127.0.0.1", "localhost"}
TABLE_RULE = re.compile(r"^\|(?:\s*:?-{3,}:?\s*\|)+\s*$", re.M)


#: Every visible table of the article: whether it is wider than its column (its parent's content box), whether that
#: parent scrolls sideways and itself stays inside the article's text column, and the numbers of its cells that are
#: split across two lines.
TABLES = r"""() => { const art = document.querySelector('article');
    if (!art) { return []; }
    const a = art.getBoundingClientRect(), as = getComputedStyle(art);
    const colRight = a.left + art.clientLeft + art.clientWidth - parseFloat(as.paddingRight);
    const NUM = /^[-+−±<>≈~]?\d[\d.,]*(?:e[-+]?\d+)?%?$/;
    return Array.from(document.querySelectorAll('article table')).filter(t => t.offsetParent !== null).map(t => {
        const c = t.parentElement, cs = getComputedStyle(c);
        const width = c.clientWidth - parseFloat(cs.paddingLeft) - parseFloat(cs.paddingRight);
        const split = [];
        for (const cell of t.querySelectorAll('td, th')) {
            const walk = document.createTreeWalker(cell, NodeFilter.SHOW_TEXT);
            for (let n = walk.nextNode(); n; n = walk.nextNode()) {
                for (const m of n.data.matchAll(/\S+/g)) {
                    if (!NUM.test(m[0])) continue;
                    const r = document.createRange(); r.setStart(n, m.index); r.setEnd(n, m.index + m[0].length);
                    if (new Set(Array.from(r.getClientRects()).map(x => Math.round(x.top))).size > 1) split.push(m[0]);
                }
            }
        }
        return {over: t.scrollWidth > width + 1, width: t.scrollWidth, column: width,
                scrolls: ['auto', 'scroll'].includes(cs.overflowX),
                inside: c.getBoundingClientRect().right <= colRight + 1, split,
                text: t.innerText.slice(0, 60).replace(/\s+/g, ' ')}; }); }"""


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


def offline_page(browser, width: int, local):
    """A page of a new browser context ``width`` px wide that lets only ``local(url)`` requests through.

    Returns the context, the page, and the lists that collect the requests refused and the console errors.
    """
    context = browser.new_context(viewport={"width": width, "height": 900})
    external, errors = [], []

    def route(r):
        if local(r.request.url):
            r.continue_()
        else:
            external.append(r.request.url)
            r.abort()

    context.route("**/*", route)
    page = context.new_page()
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    return context, page, external, errors


def test_there_are_pages():
    assert "index.html" in PAGES and len(PAGES) >= 5


@pytest.mark.parametrize("page_path", PAGES)
def test_page_reads_offline(server, browser, page_path):
    context, page, external, errors = offline_page(browser, 1280, lambda u: urlparse(u).hostname in LOCAL)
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
    # at 1280 px no table is wider than its column (issue 30, item 14; at 800 px: test_tables_fit_their_column)
    too_wide += [f"table: {t['text']}" for t in page.evaluate(TABLES) if t["over"]]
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


def _mathjax_done(page):
    page.evaluate("async () => { if (window.MathJax && MathJax.startup) { await MathJax.startup.promise; } }")


#: The pages with content: not the landing redirect (index.html, to book/intro.html).
CONTENT_PAGES = [p for p in PAGES if 'http-equiv="Refresh"' not in (HTML / p).read_text(encoding="utf-8")[:300]]


@pytest.mark.parametrize("width", [1280, 800])
@pytest.mark.parametrize("page_path", CONTENT_PAGES)
def test_tables_fit_their_column(server, browser, page_path, width):
    """Issue 30, item 14: at 1280 px no table is wider than its column; at 800 px one that is scrolls inside its
    own container, which stays in the column; at both, no number in a table is split across two lines."""
    page = browser.new_page(viewport={"width": width, "height": 900})
    page.goto(f"{server}/{page_path}", wait_until="load")
    _mathjax_done(page)
    page.evaluate("() => document.querySelectorAll('details').forEach(d => { d.open = true; })")
    tables = page.evaluate(TABLES)
    page.close()
    for t in tables:
        where = f"{page_path} at {width} px, table {t['text']!r} ({t['width']} px in a {t['column']} px column)"
        assert t["split"] == [], f"{where}: numbers split across lines: {t['split'][:5]}"
        if width >= 1280:
            assert not t["over"], f"{where}: wider than its column"
        else:
            assert not t["over"] or (t["scrolls"] and t["inside"]), f"{where}: cut off, not scrolling in its container"


#: Pages whose console must stay clean from file:// as from the server: the landing page, a chapter with wide tables,
#: and the search page with a query (its results list; on file:// without the summaries it cannot fetch).
CLEAN = ["index.html", "book/06_pointing_accuracy.html", "search.html?q=stiction"]


@pytest.mark.parametrize("width", [1280, 800])
@pytest.mark.parametrize("origin", ["server", "file"])
@pytest.mark.parametrize("target", CLEAN)
def test_no_console_error_from_file_or_server(server, browser, target, origin, width):
    """Issue 30, item 16: no console error (a CORS refusal of the search's page fetches was one), no request leaving
    the machine, and, on the search page, results."""
    path, _, query = target.partition("?")
    if origin == "server":
        url, local = f"{server}/{target}", lambda u: urlparse(u).hostname in LOCAL
    else:
        url, local = (HTML / path).as_uri() + (f"?{query}" if query else ""), lambda u: urlparse(u).scheme == "file"
    context, page, external, errors = offline_page(browser, width, local)
    page.goto(url, wait_until="networkidle")
    _mathjax_done(page)
    results = []
    if query:
        page.wait_for_function("() => /Search finished|did not match/.test(document.querySelector('#search-results')"
                               ".innerText)", timeout=20000)
        page.wait_for_load_state("networkidle")
        results = page.evaluate("() => Array.from(document.querySelectorAll('#search-results li a')).map(a => a.href)")
    page.wait_for_timeout(300)
    context.close()
    assert external == [], f"requests left the machine: {external}"
    assert errors == [], f"console errors on {url}: {errors[:3]}"
    if query:
        assert any("06_pointing_accuracy.html" in h for h in results), f"search for {query!r} found: {results[:5]}"


#: The chapter pages: one per executed notebook of book/ (issue 29, E: each links its results file).
CHAPTERS = sorted(p.stem for p in (REPO / "book").glob("[0-9][0-9]_*.ipynb"))


@pytest.mark.parametrize("stem", CHAPTERS)
def test_every_chapter_page_links_its_results_file(server, browser, stem):
    page = browser.new_page()
    page.goto(f"{server}/book/{stem}.html")
    hrefs = page.evaluate(f"""() => Array.from(document.querySelectorAll('a'))
        .map(a => a.href).filter(h => h.endsWith('/{stem}.json'))""")
    assert hrefs, f"book/{stem}.html links no {stem}.json"
    body = page.request.get(hrefs[0])
    ok, text = body.ok, body.text()          # read before the page closes (closing disposes the response)
    page.close()
    assert ok and json.loads(text).get("parameters") is not None, hrefs[0]


def test_a_chapters_code_links_the_functions_it_calls_to_the_api_reference(server, browser):
    """Issue 29, A: the Table 2 page's code links ``synthesis.design`` to its entry in the API reference."""
    page = browser.new_page()
    page.goto(f"{server}/book/03_lqr_synthesis.html")
    hrefs = page.evaluate("() => Array.from(document.querySelectorAll('a.sphinx-codeautolink-a')).map(a => a.href)")
    target = [h for h in hrefs if h.endswith("balloonlqr.design.synthesis.html#balloonlqr.design.synthesis.design")]
    assert target, f"no link from the code to synthesis.design: {sorted(set(hrefs))[:5]}"
    page.goto(target[0])
    assert page.locator("dt[id='balloonlqr.design.synthesis.design']").count() == 1
    assert page.locator("a.viewcode-link, a:has-text('[source]')").count() > 0    # and on to its source
    page.close()


@pytest.mark.parametrize("width", [1280, 800])
def test_figures_are_shown_at_least_at_the_size_their_fonts_were_checked_for(server, browser, width):
    """Issue 30, 13: ``plotting.check_layout`` holds every text of a figure to 8 pt when a figure is shown at
    ``min(1, COLUMN_PX / its width)`` of its size; here every figure of every chapter page is shown at least
    that large, at 1280 and at 800 px."""
    from balloonlqr.book.plotting import COLUMN_PX

    page = browser.new_page(viewport={"width": width, "height": 900})
    small = []
    for stem in CHAPTERS:
        page.goto(f"{server}/book/{stem}.html", wait_until="load")
        sizes = page.evaluate("""() => Array.from(document.querySelectorAll('.cell_output img'))
            .filter(i => i.naturalWidth > 0).map(i => [i.naturalWidth, i.getBoundingClientRect().width])""")
        small += [(stem, natural, round(shown)) for natural, shown in sizes if shown + 1 < min(natural, COLUMN_PX)]
    page.close()
    assert small == [], f"figures shown smaller than their fonts allow (page, natural px, shown px): {small[:5]}"
