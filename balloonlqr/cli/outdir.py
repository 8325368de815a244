"""Where a run may write: ``--out`` checked before anything runs (no papermill or Jupyter imported)."""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from ..book import location
from .common import UsageError, shortened

__all__ = ["check_out_dir"]


def check_out_dir(out: str | os.PathLike, *, force: bool = False, option: str = "--out") -> Path:
    """Refuse an output directory that cannot be created or written, or that holds the repository's files.

    Nothing is created: the nearest existing ancestor must be a directory in
    which a directory can be made (probed with a temporary one, removed at
    once), and ``out`` itself, if it exists, must be a writable directory.  A
    symlink whose target is missing is refused (it could never become the
    folder).  Unless ``force``, a folder that is, or resolves to, the book's
    own ``book/`` or any folder of the repository that git tracks files in
    (the repository's root included) is refused too: a run there would
    overwrite the reference results or the sources.

    Raises
    ------
    UsageError
        Naming ``option`` and the path (shortened when very long).
    """
    text = os.fspath(out)
    shown = shortened(text)
    if text.strip() == "":
        raise UsageError(f"{option} '' is empty; name an output directory (default: runs)")
    path, probe = Path(text), None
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
