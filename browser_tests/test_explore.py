"""The Explore page in headless Chromium (issue 20), from the local server and from ``file://``.

For each figure: Tab reaches its first control, the down arrow changes it, and the plotted data (read
from the Bokeh document on the page) becomes the precomputed values for the new setting, which this
test looks up on its own in the committed files (``book/09_explore.json``, its curves file, and the
pointing chapters' results).  No request leaves the machine, the console holds no error, each figure
has a text alternative, the page weighs at most 15 MB (every file it requests: 5.7 MB), and a screenshot of each figure is saved before
and after (``_build/screenshots/explore-<figure>-{before,after}.png``).

Issue 30, item 12: at 1280 and 800 px, the pointer over points of each figure (left, middle and right, at
three heights) shows tooltips that lie inside the viewport; the stability map's and the envelope's show
their numbers and the rerun command.
"""

import json
import re
from urllib.parse import unquote, urlparse

import numpy as np
import pytest

from balloonlqr.book.explore_page import read_curves
from test_offline_book import HTML, LOCAL, REPO, SHOTS, browser, server  # noqa: F401 (fixtures)

PAGE = "book/09_explore.html"
BOOK = REPO / "book"
MAX_BYTES = 15 * 2**20

FIND = """(name) => { for (const d of Bokeh.documents) { const m = d.get_model_by_name(name);
    if (m) { return m; } } return null; }"""
FOCUSED = f"""(name) => {{ const m = ({FIND})(name); const v = Bokeh.index.find_one(m);
    let a = document.activeElement;
    while (a && a.shadowRoot && a.shadowRoot.activeElement) {{ a = a.shadowRoot.activeElement; }}
    return v !== null && a === v.input_el; }}"""
READ = f"""([select, source, column]) => {{ const f = {FIND};
    return {{value: f(select).value, data: Array.from(f(source).data[column])}}; }}"""


def _files():
    rec = json.loads((BOOK / "09_explore.json").read_text(encoding="utf-8"))
    curves = read_curves(BOOK / rec["curves_file"])
    pointing = json.loads((BOOK / "06_pointing_accuracy.json").read_text(encoding="utf-8"))
    return rec, curves, pointing


def _fig6(value, rec, curves, pointing):
    pts = rec["fig6"]["points"]
    k = next(i for i, p in enumerate(pts) if p["scale_first"] == float(value) and p["scale_second"] == 1
             and p["command_entry"] == "error" and p["drive"] == "voltage")
    return curves["fig6"]["angle_deg"][k]


def _fig9(value, rec, curves, pointing):
    k = next(i for i, c in enumerate(rec["sv"]["cells"]) if c["loop_model"] == value and c["friction"] == 1
             and c["motor_constant"] == -0.5)
    return curves["sv"]["curves"][k]["sv_min_return_difference_db"]


def _map(value, rec, curves, pointing):
    titles = {"mimo": "MIMO", "siso": "decoupler-only"}
    k = next(i for i, m in enumerate(rec["maps"]["loops"]) if f"{titles[m['loop']]} ({m['loop_model']})" == value)
    return np.asarray(curves["maps"]["max_real"][k]).ravel().tolist()


def _envelope(value, rec, curves, pointing):
    loop = value.split(" ")[0]
    return np.asarray(pointing["envelope"][f"{loop}_yield"], dtype=float).ravel().tolist()


#: figure -> (its first control, the plotted source and column, the control's first value, the expected data)
FIGURES = {
    "fig6": ("fig6-scale-first", "fig6-source", "y", "1", _fig6),
    "fig9": ("fig9-loop-model", "fig9-source", "rd", "motor", _fig9),
    "map": ("map-loop", "map-source", "max_real", "MIMO (motor)", _map),
    "envelope": ("envelope-map", "envelope-source", "yield", "mimo (pointing chapter)", _envelope),
}


def _open(browser, url, local_only, width=1280):  # noqa: F811 (the fixture)
    context = browser.new_context(viewport={"width": width, "height": 900})
    log = {"external": [], "errors": [], "urls": set()}

    def route(r):
        if local_only(r.request.url):
            r.continue_()
        else:
            log["external"].append(r.request.url)
            r.abort()

    context.route("**/*", route)
    page = context.new_page()
    page.on("console", lambda m: log["errors"].append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: log["errors"].append(str(e)))

    page.on("request", lambda r: log["urls"].add(r.url))
    page.goto(url, wait_until="networkidle")
    page.wait_for_function("() => window.Bokeh && Bokeh.documents.length >= 4 && window.balloonlqrExplore "
                           "&& Object.keys(window.balloonlqrExplore).length === 4")
    return context, page, log


def _tab_to(page, name, limit=400):
    """Press Tab until the control named ``name`` has the focus; the number of presses, or None."""
    for n in range(1, limit + 1):
        page.keyboard.press("Tab")
        if page.evaluate(FOCUSED, name):
            return n
    return None


@pytest.mark.parametrize("origin", ["server", "file"])
def test_every_figure_follows_its_control_offline(server, browser, origin):  # noqa: F811 (fixtures)
    if origin == "server":
        url, local = f"{server}/{PAGE}", lambda u: urlparse(u).hostname in LOCAL
    else:
        url, local = (HTML / PAGE).as_uri(), lambda u: urlparse(u).scheme == "file"
    context, page, log = _open(browser, url, local)
    files = _files()
    SHOTS.mkdir(parents=True, exist_ok=True)
    for figure, (control, source, column, first, expected) in FIGURES.items():
        box = page.locator(f"#explore-{figure}")
        label = box.get_attribute("aria-label") or ""
        # a caption with headline numbers (the envelope's, with each map's counts, set when the book is rendered)
        assert len(label) > 80 and len(re.findall(r"\d+(?:\.\d+)?", label)) >= 3, (figure, label)
        assert figure != "envelope" or label.count("cells meet 0.1°") >= 6, label
        before = page.evaluate(READ, [control, source, column])
        assert before["value"] == first, (figure, before["value"])
        box.scroll_into_view_if_needed()
        box.screenshot(path=str(SHOTS / f"explore-{figure}-{origin}-before.png"))
        page.evaluate("() => document.activeElement && document.activeElement.blur()")
        assert _tab_to(page, control) is not None, f"{figure}: Tab never reached {control}"
        page.keyboard.press("ArrowDown")
        page.wait_for_function(f"() => ({FIND})({json.dumps(control)}).value !== {json.dumps(first)}")
        after = page.evaluate(READ, [control, source, column])
        assert after["data"] != before["data"], figure
        want = expected(after["value"], *files)
        assert len(after["data"]) == len(want)
        np.testing.assert_array_equal(np.array(after["data"], dtype=float), np.array(want, dtype=float))
        box.screenshot(path=str(SHOTS / f"explore-{figure}-{origin}-after.png"))
    context.close()
    assert log["external"] == [], f"requests left the machine: {log['external']}"
    assert log["errors"] == [], f"console errors: {log['errors']}"
    if origin == "server":                 # the page's weight: every file it requested, as the book holds it
        files = {HTML / unquote(urlparse(u).path).lstrip("/") for u in log["urls"]}
        weight = sum(f.stat().st_size for f in files if f.is_file())
        assert 4 * 2**20 < weight <= MAX_BYTES, f"the page weighs {weight / 2**20:.1f} MB"


#: Points of a figure (its plot named ``<figure>-plot``) in the page's coordinates: on a grid, the first, middle and last
#: column at the first, middle and 60 % row (the top rows are under the stability map's legend, which takes
#: the pointer); on a curve, its points at 2, 50 and 98 % of its length.
POINTS = f"""([plot, source, xc, yc]) => {{ const f = {FIND};
    const v = Bokeh.index.find_one(f(plot)), r = v.canvas_view.el.getBoundingClientRect();
    const d = f(source).data, xs = Array.from(d[xc]), ys = Array.from(d[yc]);
    const at = (a, q) => a[Math.round(q * (a.length - 1))];
    const pick = (a, top) => [at(a, 0), at(a, 0.5), at(a, top)];
    let pts;
    if ('rerun' in d) {{
        const sorted = (a) => [...new Set(a)].sort((p, q) => p - q);
        const ux = pick(sorted(xs), 1), uy = pick(sorted(ys), 0.6);
        pts = ux.flatMap(x => uy.map(y => [x, y]));
    }} else {{
        pts = [0.02, 0.5, 0.98].map(q => Math.round(q * (xs.length - 1))).map(i => [xs[i], ys[i]]);
    }}
    return pts.map(([x, y]) => [r.x + v.frame.x_scale.compute(x), r.y + v.frame.y_scale.compute(y)]); }}"""
#: figure -> its plotted source and the columns of its x and y
PLOTTED = {"fig6": ("fig6-source", "t", "y"), "fig9": ("fig9-source", "w", "rd"), "map": ("map-source", "x", "y"),
           "envelope": ("envelope-source", "j", "i")}
#: Every tooltip shown on the page (Bokeh draws them in shadow roots): its box and its text.
TOOLTIPS = """() => { const out = [];
    const walk = (root) => { for (const e of root.querySelectorAll('*')) {
        if (e.shadowRoot) { walk(e.shadowRoot); }
        if (!e.classList.contains('bk-Tooltip')) { continue; }
        const r = e.getBoundingClientRect(), cs = getComputedStyle(e);
        if (cs.display === 'none' || cs.visibility === 'hidden' || r.width === 0) { continue; }
        const body = (e.shadowRoot && e.shadowRoot.querySelector('.bk-tooltip-content')) || e;
        out.push({left: r.left, top: r.top, right: r.right, bottom: r.bottom, text: body.innerText}); } };
    walk(document); return out; }"""
#: What the tooltips of a figure must show (None: the figure has no hover tool).
TOOLTIP_TEXT = {"fig6": None, "fig9": None, "map": ("δ_f", "δ_k", "max Re λ", "rerun", "balloonlqr run"),
                "envelope": ("a (deg)", "Ω_B (deg/s)", "yield", "median rms", "rerun", "balloonlqr run")}


@pytest.mark.parametrize("width", [1280, 800])
def test_every_tooltip_fits_in_the_viewport(server, browser, width):  # noqa: F811 (fixtures)
    context, page, log = _open(browser, f"{server}/{PAGE}", lambda u: urlparse(u).hostname in LOCAL, width)
    SHOTS.mkdir(parents=True, exist_ok=True)
    seen = {}
    for figure, want in TOOLTIP_TEXT.items():
        page.locator(f"#explore-{figure}").scroll_into_view_if_needed()
        page.evaluate("(id) => document.getElementById(id).scrollIntoView({block: 'center'})", f"explore-{figure}")
        points = page.evaluate(POINTS, [f"{figure}-plot", *PLOTTED[figure]])
        vw, vh = page.evaluate("() => [window.innerWidth, window.innerHeight]")
        seen[figure] = 0
        for n, (x, y) in enumerate(points):            # left to right
            assert 0 <= x <= vw and 0 <= y <= vh, f"{figure} at {width} px: point {n} at ({x}, {y}) off the screen"
            page.mouse.move(x, y)
            if want:
                page.wait_for_function(f"() => ({TOOLTIPS})().length > 0", timeout=5000)
            else:
                page.wait_for_timeout(100)
            tips = page.evaluate(TOOLTIPS)
            at = f"{figure} at {width} px, pointer at ({round(x)}, {round(y)})"
            for t in tips:
                assert t["left"] >= 0 and t["top"] >= 0 and t["right"] <= vw and t["bottom"] <= vh, \
                    f"{at}: tooltip {[round(t[k]) for k in ('left', 'top', 'right', 'bottom')]} outside {vw}×{vh}"
                for label in want or ():
                    assert label in t["text"], f"{at}: {label!r} not in the tooltip {t['text']!r}"
            seen[figure] += len(tips)
            if n == len(points) - 1 and want:
                page.screenshot(path=str(SHOTS / f"explore-{figure}-tooltip-{width}.png"))
        page.mouse.move(0, 0)
    context.close()
    assert seen["map"] >= 9 and seen["envelope"] >= 9, f"tooltips shown: {seen}"
    assert log["errors"] == [], f"console errors: {log['errors']}"
