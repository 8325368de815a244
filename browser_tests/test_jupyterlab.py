"""The chapters in Jupyter with the project's kernel (issue 29 B): JupyterLab in headless Chromium, and nbconvert.

JupyterLab runs on localhost (free port, random token, private Jupyter config, data and runtime folders;
news, update checks and the extension manager off), its root a temporary copy of
``notebooks/03_lqr_synthesis.ipynb``.  Chromium opens it, waits for the venv's ``python3`` kernel to be
idle, runs all cells from the Run menu and waits until every code cell is numbered and the kernel idle.
The outputs must hold an HTML table and a figure and no error or stderr output; no request may leave
localhost; the results file lands in the temporary root and ``git status`` gains nothing.  Screenshot:
``_build/screenshots/jupyterlab-03.png``.  Second test: ``jupyter nbconvert --to html --execute`` of a
copy of ``notebooks/02_state_spaces.ipynb`` with the ``python3`` kernel exits 0 and writes HTML with a table.
"""

import json
import os
import re
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
from urllib.parse import urlparse

import pytest
from playwright.sync_api import TimeoutError as PlaywrightTimeoutError

from test_offline_book import LOCAL, REPO, SHOTS, browser  # noqa: F401 (fixture)

JUPYTER = [sys.executable, "-m", "jupyter"]
NOTEBOOK = REPO / "notebooks" / "03_lqr_synthesis.ipynb"
GUARD_S = 900  # a guard against a hang, never what decides the test (Run All takes 35 s alone)
#: How long Run All may take to start a cell before it is given again: JupyterLab can drop a Run All given
#: as soon as the kernel first reads idle (seen on a loaded machine: no cell ran, the kernel idle for 10 min).
START_S = 30
#: Run All is given at most this many times (it starts the notebook afresh, so giving it again is harmless).
RUN_ALL_TRIES = 5
STDERR = "[data-mime-type='application/vnd.jupyter.stderr']"  # JupyterLab renders errors and stderr so
ENAME = re.compile(r"^(Traceback \(most recent call last\)|\w+(Error|Exception): )", re.M)  # as a traceback shows
USER_SETTINGS = {"apputils-extension/notification": {"fetchNews": "false", "checkForUpdates": False},
                 "notebook-extension/tracker": {"windowingMode": "none"}}  # every cell in the DOM


def _env(tmp):  # the venv's Jupyter first; no user settings, data or runtime files
    return dict(os.environ, JUPYTER_PREFER_ENV_PATH="1",
                **{f"JUPYTER_{n}_DIR": str(tmp / n.lower()) for n in ("CONFIG", "DATA", "RUNTIME")})


def _get(url):  # a JSON answer of the server
    with urllib.request.urlopen(url, timeout=60) as answer:
        return json.load(answer)


def _git_status():
    return set(subprocess.run(["git", "status", "--porcelain"], cwd=REPO, capture_output=True,
                              text=True, check=True).stdout.splitlines())


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """JupyterLab on localhost, serving a temporary root that holds a copy of NOTEBOOK."""
    tmp = tmp_path_factory.mktemp("lab")
    (tmp / "root").mkdir()
    shutil.copy(NOTEBOOK, tmp / "root")
    for name, values in USER_SETTINGS.items():
        path = tmp / "config" / "lab" / "user-settings" / "@jupyterlab" / f"{name}.jupyterlab-settings"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(values), encoding="utf-8")
    with socket.create_server(("127.0.0.1", 0)) as s:
        port = s.getsockname()[1]
    token, url = secrets.token_hex(24), f"http://127.0.0.1:{port}"
    args = ["lab", "--no-browser", "--allow-root", "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}",
            "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={tmp / 'root'}",
            "--ServerApp.allow_remote_access=False", "--LabApp.news_url=None", "--LabApp.extension_manager=readonly",
            "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate"]
    with open(tmp / "server.log", "wb") as log:
        server = subprocess.Popen(JUPYTER + args, cwd=tmp / "root", env=_env(tmp), stdout=log, stderr=log)
    start = time.monotonic()
    while True:
        try:
            _get(f"{url}/api/status?token={token}")
            break
        except OSError:
            if server.poll() is not None or time.monotonic() - start > GUARD_S:
                server.kill()
                pytest.fail(f"JupyterLab did not answer:\n{(tmp / 'server.log').read_text()[-3000:]}")
            time.sleep(0.5)
    yield url, token, tmp / "root"
    server.terminate()
    try:
        server.wait(timeout=60)
    except subprocess.TimeoutExpired:
        server.kill()


def test_run_all_in_jupyterlab(lab, browser):  # noqa: F811
    url, token, root = lab
    before, requests = _git_status(), []
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    page.on("request", lambda r: requests.append(r.url))
    page.on("websocket", lambda w: requests.append(w.url))
    page.set_default_timeout(GUARD_S * 1000)
    page.goto(f"{url}/lab/tree/{NOTEBOOK.name}?token={token}")
    idle = page.locator(".jp-NotebookPanel .jp-Notebook-ExecutionIndicator[data-status='idle']")
    idle.wait_for()
    for _ in range(RUN_ALL_TRIES):  # until a cell has started: queued or running ([*]) or numbered
        page.get_by_role("menuitem", name="Run", exact=True).click()
        page.locator(".lm-Menu li[data-command='runmenu:run-all']").click()
        try:
            page.wait_for_function("""() => [...document.querySelectorAll('.jp-CodeCell .jp-InputArea-prompt')]
                .some(p => /^\\[(\\*|\\d+)\\]:$/.test(p.textContent.trim()))""", polling=250, timeout=START_S * 1000)
            break
        except PlaywrightTimeoutError:
            continue
    outputs, images = page.locator(".jp-OutputArea-output"), page.locator(".jp-OutputArea-output img")
    try:  # done: no cell queued or running ([*]), and every cell numbered or an error stopped the run
        page.wait_for_function(f"""() => {{
            const prompts = [...document.querySelectorAll('.jp-CodeCell .jp-InputArea-prompt')].map(p => p.textContent.trim());
            return prompts.length > 0 && !prompts.includes('[*]:') && (prompts.every(p => /^\\[\\d+\\]:$/.test(p))
                || document.querySelector(".jp-OutputArea-output{STDERR}") !== null); }}""", polling=500)
        idle.wait_for()
    finally:  # on a hang too
        if images.count():
            images.first.scroll_into_view_if_needed(timeout=5000)
        SHOTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SHOTS / "jupyterlab-03.png"))
    errors = page.locator(f".jp-OutputArea-output{STDERR}")
    assert errors.count() == 0, f"error or stderr outputs: {errors.all_inner_texts()}"
    assert not [t for t in outputs.all_inner_texts() if ENAME.search(t)], "an error in the outputs"
    assert outputs.locator("table").count() > 0, "no rendered table in the outputs"
    assert images.count() > 0, "no figure in the outputs"
    foreign = sorted({u for u in requests if urlparse(u).hostname not in LOCAL})
    assert not foreign, f"requests left localhost: {foreign}"
    page.close()
    assert list(root.glob("*.json")), "Run All wrote no results file into the notebook's folder"
    kernels = [s["kernel"]["name"] for s in _get(f"{url}/api/sessions?token={token}")]
    argv = _get(f"{url}/api/kernelspecs?token={token}")["kernelspecs"]["python3"]["spec"]["argv"]
    assert kernels == ["python3"] and Path(argv[0]).parent == Path(sys.executable).parent, (kernels, argv)
    assert _git_status() <= before, "running the notebook changed the repository's tree"


def test_nbconvert_execute(tmp_path):
    shutil.copy(REPO / "notebooks" / "02_state_spaces.ipynb", tmp_path)
    done = subprocess.run(JUPYTER + ["nbconvert", "--to", "html", "--execute", "--ExecutePreprocessor.kernel_name=python3",
                                     "02_state_spaces.ipynb"], cwd=tmp_path, env=_env(tmp_path), capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "<table" in (tmp_path / "02_state_spaces.html").read_text(encoding="utf-8")
