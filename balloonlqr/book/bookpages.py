"""Pages generated for the book from the executed chapters: the landing page's at-a-glance view.

``balloonlqr book`` writes these into ``book/_generated/`` (not committed) before Jupyter
Book renders, from what is committed: the results JSON of the summary chapter and the figures
of the executed notebooks.  Nothing is computed again.

* :func:`scoreboard` counts the summary chapter's verdicts and lists the claims that differ;
* :func:`tagged_figure` takes a figure out of an executed notebook by its cell tag
  (``fig-6``, ``fig-9``: the cells that draw those figures carry them);
* :func:`write_at_a_glance` writes ``at_a_glance.md`` and the two figures, which the
  introduction includes;
* :func:`write_build_record` writes ``build_record.md``, the execution times and the
  environment of this build (:func:`environment_record`, which the Reproducing chapter's
  results record too), which the Reproducing chapter includes.
"""

from __future__ import annotations

import base64
import hashlib
import json
import sys
from importlib import metadata
from pathlib import Path

__all__ = ["LANDING_FIGURES", "PACKAGES", "scoreboard", "tagged_figure", "write_at_a_glance", "environment_record",
           "write_build_record"]

#: The packages whose versions the environment record names.
PACKAGES = ("balloonlqr", "numpy", "scipy", "control", "slycot", "matplotlib", "papermill", "nbval",
            "jupyter-book", "sphinx", "myst-nb", "playwright")
_LOCK = Path(__file__).resolve().parents[2] / "environment.lock"

#: The figures of the landing page: cell tag, file name, caption.
LANDING_FIGURES = (
    ("fig-6", "fig6.png", "The paper's Fig. 6, reproduced: the MIMO controller's 10° step, nominal and with the "
                          "paper's off-nominal parameters P and M, on the nonlinear plant."),
    ("fig-9", "fig9.png", "The paper's Fig. 9, reproduced: singular values of the return difference of the MIMO loop; "
                          "its minimum is the −0.9 dB that Sec. V quotes."),
)


def _shown(claim: dict, key: str) -> str:
    """A claim's value as the summary shows it: its text, or its number with its unit."""
    if f"{key}_text" in claim:
        return claim[f"{key}_text"]
    v = claim[key]
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return f"{v:g}" + (f" {claim[key + '_unit']}" if f"{key}_unit" in claim else "")
    return str(v)


def scoreboard(summary: dict) -> str:
    """Markdown: how many of the paper's claims are matched, differ or cannot be checked."""
    counts = summary["counts"]
    total = sum(counts.values())
    lines = ["| claims of Secs. III–V judged | matched | differ | not checkable |", "|---|---|---|---|",
             f"| {total} | {counts['matched']} | {counts['differs']} | {counts['not checkable']} |", ""]
    differ = [c for c in summary["claims"] if c["verdict"].startswith("differs")]
    if differ:
        lines.append("The claims that differ:")
        lines.append("")
        for c in differ:
            where = c["section"] if c["section"].startswith("Table") else f"Sec. {c['section']}"
            lines.append(f"* {where}, {c['claim']}: paper {_shown(c, 'paper')}, this study {_shown(c, 'ours')}.")
    return "\n".join(lines)


def tagged_figure(book_dir: Path, tag: str) -> bytes:
    """The PNG drawn by the one cell tagged ``tag`` in the executed notebooks of ``book_dir``.

    Raises
    ------
    LookupError
        If no cell, or more than one, carries the tag, or the cell drew no PNG.
    """
    found = []
    for path in sorted(Path(book_dir).glob("[0-9][0-9]_*.ipynb")):
        nb = json.loads(path.read_text(encoding="utf-8"))
        for cell in nb["cells"]:
            if tag in cell.get("metadata", {}).get("tags", []):
                found.append((path.name, cell))
    if len(found) != 1:
        raise LookupError(f"expected one cell tagged {tag!r} in {book_dir}, found {len(found)}")
    name, cell = found[0]
    for o in cell.get("outputs", []):
        png = o.get("data", {}).get("image/png")
        if png:
            return base64.b64decode("".join(png) if isinstance(png, list) else png)
    raise LookupError(f"the cell tagged {tag!r} in {name} has no PNG output")


def write_at_a_glance(book_dir: Path) -> Path:
    """Write ``book_dir/_generated/at_a_glance.md`` and the landing figures; return the page's path."""
    book_dir = Path(book_dir)
    out = book_dir / "_generated"
    out.mkdir(exist_ok=True)
    summary = json.loads((book_dir / "00_summary.json").read_text(encoding="utf-8"))
    parts = [scoreboard(summary), ""]
    for tag, filename, caption in LANDING_FIGURES:
        (out / filename).write_bytes(tagged_figure(book_dir, tag))
        parts += [f"```{{figure}} _generated/{filename}", ":width: 640px", "", caption, "```", ""]
    page = out / "at_a_glance.md"
    page.write_text("\n".join(parts), encoding="utf-8")
    return page


def environment_record() -> dict:
    """Versions of :data:`PACKAGES`, the Python version and the SHA-256 of ``environment.lock``."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    sha = hashlib.sha256(_LOCK.read_bytes()).hexdigest() if _LOCK.exists() else None
    return {"python": sys.version.split()[0], "versions": versions, "environment_lock_sha256": sha}


def write_build_record(book_dir: Path, stems: list[str], timings: dict, executed: set, env: dict) -> Path:
    """Write ``book_dir/_generated/build_record.md``: each chapter's execution time and the environment.

    Parameters
    ----------
    stems : list of str
        The chapters, in book order.
    timings : dict
        Seconds by stem, from this or an earlier build.
    executed : set of str
        The stems that this build executed (the others were up to date).
    env : dict
        :func:`environment_record`.
    """
    lines = ["| notebook | execution time in this build |", "|---|---|"]
    for stem in stems:
        if stem in executed:
            lines.append(f"| `{stem}` | {timings[stem]:.1f} s |")
        else:
            lines.append(f"| `{stem}` | not executed (inputs unchanged since its committed run; "
                         "`balloonlqr book --force` times it) |")
    lines += ["", f"Environment: Python {env['python']}; `environment.lock` SHA-256 "
              f"`{env['environment_lock_sha256']}`.", "", "| package | version |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in env["versions"].items()]
    out = Path(book_dir) / "_generated" / "build_record.md"
    out.parent.mkdir(exist_ok=True)
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return out
