"""The ``balloonlqr`` command: run chapters with new parameters, build the book.

``balloonlqr run NOTEBOOK [-p NAME VALUE]... [-f params.yaml] [--out DIR]``
    Execute ``notebooks/NOTEBOOK`` with papermill and write
    ``DIR/<stem>.ipynb`` and ``DIR/<stem>.json`` (and any ``DIR/<stem>_*`` file the
    results name, such as the Monte Carlo chapter's samples table).  Values are parsed as YAML
    (numbers as YAML 1.2 spells them: ``1e-2`` is a float).  Unknown names,
    values of the wrong type or out of range, a ``-p NAME`` given twice, a
    notebook parameter set again inside ``plant``, and a DIR that cannot be
    a directory are refused (exit status 2) before the kernel starts.  A
    notebook that fails (exit 1) or is interrupted (exit 130) leaves DIR as
    it was: it runs in a temporary directory outside DIR.
``balloonlqr book [--force] [--no-html]``
    Execute every notebook into ``book/`` (skipping those whose inputs are
    unchanged) and build the HTML book with Jupyter Book.
``balloonlqr list``
    List the notebooks and their parameters with defaults.
``balloonlqr verify [DIR] [--rtol R] [--atol A] [--perturb D]``
    Compare every ``DIR/<stem>.json`` with ``book/<stem>.json`` by tolerance
    (see :mod:`balloonlqr.book.verify`); without DIR, execute every notebook into
    a temporary folder first.  Exit status 0 when everything agrees, 1 when
    anything differs (each differing key is listed), 2 for a usage error.
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import hashlib
import json
import logging
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

import yaml

from ..book import bookpages, report, verify
from ..model.params import PERTURB_ENV, check_perturbation
from ..book.verify import ATOL, RTOL

__all__ = [
    "REPO",
    "NOTEBOOK_DIR",
    "BOOK_DIR",
    "UsageError",
    "NotebookFailed",
    "notebooks",
    "resolve_notebook",
    "notebook_parameters",
    "parse_overrides",
    "check_parameters",
    "check_values",
    "check_out_dir",
    "input_hash",
    "execute",
    "build_book",
    "list_text",
    "environment_record",
    "verify_run",
    "main",
]

REPO = Path(__file__).resolve().parents[2]
NOTEBOOK_DIR = REPO / "notebooks"
BOOK_DIR = REPO / "book"
BUILD_DIR = REPO / "_build"
TIMINGS_FILE = BUILD_DIR / "execution_times.json"
KERNEL = "python3"


class UsageError(Exception):
    """Bad command-line input: exit status 2, nothing written."""


class NotebookFailed(Exception):
    """A notebook raised during execution: exit status 1, nothing written."""


# ----------------------------------------------------------------------------
# Notebooks and their parameters


def notebooks() -> list[Path]:
    """The chapter notebooks in ``notebooks/``, in book order."""
    return sorted(NOTEBOOK_DIR.glob("[0-9][0-9]_*.ipynb"))


def resolve_notebook(name: str) -> Path:
    """Find a notebook by name; the numeric prefix and ``.ipynb`` are optional.

    ``lqr_synthesis``, ``03_lqr_synthesis`` and ``03_lqr_synthesis.ipynb``
    all name ``notebooks/03_lqr_synthesis.ipynb``.
    """
    stem = Path(name).name
    if stem.endswith(".ipynb"):
        stem = stem[: -len(".ipynb")]
    for path in notebooks():
        if stem in (path.stem, path.stem.split("_", 1)[1]):
            return path
    known = ", ".join(p.stem.split("_", 1)[1] for p in notebooks()) or "none"
    raise UsageError(f"no notebook named {name!r}; the notebooks are: {known}")


def notebook_parameters(path: Path) -> dict[str, dict[str, Any]]:
    """Parameters declared in the notebook's cell tagged ``parameters``.

    Returns a mapping of name to ``{"default": value, "text": source text,
    "help": comment}`` in declaration order.  Defaults are Python literals.
    """
    import papermill as pm

    out = {}
    for name, info in pm.inspect_notebook(str(path)).items():
        text = info["default"]
        try:
            default = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            raise RuntimeError(
                f"{path.name}: the default of parameter {name!r} ({text}) is not a literal"
            ) from None
        out[name] = {"default": default, "text": text, "help": info.get("help", "")}
    return out


def list_text() -> str:
    """What ``balloonlqr list`` prints: each notebook with its parameters and defaults."""
    parts = []
    for path in notebooks():
        parts.append(f"{path.stem.split('_', 1)[1]}  (notebooks/{path.name})")
        parts.append(_describe(notebook_parameters(path)))
    return "\n".join(parts)


def environment_record() -> dict:
    """Versions of the main packages and the SHA-256 of ``environment.lock``."""
    from importlib import metadata

    lock = REPO / "environment.lock"
    names = ["balloonlqr", "numpy", "scipy", "control", "slycot", "matplotlib", "papermill", "nbval",
             "jupyter-book", "sphinx", "myst-nb", "playwright"]
    versions = {}
    for name in names:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return {"python": sys.version.split()[0], "versions": versions,
            "environment_lock_sha256": hashlib.sha256(lock.read_bytes()).hexdigest() if lock.exists() else None}


def _describe(spec: Mapping[str, Mapping[str, Any]]) -> str:
    width = max((len(n) for n in spec), default=0)
    lines = []
    for name, info in spec.items():
        d = info["default"]
        if type(d) is float and float(report.sig(d)) != d:      # at most six significant digits shown
            line = f"  {name:<{width}} ≈ {report.sig(d)}"
        else:
            line = f"  {name:<{width}} = {info['text']}"
        if info["help"]:
            line += f"  # {info['help']}"
        lines.append(line)
    return "\n".join(lines)


class _YamlLoader(yaml.SafeLoader):
    """A SafeLoader that reads numbers as YAML 1.2 does, and refuses duplicate keys.

    PyYAML implements YAML 1.1, where a float needs a decimal point: ``1e-2``
    and ``1e6`` would be strings.  The loader adds the YAML 1.2 core-schema
    float pattern (after the integer pattern, so integers stay integers), so the
    ordinary spellings are numbers.  A mapping that gives a key twice is an
    error, not "last wins".
    """

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping", node.start_mark,
                    f"found the key {key!r} twice", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_YamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?$"),
    list("-+.0123456789"))


def _yaml(text: str, what: str):
    try:
        return yaml.load(text, Loader=_YamlLoader)
    except yaml.YAMLError as exc:
        raise UsageError(f"{what} is not valid YAML: {exc}") from None


def parse_overrides(pairs: Sequence[Sequence[str]] = (), files: Sequence[str] = ()) -> dict[str, Any]:
    """Collect parameter values from ``-f`` YAML files, then ``-p NAME VALUE`` pairs.

    Each VALUE is parsed as YAML, so ``'[1, 3]'`` is a list and ``0.2``,
    ``1e-2`` and ``1e6`` are floats.  A ``-p`` value overrides a file's, and
    a later file an earlier one; the same ``-p NAME`` given twice is refused.

    Raises
    ------
    UsageError
        For an unreadable or non-UTF-8 file, invalid YAML, a file that is
        not a mapping, or a ``-p NAME`` given twice.
    """
    values: dict[str, Any] = {}
    for f in files:
        try:
            text = Path(f).read_text(encoding="utf-8")
        except OSError as exc:
            raise UsageError(f"cannot read parameter file {f}: {exc.strerror}") from None
        except UnicodeDecodeError as exc:
            raise UsageError(f"parameter file {f} is not UTF-8 text (byte 0x{exc.object[exc.start]:02x} "
                             f"at offset {exc.start}); save it as UTF-8") from None
        data = _yaml(text, f"parameter file {f}")
        if data is None:
            continue
        if not isinstance(data, dict):
            raise UsageError(f"parameter file {f} must hold a mapping of name: value")
        values.update({str(k): v for k, v in data.items()})
    given: dict[str, str] = {}
    for name, text in pairs:
        if name in given:
            raise UsageError(f"-p {name} is given twice ({given[name]!r} and {text!r}); give each "
                             "parameter once")
        given[name] = text
        values[name] = _yaml(text, f"value of -p {name}")
    return values


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _type_ok(default, value) -> bool:
    if default is None:
        return True
    if isinstance(default, bool):
        return isinstance(value, bool)
    if isinstance(default, int):
        return isinstance(value, int) and not isinstance(value, bool)
    if isinstance(default, float):
        return _is_number(value)
    if isinstance(default, str):
        return isinstance(value, str)
    if isinstance(default, (list, tuple)):
        if not isinstance(value, list):
            return False
        if default and all(_is_number(d) for d in default):
            return all(_is_number(v) for v in value)
        return True
    if isinstance(default, dict):
        return isinstance(value, dict)
    return type(value) is type(default)


def _type_name(x) -> str:
    if isinstance(x, (list, tuple)) and x and all(_is_number(v) for v in x):
        return "list of numbers"
    return {bool: "bool", int: "int", float: "float", str: "str", dict: "mapping",
            list: "list", tuple: "list"}.get(type(x), type(x).__name__)


def check_parameters(path: Path, values: Mapping[str, Any]) -> None:
    """Refuse unknown names and values whose type differs from the default's.

    Raises
    ------
    UsageError
        With a message that lists the notebook's parameters.
    """
    spec = notebook_parameters(path)
    unknown = [n for n in values if n not in spec]
    problems = [f"unknown parameter {n!r}" for n in unknown]
    for name, value in values.items():
        if name in spec and not _type_ok(spec[name]["default"], value):
            problems.append(
                f"parameter {name!r} must be a {_type_name(spec[name]['default'])}, "
                f"got {value!r} ({_type_name(value)})"
            )
    if problems:
        raise UsageError(
            f"{path.name}: " + "; ".join(problems)
            + f"\nThe parameters of {path.stem} are:\n" + _describe(spec)
        )


def check_values(path: Path, values: Mapping[str, Any]) -> None:
    """Everything that can be checked before the kernel starts.

    Names and types (:func:`check_parameters`), then the values themselves
    with the notebook's defaults filled in (:func:`balloonlqr.chapters.checks.check_notebook`):
    ranges, Table 1 fields inside ``plant``, conflicts between a notebook
    parameter and the same field in ``plant``, and whether the designs exist.

    Raises
    ------
    UsageError
        Naming the notebook parameter and its value.
    """
    from ..chapters import checks  # scipy and python-control: not loaded for `list`, `verify DIR` or --help

    check_parameters(path, values)
    full = {name: info["default"] for name, info in notebook_parameters(path).items()}
    full.update(values)
    try:
        checks.check_notebook(path.stem, full)
    except ValueError as exc:
        raise UsageError(f"{path.name}: {exc}") from None


def check_out_dir(out: str | os.PathLike) -> Path:
    """Refuse an output directory that cannot be created or written, before anything runs.

    Nothing is created: the nearest existing ancestor must be a directory in
    which a directory can be made (probed with a temporary one, removed at
    once), and ``out`` itself, if it exists, must be a writable directory.

    Raises
    ------
    UsageError
        Naming ``--out`` and the path.
    """
    text = os.fspath(out)
    if text.strip() == "":
        raise UsageError("--out '' is empty; name an output directory (default: runs)")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise UsageError(f"--out {text}: exists and is not a directory")
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise UsageError(f"--out {text}: cannot be a directory, because {probe} is a file")
    try:
        tempfile.TemporaryDirectory(prefix=".balloonlqr-probe-", dir=probe).cleanup()
    except OSError as exc:
        where = "" if probe == path else f" (in {probe})"
        raise UsageError(f"--out {text}: cannot create a directory there{where}: "
                         f"{exc.strerror or exc}") from None
    return path


# ----------------------------------------------------------------------------
# Execution


def input_hash(path: Path, values: Mapping[str, Any]) -> str:
    """Hash of everything an executed notebook depends on.

    The notebook source, every module of the package, the parameter values
    and the locked environment.
    """
    h = hashlib.sha256()

    def add(label: str, data: bytes):
        h.update(label.encode() + b"\0" + hashlib.sha256(data).digest())

    add("notebook", path.read_bytes())
    for mod in sorted((REPO / "balloonlqr").glob("*.py")):
        add(f"package/{mod.name}", mod.read_bytes())
    lock = REPO / "environment.lock"
    if lock.exists():
        add("environment.lock", lock.read_bytes())
    add("parameters", json.dumps(values, sort_keys=True).encode())
    return h.hexdigest()


def _strip_execution_metadata(nb) -> float | None:
    """Remove papermill's and nbclient's timestamps and durations; return the run time.

    Consecutive pieces of one stream are joined too: the kernel splits
    printed text into outputs wherever its flushes happen to fall, which
    would make two executions of the same code differ.
    """
    duration = nb.metadata.pop("papermill", {}).get("duration")
    for cell in nb.cells:
        cell.metadata.pop("papermill", None)
        cell.metadata.pop("execution", None)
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


@contextlib.contextmanager
def _perturbation(perturb: float):
    """Set the round-off check's ``BALLOONLQR_PERTURB`` for the kernels started inside."""
    old = os.environ.get(PERTURB_ENV)
    if perturb:
        os.environ[PERTURB_ENV] = repr(float(perturb))
    else:
        os.environ.pop(PERTURB_ENV, None)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(PERTURB_ENV, None)
        else:
            os.environ[PERTURB_ENV] = old


def _kernel_manager(log: Path, launched: list):
    """A kernel manager whose kernel writes its stderr to ``log``, not to the terminal.

    The kernel's own warnings (transport, and the tracebacks of its message
    loop when it is interrupted) are noise on the command line; a failing
    cell is reported from the notebook's error output instead.  Each manager
    that launches a kernel is appended to ``launched``, so that
    :func:`_stop_kernels` can make sure no kernel outlives the run.
    """
    from jupyter_client.manager import AsyncKernelManager

    class QuietKernelManager(AsyncKernelManager):
        async def _async_launch_kernel(self, kernel_cmd, **kw):
            with open(log, "ab") as fh:  # the child gets its own copy of the descriptor
                kw["stderr"] = fh
                await super()._async_launch_kernel(kernel_cmd, **kw)
            launched.append(self)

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


def execute(path: Path, values: Mapping[str, Any], out_dir: Path, *, progress: bool = True,
            hash_: str | None = None, perturb: float = 0.0) -> tuple[Path, Path, float]:
    """Execute one notebook with papermill into ``out_dir``.

    The notebook runs in a temporary directory under
    :func:`tempfile.gettempdir`, outside ``out_dir``; only when it has
    finished and written its results JSON is ``out_dir`` created (if need
    be) and are the two files moved into place (copied first when the
    temporary directory is on another file system, then renamed).  A
    failure, an interrupt or a kill therefore never leaves anything in
    ``out_dir``, not even the directory, and never overwrites a good earlier run.

    Returns
    -------
    notebook, results : Path
        The executed notebook and its results JSON.
    seconds : float
        Execution time as papermill recorded it.

    Raises
    ------
    NotebookFailed
        If a cell raises, naming the cell; or if no results JSON was written.

    With ``perturb`` = δ ≠ 0, every default plant value is changed by a
    relative ±δ in the kernel (the round-off check, see
    :mod:`balloonlqr.model.params`), and the notebook's metadata records δ.
    """
    import nbformat
    import papermill as pm
    from nbclient.exceptions import DeadKernelError

    out_dir = Path(out_dir)
    stem = path.stem
    launched: list = []
    with tempfile.TemporaryDirectory(prefix=f"balloonlqr-{stem}-") as tmp:
        tmp = Path(tmp)
        nb_tmp = tmp / f"{stem}.ipynb"
        try:
            with _perturbation(perturb), _library_log(tmp / "kernel.log"), contextlib.ExitStack() as cleanup:
                cleanup.callback(_stop_kernels, launched)
                pm.execute_notebook(
                    str(path),
                    str(nb_tmp),
                    parameters=dict(values),
                    kernel_name=KERNEL,
                    cwd=str(tmp),
                    progress_bar=progress,
                    log_output=False,
                    kernel_manager_class=_kernel_manager(tmp / "kernel.log", launched),
                )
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
        json_tmp = tmp / f"{stem}.json"
        if not json_tmp.exists():
            raise NotebookFailed(f"{path.name} ran but wrote no {stem}.json; nothing was written")
        nb = nbformat.read(nb_tmp, as_version=4)
        seconds = _strip_execution_metadata(nb) or 0.0
        nb.metadata["balloonlqr"] = {
            "source": f"notebooks/{path.name}",
            "parameters": dict(values),
            "input_hash": hash_ or input_hash(path, values),
        }
        if perturb:
            nb.metadata["balloonlqr"]["perturbation"] = float(perturb)
        nbformat.write(nb, nb_tmp)
        targets = (out_dir / f"{stem}.ipynb", out_dir / f"{stem}.json")
        try:
            out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise NotebookFailed(f"{path.name} ran, but --out {out_dir} cannot be created: "
                                 f"{exc.strerror or exc}") from None
        for companion in sorted(tmp.glob(f"{stem}_*")):   # files the results JSON names, e.g. a samples table
            _install(companion, out_dir / companion.name)
        _install(json_tmp, targets[1])
        _install(nb_tmp, targets[0])
    return targets[0], targets[1], float(seconds)


def _install(src: Path, dst: Path) -> None:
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


def _up_to_date(target: Path, hash_: str) -> bool:
    if not (target.exists() and target.with_suffix(".json").exists()):
        return False
    try:
        meta = json.loads(target.read_text(encoding="utf-8"))["metadata"]
        return meta.get("balloonlqr", {}).get("input_hash") == hash_
    except (ValueError, KeyError):
        return False


def build_book(*, force: bool = False, html: bool = True, out=sys.stdout) -> int:
    """Execute every notebook into ``book/`` and build the HTML book.

    Notebooks whose inputs (see :func:`input_hash`) are unchanged since the
    committed execution are skipped unless ``force``.  Execution times go to
    ``_build/execution_times.json``, never into the committed notebooks.
    """
    nbs = notebooks()
    timings = {}
    if TIMINGS_FILE.exists():
        timings = json.loads(TIMINGS_FILE.read_text(encoding="utf-8"))
    start = time.perf_counter()
    executed = set()
    for i, path in enumerate(nbs, 1):
        h = input_hash(path, {})
        target = BOOK_DIR / f"{path.stem}.ipynb"
        if not force and _up_to_date(target, h):
            print(f"[{i}/{len(nbs)}] {path.stem}: inputs unchanged, kept", file=out, flush=True)
            continue
        print(f"[{i}/{len(nbs)}] {path.stem}: executing", file=out, flush=True)
        _, _, seconds = execute(path, {}, BOOK_DIR, hash_=h)
        timings[path.stem] = round(seconds, 1)
        executed.add(path.stem)
        print(f"[{i}/{len(nbs)}] {path.stem}: done in {seconds:.1f} s", file=out, flush=True)
    BUILD_DIR.mkdir(exist_ok=True)
    TIMINGS_FILE.write_text(json.dumps(timings, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    bookpages.write_build_record(BOOK_DIR, [p.stem for p in nbs], timings, executed, environment_record())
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


def verify_run(directory: str | None, *, rtol: float, atol: float, perturb: float = 0.0,
               out=sys.stdout) -> int:
    """``balloonlqr verify``: compare results with the book's; returns the exit status.

    Without ``directory``, every notebook is first executed with its defaults
    into a temporary folder (removed afterwards).
    """
    with contextlib.ExitStack() as stack:
        if directory is None:
            tmp = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="balloonlqr-verify-")))
            nbs = notebooks()
            for i, path in enumerate(nbs, 1):
                print(f"[{i}/{len(nbs)}] {path.stem}: executing", file=out, flush=True)
                execute(path, {}, tmp, progress=False, perturb=perturb)
            directory = tmp
            where = "a fresh run of every notebook" + (f" (perturbation {perturb:g})" if perturb else "")
        else:
            directory = Path(directory)
            if not directory.is_dir():
                raise UsageError(f"verify: DIR {str(directory)!r} is not a directory")
            where = str(directory)
        try:
            stems, diffs, notes = verify.verify_dir(directory, BOOK_DIR, rtol=rtol, atol=atol)
        except FileNotFoundError as exc:
            raise UsageError(f"verify: {exc}") from None
    rule = f"|a - b| <= {atol:g} + {rtol:g} |b|"
    if notes:
        print("note: this machine's environment differs from the book's (not a difference of results):",
              file=out)
        print(verify.format_differences(notes), file=out)
    if not diffs:
        print(f"reproduced: {len(stems)} results files of {where} agree with book/ ({rule}): "
              + ", ".join(stems), file=out)
        return 0
    print(f"NOT reproduced: {len(diffs)} values of {where} differ from book/ ({rule}):", file=out)
    print(verify.format_differences(diffs), file=out)
    return 1


def _tolerance(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def _perturb_value(text: str) -> float:
    try:
        return check_perturbation(text, "the value")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).replace("the value must be", "must be")) from None


# ----------------------------------------------------------------------------
# Command line


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="balloonlqr",
        description="Run the balloonlqr chapters with new parameters, or build the book.",
    )
    sub = ap.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="execute one notebook with parameters")
    run.add_argument("notebook", help="notebook name, e.g. lqr_synthesis")
    run.add_argument("-p", "--parameter", nargs=2, action="append", default=[],
                     metavar=("NAME", "VALUE"), help="set a parameter; VALUE is parsed as YAML")
    run.add_argument("-f", "--file", action="append", default=[], metavar="PARAMS.yaml",
                     help="YAML file of name: value parameters")
    run.add_argument("--out", default="runs", metavar="DIR",
                     help="output directory (default: ./runs)")
    run.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    run.add_argument("--perturb", type=_perturb_value, default=0.0, metavar="DELTA",
                     help="change every default plant value by a relative ±DELTA (round-off check)")

    book = sub.add_parser("book", help="execute every notebook into book/ and build the HTML")
    book.add_argument("--force", action="store_true", help="re-execute even unchanged notebooks")
    book.add_argument("--no-html", action="store_true", help="execute only; skip Jupyter Book")

    sub.add_parser("list", help="list the notebooks and their parameters")

    ver = sub.add_parser("verify", help="did this machine reproduce the book? compare results JSON by tolerance",
                         description="Compare DIR/<stem>.json with book/<stem>.json key by key; without DIR, "
                                     "execute every notebook into a temporary folder first.")
    ver.add_argument("dir", nargs="?", default=None, metavar="DIR",
                     help="folder of results JSON, e.g. the --out of balloonlqr run")
    ver.add_argument("--rtol", type=_tolerance, default=RTOL, help=f"relative tolerance (default {RTOL:g})")
    ver.add_argument("--atol", type=_tolerance, default=ATOL,
                     help=f"absolute floor for round-off-sized values (default {ATOL:g})")
    ver.add_argument("--perturb", type=_perturb_value, default=0.0, metavar="DELTA",
                     help="without DIR: change every default plant value by a relative ±DELTA (round-off check)")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``balloonlqr`` command; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "list":
            print(list_text())
            return 0
        if args.command == "book":
            return build_book(force=args.force, html=not args.no_html)
        if args.command == "verify":
            if args.dir is not None and args.perturb:
                raise UsageError("verify: --perturb applies only without DIR (it changes the execution)")
            return verify_run(args.dir, rtol=args.rtol, atol=args.atol, perturb=args.perturb)
        path = resolve_notebook(args.notebook)
        out = check_out_dir(args.out)
        values = parse_overrides(args.parameter, args.file)
        check_values(path, values)
        nb, js, seconds = execute(path, values, out, progress=not args.no_progress, perturb=args.perturb)
        extra = "".join(f", {p}" for p in sorted(Path(js).parent.glob(f"{path.stem}_*")))
        print(f"wrote {nb}{extra} and {js} ({seconds:.1f} s)")
        return 0
    except KeyboardInterrupt:
        # nbclient's cell tasks die with the kernel; asyncio would report each at exit
        logging.getLogger("asyncio").setLevel(logging.CRITICAL)
        print("balloonlqr: interrupted; nothing was written", file=sys.stderr)
        return 130
    except UsageError as exc:
        print(f"balloonlqr: error: {exc}", file=sys.stderr)
        return 2
    except NotebookFailed as exc:
        print(f"balloonlqr: notebook failed: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
