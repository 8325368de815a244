"""One home for the setup: each chapter's parameters live in its ``Params``, their defaults are the package's.

The tests loop over the chapters' dataclasses (``balloonlqr.chapters``): none of them types a
default.  The house's limits (issue 17, Done means) are counted here too.
"""

import ast
import json
import re
from collections import defaultdict
from pathlib import Path

import pytest

from balloonlqr.chapters.base import check_type, type_name
from balloonlqr.cli.common import notebooks
from balloonlqr.cli.params_io import chapter_params
from balloonlqr.design import study
from balloonlqr.model import paper
from balloonlqr.model.params import BalloonParams

REPO = Path(__file__).resolve().parents[1]
W, C, RUN = study.WEIGHTS, study.CASES, study.RUN
PARAMS = {p.stem: chapter_params(p) for p in notebooks()}
FIELDS = [(stem, name, info) for stem, P in PARAMS.items() for name, info in P.fields_info().items()]
IDS = [f"{stem}:{name}" for stem, name, _ in FIELDS]

#: parameter name -> the package value its default must equal, derived from the package's homes
HOME = {
    **{f"{loop}_{m}_diag": list(getattr(w, f"{m}_diag")) for loop, w in W.items() for m in "QR"},
    **dict(RUN),
    **{name: getattr(BalloonParams(), name) for name in BalloonParams.field_names()},
}
#: Limits of the house: lines of a module, of a function, of a compiled (numba) kernel.
MAX_MODULE_LINES, MAX_FUNCTION_LINES, MAX_KERNEL_LINES = 600, 80, 150


@pytest.mark.parametrize("stem, name, info", FIELDS, ids=IDS)
def test_every_parameter_has_a_meaning_and_a_type_its_default_has(stem, name, info):
    assert info["help"].strip(), f"{stem}: {name} has no one-line meaning"
    assert type_name(info["type"]) != "Any", f"{stem}: {name} has no type"
    assert check_type(name, info["type"], info["default"]) == info["default"]
    if info["choices"] is not None:
        assert info["default"] in info["choices"]


@pytest.mark.parametrize("stem", PARAMS)
def test_the_defaults_pass_their_own_checks(stem):
    P = PARAMS[stem]
    assert P.from_values({}) == P()
    assert json.loads(json.dumps(P().record())) == P().record()  # the results file's parameters.notebook


def test_a_name_shared_by_chapters_has_one_default():
    defaults = defaultdict(dict)
    for stem, name, info in FIELDS:
        defaults[name][stem] = info["default"]
    differ = {n: d for n, d in defaults.items() if any(v != next(iter(d.values())) for v in d.values())}
    assert differ == {}


@pytest.mark.parametrize("stem, name, info", [f for f in FIELDS if f[1] in HOME],
                         ids=[i for i, f in zip(IDS, FIELDS) if f[1] in HOME])
def test_a_default_with_a_home_in_the_package_is_the_package_value(stem, name, info):
    assert info["default"] == HOME[name]


def _functions(tree):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


def _is_kernel(fn) -> bool:
    """A numba-compiled function: decorated with ``njit``/``jit`` (``numba.njit(...)`` too)."""
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("njit", "jit"):
            return True
    return False


MODULES = sorted((REPO / "balloonlqr").rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(REPO)))
def test_modules_and_functions_are_short(path):
    text = path.read_text(encoding="utf-8")
    lines = len(text.splitlines())
    assert lines <= MAX_MODULE_LINES, f"module of {lines} lines"
    long = {}
    for fn in _functions(ast.parse(text)):
        n = fn.end_lineno - fn.lineno + 1
        if n > (MAX_KERNEL_LINES if _is_kernel(fn) else MAX_FUNCTION_LINES):
            long[f"{fn.name} (line {fn.lineno})"] = n
    assert long == {}, "functions over 80 lines (compiled kernels: 150)"


def _imports(path: Path) -> set:
    """The package's modules that ``path`` imports, at any depth of its code (``TYPE_CHECKING`` blocks too)."""
    name = ".".join(path.relative_to(REPO).with_suffix("").parts).removesuffix(".__init__")
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            parent = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package  # level 1: "."
            base = ".".join(filter(None, [parent if node.level else "", node.module or ""]))
            out |= {base} | {f"{base}.{a.name}" for a in node.names}
    return out


def test_the_package_imports_form_no_cycle():
    """The data flow one way (model → design → sim → studies → chapters → book): no module imports, even
    for type hints only, a module that imports it back, at any remove (issue 32: ``design.mu`` and
    ``design.stability`` did, until the LFT got its own room, ``design.lft``)."""
    names = {".".join(p.relative_to(REPO).with_suffix("").parts).removesuffix(".__init__"): p for p in MODULES}
    graph = {n: (_imports(p) & names.keys()) - {n} for n, p in names.items()}
    state, cycles = {}, []

    def visit(n, path):
        state[n] = "open"
        for m in sorted(graph[n]):
            if state.get(m) == "open":
                cycles.append(path[path.index(m):] + [m])
            elif m not in state:
                visit(m, path + [m])
        state[n] = "done"

    for n in sorted(graph):
        if n not in state:
            visit(n, [n])
    assert cycles == []
    assert "balloonlqr.design.lft" in graph["balloonlqr.design.mu"] & graph["balloonlqr.design.stability"]


def test_the_setup_is_the_papers():
    assert study.weights("mimo") == (paper.TABLE2["mimo"]["Q_diag"], paper.TABLE2["mimo"]["R_diag"])
    assert study.weights("siso") == (paper.TABLE2["siso"]["Q_diag"], paper.TABLE2["siso"]["R_diag"])
    assert "chosen here" in W["elevation"].source
    p = BalloonParams()
    P = study.case_params(p, "mimo", "P")
    assert P.mu_W == pytest.approx(2 * p.mu_W) and P.K_D == pytest.approx(0.5 * p.K_D) and P.Kb_D == p.Kb_D
    Ps = study.case_params(p, "siso", "P")
    assert Ps.K_D == pytest.approx(0.8 * p.K_D) and Ps.K_W == p.K_W and Ps.mu_D == p.mu_D
    M = study.case_params(p, "mimo", "M", back_emf_varies=True)
    assert M.mu_D == 0.0 and M.Kb_W == pytest.approx(1.5 * p.Kb_W)
    assert list(study.cases(p, "siso")) == ["nominal", "P", "M"]
    with pytest.raises(ValueError, match="case must be 'nominal', 'P' or 'M', got 'Q'"):
        study.case_params(p, "mimo", "Q")
    with pytest.raises(ValueError, match=r"loop must be one of \('mimo', 'siso', 'elevation'\), got 'pitch'"):
        study.weights("pitch")


def test_no_notebook_types_the_table2_weights():
    """The Table 2 weights and the P/M variations appear in code only through the package."""
    pattern = re.compile(r"\[1, 0, 50, 1000, 0\]|\[2, 20, 0\]|friction=-?1\.0, motor_constant")
    for nb in sorted((REPO / "notebooks").glob("*.ipynb")):
        cells = json.loads(nb.read_text(encoding="utf-8"))["cells"]
        code = ["".join(c["source"]) for c in cells
                if c["cell_type"] == "code" and "parameters" not in c["metadata"].get("tags", [])]
        assert not any(pattern.search(c) for c in code), nb.name


def test_every_errata_evidence_names_an_existing_test():
    for e in paper.ERRATA:
        for ref in e["evidence"].split("; "):
            path, name = ref.split("::")
            text = (REPO / path).read_text(encoding="utf-8")
            assert re.search(rf"^def {re.escape(name)}\(", text, re.M), ref
