"""The perturbed closed loop, its LFT, μ against the exact stability box, the maps, the units chain."""

import dataclasses

import numpy as np
import pytest

from balloonlqr.chapters import singular_values
from balloonlqr.design import lft, loops, robustness as rb, stability as st, study
from balloonlqr.model import design_models as models
from balloonlqr.model.params import BalloonParams

P = BalloonParams()
W = rb.frequency_grid(1e-4, 1e3, 351)
W_MU = rb.frequency_grid(1e-4, 1e3, 71)
CASES = [("mimo", m) for m in loops.LOOP_MODELS] + [("siso", "motor"), ("siso", "design")]


def _loop(loop, model):
    return loops.build_loop(loop, model, P, *study.weights(loop))


def _direct_closed_loop(lp, params):
    """A* - B* K with numpy, from the design model of the perturbed plant and the nominal gain."""
    sys_ = models.design_model(lp.loop, params, motor=lp.loop_model != "design")
    return np.asarray(sys_.A) - np.asarray(sys_.B) @ lp.K


@pytest.mark.parametrize("loop, model", CASES)
def test_lft_closed_with_delta_is_the_perturbed_closed_loop(loop, model):
    lp = _loop(loop, model)
    pl = lft.parametric_loop(lp, P)
    assert all(b in {("friction", "D"), ("friction", "W"), ("motor_constant", "D"), ("motor_constant", "W")}
               for b in pl.blocks)
    assert len(pl.blocks) == (4 if loop == "mimo" else 2)
    df, dk = 0.7, -0.3
    ref = _direct_closed_loop(lp, P.varied(friction=df, motor_constant=dk))
    delta = np.where(pl.block_parameter() == 0, df, dk)
    A = pl.A0 + pl.U @ np.diag(delta) @ pl.V
    np.testing.assert_allclose(A, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_allclose(st.closed_loop_matrix(pl, df, dk), ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    # and each motor on its own: the blocks are the motors' parameters
    if loop == "mimo":
        ref_w = _direct_closed_loop(lp, P.varied(friction=0.4, motors="W"))
        delta = np.array([0.4 if b == ("friction", "W") else 0.0 for b in pl.blocks])
        np.testing.assert_allclose(pl.A0 + pl.U @ np.diag(delta) @ pl.V, ref_w, rtol=0,
                                   atol=1e-12 * np.abs(ref_w).max())


def test_lft_response_is_the_frequency_response_of_the_lft():
    pl = lft.parametric_loop(_loop("mimo", "motor"), P)
    w = np.array([0.0, 0.01, 0.3, 10.0])
    M = lft.lft_response(pl, w)
    for wi, Mi in zip(w, M):
        ref = pl.V @ np.linalg.solve(1j * wi * np.eye(pl.A0.shape[0]) - pl.A0, pl.U)
        np.testing.assert_allclose(Mi, ref, rtol=1e-10, atol=1e-14)
    with pytest.raises(ValueError, match="frequencies >= 0"):
        lft.lft_response(pl, [-1.0])


def test_stability_map_is_the_eigenvalues_point_by_point():
    lp = _loop("mimo", "motor")
    pl = lft.parametric_loop(lp, P)
    f, k = np.array([-1.0, 0.0, 1.0, 4.0]), np.array([-0.99, -0.9, -0.5, 2.0])
    m = st.stability_map(pl, f, k)
    assert m.shape == (4, 4)
    for i, fi in enumerate(f):
        for j, kj in enumerate(k):
            ref = np.linalg.eigvals(_direct_closed_loop(lp, P.varied(friction=fi, motor_constant=kj))).real.max()
            assert m[i, j] == pytest.approx(ref, rel=1e-9, abs=1e-12)


def test_review_points():
    """(+1, -0.8) fails Eq. (46) yet is stable; (0, -0.9) is unstable on the 7-state loops."""
    for model in loops.LOOP_MODELS:
        lp = _loop("mimo", model)
        pl = lft.parametric_loop(lp, P)
        assert st.max_real_eigenvalue(pl, 1.0, -0.8) < 0
        assert st.eq46_gaps(lp, P, [[1.0, -0.8]], W)[0] < 0
        assert bool(st.max_real_eigenvalue(pl, 0.0, -0.9) > 0) is (model != "design")


def test_eq46_gaps_equal_the_chapter_test():
    lp = _loop("mimo", "design_gains_on_motor")
    pts = [(1.0, -0.5), (-1.0, 0.5), (0.3, 0.2)]
    g = st.eq46_gaps(lp, P, pts, W)
    for (f, k), gi in zip(pts, g):
        t = loops.analyse(lp, W, P.varied(friction=f, motor_constant=k))["test"]
        assert gi == pytest.approx(t.min_gap_db, rel=1e-7, abs=1e-9)
    m = st.eq46_map(lp, P, [1.0, -1.0], [-0.5, 0.5], W)
    assert m[0, 0] == pytest.approx(g[0], rel=1e-12) and m[1, 1] == pytest.approx(g[1], rel=1e-12)


def _box_stable(pl, k, n=81):
    axis = np.linspace(-k, k, n)
    F, K = np.meshgrid(axis, axis, indexing="ij")
    return bool(np.all(st.max_real_eigenvalue(pl, F, K) < 0))


@pytest.mark.parametrize("loop, model", [("mimo", "motor"), ("siso", "motor")])
def test_mu_is_sound_against_the_exact_box(loop, model):
    lp = _loop(loop, model)
    pl = lft.parametric_loop(lp, P)
    peak, w_peak, _, _ = st.mu_peak(pl, W_MU)
    k_mu = st.k_mu(peak)
    k_ex = st.k_exact(pl)
    assert 0 < k_mu <= k_ex < 1
    # bisection on the eigenvalues, on a finer grid than k_exact's: the μ box is stable
    assert _box_stable(pl, k_mu)
    assert st.bisect_box(lambda k: _box_stable(pl, k), st.K_UPPER) >= k_mu
    # just beyond k_exact the box holds an unstable point, and μ does not certify it
    beyond = k_ex + 2 * st.BISECTION_TOL
    assert not _box_stable(pl, beyond, 41)
    assert peak * beyond > 1
    # 1x1 blocks certify each motor on its own: that set's exact box is no larger
    assert st.k_exact_independent(pl) <= k_ex


def test_purely_real_mu_on_a_grid_misses_the_peak():
    """Why the real blocks are complexified: with ε = 0 the grid peak certifies an unstable box."""
    pl = lft.parametric_loop(_loop("siso", "motor"), P)
    peak = st.mu_peak(pl, W_MU, complex_fraction=0.0)[0]
    assert st.k_mu(peak) > st.k_exact(pl)
    assert not _box_stable(pl, st.k_mu(peak), 41)


def test_k_eq46_box_passes_and_is_inside_the_exact_box():
    lp = _loop("mimo", "motor")
    k46 = st.k_eq46(lp, P, W)
    assert 0 < k46 < st.k_exact(lft.parametric_loop(lp, P))
    pts = [(k46 * a, k46 * b) for a in (-1, 0, 1) for b in (-1, 0, 1)]
    assert np.all(st.eq46_gaps(lp, P, pts, W) > 0)


def test_bisect_box_rounds_down_to_its_tolerance():
    assert st.bisect_box(lambda k: k <= 0.123456) == 0.1234
    assert st.bisect_box(lambda k: True, 0.5) == 0.5
    assert st.k_mu(1.2320502) == 0.8116 and st.k_mu(0.0) == np.inf
    with pytest.raises(ValueError, match="mu_peak must be finite"):
        st.k_mu(float("nan"))


def test_parametric_loop_refuses_another_plant():
    lp = _loop("mimo", "motor")
    with pytest.raises(ValueError, match="not the plant the loop was built with"):
        lft.parametric_loop(lp, P.varied(friction=0.5))
    with pytest.raises(TypeError, match="LoopTransfer"):
        lft.parametric_loop("mimo", P)


def test_variation_grid():
    f, k = st.variation_grid([-1.0, 4.0, 51], [-0.99, 2.01, 61])
    assert f[0] == -1 and f[-1] == 4 and f.size == 51 and k[0] == -0.99 and k.size == 61
    with pytest.raises(ValueError, match=r"motor-constant grid = \[-1.0, 2.0, 5\]: start must be > -1"):
        st.variation_grid([-1.0, 4.0, 5], [-1.0, 2.0, 5])
    with pytest.raises(ValueError, match="stop must exceed start"):
        st.variation_grid([4.0, 1.0, 5], [0.0, 1.0, 5])


def test_input_units_chain():
    """−0.693 dB in A/s is −0.988 dB in V/s for the same closed loop; the L/R lag adds < 0.01 dB."""
    rows = {r["variant"]: r for r in loops.input_units_chain(P, *study.weights("mimo"), rb.frequency_grid(1e-4, 1e3, 4000))}
    assert round(rows["design"]["min_sv_db"], 3) == -0.693
    assert round(rows["design, V/s"]["min_sv_db"], 3) == -0.988
    assert rows["design, V/s"]["max_real_closed_loop"] == pytest.approx(rows["design"]["max_real_closed_loop"], rel=1e-12)
    assert 0 < rows["design, V/s"]["min_sv_db"] - rows["+ L/R lag"]["min_sv_db"] < 0.01
    assert round(rows["+ back-emf"]["min_sv_db"], 2) == -0.61
    assert round(rows["design_gains_on_motor"]["min_sv_db"], 2) == -0.87
    assert round(rows["motor"]["min_sv_db"], 2) == -0.92


def test_voltage_input_is_a_similarity_of_the_loop():
    lp = _loop("mimo", "design")
    v = loops.voltage_input(lp, P)
    L, Lv = rb.loop_response(lp.A, lp.B, lp.K, W), rb.loop_response(v.A, v.B, v.K, W)
    D = np.diag([P.R_W, P.R_D])
    np.testing.assert_allclose(Lv, D @ L @ np.linalg.inv(D), rtol=1e-10, atol=0)
    assert v.inputs == ("du_W", "du_D")
    with pytest.raises(ValueError, match="motor-free"):
        loops.voltage_input(_loop("mimo", "motor"), P)
    with pytest.raises(ValueError, match="motor dynamics"):
        loops.without_back_emf(lp)


@pytest.mark.parametrize("name, value, message", [
    ("map_friction", [-1.5, 4.0, 51], r"map_friction = \[-1.5, 4.0, 51\]: start must be >= -1"),
    ("map_motor_constant", [0.0, 2.0], r"map_motor_constant = \[0.0, 2.0\]: must be \[start, stop, number"),
    ("eq46_map_stride", 0, "eq46_map_stride = 0: must be an integer >= 1"),
    ("mu_points_per_decade", 2, "mu_points_per_decade = 2: at least 5 frequencies per decade"),
    ("mu_complex_fraction", -0.1, r"mu_complex_fraction = -0.1: must be in \[0, 1\]"),
])
def test_new_parameters_are_checked(name, value, message):
    singular_values.Params.from_values({})
    with pytest.raises(ValueError, match=message):
        singular_values.Params.from_values({name: value})


# ----------------------------------------------------------------------------
# Batches of plants (the Monte Carlo study's samples)


def test_per_decade_grid_has_its_points_per_decade_and_both_ends():
    w = st.per_decade_grid(1e-4, 1e3, 20)
    assert w.size == 141 and w[0] == pytest.approx(1e-4, rel=1e-15) and w[-1] == pytest.approx(1e3, rel=1e-15)
    np.testing.assert_allclose(np.diff(np.log10(w)), 0.05, rtol=1e-9)
    assert np.array_equal(st.per_decade_grid(1e-4, 1e3, 10), rb.frequency_grid(1e-4, 1e3, 71))
    with pytest.raises(ValueError, match="omega_max must exceed omega_min"):
        st.per_decade_grid(1.0, 0.1, 10)


def test_batch_of_plants_equals_the_parametric_loop():
    lp = _loop("mimo", "motor")
    pl = lft.parametric_loop(lp, P)
    pts = [(1.0, -0.5), (-0.5, 0.3), (0.0, -0.9)]
    plants = st.varied_plants(P, pts)
    A = lft.closed_loop_matrices(lp, plants)
    for (f, k), Ai in zip(pts, A):
        np.testing.assert_allclose(Ai, st.closed_loop_matrix(pl, f, k), rtol=0, atol=1e-12 * np.abs(Ai).max())
    assert st.closed_loop_max_real(lp, plants) == pytest.approx(
        st.max_real_eigenvalue(pl, *np.array(pts).T), rel=1e-9, abs=1e-12)
    assert np.array_equal(st.closed_loop_max_real(lp, [P]), st.spectral_abscissa((lp.A - lp.B @ lp.K)[None]))
    with pytest.raises(ValueError, match="does not match its design model"):
        lft.closed_loop_matrices(dataclasses.replace(lp, loop_model="design"), [P])   # 7 states against 5


def test_eq46_of_a_batch_of_plants_is_the_test_at_their_variations():
    lp = _loop("mimo", "motor")
    pts = [(1.0, -0.5), (-0.5, 0.3)]
    assert np.array_equal(st.eq46_plant_gaps(lp, st.varied_plants(P, pts), W), st.eq46_gaps(lp, P, pts, W))
    assert st.eq46_plant_gaps(lp, [P], W)[0] > 100                 # the nominal plant: an error of round-off
    with pytest.raises(ValueError, match="pairs"):
        st.varied_plants(P, [(1.0, 2.0, 3.0)])


# -- Eq. (46) certificates that a grid cannot fool (issue 19, E) ----------------------------------------------

#: Sample 8649 of the Monte Carlo chapter's default run (seed 2026): its Eq. (46) gap is +0.0038 dB on
#: the chapter's 20-per-decade grid and -0.0095 dB at 0.24 rad/s, between two of its points.
SAMPLE_8649 = {"I_G": 16072.441214289516, "I_W": 259.0498601543174, "mu_D": 0.03490322291015815,
               "mu_W": 0.07946310794958725, "K_D": 0.31763852919082014, "K_W": 0.9670306681998392,
               "L_D": 0.0027553152163177154, "L_W": 0.004892220414621255, "R_D": 1.046403342086262,
               "R_W": 1.4197932206739412, "I_B": 25644826.49056503, "I_D": 60.05981394757919,
               "I_BH": 1050.211089956396, "k_BD": 6.478567468451363, "k_GBH": 674.4250660173885,
               "Kb_D": 0.430348975032724, "Kb_W": 1.3204434826825113}


def _monte_carlo_design():
    from balloonlqr.chapters import monte_carlo as chapter
    from balloonlqr.studies import montecarlo as mc
    P = chapter.Params()
    return P, chapter.setup(P), mc


def test_a_dip_between_two_grid_points_no_longer_certifies_a_plant():
    P, study_, mc = _monte_carlo_design()
    w = np.asarray(mc.eq46_omega(P.eq46_points_per_decade))
    lt, plant = study_.design.loop_transfer, dataclasses.replace(study_.params, **SAMPLE_8649)
    grid_only = st.eq46_plant_gaps(lt, [plant], w, refine_below_db=-np.inf)[0]
    refined = st.eq46_plant_gaps(lt, [plant], w)[0]
    assert 0.0037 < grid_only < 0.0038                                  # the grid's points miss the dip
    assert -0.0096 < refined < -0.0095                                  # the dip: not certified
    fine = st.eq46_plant_gaps(lt, [plant], np.asarray(mc.eq46_omega(10 * P.eq46_points_per_decade)),
                              refine_below_db=-np.inf)[0]
    assert refined <= fine < 0


def test_the_refined_certificates_are_those_of_a_ten_times_finer_grid():
    """1,000 samples of the Monte Carlo chapter's default run (its first two chunks): the refined verdicts
    on the chapter's grid equal those of a grid ten times finer, and no refined gap lies above that grid's."""
    from balloonlqr.studies import uncertainty as uq
    P, study_, mc = _monte_carlo_design()
    seeds = mc.chunk_seeds(P.seed, P.n_samples // P.chunk_size)[:2]
    u = np.vstack([np.random.default_rng(s).random((P.chunk_size, len(study_.spec.names))) for s in seeds])
    plants = uq.params_from_factors(study_.spec, uq.factors(study_.spec, u), study_.params)
    lt = study_.design.loop_transfer
    refined = st.eq46_plant_gaps(lt, plants, np.asarray(mc.eq46_omega(P.eq46_points_per_decade)))
    fine = st.eq46_plant_gaps(lt, plants, np.asarray(mc.eq46_omega(10 * P.eq46_points_per_decade)),
                              refine_below_db=-np.inf)
    assert len(plants) == 1000
    np.testing.assert_array_equal(refined > 0, fine > 0)
    near = fine < st.EQ46_REFINE_BELOW_DB
    assert near.sum() >= 5 and np.all(refined[near] <= fine[near] + 1e-9)


@pytest.mark.parametrize("loop", ["siso", "elevation"])
def test_the_refined_mu_peak_is_not_beaten_by_a_ten_times_finer_grid(loop):
    """The same rule for μ (issue 19, E): the peak of the singular-value chapter's grid, refined around its
    maximum (:func:`balloonlqr.design.mu.mu_peak`), is at least the largest bound on a grid ten times
    finer, so the certified box ``k_mu`` is the same.  (The MIMO loop holds too, 1.232050 against
    1.232049, but its fine grid costs 15-25 s of SLICOT calls, so it is not repeated here.)"""
    sv = singular_values.Params()
    lp = loops.build_loop(loop, "motor", P, *study.weights(loop))
    pl = lft.parametric_loop(lp, P)
    peak = st.mu_peak(pl, st.per_decade_grid(sv.omega_min, sv.omega_max, sv.mu_points_per_decade))[0]
    fine = st.mu_upper_bound(pl, st.per_decade_grid(sv.omega_min, sv.omega_max, 10 * sv.mu_points_per_decade))
    assert peak >= fine.max() - 1e-9
    assert st.k_mu(peak) == st.k_mu(max(peak, float(fine.max())))


def test_the_monte_carlo_mu_peak_over_the_whole_axis_is_that_of_a_ten_times_finer_grid():
    """Issue 21: the Monte Carlo chapter's μ peak, over ω = 0 and 1e-8 to 1e5 rad/s refined around its maxima,
    is not beaten by a grid ten times finer over the same span, so its box k_mu is the same; and it is the
    peak of the former range, 1e-4 to 1e3 rad/s (the bound is below 1e-7 at 1e5 rad/s)."""
    P, study_, mc = _monte_carlo_design()
    boxes = mc.mu_boxes(study_.design, study_.params)
    pl = lft.parametric_loop(study_.design.loop_transfer, study_.params)
    fine = st.mu_upper_bound(pl, st.per_decade_grid(*mc.scenario.MU_OMEGA_RANGE, 100))
    assert boxes["mu_grid"] == {"omega_min": 1e-8, "omega_max": 1e5, "with_zero": True, "points": 216,
                                "points_per_decade": 10}
    assert boxes["mu_peak"] >= fine.max() - 1e-9 and fine[-1] < 1e-7
    assert boxes["k_mu"] == st.k_mu(max(boxes["mu_peak"], float(fine.max()))) == 0.8116
    assert boxes["mu_peak"] == pytest.approx(st.mu_peak(pl, st.per_decade_grid(1e-4, 1e3, 10))[0], abs=1e-12)


def _streams():
    from balloonlqr.studies.montecarlo import scheduling
    return scheduling


def _stress_plants(n: int, stream: int):
    """The first ``n`` plants of the Monte Carlo chapter's stress test, drawn as its chunks draw them from
    ``stream``: the chapter's own (``mc.STRESS_STREAM``), or the main stream, which the chapter used before
    issue 21 and on which the audit found the samples that fail only as ω → 0."""
    from balloonlqr.studies import uncertainty as uq
    P, study_, mc = _monte_carlo_design()
    spec = P.stress_spec(study_.params)
    seeds = mc.chunk_seeds(P.seed, -(-P.stress_samples // P.chunk_size), stream)
    u = np.vstack([np.random.default_rng(s).random((P.chunk_size, len(spec.names))) for s in seeds])[:n]
    return P, study_, mc, uq.params_from_factors(spec, uq.factors(spec, u), study_.params)


def _lu_margin(lt, plant, w):
    """The Eq. (46) margin at ``w`` by dense LU on the plant (no Hessenberg form): the reference at low ω."""
    from balloonlqr.model import design_models as models
    A, B = models.design_matrices(lt.loop, plant, motor=lt.loop_model != "design")
    out = []
    for x in w:
        G = lt.K @ np.linalg.solve(1j * x * np.eye(lt.A.shape[0]) - lt.A, lt.B)
        Gs = lt.K @ np.linalg.solve(1j * x * np.eye(A.shape[0]) - A, B)
        Lp = np.linalg.solve(G, Gs) - np.eye(G.shape[0])
        T = np.eye(G.shape[0]) + np.linalg.inv(G)
        out.append(20 * np.log10(np.linalg.svd(T, compute_uv=False).min() / np.linalg.svd(Lp, compute_uv=False).max()))
    return np.array(out)


def test_stress_samples_that_fail_only_as_omega_goes_to_0_are_not_certified():
    """Issue 21: the former grid (1e-4 to 1e3 rad/s) certified stress samples whose margin is below 0 only under
    1e-4 rad/s (dense LU on the plant shows it, flat from 1e-7 to 1e-12); the grid to 1e-8 with the limit
    certifies none of them (on the audit's samples, the main stream's: its certified fraction is at most the
    audit's 55.95 %), and on the chapter's own stress stream it agrees with a grid ten times finer."""
    P, study_, mc, plants = _stress_plants(2000, _streams().MAIN_STREAM)
    lt = study_.design.loop_transfer
    old = st.eq46_plant_gaps(lt, plants, st.per_decade_grid(1e-4, 1e3, P.eq46_points_per_decade))
    new = st.eq46_plant_gaps(lt, plants, np.asarray(mc.eq46_omega(P.eq46_points_per_decade)))
    lost = np.flatnonzero((old > 0) & (new <= 0))
    assert len(lost) >= 20 and not np.any((old <= 0) & (new > 0))
    assert np.mean(new > 0) <= 0.5595
    low, mid = 10.0 ** np.arange(-12.0, -4.0), st.per_decade_grid(1e-4, 1e3, 10)
    for i in lost[:20]:
        m_low, m_mid = _lu_margin(lt, plants[i], low), _lu_margin(lt, plants[i], mid)
        assert m_low.min() < 0 < m_mid.min()                  # fails only as ω -> 0 ...
        assert np.ptp(m_low[:5]) < 1e-3                        # ... where the margin has reached its limit
    own = _stress_plants(500, mc.STRESS_STREAM)[3]
    fine = st.eq46_plant_gaps(lt, own, np.asarray(mc.eq46_omega(10 * P.eq46_points_per_decade)),
                              refine_below_db=-np.inf)
    np.testing.assert_array_equal(st.eq46_plant_gaps(lt, own, np.asarray(mc.eq46_omega(P.eq46_points_per_decade)))
                                  > 0, fine > 0)


def test_low_frequencies_are_solved_on_the_plant():
    """Below LOW_OMEGA the loop responses come from LU on the plant, and agree with it; above, the Hessenberg
    solve is kept to the last bit."""
    from balloonlqr.design import frequency_response as fr
    P, study_, mc, plants = _stress_plants(3, _streams().STRESS_STREAM)
    from balloonlqr.model import design_models as models
    A, B = map(np.array, zip(*(models.design_matrices("mimo", p, motor=True) for p in plants)))
    K = study_.design.loop_transfer.K
    w = np.array([1e-10, 1e-7, 1e-4, 1.0])
    L = fr.loop_responses(A, B, K, w)
    for p in range(3):
        for j, x in enumerate(w[:2]):
            ref = K @ np.linalg.solve(1j * x * np.eye(A.shape[1]) - A[p], B[p])
            np.testing.assert_allclose(L[p, j], ref, rtol=1e-12)
        np.testing.assert_array_equal(L[p, 2:], fr.loop_responses(A[p:p + 1], B[p:p + 1], K, w[2:])[0])
