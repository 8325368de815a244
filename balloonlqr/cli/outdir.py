"""Where a run may write: ``--out`` checked before anything runs (no papermill or Jupyter imported)."""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import tempfile
from pathlib import Path

from ..book import location
from .common import UsageError, quoted, shortened

__all__ = ["check_out_dir", "lock"]


def check_out_dir(out: str | os.PathLike, *, force: bool = False, option: str = "--out") -> Path:
    """Refuse an output directory that cannot be created or written, or that holds the repository's files.

    Nothing is created: the nearest existing ancestor must be a directory in
    which a directory can be made (probed with a temporary one, removed at
    once), and ``out`` itself, if it exists, must be a writable directory.  A
    symlink whose target is missing is refused (it could never become the
    folder).  Unless ``force``, a folder that is, or resolves to, the book's
    own ``book/`` or any folder of the repository that git tracks files in
    (the repository's root included) is refused too: a run there would
    overwrite the reference results or the sources.  A leading ``~`` is expanded, as a shell
    would; a folder inside a ``.git`` folder is always refused.

    Raises
    ------
    UsageError
        Naming ``option`` and the path (shortened when very long).
    """
    text = os.fspath(out)
    if text.strip() == "":
        raise UsageError(f"{option} {quoted(text)} is empty or blank; name an output directory (default: runs)")
    if text.startswith("~"):
        expanded = os.path.expanduser(text)
        if expanded.startswith("~"):
            raise UsageError(f"{option} {quoted(text)}: no such user's home folder to expand {text.split('/')[0]!r} to")
        text = expanded
    shown = shortened(text)
    path, probe = Path(text), None
    if ".git" in Path(os.path.abspath(text)).parts or ".git" in path.resolve().parts:
        raise UsageError(f"{option} {shown}: is inside a .git folder, git's own records; choose another folder")
    try:
        if path.is_symlink() and not path.exists():
            raise UsageError(f"{option} {shown}: is a symlink to {os.readlink(path)!r}, which does not exist")
        if path.exists() and not path.is_dir():
            raise UsageError(f"{option} {shown}: exists and is not a directory")
        probe = path
        while not probe.exists() and probe.parent != probe:
            probe = probe.parent
        if not probe.is_dir():
            raise UsageError(f"{option} {shown}: cannot be a directory, because {shortened(str(probe))} is a file")
        tempfile.TemporaryDirectory(prefix=".balloonlqr-probe-", dir=probe).cleanup()
        # the name itself must be creatable: each missing component within the file system's limit
        limit = os.pathconf(probe, "PC_NAME_MAX")
        for part in path.resolve().relative_to(probe.resolve()).parts:
            if len(os.fsencode(part)) > limit:
                raise OSError(errno.ENAMETOOLONG, os.strerror(errno.ENAMETOOLONG))
        protected = None if force else location.protected(path.resolve())
    except OSError as exc:
        where = "" if probe is None or probe == path else f" (in {shortened(str(probe))})"
        raise UsageError(f"{option} {shown}: cannot create a directory there{where}: "
                         f"{exc.strerror or exc}") from None
    if protected:
        raise UsageError(f"{option} {shown}: {protected}; a run there would overwrite them. Choose another "
                         f"folder, or add --force to write there anyway")
    return path


@contextlib.contextmanager
def lock(out: Path, option: str = "--out"):
    """Hold ``out`` for one run: a second run into the same folder at once is refused (exit status 2).

    The lock is an exclusive ``flock`` on a hidden file in the nearest existing folder above ``out``, named
    by a hash of ``out``'s resolved path (``out`` itself need not exist yet, and nothing is
    created for it), released and removed when the block ends, however it ends.

    Raises
    ------
    UsageError
        When another run holds the folder.
    """
    import hashlib

    out = Path(out)
    anchor = out.resolve().parent                   # beside out, never inside it: out stays as it was
    while not anchor.is_dir() and anchor.parent != anchor:
        anchor = anchor.parent
    path = anchor / f".balloonlqr-lock-{hashlib.sha256(str(out.resolve()).encode()).hexdigest()[:16]}"
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise UsageError(f"{option} {shortened(str(out))}: another balloonlqr run is writing there now; wait "
                             "for it to end, or choose another folder") from None
        try:
            yield
        finally:
            with contextlib.suppress(OSError):
                path.unlink()
    finally:
        os.close(fd)
