"""The Monte Carlo study: the uncertainty spec, the streaming engine, seeds and schedulers, the chapter's files."""

import contextlib
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from threadpoolctl import threadpool_limits

from balloonlqr.chapters import monte_carlo as chapter
from balloonlqr.design import stability, study
from balloonlqr.model import torsion
from balloonlqr.model.params import BalloonParams
from balloonlqr.sim import closed_loop as cl, engine, mcengine, metrics
from balloonlqr.studies import montecarlo as mc
from balloonlqr.studies import pointing, uncertainty as uq

REPO = Path(__file__).resolve().parents[1]
P = BalloonParams()
D = chapter.Params()    # the chapter's defaults
WEIGHTS = {k: study.weights(k) for k in ("mimo", "siso", "elevation")}


@pytest.fixture(scope="module")
def design():
    return mc.nominal_design(P, WEIGHTS, "mimo", 0.1, "motor")


def _scenario(**kw):
    return mc.Scenario(omega=mc.eq46_omega(10), **kw)


# ----------------------------------------------------------------------------
# The spec


def test_default_spec_is_valid_and_k_bd_spans_the_measured_torsion_periods():
    spec = uq.parse_spec()
    assert spec.names == tuple(uq.DEFAULT_SPEC)
    assert set(spec.names) == set(uq.REASONS)
    assert not any(n.endswith("_E") or n.startswith("W_") or n == "g" for n in spec.names)
    lo, hi = spec.distributions["k_BD"].support
    periods = [torsion.torsion_period_locked(P.replace(k_BD=f * P.k_BD)) for f in (hi, lo)]
    assert periods == pytest.approx(uq.TORSION_PERIOD_RANGE_S, rel=1e-3)


@pytest.mark.parametrize("user, message", [
    ({"K_X": {"dist": "uniform", "low": 0.9, "high": 1.1}}, "distributions: unknown parameter(s) 'K_X'"),
    ({"I_G": {"dist": "gamma", "low": 0.9}}, "distributions.I_G.dist = 'gamma': must be one of uniform, "
                                             "loguniform, normal, fixed"),
    ({"I_G": {"dist": "uniform", "low": 0.9, "hi": 1.1}}, "unknown key(s) 'hi' for a uniform distribution"),
    ({"I_G": {"dist": "uniform", "low": 0.9}}, "a uniform distribution needs high"),
    ({"I_G": {"dist": "uniform", "low": 1.1, "high": 0.9}}, "high must exceed low"),
    ({"K_D": {"dist": "normal", "sd": -0.1}}, "distributions.K_D.sd = -0.1: must be > 0 (a negative or zero "
                                              "scale is not a distribution"),
    ({"K_D": {"dist": "normal", "sd": 0.0}}, "distributions.K_D.sd = 0.0: must be > 0"),
    ({"K_D": {"dist": "normal", "sd": 0.5}}, "its support reaches the factor -0.5, but K_D must be > 0"),
    ({"I_G": {"dist": "uniform", "low": -0.1, "high": 1.0}}, "its support reaches the factor -0.1, but I_G "
                                                             "must be > 0"),
    ({"mu_D": {"dist": "uniform", "low": -0.5, "high": 2.0}}, "but mu_D must be >= 0"),
    ({"I_G": {"dist": "loguniform", "low": 0.0, "high": 2.0}}, "distributions.I_G.low = 0.0: a log-uniform "
                                                               "distribution needs low > 0"),
    ({"mu_D": {"dist": "loguniform", "low": 0, "high": 2}}, "distributions.mu_D.low = 0: a log-uniform"),
    ({"K_D": {"dist:normal": None}}, "distributions.K_D.dist = None: must be one of uniform, loguniform, "
                                     "normal, fixed (the entry read was {'dist:normal': None}"),
    ({"R_D": {"dist": "uniform", "low": 0.9, "high": math.inf}}, "distributions.R_D.high = inf: must be a "
                                                                 "finite number"),
    ({"R_D": "wide"}, "distributions.R_D = 'wide': must be a mapping"),
    ({"Kb_D": {"dist": "uniform", "low": 0.9, "high": 1.1}}, "distributions.Kb_D: the back-emf constant "
                                                             "follows K_D (back_emf_tied = true)"),
    ({"I_BH": {"dist": "uniform", "low": 1.0, "high": 12.0}}, "the hopper is part of the gondola (I_BH < I_G)"),
])
def test_bad_distributions_are_refused(user, message):
    with pytest.raises(ValueError) as exc:
        uq.parse_spec(user)
    assert message in str(exc.value)


def test_user_entries_replace_the_defaults_and_null_fixes_a_parameter():
    spec = uq.parse_spec({"I_G": None, "mu_E": {"dist": "uniform", "low": 0.5, "high": 1.5},
                          "Kb_D": {"dist": "fixed"}}, back_emf_tied=False)
    assert "I_G" not in spec.names and "mu_E" in spec.names and "Kb_D" not in spec.names
    assert spec.distributions["K_D"] == uq.parse_spec().distributions["K_D"]
    with pytest.raises(ValueError, match="back_emf_tied = 'yes': must be true or false"):
        uq.parse_spec(back_emf_tied="yes")


def test_factors_follow_each_distribution():
    spec = uq.parse_spec({"I_G": {"dist": "uniform", "low": 0.8, "high": 1.2},
                          "mu_D": {"dist": "loguniform", "low": 0.5, "high": 2.0},
                          "K_D": {"dist": "normal", "sd": 0.1, "truncate": 2.0}})
    i = {n: spec.names.index(n) for n in ("I_G", "mu_D", "K_D")}
    u = np.full((3, len(spec.names)), 0.5)
    u[0], u[2] = 0.0, 1.0 - 1e-15
    F = uq.factors(spec, u)
    assert F[:, i["I_G"]] == pytest.approx([0.8, 1.0, 1.2])
    assert F[:, i["mu_D"]] == pytest.approx([0.5, 1.0, 2.0])            # the geometric middle
    assert F[:, i["K_D"]] == pytest.approx([0.8, 1.0, 1.2], abs=1e-6)    # cut at ±2 sd
    U = np.random.default_rng(0).random((20000, len(spec.names)))
    k = uq.factors(spec, U)[:, i["K_D"]]
    assert k.min() >= 0.8 and k.max() <= 1.2
    assert np.std(k) == pytest.approx(0.1 * 0.8796, rel=0.03)          # sd of a normal cut at ±2 sd


def test_tied_back_emf_follows_the_motor_constant():
    spec = uq.parse_spec()
    u = np.random.default_rng(1).random((4, len(spec.names)))
    for p in uq.params_from_factors(spec, uq.factors(spec, u)):
        assert p.Kb_D / P.Kb_D == pytest.approx(p.K_D / P.K_D, rel=1e-14)
        assert p.Kb_W / P.Kb_W == pytest.approx(p.K_W / P.K_W, rel=1e-14)
        assert p.Kb_E == P.Kb_E and p.g == P.g


# ----------------------------------------------------------------------------
# The engine


def test_streamed_figures_equal_simulate_and_step_metrics(design):
    rng = np.random.default_rng(7)
    plants = [P.varied(friction=rng.uniform(-0.5, 2), motor_constant=rng.uniform(-0.3, 0.3))
            .replace(k_BD=P.k_BD * rng.uniform(0.03, 0.06), I_G=P.I_G * rng.uniform(0.8, 1.2)) for _ in range(12)]
    lp = cl.azimuth_loop("mimo", plants, design.K_discrete)
    ours = mcengine.step_batch(lp, 300.0, 0.1)
    ref = metrics.step_metrics(engine.simulate(lp, 300.0, 0.1), 10.0)
    for key in ("overshoot_deg", "undershoot_deg", "iae_deg_s", "final_flywheel_rpm", "min_flywheel_rpm",
                "max_flywheel_rpm"):
        assert ours[key] == pytest.approx([m[key] for m in ref], rel=1e-10, abs=1e-12), key
    assert ours["final_error_deg"] == pytest.approx([m["final_error_deg"] for m in ref], abs=1e-12)
    for key in ("settling_time_s", "settling_time_5pct_s", "settling_time_2pct_spread_s"):
        assert list(ours[key]) == [m[key] for m in ref], key                   # on the sample grid: exact
    assert ours["max_abs_voltage_W"] == pytest.approx([m["max_abs_drive"]["u_W"] for m in ref], rel=1e-12)
    assert ours["max_abs_voltage_D"] == pytest.approx([m["max_abs_drive"]["u_D"] for m in ref], rel=1e-12)
    assert np.all(np.isnan(ours["diverged_at_s"]))


def test_growth_rate_separates_round_off_modes_from_instability(design):
    weak = P.replace(K_W=0.1 * P.K_W, Kb_W=0.1 * P.Kb_W)
    lp = cl.azimuth_loop("mimo", [P, weak], design.K_discrete)
    g = mcengine.step_batch(lp, 300.0, 0.1)["growth_rate_per_s"]
    assert abs(g[0]) < 1e-6 < mc.GROWTH_TOLERANCE_PER_S            # the nominal loop: round-off-sized rates
    assert g[1] > 1e-3                                             # a 90 % weaker flywheel motor: unstable
    lt = design.loop_transfer
    assert stability.closed_loop_max_real(lt, [P])[0] == pytest.approx(
        np.linalg.eigvals(lt.A - lt.B @ lt.K).real.max(), rel=1e-12)


def test_the_neutral_modes_are_the_wheel_angle_and_the_balloon_turning_with_the_decoupler(design):
    """No external torque: the balloon and decoupler body turning together is a double eigenvalue at 1."""
    assert mc.neutral_modes(_scenario(), P, design) == [["q_B", "q_D"], ["q_B", "q_D"], ["q_W"]]


def test_divergence_is_reported_not_raised(design):
    weak = P.replace(K_W=0.05 * P.K_W, Kb_W=0.05 * P.Kb_W)           # grows at 2.6e-3 /s
    lp = cl.azimuth_loop("mimo", [P, weak], design.K_discrete)
    r = mcengine.step_batch(lp, 6000.0, 0.1, divergence_limit=1e5)    # the wheel turns 3.8e4 rad in 6000 s
    assert np.isnan(r["diverged_at_s"][0]) and r["diverged_at_s"][1] > 0
    assert np.isnan(r["overshoot_deg"][1]) and np.isfinite(r["overshoot_deg"][0])


def test_a_chunk_measures_with_the_robustness_chapters_functions(design):
    """Eq. (46) and A* - B*K of each sample are design.stability's, on the sample's plant."""
    spec = uq.parse_spec()
    sc = _scenario()
    task = mc.chunk_tasks(6, 6, 4, spec=spec, scenario=sc, nominal=P, design=design)[0]
    cols = mc.run_chunk(task)
    u = np.random.default_rng(mc.chunk_seeds(4, 1)[0]).random((6, len(spec.names)))
    plants = uq.params_from_factors(spec, uq.factors(spec, u), P)
    lt = design.loop_transfer
    assert np.array_equal(cols["eq46_gap_db"], stability.eq46_plant_gaps(lt, plants, sc.omega))
    assert np.array_equal(cols["design_max_real"], stability.closed_loop_max_real(lt, plants))
    assert np.array_equal(cols["I_G"], [p.I_G for p in plants])


# ----------------------------------------------------------------------------
# Seeds, chunks and schedulers


def test_same_seed_same_table_and_chunks_draw_their_own_streams(design):
    spec = uq.parse_spec()
    a = mc.run_study(30, 5, spec, _scenario(), P, design, chunk_size=10)
    b = mc.run_study(30, 5, spec, _scenario(), P, design, chunk_size=10)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    seeds = mc.chunk_seeds(5, 3)
    first = np.random.default_rng(seeds[1]).random((10, len(spec.names)))
    assert a["I_G"].iloc[10:20].to_numpy() == pytest.approx(
        P.I_G * uq.factors(spec, first)[:, spec.names.index("I_G")], rel=1e-15)
    c = mc.run_study(30, 6, spec, _scenario(), P, design, chunk_size=10)
    assert not np.allclose(a["I_G"], c["I_G"])


def test_a_chunk_does_not_depend_on_the_blas_thread_count(design):
    """OpenBLAS sums a LAPACK solve of expm's Padé step in another order with 2 threads than with 1."""
    task = mc.chunk_tasks(8, 8, 11, spec=uq.parse_spec(), scenario=_scenario(), nominal=P, design=design)[0]
    with threadpool_limits(limits=2, user_api="blas"):
        two = mc.run_chunk(task)
    with threadpool_limits(limits=1, user_api="blas"):
        one = mc.run_chunk(task)
    pd.testing.assert_frame_equal(pd.DataFrame(two), pd.DataFrame(one), check_exact=True)


def test_the_holds_are_evenly_spread_and_exactly_as_many_as_asked():
    for n, h in ((45, 3), (300, 200), (10000, 200), (7, 7), (10, 0)):
        chosen = [g for g in range(n) if mc.holds(g, h, n)]
        assert chosen == sorted({k * n // h for k in range(h)}), (n, h)


@pytest.mark.parametrize("bad", ["dask", "", "http://x:1", "tcp://", "tcp://host", None, 3])
def test_unknown_schedulers_are_refused(bad):
    with pytest.raises(ValueError, match="scheduler = .*: must be 'none' \\(in-process\\), 'local'"):
        mc.check_scheduler("scheduler", bad)
    assert mc.check_scheduler("scheduler", "tcp://10.0.0.5:8786") == "tcp://10.0.0.5:8786"


def test_summary_counts_the_table(design):
    spec = uq.parse_spec({"K_W": {"dist": "uniform", "low": 0.05, "high": 1.9}})
    sc = _scenario(overshoot_limit_deg=3.0)
    t = mc.run_study(40, 2, spec, sc, P, design, chunk_size=20)
    s = mc.summarise(t, sc, k_mu=0.8, k_exact=0.9)
    assert 0 < s["stable_fraction"] < 1                       # the wide K_W spread reaches unstable plants
    assert s["yield"]["stable"] == t["stable"].mean()
    assert s["yield"]["overshoot"] == (t["overshoot_deg"] <= 3.0).mean()
    assert s["yield"]["settled"] == t["settling_time_s"].notna().mean()
    assert s["mu_box_fraction"] == (t["mu_variation"] < 0.8).mean()
    assert "pointing" not in s["yield"]
    lo, hi = s["yield_ci"]["stable"]
    assert lo < s["yield"]["stable"] < hi
    assert mc.binomial_ci(0, 200)[1] == pytest.approx(1 - 0.025 ** (1 / 200), rel=1e-9)
    split = mc.settling_split(t, 10.0)
    assert split["outside"][0] + split["inside"][0] == 40
    assert split["outside"][0] == (t["undershoot_deg"] > 0.2).sum()
    worst = mc.worst_samples(t, spec.names, 3)
    assert all(not w["metrics"]["stable"] for w in worst[:1])


def test_sobol_ranks_the_parameter_that_matters(design):
    spec = uq.parse_spec({n: None for n in uq.DEFAULT_SPEC if n not in ("I_G", "L_D")})
    s = mc.sensitivity(spec, _scenario(), P, design, base_samples=16, seed=1)
    assert s["n_runs"] == 16 * 4 and s["history"] == [] and not s["converged"]
    r = s["metrics"]["flywheel_range_rpm"]
    assert r["ranking"][0] == "I_G" and r["indices"]["I_G"]["ST"] > 10 * abs(r["indices"]["L_D"]["ST"])
    assert set(s["metrics"]) == set(mc.SENSITIVITY_METRICS) and s["metrics"]["settling_time_s"]["jumps"]
    assert s == mc.sensitivity(spec, _scenario(), P, design, base_samples=16, seed=1)


def test_the_sobol_base_doubles_until_the_ranking_has_converged(design):
    """Issue 21: the doubling runs only the new rows of each larger design (SALib's design at 2N begins with
    the design at N), so its indices at the base it reaches are those of one run at that base; each doubling
    is judged by convergence_check, and the search stops at the first that passes or at the largest base."""
    spec = uq.parse_spec({n: None for n in uq.DEFAULT_SPEC if n not in ("I_G", "L_D", "I_W")})
    s = mc.sensitivity(spec, _scenario(), P, design, base_samples=8, max_base_samples=64, seed=1)
    once = mc.sensitivity(spec, _scenario(), P, design, base_samples=s["base_samples"], seed=1)
    assert s["metrics"] == once["metrics"] and s["n_runs"] == once["n_runs"] == s["base_samples"] * 5
    assert [h["base_samples"] for h in s["history"]] == [8 * 2 ** k for k in range(1, len(s["history"]) + 1)]
    assert s["converged"] == s["history"][-1]["passed"]
    assert all(not h["passed"] for h in s["history"][:-1])
    assert s["converged"] or s["base_samples"] == 64
    assert "settling_time_s" not in s["history"][-1]["metrics"]         # a jump metric takes no part
    with pytest.raises(ValueError, match="max_base_samples = 8: below base_samples = 16"):
        mc.sensitivity(spec, _scenario(), P, design, base_samples=16, max_base_samples=8, seed=1)


def test_the_convergence_check_asks_for_the_same_top_three_and_every_index_inside_its_interval():
    ix = lambda st, conf=0.1: {"S1": st, "S1_conf": conf, "ST": st, "ST_conf": conf}       # noqa: E731
    prev = {"m": {"ranking": ["a", "b", "c", "d"], "indices": {"a": ix(.5), "b": ix(.3), "c": ix(.2), "d": ix(.0)}},
            "settling_time_s": {"ranking": ["a"], "indices": {"a": ix(.9)}}}
    same = {"m": {"ranking": ["a", "b", "c", "d"], "indices": {"a": ix(.55), "b": ix(.25), "c": ix(.15),
                                                               "d": ix(.05)}},
            "settling_time_s": {"ranking": ["a"], "indices": {"a": ix(.1)}}}        # jumps: not checked
    assert mc.convergence_check(prev, same) == {"passed": True, "metrics": {"m": {"top_stable": True,
                                                                                  "outside": []}}}
    swapped = {"m": {"ranking": ["a", "c", "b", "d"], "indices": {"a": ix(.5), "b": ix(.2), "c": ix(.21),
                                                                  "d": ix(.0)}}}
    assert mc.convergence_check(prev, swapped)["metrics"]["m"] == {"top_stable": False, "outside": []}
    moved = {"m": {"ranking": ["a", "b", "c", "d"], "indices": {"a": ix(.5), "b": ix(.3), "c": ix(.2),
                                                                "d": ix(.11)}}}
    assert mc.convergence_check(prev, moved)["metrics"]["m"]["outside"] == ["d S1", "d ST"]
    assert not mc.convergence_check(prev, {"m": None})["passed"]


# ----------------------------------------------------------------------------
# The chapter's files


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "balloonlqr", *args], capture_output=True, text=True, cwd=REPO)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The chapter's files from a small run (4 chunks): twice with ``balloonlqr run``, once in-process on a
    2-worker LocalCluster.

    Run "a" shows its progress (the command's default), so its stderr holds the bars the command draws;
    run "b" is given ``--no-progress``.  The LocalCluster run has its own temporary folder (``$TMPDIR``
    for the workers, ``tempfile``'s for this process), in ``out["local_tmp"]``: issue 18, defect 10 asks
    that it stays empty.
    """
    out = {}
    base = tmp_path_factory.mktemp("mc")
    small = {"n_samples": 400, "seed": 3, "sobol_base_samples": 16, "sobol_max_base_samples": 32,
             "stress_samples": 100, "hold_samples": 8,
             "sample_hold_duration_s": 120.0, "chunk_size": 100}
    args = [a for k, v in small.items() for a in ("-p", k, repr(v))]
    for name, extra in (("a", []), ("b", ["--no-progress"])):
        out[name] = base / name
        r = subprocess.run([sys.executable, "-m", "balloonlqr", "run", "monte_carlo", *args, *extra,
                            "--out", str(out[name])], cwd=REPO, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr[-2000:]
        if name == "a":
            out["bars"] = r.stderr
    out["local_tmp"] = base / "local_tmp"
    out["local_tmp"].mkdir()
    out["local"] = base / "local"
    out["local"].mkdir()
    with _temporary_folder(out["local_tmp"]):
        _execute_chapter({**small, "scheduler": "local", "n_workers": 2}, out["local"])
    return out


def _execute_chapter(values: dict, out: Path) -> dict:
    """The chapter notebook's code cells run in this process, ``values`` over its parameters cell and its
    files written to ``out``; returns the notebook's namespace."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    nb = json.loads((REPO / "notebooks" / "07_monte_carlo.ipynb").read_text(encoding="utf-8"))
    ns = {}
    for cell in (c for c in nb["cells"] if c["cell_type"] == "code"):
        exec("".join(cell["source"]), ns)
        if "parameters" in cell["metadata"].get("tags", []):
            ns.update(values, results_dir=str(out))
    plt.close("all")
    return ns


def test_the_chunk_loops_draw_their_bars_for_the_command_and_change_nothing(runs):
    """Issue 18, friction "no progress inside cells": the command shows a bar for each chunk loop, of the
    samples, the stress test and the Sobol design; its files are the same bytes as those of run "b",
    which drew none (the identical-files test), so a bar changes nothing."""
    text = runs["bars"]
    res = json.loads((runs["a"] / "07_monte_carlo.json").read_text())
    sens = res["sensitivity"]
    per_base = sens["n_runs"] // sens["base_samples"]                   # d + 2 runs per base sample
    bases = [16, *(h["base_samples"] for h in sens["history"])]
    sobol = [(f"Sobol chunks (base {b})", math.ceil((b if b == 16 else b // 2) * per_base / 100)) for b in bases]
    for desc, chunks in (("Monte Carlo chunks", 4), ("stress-test chunks", 1), *sobol):
        assert f"{desc}:   0%|" in text and f"| 0/{chunks} [" in text, (desc, text)


@contextlib.contextmanager
def _temporary_folder(folder):
    """``tempfile``'s folder and ``$TMPDIR`` set to ``folder`` inside the block (``None``: unchanged)."""
    if folder is None:
        yield
        return
    saved = tempfile.tempdir, os.environ.get("TMPDIR")
    tempfile.tempdir, os.environ["TMPDIR"] = str(folder), str(folder)
    try:
        yield
    finally:
        tempfile.tempdir = saved[0]
        if saved[1] is None:
            os.environ.pop("TMPDIR")
        else:
            os.environ["TMPDIR"] = saved[1]


def test_a_local_cluster_leaves_nothing_in_tmpdir(runs):
    """Issue 18, defect 10: no ``dask-scratch-space`` (the scheduler's or a worker's) and no other entry."""
    assert sorted(os.listdir(runs["local_tmp"])) == []


def test_the_same_commit_and_machine_give_identical_notebooks_and_results(runs):
    """Determinism: the chapter run twice by the command, seeded noise and holds included, gives the same bytes.

    ``make test`` executes the book once, on the perturbed plant (its nbval and round-off check), so
    this is where one machine repeating itself to the bit is shown: a small Monte Carlo chapter with
    chunks, holds, a stress test and the Sobol doubling, twice, its notebook, results file and samples
    table compared byte for byte (run "a" drew its progress bars, run "b" none).
    """
    for f in ("07_monte_carlo.json", "07_monte_carlo_samples.parquet", "07_monte_carlo.ipynb"):
        assert (runs["a"] / f).read_bytes() == (runs["b"] / f).read_bytes(), f


def test_a_local_cluster_gives_the_same_yields(runs):
    a = json.loads((runs["a"] / "07_monte_carlo.json").read_text())
    c = json.loads((runs["local"] / "07_monte_carlo.json").read_text())
    assert a["yield"] == c["yield"] and a["stable_fraction"] == c["stable_fraction"]
    assert {k: v for k, v in a.items() if k != "parameters"} == {k: v for k, v in c.items() if k != "parameters"}
    # and every sample's row, holds included, is the same to the bit on the two workers
    ta, tc = (pd.read_parquet(runs[k] / a["samples_file"]) for k in ("a", "local"))
    assert ta["hold_rms_arcsec"].notna().sum() == a["parameters"]["notebook"]["hold_samples"]
    pd.testing.assert_frame_equal(ta, tc, check_exact=True)


def test_the_samples_table_agrees_with_the_summary(runs):
    res = json.loads((runs["a"] / "07_monte_carlo.json").read_text())
    t = pd.read_parquet(runs["a"] / res["samples_file"])
    assert res["samples_file"] == "07_monte_carlo_samples.parquet"
    assert len(t) == res["n_samples"] == 400 and list(t["sample"]) == list(range(400))
    assert set(res["distributions"]) | {"Kb_D", "Kb_W"} <= set(t.columns)
    assert set(t.columns) & set(BalloonParams.field_names()) == set(res["distributions"]) | {"Kb_D", "Kb_W"}
    assert t["stable"].dtype == bool
    assert res["stable_fraction"] == t["stable"].mean() == res["yield"]["stable"]
    assert res["eq46_certified_fraction"] == t["eq46_certified"].mean()
    assert res["yield"]["overshoot"] == (t["overshoot_deg"] <= res["limits"]["overshoot_deg"]).mean()
    vmax = t[["max_abs_voltage_D", "max_abs_voltage_W"]].max(axis=1)
    assert res["yield"]["voltage"] == (vmax <= res["limits"]["voltage_V"]).mean()
    held = t["hold_peak_arcsec"].notna()
    assert res["yield_n"]["pointing"] == held.sum() == res["parameters"]["notebook"]["hold_samples"]
    assert res["yield"]["pointing"] == (t.loc[held, "hold_peak_arcsec"] <= pointing.REQUIREMENT_ARCSEC).mean()
    # the results file keeps 12 significant digits (balloonlqr.book.results)
    assert res["worst"][0]["metrics"]["overshoot_deg"] == pytest.approx(t["overshoot_deg"].max(), rel=1e-11)


@pytest.mark.parametrize("values, message", [
    ({"distributions": {"K_D": {"dist": "normal", "sd": -1}}}, "distributions.K_D.sd = -1: must be > 0"),
    ({"distributions": {"K_Q": {"dist": "uniform", "low": 0.9, "high": 1.1}}},
     "distributions: unknown parameter(s) 'K_Q'"),
    ({"scheduler": "dask"}, "scheduler = 'dask': must be 'none' (in-process), 'local'"),
    ({"scheduler": "tcp://"}, "scheduler = 'tcp://': must be 'none' (in-process), 'local'"),
    ({"n_samples": 0}, "n_samples = 0: must be an integer from 2 to 1000000000"),
    ({"n_samples": 1e4}, None),
    ({"sobol_base_samples": 100}, "sobol_base_samples = 100: must be 0 (no sensitivity analysis) or a power of 2"),
    ({"sobol_max_base_samples": 96}, "sobol_max_base_samples = 96: must be 0 (no sensitivity analysis) or a power"),
    ({"sobol_base_samples": 256, "sobol_max_base_samples": 128},
     "sobol_max_base_samples = 128: must be at least sobol_base_samples = 256"),
    ({"sobol_base_samples": 0, "sobol_max_base_samples": 8}, None),
    ({"hold_samples": 2 * D.n_samples}, f"hold_samples = {2 * D.n_samples}: must be an integer from 0 to "
                                        f"{D.n_samples}"),
    ({"n_samples": D.hold_samples // 2}, None),                   # the coupled default follows n_samples
    ({"n_samples": D.hold_samples // 2, "hold_samples": D.hold_samples // 2}, None),
    ({"stress_distributions": {"mu_D": {"dist": "uniform", "low": -1, "high": 2}}},
     "stress_distributions (over distributions): distributions.mu_D"),
    ({"step_duration_s": D.step_duration_s + D.dt / 2}, f"step_duration_s = {D.step_duration_s + D.dt / 2!r}: must be a whole number of sample "
                                        f"intervals dt = {D.dt:g} s"),
    ({"sample_hold_duration_s": 30.0}, "sample_hold_duration_s = 30.0: must be longer than the first 60 s"),
    ({"command_deg": 0.0}, "command_deg = 0.0: must be a nonzero step"),
    ({"overshoot_limit_ratio": 0.5}, "overshoot_limit_ratio = 0.5: must be >= 1"),
    ({"loop": "elevation"}, "loop = 'elevation': must be one of 'mimo', 'siso'"),
    ({"mimo_R_diag": [1]}, "mimo_R_diag = [1]: must have 2 entries"),
    ({"plant": {"K_D": -1.0}}, "K_D"),
])
def test_the_parameters_are_checked_before_anything_runs(values, message):
    if message is None:
        chapter.Params.from_values(values)
        return
    with pytest.raises(ValueError) as exc:
        chapter.Params.from_values(values)
    assert message in str(exc.value)


def test_the_notebook_parameters_cell_is_the_params_defaults():
    nb = json.loads((REPO / "notebooks" / "07_monte_carlo.ipynb").read_text(encoding="utf-8"))
    cell = next(c for c in nb["cells"] if "parameters" in c["metadata"].get("tags", []))
    assert "".join(cell["source"]) == chapter.Params.cell_source()
    ns = {}
    exec("".join(cell["source"]), ns)
    assert chapter.Params.from_namespace(ns) == chapter.Params()
    assert chapter.Params().stress_distributions == uq.STRESS_DISTRIBUTIONS


def test_bad_monte_carlo_parameters_exit_2_and_write_nothing(tmp_path):
    out = tmp_path / "out"
    r = run_cli("run", "monte_carlo", "-p", "scheduler", "dask", "--out", str(out), "--no-progress")
    assert r.returncode == 2, r.stderr
    assert "scheduler = 'dask': must be 'none' (in-process), 'local'" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_a_spec_file_is_read(tmp_path):
    f = tmp_path / "spec.yaml"
    f.write_text("distributions:\n  I_G: {dist: uniform, low: 0.9, high: -1.1}\n", encoding="utf-8")
    out = tmp_path / "out"
    r = run_cli("run", "monte_carlo", "-f", str(f), "--out", str(out), "--no-progress")
    assert r.returncode == 2 and "distributions.I_G" in r.stderr and "high must exceed low" in r.stderr
    assert not out.exists()



def test_no_sentence_or_key_calls_a_sample_inside_the_mu_box_certified():
    """Issue 21: the μ box certifies only the family that varies the frictions and motor constants; a sample
    varies more, so no results key and no sentence of the executed chapter counts samples inside it as
    certified."""
    import json
    import re
    from pathlib import Path
    book = Path(__file__).resolve().parents[1] / "book"
    res = json.loads((book / "07_monte_carlo.json").read_text(encoding="utf-8"))

    def keys(x, path=""):
        if isinstance(x, dict):
            for k, v in x.items():
                yield f"{path}.{k}"
                yield from keys(v, f"{path}.{k}")
    bad = [k for k in keys(res) if "certif" in k and ("mu_box" in k or "exact_box" in k)]
    assert bad == [], bad
    for part in (res, res["stress"]):
        assert set(part["certified_but_unstable"]) == {"eq46", "eq46_sampled"}
        assert set(part["inside_mu_box_but_unstable"]) == {"continuous", "sampled"}
    nb = json.loads((book / "07_monte_carlo.ipynb").read_text(encoding="utf-8"))
    text = " ".join("".join(c["source"]) if c["cell_type"] == "markdown" else
                    " ".join("".join(o.get("data", {}).get("text/markdown", "")) + "".join(o.get("text", ""))
                             for o in c.get("outputs", [])) for c in nb["cells"])
    sentences = [s for s in re.split(r"(?<=\.)\s+|\n", text) if re.search(r"μ box|mu box", s) and
                 re.search(r"\bcertified\b", s)]                   # sentences and table rows
    assert sentences and all(re.search(r"\bnot\b|only", s) for s in sentences), sentences
