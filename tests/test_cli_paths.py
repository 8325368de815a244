"""Issue 18, defects 2-5: where a run may write, and which notebook a path names.

Each test goes through the command's entry point (``balloonlqr.cli.main.main``) and checks the
exit status, the one line on stderr, and that nothing was written or created.  None of them
starts a kernel: every refusal is decided before execution.
"""

import hashlib
import os
import shutil
from pathlib import Path

import pytest

from balloonlqr.cli import main as cli
from balloonlqr.cli.outdir import check_out_dir
from balloonlqr.cli.common import UsageError

REPO = Path(__file__).resolve().parents[1]
BOOK = REPO / "book"


def book_digest() -> str:
    h = hashlib.sha256()
    for f in sorted(BOOK.rglob("*")):
        if f.is_file():
            h.update(f.relative_to(BOOK).as_posix().encode() + f.read_bytes())
    return h.hexdigest()


def refused(capsys, *argv) -> str:
    """The one-line refusal of ``balloonlqr ARGV`` (exit status 2, no traceback)."""
    rc = cli.main(list(argv))
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.startswith("balloonlqr: error: ") and err.count("\n") == 1, err
    return err


@pytest.mark.parametrize("spelling", ["book", "./book/", "absolute", "symlink", "repo", "notebooks"])
def test_the_reference_results_and_tracked_folders_are_refused(tmp_path, monkeypatch, capsys, spelling):
    monkeypatch.chdir(REPO)
    link = tmp_path / "to-book"
    link.symlink_to(BOOK)
    out = {"book": "book", "./book/": "./book/", "absolute": str(BOOK), "symlink": str(link),
           "repo": str(REPO), "notebooks": "notebooks"}[spelling]
    before = book_digest()
    err = refused(capsys, "run", "lqr_synthesis", "-p", "mimo_R_diag", "[1, 3]", "--out", out)
    what = "book's folder" if spelling in ("book", "./book/", "absolute", "symlink") else "tracked files"
    assert what in err and "--force" in err
    assert book_digest() == before


def test_force_lets_a_run_write_into_a_tracked_folder():
    assert check_out_dir(BOOK, force=True) == BOOK
    with pytest.raises(UsageError, match="book's folder"):
        check_out_dir(BOOK)
    assert check_out_dir(REPO / "runs" / "x") == REPO / "runs" / "x"    # the default, ignored by git


def test_a_path_must_be_a_chapters_notebook(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    err = refused(capsys, "run", "/etc/state_spaces.ipynb", "--out", str(tmp_path / "o"))
    assert "notebook '/etc/state_spaces.ipynb': no such file" in err
    copy = tmp_path / "02_state_spaces.ipynb"
    shutil.copyfile(REPO / "notebooks" / "02_state_spaces.ipynb", copy)
    for name in (str(copy), "02_state_spaces.ipynb", "./02_state_spaces.ipynb"):
        err = refused(capsys, "run", name, "--out", str(tmp_path / "o"))
        assert "not one of the chapters' notebooks" in err, name
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("where", ["component", "path"])
def test_overlong_paths_are_refused_in_one_line(tmp_path, capsys, where):
    long = tmp_path / ("a" * 300) if where == "component" else tmp_path / "/".join(["b" * 200] * 25)
    for argv in (["run", "state_spaces", "--out", str(long)], ["verify", str(long)],
                 ["verify", "--out", str(long)]):
        err = refused(capsys, *argv)
        assert "File name too long" in err and len(err) < 400, argv
    # a notebook path is looked up component by component: the first that is missing answers
    err = refused(capsys, "run", str(long / "x.ipynb"))
    why = "File name too long" if where == "component" else "no such file"
    assert why in err and len(err) < 600
    assert sorted(os.listdir(tmp_path)) == []


def test_a_dangling_symlink_is_refused_before_the_kernel_starts(tmp_path, capsys):
    out = tmp_path / "out"
    out.symlink_to(tmp_path / "missing")
    err = refused(capsys, "run", "state_spaces", "--out", str(out))
    assert f"--out {out}: is a symlink to '{tmp_path / 'missing'}', which does not exist" in err
    assert sorted(os.listdir(tmp_path)) == ["out"]
