"""The ``balloonlqr`` command: run chapters with new parameters, verify a run, build the book.

``balloonlqr run NOTEBOOK [-p NAME VALUE]... [-f params.yaml] [--out DIR] [--perturb D]``
    Execute ``notebooks/NOTEBOOK`` with papermill and write ``DIR/<stem>.ipynb`` and
    ``DIR/<stem>.json`` (and any ``DIR/<stem>_*`` file the results name, such as the Monte Carlo
    chapter's samples table).  Values are YAML 1.2 (:mod:`balloonlqr.cli.params_io`) and are
    checked against the chapter's ``Params`` before the kernel starts: a refusal is exit status 2
    with nothing written.  A notebook that fails (exit 1) or is interrupted (exit 130) leaves DIR
    as it was (:mod:`balloonlqr.cli.runner`).
``balloonlqr book [--force] [--no-html]``
    Execute every notebook into ``book/`` (skipping those whose inputs are unchanged) and build
    the HTML book with Jupyter Book (:mod:`balloonlqr.cli.build`).
``balloonlqr list``
    List the notebooks and their parameters with defaults, from each chapter's ``Params``.
``balloonlqr compare RUN [REFERENCE]``
    What a run changed: each chapter's headline results against REFERENCE's (default ``book/``),
    then every value that differs beyond ``verify``'s tolerances, largest relative change first
    (:mod:`balloonlqr.book.headlines`).  Exit status 0 whatever changed.
``balloonlqr verify [DIR] [--rtol R] [--atol A] [--perturb D] [--out KEEP]``
    Compare every ``DIR/<stem>.json`` with ``book/<stem>.json`` by tolerance (see
    :mod:`balloonlqr.book.verify`); without DIR, execute every notebook first, into a temporary
    folder or into KEEP.  Exit status 0 when everything agrees, 1 when anything differs (each
    differing key is listed) or a notebook fails, 2 for a usage error.

The command imports the chapters, papermill and Jupyter only for the subcommands that need them,
so that ``--help`` and ``verify DIR`` start at once.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import signal
import sys
import tempfile
from pathlib import Path
from typing import Sequence

from ..book import verify
from ..book.verify import ATOL, RTOL
from ..model.perturbation import check_perturbation
from .common import BOOK_DIR, NotebookFailed, UsageError, quoted, resolve_notebook
from . import outdir
from .outdir import check_out_dir

__all__ = ["main", "run", "verify_run", "compare_run"]


def run(args: argparse.Namespace) -> int:
    """``balloonlqr run``: check everything, then execute one notebook into ``--out``."""
    from . import params_io  # lazy: the chapters

    path = resolve_notebook(args.notebook)
    out = check_out_dir(args.out, force=args.force)
    values = params_io.check_values(path, params_io.parse_overrides(args.parameter, args.file))
    from . import build, runner  # lazy, and only once the values have passed: papermill and Jupyter

    with outdir.lock(out):
        print(_changed_line(path, values), flush=True)
        written, seconds = runner.execute(path, values, out, progress=not args.no_progress,
                                          hash_=build.input_hash(path, values), perturb=args.perturb, html=True)
    print(f"wrote {', '.join(map(str, written[:-1]))} and {written[-1]} ({seconds:.1f} s)")
    _print_headlines(path.stem, out / f"{path.stem}.json")
    return 0


def _print_headlines(stem: str, results: Path) -> None:
    """The chapter's headline results against the book's (:mod:`balloonlqr.book.headlines`)."""
    import json

    from ..book import headlines

    reference = BOOK_DIR / results.name
    try:
        run = json.loads(results.read_text(encoding="utf-8"))
        ref = json.loads(reference.read_text(encoding="utf-8")) if reference.is_file() else None
    except (OSError, ValueError):
        return
    lines = headlines.headline_lines(stem, run, ref)
    if lines:
        print("headline results, the book's → this run's (balloonlqr compare "
              f"{quoted(str(results.parent))} lists every change):" if ref is not None else "headline results:")
        print("\n".join(f"  {line}" for line in lines))


def compare_run(run_dir: str, reference: str | None, out=None) -> int:
    """``balloonlqr compare``: what a run changed against a reference (default ``book/``); always 0."""
    from ..book import headlines

    out = out or sys.stdout
    ref_dir = Path(reference) if reference is not None else BOOK_DIR
    for label, d in (("RUN", run_dir), ("REFERENCE", str(ref_dir))):
        _check_dir_argument(d, command="compare", label=label)
    try:
        for line in headlines.compare_dirs(Path(run_dir), ref_dir):
            print(line, file=out)
    except (FileNotFoundError, ValueError) as exc:
        raise UsageError(f"compare: {exc}") from None
    return 0


def _changed_line(path: Path, values: dict) -> str:
    """One line naming the parameters that differ from the chapter's defaults (after every -f and -p)."""
    from .. import chapters  # lazy, as in run

    defaults = chapters.params_class(path.stem)().record()
    changed = [f"{k} = {v!r} (default {defaults[k]!r})" for k, v in values.items()
               if k in defaults and v != defaults[k]]
    name = path.stem.split("_", 1)[1]
    return f"running {name} with " + ("; ".join(changed) if changed else "every parameter at its default")


def verify_run(directory: str | None, *, rtol: float, atol: float, perturb: float = 0.0,
               keep: str | None = None, out=None) -> int:
    """``balloonlqr verify``: compare results with the book's; returns the exit status.

    Without ``directory``, every notebook is first executed with its defaults into ``keep``, or
    into a temporary folder removed afterwards; a chapter that fails is reported (exit status 1)
    and the others are compared.  The report goes to ``out`` (default: stdout).
    """
    import collections

    out = out or sys.stdout
    with contextlib.ExitStack() as stack:
        if directory is None:
            from . import build, runner  # lazy: papermill and Jupyter

            if keep is None:
                target = Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="balloonlqr-verify-")))
            else:
                target = check_out_dir(keep)
            failures = build.execute_all(target, perturb=perturb, out=out)
            for message in failures:
                print(f"balloonlqr: notebook failed: {message}", file=sys.stderr)
            if failures and not any(target.glob("*.json")):
                return 1
            directory = target
            where = "a fresh run of every notebook" + (f" (perturbation {perturb:g})" if perturb else "")
        else:
            failures, directory = [], Path(directory)
            if not directory.is_dir():
                raise UsageError(f"verify: DIR {str(directory)!r} is not a directory")
            where = str(directory)
        tally, skipped = collections.Counter(), []      # each class of value compared, with its rule: how many
        try:
            stems, diffs, notes = verify.verify_dir(directory, BOOK_DIR, rtol=rtol, atol=atol, tally=tally,
                                                    skipped=skipped)
        except FileNotFoundError as exc:
            raise UsageError(f"verify: {exc}") from None
    for name, why in skipped:
        print(f"not compared: {name}: {why}", file=out)
    rc = _report(stems, diffs, notes, where, verify.describe_tally(tally), out)
    return 1 if failures else rc


#: The header of each group of notes, by the top-level key of the results file that holds them
#: (:data:`balloonlqr.book.verify.PROVENANCE_KEYS`): what the values are, not a guess at their cause.
_NOTE_HEADERS = {
    "environment": "the machine's record (`environment`: the Python and package versions)",
    "statistical": "the record of the chaotic statistics (`statistical`: which keys they are, their "
                   "tolerance and the measured spread it was set from)",
}


def _report(stems, diffs, notes, where: str, rules: str, out) -> int:
    """Print the outcome of ``verify``; returns its exit status (0 agree, 1 differ).

    ``rules`` names each class of value compared, how many there were and the tolerance applied
    to it (:func:`balloonlqr.book.verify.describe_tally`); it is part of the pass line and of the
    header of the differences.  Differences of the recorded parameters come first: they explain
    the others.
    """
    for key, header in _NOTE_HEADERS.items():
        group = [d for d in notes if d.path.split(".")[1:2] == [key]]
        if group:
            print(f"note: {header} differs from the book's (a record, not a result: not compared):", file=out)
            print(verify.format_differences(group), file=out)
    other = [d for d in notes if d.path.split(".")[1:2] not in ([k] for k in _NOTE_HEADERS)]
    if other:
        print("note: a record that is not a result differs from the book's (not compared):", file=out)
        print(verify.format_differences(other), file=out)
    if not diffs:
        print(f"reproduced: {len(stems)} results files of {where} agree with book/ ({rules}): "
              + ", ".join(stems), file=out)
        return 0
    print(f"NOT reproduced: {len(diffs)} values of {where} differ from book/ ({rules}):", file=out)
    inputs, results = verify.split_parameters(diffs)
    if inputs:
        print(f"{len(inputs)} in the recorded {verify.PARAMETERS_KEY} (the inputs: they explain the rest):",
              file=out)
        print(verify.format_differences(inputs), file=out)
        if results:
            print(f"{len(results)} in the results:", file=out)
    if results:
        print(verify.format_differences(results), file=out)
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


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="balloonlqr",
                                 description="Run the balloonlqr chapters with new parameters, or build the book.")
    sub = ap.add_subparsers(dest="command", required=True)
    perturb_help = "change every default plant value by a relative ±DELTA (round-off check)"

    r = sub.add_parser("run", help="execute one notebook with parameters")
    r.add_argument("notebook", help="notebook name, e.g. lqr_synthesis")
    r.add_argument("-p", "--parameter", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                   help="set a parameter; VALUE is parsed as YAML 1.2")
    r.add_argument("-f", "--file", action="append", default=[], metavar="PARAMS.yaml",
                   help="YAML file of name: value parameters")
    r.add_argument("--out", default="runs", metavar="DIR", help="output directory (default: ./runs)")
    r.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    r.add_argument("--perturb", type=_perturb_value, default=0.0, metavar="DELTA", help=perturb_help)
    r.add_argument("--force", action="store_true",
                   help="write even into book/ or a folder of the repository that holds tracked files")

    b = sub.add_parser("book", help="execute every notebook into book/ and build the HTML")
    b.add_argument("--force", action="store_true", help="re-execute even unchanged notebooks")
    b.add_argument("--no-html", action="store_true", help="execute only; skip Jupyter Book")

    sub.add_parser("list", help="list the notebooks and their parameters")

    v = sub.add_parser("verify", help="did this machine reproduce the book? compare results JSON by tolerance",
                       description="Compare DIR/<stem>.json with book/<stem>.json key by key; without DIR, "
                                   "execute every notebook first (into a temporary folder, or --out).")
    v.add_argument("dir", nargs="?", default=None, metavar="DIR",
                   help="folder of results JSON, e.g. the --out of balloonlqr run")
    v.add_argument("--rtol", type=_tolerance, default=RTOL, help=f"relative tolerance (default {RTOL:g})")
    v.add_argument("--atol", type=_tolerance, default=ATOL,
                   help=f"absolute floor for round-off-sized values (default {ATOL:g})")
    v.add_argument("--perturb", type=_perturb_value, default=0.0, metavar="DELTA",
                   help=f"without DIR: {perturb_help}")
    v.add_argument("--out", default=None, metavar="KEEP",
                   help="without DIR: execute into KEEP and keep the files (default: a temporary folder)")
    c = sub.add_parser("compare", help="what a run changed: headline results, then every changed value",
                       description="Print what RUN's results changed against REFERENCE's (default: book/): each "
                                   "chapter's headline results first, then every value that differs beyond verify's "
                                   "tolerances, the inputs first, then the largest relative change first. Exit "
                                   "status 0 whatever changed: verify is the reproduction check.")
    c.add_argument("run", metavar="RUN", help="folder of results JSON, e.g. the --out of balloonlqr run")
    c.add_argument("reference", nargs="?", default=None, metavar="REFERENCE",
                   help="folder of the results to compare with (default: book/)")
    return ap


def _check_dir_argument(text: str, command: str = "verify", label: str = "DIR") -> None:
    """``verify DIR``, ``compare RUN``: an existing directory; a path the system cannot even look up is a usage
    error too."""
    try:
        ok = Path(text).is_dir()
        why = "is not a directory"
    except OSError as exc:
        ok, why = False, f"cannot be read: {exc.strerror or exc}"
    if not ok:
        raise UsageError(f"{command}: {label} {quoted(text)} {why}")


def _command(args: argparse.Namespace) -> int:
    if args.command == "list":
        from . import params_io  # lazy: the chapters

        print(params_io.list_text())
        return 0
    if args.command == "book":
        from . import build  # lazy: papermill and Jupyter

        return build.build_book(force=args.force, html=not args.no_html)
    if args.command == "verify":
        if args.dir is not None:
            _check_dir_argument(args.dir)
        if args.dir is not None and (args.perturb or args.out is not None):
            option = "--perturb" if args.perturb else "--out"
            raise UsageError(f"verify: {option} applies only without DIR (it changes the execution)")
        return verify_run(args.dir, rtol=args.rtol, atol=args.atol, perturb=args.perturb, keep=args.out)
    if args.command == "compare":
        return compare_run(args.run, args.reference)
    return run(args)


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where the command is, so that it unwinds (and cleans up) as Ctrl-C does."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum, frame):
    raise Terminated(signum)


@contextlib.contextmanager
def _terminating_signals():
    """While the command runs, SIGTERM and SIGHUP raise :class:`Terminated` (their handlers restored after)."""
    old = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        try:
            old[sig] = signal.signal(sig, _raise_terminated)
        except (ValueError, OSError):     # not the main thread (an embedding program): leave them alone
            pass
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def _check_environment() -> None:
    """The project's environment variables that the command reads, checked before anything imports them.

    ``BALLOONLQR_PERTURB`` (the round-off check's δ, read by :mod:`balloonlqr.model.params` at
    import) must be a number; ``BALLOONLQR_PROGRESS`` is only cosmetic (the bars' file), so the
    command removes it from its own environment (``run`` sets it for its kernel itself).
    """
    import os

    from ..model.perturbation import PERTURB_ENV
    from ..studies.progress import PROGRESS_ENV

    text = os.environ.get(PERTURB_ENV, "").strip()
    if text:
        try:
            check_perturbation(text, PERTURB_ENV)
        except ValueError as exc:
            raise UsageError(f"environment variable {exc}; unset it (balloonlqr run --perturb DELTA sets it for "
                             "a run's kernel)") from None
    os.environ.pop(PROGRESS_ENV, None)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``balloonlqr`` command; returns the exit status.

    Ctrl-C (SIGINT) exits with status 130, SIGTERM with 143 and SIGHUP with 129, each after
    the same clean-up (the kernel stopped, the temporary folder removed, ``--out`` as it was)
    and with one line on stderr.
    """
    args = _parser().parse_args(argv)
    try:
        _check_environment()
        with _terminating_signals():
            return _command(args)
    except KeyboardInterrupt as exc:
        # nbclient's cell tasks die with the kernel; asyncio would report each at exit
        logging.getLogger("asyncio").setLevel(logging.CRITICAL)
        if isinstance(exc, Terminated):
            name = signal.Signals(exc.signum).name
            print(f"balloonlqr: terminated by {name}; nothing was written", file=sys.stderr)
            return 128 + exc.signum
        print("balloonlqr: interrupted; nothing was written", file=sys.stderr)
        return 130
    except UsageError as exc:
        print(f"balloonlqr: error: {exc}", file=sys.stderr)
        return 2
    except NotebookFailed as exc:
        print(f"balloonlqr: notebook failed: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        # the reader of stdout went away (``balloonlqr verify | head``): stop quietly, as a program killed by
        # SIGPIPE does, and keep Python from reporting the failed flush of stdout at exit
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
