"""Every chapter runs at the edges of its own documented ranges (issue 30, item 10).

Each chapter runs ONCE, with ``balloonlqr run NAME -f edges.yaml --out DIR --no-progress`` as a subprocess,
its parameters at the edges ``balloonlqr list`` states (and :mod:`balloonlqr.limits.bounds` and the
validators derive), in the cheapest combination: the smallest sizes, the one-element or empty lists, the
ends of the stated ranges.  The run must exit 0 and write results whose numbers are all finite or null.

The runs go two at a time (the machine's two cores); each test then checks its own chapter's run.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import yaml

from balloonlqr.chapters import MODULES

SEED_MAX = 2**63 - 1

#: chapter -> its parameters at their edges; each value with the rule it sits on.
EDGES = {
    "dynamics": {
        "conservation_duration_s": 1e-3,        # > 0 (check_t_final): a 1 ms run, the shortest that is cheap
        "friction_duration_s": 1e-3,            # > 0 (check_t_final)
        "plant": {"mu_D": 0.0},                 # a friction coefficient >= 0 (check_plant): frictionless bearing
    },
    "lqr_synthesis": {
        "dt": 2.1e-7,                           # smallest dt: the ZOH model stays controllable (PBH min σ >= 1e-10,
                                                # synthesis.check_sample_interval; 2.01e-7 s is refused)
        "plant": {"mu_D": 0.0, "mu_W": 0.0},    # friction coefficients >= 0: no friction, only integrators
    },
    "singular_values": {
        "n_omega": 351,                         # fewest frequencies (robustness.check_frequency_grid, 50/decade)
        "map_friction": [-1.0, 4.0, 2],         # start >= -1 (closed), points >= 2 (stability.check_grid)
        "map_motor_constant": [-0.99, 2.01, 2],  # start > -1 (open), points >= 2
        "mu_points_per_decade": 5,              # >= MU_MIN_POINTS_PER_DECADE
        "mu_complex_fraction": 0.0,             # in [0, 1]: 0, purely real blocks
        "eq46_map_stride": 1000,                # >= 1, beyond the map: only its first point is tested
        "friction_variation": -1.0,             # a relative variation >= -1 (BalloonParams.varied): no friction
        "motor_constant_variation": -0.99,      # > -1
    },
    "time_responses": {
        "dt": 0.4,                              # dt·|λ|max <= 0.5 (bounds.DT_RULE: dt <= 0.439 s), dividing 30 s
        "command_deg": 180.0,                   # |command| <= 180° (bounds.COMMAND_MAX_DEG)
        "mimo_duration_s": 60.0,                # shortest run in which the nominal steps settle (the chapter's
        "siso_duration_s": 60.0,                # own check), a whole number of dt
        "flywheel_rpm": 0.0,                    # the flywheel at rest
    },
    "pointing_accuracy": {
        "sources": [],                          # may be empty: the ideal loop, the exact-hold check
        "dt": 0.4,                              # DT_RULE, as above
        "hold_duration_s": 60.4,                # > HOLD_WINDOW_S (check_hold_length), one dt over it
        "slew_duration_s": 0.4,                 # > 0, one sample
        "reference_duration_s": 0.4,            # > 0, one sample
        "envelope_duration_s": 60.4,            # > HOLD_WINDOW_S
        "envelope_seeds": 1,                    # >= 1
        "substeps": 1,                          # from 1 (check_substeps)
        "seed": SEED_MAX,                       # 0 to 2**63 - 1 (check_seed)
        "command_deg": 180.0,                   # COMMAND_MAX_DEG
        "friction_estimate_errors": [1.0],      # lists of 1 to 64 numbers: one
        "envelope_amplitudes_deg": [0.0],
        "envelope_rates_deg_s": [0.4],
        "envelope_coulomb_factors": [1.0],
        "encoder_bits": 0,                      # >= 0: no encoder count (the feed-forward reads the rate exactly)
    },
    "monte_carlo": {
        "n_samples": 2,                         # from 2
        "chunk_size": 1,                        # >= 1
        "hold_samples": 0,                      # 0: no pointing hold
        "stress_samples": 0,                    # 0: no stress test
        "sobol_base_samples": 0,                # 0: no sensitivity
        "sobol_max_base_samples": 0,
        "seed": 0,                              # check_seed: both ends, one per seed
        "hold_seed": SEED_MAX,
        "dt": 0.4,                              # DT_RULE
        "command_deg": -180.0,                  # -COMMAND_MAX_DEG
        "step_duration_s": 60.0,                # the shortest in which the median plant's step settles
        "sample_hold_duration_s": 60.4,         # > HOLD_WINDOW_S
    },
    "pointing_design": {
        "sources": [],                          # may be empty
        "mc_samples": 1,                        # >= 1
        "envelope_seeds": 1,                    # >= 1
        "dt": 0.125,                            # DT_RULE for the re-weighted design (dt <= 0.139 s)
        "design_hold_duration_s": 60.125,       # > HOLD_WINDOW_S, one dt over it
        "substeps": 1,                          # from 1
        "seed": 0,                              # check_seed
        "envelope_amplitudes_deg": [30.0],      # one-element lists
        "envelope_rates_deg_s": [0.8],
    },
    "explore": {
        "fig6_scales": [1.0, 4.0],              # at least two increasing scales, among them 1
        "fig6_command_entries": ["error"],      # one choice each
        "fig6_drives": ["voltage"],
        "fig6_every": 100,                      # from 1 to 100
        "sv_frictions": [0.0],                  # one-element lists
        "sv_motor_constants": [0.0],
        "sv_n_omega": 50,                       # from 50 to 4000
        "stability_map_friction": [-1.0, 4.0, 3],       # from 3 points
        "stability_map_motor_constant": [-0.99, 2.01, 3],
    },
    # no ranges but the plant's (or, reproducing, one weight list): the defaults are the edges, which the
    # book's own execution (nbval, under make test) runs already; None: not run again here
    "summary": None, "state_spaces": None, "errata": None, "reproducing": None,
}
#: A guard against a hung run, never a verdict.
HANG_GUARD_S = 3600


def test_every_chapter_has_an_edge_case():
    assert set(EDGES) == set(MODULES.values())


def _run(name: str, root: Path) -> tuple[int, str, Path]:
    out = root / name
    params = root / f"{name}.yaml"
    params.write_text(yaml.safe_dump(EDGES[name]))
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    p = subprocess.run([sys.executable, "-m", "balloonlqr", "run", name, "-f", str(params), "--out", str(out),
                        "--no-progress"], capture_output=True, text=True, env=env, timeout=HANG_GUARD_S)
    return p.returncode, p.stdout + p.stderr, out


@pytest.fixture(scope="module")
def edge_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("edges")
    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = {name: pool.submit(_run, name, root) for name, edges in EDGES.items() if edges is not None}
        return {name: f.result() for name, f in futures.items()}


def _reject(constant):
    raise ValueError(f"non-finite number {constant} in a results file")


def _finite_or_null(x, where="") -> list[str]:
    if isinstance(x, dict):
        return [p for k, v in x.items() for p in _finite_or_null(v, f"{where}.{k}")]
    if isinstance(x, list):
        return [p for i, v in enumerate(x) for p in _finite_or_null(v, f"{where}[{i}]")]
    if isinstance(x, float) and not math.isfinite(x):
        return [where]
    return []


@pytest.mark.parametrize("name", sorted(n for n, edges in EDGES.items() if edges is not None))
def test_chapter_runs_at_its_edges(edge_runs, name):
    rc, log, out = edge_runs[name]
    assert rc == 0, f"{name} at its edges exited {rc}:\n{log[-3000:]}"
    files = sorted(out.glob("*.json"))
    assert files, f"{name} wrote no results file:\n{log[-2000:]}"
    for f in files:
        data = json.loads(f.read_text(), parse_constant=_reject)
        bad = _finite_or_null(data)
        assert not bad, f"{f.name}: non-finite numbers at {bad[:10]}"
