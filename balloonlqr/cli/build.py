"""The book build: every chapter executed into ``book/`` when its inputs changed, then the HTML.

:func:`input_hash` is what a committed execution depends on; :func:`build_book` re-executes a
notebook only when it changed, and :func:`execute_all` runs every chapter into one folder (for
``balloonlqr verify`` and the test suite).
"""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Mapping

from ..book import bookpages
from .common import BOOK_DIR, BUILD_DIR, REPO, NotebookFailed, notebooks
from .runner import execute

__all__ = ["TIMINGS_FILE", "input_hash", "execute_all", "build_book"]

TIMINGS_FILE = BUILD_DIR / "execution_times.json"


def input_hash(path: Path, values: Mapping[str, Any]) -> str:
    """Hash of everything an executed notebook depends on.

    The notebook source, every module of the package (in every subpackage), the parameter
    values and the locked environment.
    """
    h = hashlib.sha256()

    def add(label: str, data: bytes):
        h.update(label.encode() + b"\0" + hashlib.sha256(data).digest())

    add("notebook", path.read_bytes())
    package = REPO / "balloonlqr"
    for mod in sorted(package.rglob("*.py")):
        add(f"package/{mod.relative_to(package).as_posix()}", mod.read_bytes())
    lock = REPO / "environment.lock"
    if lock.exists():
        add("environment.lock", lock.read_bytes())
    add("parameters", json.dumps(values, sort_keys=True).encode())
    return h.hexdigest()


def execute_all(out_dir: Path, *, perturb: float = 0.0, out=None) -> list[str]:
    """Execute every chapter with its defaults into ``out_dir``, on past a failing one.

    Returns
    -------
    list of str
        The message of each chapter that failed (:class:`~balloonlqr.cli.common.NotebookFailed`).
    """
    out = out or sys.stdout
    nbs, failures = notebooks(), []
    for i, path in enumerate(nbs, 1):
        print(f"[{i}/{len(nbs)}] {path.stem}: executing", file=out, flush=True)
        try:
            execute(path, {}, out_dir, progress=False, hash_=input_hash(path, {}), perturb=perturb)
        except NotebookFailed as exc:
            print(f"[{i}/{len(nbs)}] {path.stem}: FAILED", file=out, flush=True)
            failures.append(str(exc))
    return failures


def _up_to_date(target: Path, hash_: str) -> bool:
    if not (target.exists() and target.with_suffix(".json").exists()):
        return False
    try:
        meta = json.loads(target.read_text(encoding="utf-8"))["metadata"]
        return meta.get("balloonlqr", {}).get("input_hash") == hash_
    except (ValueError, KeyError):
        return False


def _execute_changed(force: bool, out) -> tuple[dict, set]:
    """Execute into ``book/`` every notebook whose inputs changed (all with ``force``)."""
    nbs = notebooks()
    timings = json.loads(TIMINGS_FILE.read_text(encoding="utf-8")) if TIMINGS_FILE.exists() else {}
    executed = set()
    for i, path in enumerate(nbs, 1):
        h = input_hash(path, {})
        if not force and _up_to_date(BOOK_DIR / f"{path.stem}.ipynb", h):
            print(f"[{i}/{len(nbs)}] {path.stem}: inputs unchanged, kept", file=out, flush=True)
            continue
        print(f"[{i}/{len(nbs)}] {path.stem}: executing", file=out, flush=True)
        _, seconds = execute(path, {}, BOOK_DIR, hash_=h)
        timings[path.stem] = round(seconds, 1)
        executed.add(path.stem)
        print(f"[{i}/{len(nbs)}] {path.stem}: done in {seconds:.1f} s", file=out, flush=True)
    return timings, executed


def build_book(*, force: bool = False, html: bool = True, out=None) -> int:
    """Execute every notebook into ``book/`` and build the HTML book; returns the exit status.

    Notebooks whose inputs (see :func:`input_hash`) are unchanged since the
    committed execution are skipped unless ``force``.  Execution times go to
    ``_build/execution_times.json``, never into the committed notebooks.
    """
    start, out = time.perf_counter(), out or sys.stdout
    timings, executed = _execute_changed(force, out)
    BUILD_DIR.mkdir(exist_ok=True)
    TIMINGS_FILE.write_text(json.dumps(timings, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    bookpages.write_build_record(BOOK_DIR, [p.stem for p in notebooks()], timings, executed,
                                 bookpages.environment_record())
    bookpages.write_at_a_glance(BOOK_DIR)
    if not html:
        return 0
    print("building HTML with Jupyter Book (-W -n --keep-going)", file=out, flush=True)
    jb = shutil.which("jupyter-book", path=str(Path(sys.executable).parent)) or "jupyter-book"
    rc = subprocess.call([jb, "build", str(REPO), "-W", "-n", "--keep-going"], cwd=REPO)
    total = time.perf_counter() - start
    status = "done" if rc == 0 else f"FAILED (exit {rc})"
    print(f"book {status} in {total:.0f} s: {BUILD_DIR / 'html' / 'index.html'}", file=out, flush=True)
    return rc
