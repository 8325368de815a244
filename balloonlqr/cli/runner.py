"""Execute one chapter notebook with papermill, and install its files into the output folder.

The notebook runs in a temporary directory outside the output folder, with its kernel's stderr
and nbclient's log lines sent to a log file there.  Only when it has finished and written its
results JSON is the output folder created and are the files moved in (:func:`install`), so a
failure, an interrupt or a kill never leaves anything there.

The round-off check (``--perturb δ``) reaches the kernel through its environment only:
:func:`kernel_manager` starts the kernel with ``BALLOONLQR_PERTURB`` set to δ (and removes it
otherwise), and :mod:`balloonlqr.model.params` reads it once, when the kernel imports it.
Progress inside a cell reaches the command the same way: with ``progress``, the kernel gets
``BALLOONLQR_PROGRESS`` naming a file of the execution folder, its long loops draw their bars
there (:mod:`balloonlqr.studies.progress`), and :func:`_relay` copies them to stderr; without it
the variable is removed, so the notebook's outputs never hold a bar.
"""

from __future__ import annotations

import contextlib
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path
from typing import Any, Mapping

import nbformat
import papermill as pm
from jupyter_client.manager import AsyncKernelManager
from nbclient.exceptions import DeadKernelError

from ..model.perturbation import PERTURB_ENV
from ..studies.progress import PROGRESS_ENV
from .common import NotebookFailed, UsageError

__all__ = ["KERNEL", "NotebookFailed", "kernel_manager", "execute", "install", "install_all"]

KERNEL = "python3"
#: The id of the cell papermill injects for ``-p`` values (papermill's own is random).
INJECTED_ID = "injected-parameters"
#: Seconds papermill waits for a started kernel to answer: a guard against a hang, never a verdict.
KERNEL_START_GUARD_S = 3600


def _strip_execution_metadata(nb) -> float | None:
    """Remove papermill's and nbclient's timestamps and durations; return the run time.

    Consecutive pieces of one stream are joined too: the kernel splits
    printed text into outputs wherever its flushes happen to fall, which
    would make two executions of the same code differ.  The cell papermill
    injects for ``-p`` values gets a fixed id (:data:`INJECTED_ID`): papermill
    draws a random one, which would make two runs with the same values differ.
    """
    duration = nb.metadata.pop("papermill", {}).get("duration")
    for cell in nb.cells:
        cell.metadata.pop("papermill", None)
        cell.metadata.pop("execution", None)
        if "injected-parameters" in cell.metadata.get("tags", []) and "id" in cell:
            cell.id = INJECTED_ID
        if cell.cell_type == "code":
            cell.outputs = _join_streams(cell.outputs)
    return duration


def _join_streams(outputs: list) -> list:
    joined = []
    for o in outputs:
        if (o.get("output_type") == "stream" and joined and joined[-1].get("output_type") == "stream"
                and joined[-1].get("name") == o.get("name")):
            joined[-1]["text"] = joined[-1]["text"] + o["text"]
        else:
            joined.append(o)
    return joined


def kernel_manager(log: Path, launched: list, perturb: float = 0.0, progress_file: Path | None = None):
    """A kernel manager class whose kernels write their stderr to ``log`` and get δ = ``perturb``.

    The kernel's own warnings (transport, and the tracebacks of its message loop when it is
    interrupted) are noise on the command line; a failing cell is reported from the notebook's
    error output instead.  The kernel's environment holds ``BALLOONLQR_PERTURB`` = δ when
    δ ≠ 0 and never otherwise (the command's own environment is left alone).  Each manager
    is appended to ``launched``, so that :func:`_stop_kernels` can make sure no kernel outlives
    the run.  ``BALLOONLQR_PROGRESS`` names ``progress_file`` when one is given, and is removed
    otherwise.
    """

    class QuietKernelManager(AsyncKernelManager):
        async def start_kernel(self, **kw: Any) -> None:
            env = dict(kw.pop("env", None) or os.environ)
            env.pop(PERTURB_ENV, None)
            env.pop(PROGRESS_ENV, None)
            if perturb:
                env[PERTURB_ENV] = repr(float(perturb))
            if progress_file is not None:
                env[PROGRESS_ENV] = str(progress_file)
            launched.append(self)
            with open(log, "ab") as fh:  # the child gets its own copy of the descriptor
                await super().start_kernel(env=env, stderr=fh, **kw)

    return QuietKernelManager


#: The loggers through which nbclient reports: its own (traitlets') and the one papermill hands it.
_LIBRARY_LOGGERS = ("traitlets", "papermill")


@contextlib.contextmanager
def _library_log(path: Path):
    """Send the messages that nbclient logs to ``path``, not to stderr.

    nbclient logs through traitlets' logger, or through papermill's when
    papermill runs it.  The command reports a failing cell, a dead kernel and
    an interrupt itself, in one line; nbclient's own lines (e.g. "Kernel died
    while waiting for execute reply" after Ctrl-C) would only repeat them.
    """
    loggers = [logging.getLogger(name) for name in _LIBRARY_LOGGERS]
    handler = logging.FileHandler(path, encoding="utf-8")
    old = [lg.propagate for lg in loggers]
    for lg in loggers:
        lg.addHandler(handler)
        lg.propagate = False
    try:
        yield
    except BaseException:
        # the run is ending (interrupt, failure): nbclient's cancelled tasks may still log while the
        # exception unwinds, and the command reports it in one line, so they stay silent
        for lg in loggers:
            lg.removeHandler(handler)
            lg.addHandler(logging.NullHandler())
        handler.close()
        raise
    else:
        for lg, propagate in zip(loggers, old):
            lg.removeHandler(handler)
            lg.propagate = propagate
        handler.close()


def _stop_kernels(launched: list) -> None:
    """Kill and reap every kernel in ``launched`` that is still running.

    After an interrupt, papermill may return before its kernel has exited;
    the kernel must be gone before its working directory is removed, or it
    could still write there.
    """
    for km in launched:
        proc = getattr(getattr(km, "provisioner", None), "process", None)
        if proc is not None and proc.poll() is None:
            proc.kill()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass


@contextlib.contextmanager
def _relay(path: Path, stream=None):
    """Copy what the kernel's progress bars write to ``path`` onto ``stream`` (stderr), as it arrives.

    A thread polls the file every :data:`RELAY_POLL_S` seconds while the block runs, and copies
    the rest when it ends.
    """
    stream = stream or sys.stderr
    path.touch()
    stop = threading.Event()

    def pump():
        with open(path, encoding="utf-8", errors="replace", newline="") as fh:   # keep the bars' \r
            while True:
                chunk = fh.read()
                if chunk:
                    stream.write(chunk)
                    stream.flush()
                elif stop.is_set():
                    return
                else:
                    stop.wait(RELAY_POLL_S)

    thread = threading.Thread(target=pump, name="balloonlqr-progress", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


#: Seconds between two looks at the kernel's progress file.
RELAY_POLL_S = 0.2


def _papermill(path: Path, nb_tmp: Path, values: Mapping[str, Any], tmp: Path, *, progress: bool,
               perturb: float, out_dir: Path) -> None:
    """Run papermill in ``tmp``; a failing cell or a dead kernel becomes :class:`NotebookFailed`."""
    launched: list = []
    bars = tmp / "progress.txt" if progress else None
    try:
        with _library_log(tmp / "kernel.log"), contextlib.ExitStack() as cleanup:
            cleanup.callback(_stop_kernels, launched)
            if bars is not None:
                cleanup.enter_context(_relay(bars))
            pm.execute_notebook(str(path), str(nb_tmp), parameters=dict(values), kernel_name=KERNEL,
                                cwd=str(tmp), progress_bar=progress, log_output=False,
                                start_timeout=KERNEL_START_GUARD_S,
                                kernel_manager_class=kernel_manager(tmp / "kernel.log", launched, perturb, bars))
    except DeadKernelError:
        raise NotebookFailed(f"{path.name}: the kernel died during execution (see the cell that was "
                             f"running); nothing was written to {out_dir}") from None
    except pm.PapermillExecutionError as exc:
        if exc.ename == "KeyboardInterrupt":
            raise KeyboardInterrupt from None
        raise NotebookFailed(
            f"{path.name}: cell {exc.cell_index} (execution count {exc.exec_count}) "
            f"failed with {exc.ename}: {exc.evalue}\n"
            f"The failing cell:\n{exc.source}\nNothing was written to {out_dir}."
        ) from None


def execute(path: Path, values: Mapping[str, Any], out_dir: Path, *, progress: bool = True,
            hash_: str | None = None, perturb: float = 0.0, html: bool = False) -> tuple[list[Path], float]:
    """Execute one notebook with papermill into ``out_dir``.

    The notebook runs in a temporary directory under :func:`tempfile.gettempdir`, outside
    ``out_dir``; only when it has finished and written its results JSON is ``out_dir`` created
    (if need be) and are the files moved into place (:func:`install`).  A failure, an interrupt
    or a kill therefore never leaves anything in ``out_dir``, not even the directory, and never
    overwrites a good earlier run.  The notebook's metadata records its source, ``values``, the
    input hash ``hash_`` (see :func:`balloonlqr.cli.build.input_hash`) and a perturbation δ ≠ 0.
    With ``html``, the executed notebook is also rendered as ``<stem>.html`` beside it
    (:func:`balloonlqr.book.html.notebook_html`: figures embedded, code folded, read offline).

    Returns
    -------
    written : list of Path
        The files written into ``out_dir`` (:func:`install_all`): the companions the results name,
        the results JSON, the executed notebook and, with ``html``, its page.
    seconds : float
        Execution time as papermill recorded it.

    Raises
    ------
    NotebookFailed
        If a cell raises, naming the cell; or if no results JSON was written.
    """
    out_dir, stem = Path(out_dir), path.stem
    with tempfile.TemporaryDirectory(prefix=f"balloonlqr-{stem}-") as tmp:
        tmp = Path(tmp)
        nb_tmp, json_tmp = tmp / f"{stem}.ipynb", tmp / f"{stem}.json"
        _papermill(path, nb_tmp, values, tmp, progress=progress, perturb=perturb, out_dir=out_dir)
        if not json_tmp.exists():
            raise NotebookFailed(f"{path.name} ran but wrote no {stem}.json; nothing was written")
        nb = nbformat.read(nb_tmp, as_version=4)
        seconds = _strip_execution_metadata(nb) or 0.0
        meta = {"source": f"notebooks/{path.name}", "parameters": dict(values)}
        if hash_ is not None:
            meta["input_hash"] = hash_
        if perturb:
            meta["perturbation"] = float(perturb)
        nb.metadata["balloonlqr"] = meta
        nbformat.write(nb, nb_tmp)
        if html:
            from ..book.html import notebook_html

            (tmp / f"{stem}.html").write_text(notebook_html(nb), encoding="utf-8")
        files = [*sorted(tmp.glob(f"{stem}_*")), json_tmp, nb_tmp]    # companions the results name, e.g. samples
        if html:
            files.append(tmp / f"{stem}.html")
        written = install_all(files, out_dir, what=path.name)
    return written, float(seconds)


def install_all(files: list[Path], out_dir: Path, *, what: str) -> list[Path]:
    """Move ``files`` into ``out_dir`` together: every file staged first, then each renamed into place.

    The files are first copied (or moved) into a hidden staging folder on ``out_dir``'s file system
    (in the nearest folder above it that exists, never inside it), where a full disk or any other failure can happen; only
    when every file is there are they renamed into place, renames within one file system, which
    need no space.  The folders created for the run are renamed into place whole, with the files.
    On any failure the staging is removed and ``out_dir`` is as it was, and the one-line
    :class:`NotebookFailed` says why.

    Returns
    -------
    list of Path
        The files written, in ``out_dir``.
    """
    anchor = out_dir.parent if out_dir.exists() else out_dir
    while not anchor.exists() and anchor.parent != anchor:      # the nearest folder that exists, outside out_dir
        anchor = anchor.parent
    missing = () if out_dir.exists() else out_dir.relative_to(anchor).parts   # the folders the run creates
    try:
        staging = Path(tempfile.mkdtemp(prefix=".balloonlqr-staging-", dir=anchor))
    except OSError as exc:
        raise NotebookFailed(f"{what} ran, but --out {out_dir} cannot be written: {exc.strerror or exc}; "
                             "nothing was written") from None
    try:
        target = staging.joinpath(*missing)
        target.mkdir(parents=True, exist_ok=True)      # the folders created get the umask's mode, as mkdir gives
        for f in files:
            install(f, target / f.name)
        if missing:
            os.rename(staging / missing[0], anchor / missing[0])
        else:
            for f in files:
                os.replace(target / f.name, out_dir / f.name)
        staging.rmdir()
    except OSError as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise NotebookFailed(f"{what} ran, but its files could not be written into {out_dir}: "
                             f"{exc.strerror or exc}; {out_dir} is as it was") from None
    return [out_dir / f.name for f in files]


def install(src: Path, dst: Path) -> None:
    """Move ``src`` to ``dst`` atomically, also across file systems.

    A rename when both are on one file system; otherwise a copy to a hidden
    name beside ``dst``, then a rename over it.
    """
    try:
        os.replace(src, dst)
        return
    except OSError:
        pass
    part = dst.with_name(f".{dst.name}.{os.getpid()}.part")
    try:
        shutil.copyfile(src, part)
        os.replace(part, dst)
    finally:
        if part.exists():
            part.unlink()
