"""The Explore page's grids (issue 20): what they hold, and that any point equals what ``balloonlqr run`` gives.

Five grid points drawn at random (an explicit SeedSequence) are rerun with the source chapter's command that
the page shows for them, and compared with verify's tolerances (:func:`balloonlqr.book.verify.compare`).
"""

import json
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from balloonlqr.book import explore_page, verify
from balloonlqr.book.pages import explore as page
from balloonlqr.chapters import explore
from balloonlqr.studies import explore as grid_module

REPO = Path(__file__).resolve().parents[1]
#: The draw of the five points: SeedSequence(SEED), three Fig. 6 points and two Figs. 9-10 cells.
SEED, N_FIG6, N_SV = 20261220, 3, 2


@pytest.fixture(scope="module")
def grids(fresh_runs):
    rec = json.loads((fresh_runs / "09_explore.json").read_text())
    curves = explore_page.read_curves(fresh_runs / rec["curves_file"])
    return rec, curves


def test_the_grids_are_the_stated_ones(grids):
    rec, curves = grids
    P = explore.Params()
    pts = rec["fig6"]["points"]
    assert len(pts) == len(P.fig6_scales) ** 2 * len(P.fig6_command_entries) * len(P.fig6_drives) == 100
    assert rec["fig6"]["weights"] == [3, 2]                      # Ė_ψ (1000) and E_ψ (50) of Table 2
    assert len(curves["fig6"]["angle_deg"]) == 100 and len(curves["fig6"]["t"]) == 301
    assert len(rec["sv"]["cells"]) == 3 * len(P.sv_frictions) * len(P.sv_motor_constants) == 27
    assert [(m["loop"], m["loop_model"]) for m in rec["maps"]["loops"]] == [
        ("mimo", "design"), ("mimo", "motor"), ("mimo", "design_gains_on_motor"), ("siso", "motor")]
    # the paper's weights, error entry and voltage drive: the time-response chapter's Fig. 6 (book/05)
    nominal = next(p for p in pts if p["scale_first"] == p["scale_second"] == 1 and p["command_entry"] == "error"
                   and p["drive"] == "voltage")
    tr = json.loads((REPO / "book" / "05_time_responses.json").read_text())["mimo"]["nominal"]
    assert verify.compare({k: tr[k] for k in grid_module.FIG6_METRICS},
                          {k: nominal[k] for k in grid_module.FIG6_METRICS}) == []


def test_the_motor_loop_boxes_are_the_singular_value_chapters(grids, fresh_runs):
    rec, _ = grids
    sv = json.loads((fresh_runs / "04_singular_values.json").read_text())
    mimo = next(m for m in rec["maps"]["loops"] if m["loop"] == "mimo" and m["loop_model"] == sv["loop_model"])
    assert verify.compare({k: sv["mu"][k] for k in ("k_mu", "k_eq46", "k_exact", "k_exact_independent")},
                          {k: mimo[k] for k in ("k_mu", "k_eq46", "k_exact", "k_exact_independent")}) == []


def _run(command: str, out: Path) -> dict:
    args = shlex.split(command)
    assert args[:2] == ["balloonlqr", "run"]
    r = subprocess.run([sys.executable, "-m", "balloonlqr", *args[1:], "--out", str(out)], capture_output=True,
                       text=True, cwd=REPO)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(next(out.glob("[0-9][0-9]_*.json")).read_text())


def test_five_random_grid_points_equal_balloonlqr_run(grids, tmp_path):
    """Issue 20, Done: each point's rerun command gives the point's values, within verify's tolerances."""
    rec, curves = grids
    rng = np.random.default_rng(np.random.SeedSequence(SEED))
    fig6 = rng.choice(len(rec["fig6"]["points"]), N_FIG6, replace=False)
    cells = [c for c in range(len(rec["sv"]["cells"])) if not isinstance(rec["sv"]["cells"][c]["min_gap_db"], dict)]
    sv = rng.choice(cells, N_SV, replace=False)
    for n, k in enumerate(fig6):
        point, command = rec["fig6"]["points"][k], curves["fig6"]["rerun"][k]
        run = _run(command, tmp_path / f"fig6-{n}")["mimo"]["nominal"]
        keys = grid_module.FIG6_METRICS
        assert verify.compare({key: point[key] for key in keys}, {key: run[key] for key in keys}) == [], command
    for n, k in enumerate(sv):
        cell, command = rec["sv"]["cells"][k], curves["sv"]["rerun"][k]
        run = _run(command, tmp_path / f"sv-{n}")
        assert run["robustness_test_passed"] == cell["passed"], command
        assert verify.compare({"gap": cell["min_gap_db"], "w": cell["omega_at_min_gap"], "sv": cell["min_sv_db"]},
                              {"gap": run["min_gap_db"], "w": run["omega_at_min_gap_rad_s"],
                               "sv": run["min_sv_return_difference_db"]}) == [], command


def test_a_placeholder_names_its_figure_and_labels_it():
    html = explore_page.placeholder("fig6", 'overshoot < 3° & "more"')
    assert 'id="explore-fig6"' in html and 'role="figure"' in html
    assert 'aria-label="overshoot &lt; 3° &amp; &quot;more&quot;"' in html
    assert html.endswith('<script src="../_static/explore/fig6.js"></script>')
    with pytest.raises(ValueError, match="figure = 'fig7'"):
        explore_page.placeholder("fig7", "")


@pytest.mark.parametrize("name, value, message", [
    ("fig6_scales", [0.5, 2.0], "must be at least two increasing scales > 0, among them 1"),
    ("fig6_drives", ["voltage", "torque"], "must be a list of distinct values among ['voltage', 'current']"),
    ("sv_frictions", [-1.5, 0.0], "-1.5: variation friction must be >= -1, got -1.5"),
    ("sv_frictions", [], "must be 1 to 9 distinct relative changes, among them 0 (nominal)"),
    ("sv_motor_constants", [-1.0, 0.0], "-1.0: variation motor_constant must be > -1, got -1.0"),
    ("sv_motor_constants", [0, 1e308], "1e+308: BalloonParams.K_E (elevation motor constant) must be finite"),
    ("sv_n_omega", 10, "must be an integer from 50 to 4000"),
    ("fig6_scales", "14", "must be a list of numbers, got a string"),
    ("fig6_scales", [True, 2], "must be a list of numbers"),
])
def test_bad_grids_are_refused_by_name(name, value, message):
    with pytest.raises(ValueError, match=None) as e:
        explore.Params.from_values({name: value})
    assert f"{name} = {value!r}: {message}" in str(e.value)


def test_the_rerun_commands_carry_the_weights_exactly():
    """Every command names both MIMO weights in full (the Explore chapter's own, scaled for Fig. 6)."""
    P = explore.Params.from_values({"mimo_R_diag": [1, 3]})
    point = {"Q_diag": [1, 0, 50, 1000 / 3, 0], "command_entry": "integral", "drive": "current"}
    assert page.rerun_fig6(P, point) == (
        "balloonlqr run time_responses -p mimo_Q_diag '[1, 0, 50, 333.3333333333333, 0]' -p mimo_R_diag '[1, 3]' "
        "-p command_entry integral -p drive current")
    cell = {"loop_model": "design", "friction": -1.0, "motor_constant": 0.5}
    assert page.rerun_sv(P, cell).startswith("balloonlqr run singular_values -p mimo_Q_diag '[1, 0, 50, 1000, 0]' "
                                             "-p mimo_R_diag '[1, 3]' -p n_omega 400 -p loop_model design "
                                             "-p friction_variation -1 -p motor_constant_variation 0.5")
    assert "-p map_friction '[-1, 4, 26]' -p map_motor_constant '[-0.99, 2.01, 31]'" in page.rerun_map(
        P, "siso", "motor")
