"""One home for the setup: the chapters' parameter defaults are the package's values."""

import dataclasses
import json
import re
from pathlib import Path

import pytest

from balloonlqr.cli import main as cli
from balloonlqr.model import paper
from balloonlqr.design import study
from balloonlqr.model.params import BalloonParams
from balloonlqr.studies.pointing import SOURCES, PointingConfig
from balloonlqr.studies.uncertainty import STRESS_DISTRIBUTIONS

REPO = Path(__file__).resolve().parents[1]
W, C, RUN = study.WEIGHTS, study.CASES, study.RUN

#: notebook parameter -> the package value its default must equal
HOME = {
    "mimo_Q_diag": list(W["mimo"].Q_diag), "mimo_R_diag": list(W["mimo"].R_diag),
    "siso_Q_diag": list(W["siso"].Q_diag), "siso_R_diag": list(W["siso"].R_diag),
    "elevation_Q_diag": list(W["elevation"].Q_diag), "elevation_R_diag": list(W["elevation"].R_diag),
    "dt": RUN["dt"], "command_deg": RUN["command_deg"], "flywheel_rpm": RUN["flywheel_rpm"],
    "t_final": RUN["t_final"], "siso_t_final": RUN["siso_t_final"],
    "command_entry": RUN["command_entry"], "drive": RUN["drive"],
    "P_friction": C["mimo"]["P"].friction, "P_motor_constant": C["mimo"]["P"].motor_constant,
    "M_friction": C["mimo"]["M"].friction, "M_motor_constant": C["mimo"]["M"].motor_constant,
    "P_siso_decoupler_constant": C["siso"]["P"].motor_constant,
    "friction_variation": C["mimo"]["P"].friction, "motor_constant_variation": C["mimo"]["P"].motor_constant,
    "siso_motor_constant_variation": C["siso"]["P"].motor_constant,
    **{name: getattr(BalloonParams(), name) for name in BalloonParams.field_names()},
    **{f.name: getattr(PointingConfig(), f.name) for f in dataclasses.fields(PointingConfig)},
    "sources": list(SOURCES),
    "distributions": {}, "stress_distributions": STRESS_DISTRIBUTIONS,
}
#: parameters that belong to one chapter only (run lengths, grids, switches, examples)
OWN = {"plant", "mode", "back_emf_varies", "conservation_t_final", "friction_t_final", "omega_min", "omega_max",
       "n_omega", "loop_model", "example_mimo_R_diag", "map_friction", "map_motor_constant", "eq46_map_stride",
       "mu_points_per_decade", "mu_complex_fraction",
       "duration_s", "slew_duration_s", "seed", "substeps", "reference_s",
       "n_samples", "chunk_size", "scheduler", "n_workers", "progress", "back_emf_tied", "loop",
       "overshoot_limit_ratio", "hold_samples", "hold_duration_s", "hold_seed", "stress_samples",
       "sobol_base_samples", "eq46_points_per_decade"}

PARAMS = [(p.stem, name, info["default"]) for p in cli.notebooks()
          for name, info in cli.notebook_parameters(p).items()]


@pytest.mark.parametrize("stem, name, default", PARAMS, ids=[f"{s}:{n}" for s, n, _ in PARAMS])
def test_notebook_default_is_the_package_value(stem, name, default):
    assert name in HOME or name in OWN, f"{stem}: parameter {name!r} has no home: add it to study or to OWN"
    if name in HOME:
        assert default == HOME[name]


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
