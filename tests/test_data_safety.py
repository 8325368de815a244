"""Issue 30, data safety and paths: a full disk loses nothing, one run at a time per folder, bounded inputs.

* 1: a run's files are staged on the output folder's file system and renamed into place together
  (:func:`balloonlqr.cli.runner.install_all`): on a full disk the folder stays as it was, and
  a folder the run would create is not left behind.  The full disk is a real one: a 64 kB tmpfs
  mounted for the test (the tests run as root in CI); where mounting is not permitted, the copy
  fails by injection instead (``ENOSPC`` from :func:`balloonlqr.cli.runner.install`), and the test says which.
* 2: a second run into a folder that a run holds is refused, status 2, before it executes.
* 3: a parameter file larger than 1 MiB (``-f /dev/zero``) is refused in one line.
* 6: ``--out '~/x'`` expands ``~``; a folder inside ``.git`` is refused; a blank ``--out`` is quoted.
* 8: only the files written are reported (a file already in the folder is not).
* 9: two ``-f`` files that both set ``plant`` are merged key by key.
"""

import errno
import os
import shutil
import subprocess
import uuid
from pathlib import Path

import pytest

from balloonlqr.cli import outdir, params_io, runner
from balloonlqr.cli.common import NotebookFailed, UsageError
from balloonlqr.cli.main import main

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def small_disk(tmp_path, monkeypatch):
    """A folder on a full-able file system: a 64 kB tmpfs, or (where mounting is refused) an injected ENOSPC."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)], capture_output=True)
    if r.returncode == 0:
        yield mnt, "tmpfs"
        subprocess.run(["umount", str(mnt)], check=True)
        return
    real = runner.install

    def full(src, dst):
        if str(dst).startswith(str(mnt)) and Path(src).stat().st_size > 32 * 1024:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(src, dst)

    monkeypatch.setattr(runner, "install", full)
    yield mnt, "injection"


def _run_files(where: Path, sizes: dict) -> list:
    where.mkdir(parents=True, exist_ok=True)
    files = []
    for name, size in sizes.items():
        (where / name).write_bytes(os.urandom(size))
        files.append(where / name)
    return files


def _tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_full_disk_leaves_the_output_folder_as_it_was(small_disk, tmp_path):
    mnt, how = small_disk
    out = mnt / "runs"
    _run_files(out, {"03_lqr_synthesis.json": 4096, "03_lqr_synthesis.ipynb": 8192})     # an earlier run
    before = _tree(mnt)
    files = _run_files(Path(os.environ.get("TMPDIR", "/tmp")) / f"bl-{uuid.uuid4().hex}",
                       {"03_lqr_synthesis.json": 4096, "03_lqr_synthesis.ipynb": 200_000})   # too large to fit
    with pytest.raises(NotebookFailed) as exc:
        runner.install_all(files, out, what="03_lqr_synthesis.ipynb")
    assert "\n" not in str(exc.value) and f"{out} is as it was" in str(exc.value), how
    assert _tree(mnt) == before, how                      # no new JSON beside the old notebook, no staging left
    # a folder that the run would have created is not left behind holding part of the run
    with pytest.raises(NotebookFailed):
        runner.install_all(files, mnt / "new" / "deeper", what="03_lqr_synthesis.ipynb")
    assert _tree(mnt) == before and not (mnt / "new").exists(), how
    shutil.rmtree(files[0].parent)


def test_the_files_are_installed_together_and_only_they_are_reported(tmp_path):
    out = tmp_path / "out"
    _run_files(out, {"03_lqr_synthesis_notes.txt": 10})
    files = _run_files(tmp_path / "run", {"03_lqr_synthesis.json": 10, "03_lqr_synthesis.ipynb": 10})
    assert runner.install_all(files, out, what="x") == [out / "03_lqr_synthesis.json", out / "03_lqr_synthesis.ipynb"]
    assert sorted(p.name for p in out.iterdir()) == ["03_lqr_synthesis.ipynb", "03_lqr_synthesis.json",
                                                      "03_lqr_synthesis_notes.txt"]
    fresh = tmp_path / "a" / "b"
    assert runner.install_all(_run_files(tmp_path / "run2", {"x.json": 1}), fresh, what="x") == [fresh / "x.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "out", "run", "run2"]      # no staging left


def test_a_second_run_into_a_held_folder_is_refused_before_it_runs(tmp_path, capsys):
    out = tmp_path / "D"
    with outdir.lock(out):
        assert main(["run", "state_spaces", "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "another balloonlqr run is writing there now" in err
    assert not out.exists() and list(tmp_path.iterdir()) == []        # the lock file is gone with the lock


def test_an_endless_parameter_file_is_refused():
    with pytest.raises(UsageError, match=r"parameter file /dev/zero is larger than 1 MiB \(or endless\)"):
        params_io.parse_overrides((), ["/dev/zero"])


def test_two_files_that_set_plant_are_merged_key_by_key(tmp_path):
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    a.write_text("plant: {g: 32.2, K_D: 0.3}\ndt: 0.1\n")
    b.write_text("plant: {K_D: 0.3105}\n")
    assert params_io.parse_overrides([["plant", "{mu_D: 0.1}"]], [str(a), str(b)]) == {
        "plant": {"g": 32.2, "K_D": 0.3105, "mu_D": 0.1}, "dt": 0.1}


@pytest.mark.parametrize("given, message", [
    ("/x/.git/objects", "is inside a .git folder"),
    (str(REPO / ".git" / "runs"), "is inside a .git folder"),
    (" ", "--out ' ' is empty or blank"),
    ("~no-such-user-here/x", "no such user's home folder"),
])
def test_out_paths_that_cannot_be_meant_are_refused(given, message):
    with pytest.raises(UsageError, match=message):
        outdir.check_out_dir(given)


def test_a_tilde_is_expanded(monkeypatch, tmp_path):
    monkeypatch.setenv("HOME", str(tmp_path))
    assert outdir.check_out_dir("~/x") == tmp_path / "x"
    assert not (tmp_path / "x").exists() and not Path("~").exists()
