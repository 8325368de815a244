import control as ct
import numpy as np
import pytest

from balloonlqr.design import loops, robustness as rb, study
from balloonlqr.model import design_models as models
from balloonlqr.model.params import BalloonParams

MIMO = study.weights("mimo")
SISO = study.weights("siso")
W = np.logspace(-3, 3, 1500)


@pytest.fixture(scope="module", params=loops.LOOP_MODELS)
def mimo_loop(request):
    return loops.build_loop("mimo", request.param, BalloonParams(), *MIMO)


def test_singular_values_match_python_control(mimo_loop):
    transfer = mimo_loop
    sv = rb.return_difference_sv(rb.loop_response(transfer.A, transfer.B, transfer.K, W))
    ref = np.asarray(ct.singular_values_response(ct.ss(transfer.A, transfer.B, transfer.K, np.eye(2)), W).magnitude)[:, 0, :].T
    np.testing.assert_allclose(sv, ref, rtol=1e-7)


def test_loop_response_matches_dense_solve_at_low_frequency(mimo_loop):
    """Against a plain LU solve per frequency, accurate to 1e-15 here (checked in 40 digits)."""
    transfer = mimo_loop
    w = np.logspace(-5, 3, 400)
    L = rb.loop_response(transfer.A, transfer.B, transfer.K, w)
    M = 1j * w[:, None, None] * np.eye(transfer.A.shape[0]) - transfer.A
    ref = transfer.K @ np.linalg.solve(M, np.broadcast_to(transfer.B.astype(complex), (w.size, *transfer.B.shape)))
    err = np.max(np.abs(L - ref), axis=(1, 2)) / np.max(np.abs(ref), axis=(1, 2))
    assert err.max() < 1e-6


def test_closed_form_2x2_singular_values():
    rng = np.random.default_rng(1)
    M = rng.normal(size=(200, 2, 2)) + 1j * rng.normal(size=(200, 2, 2))
    np.testing.assert_allclose(rb.singular_values(M), np.linalg.svd(M, compute_uv=False), rtol=1e-12)


def test_inverse_return_difference():
    transfer = loops.build_loop("mimo", "design", BalloonParams(), *MIMO)
    L = rb.loop_response(transfer.A, transfer.B, transfer.K, W)
    ref = np.linalg.svd(np.eye(2) + np.linalg.inv(L), compute_uv=False)
    np.testing.assert_allclose(rb.inverse_return_difference_sv(L), ref, rtol=1e-12)


def test_equal_control_weights_give_0_db():
    """LQR with R = r I: σ(I + L) >= 1 at every frequency (Refs. 5-6)."""
    for loop, R in (("mimo", [3.0, 3.0]), ("siso", [1.0]), ("elevation", [10.0])):
        transfer = loops.build_loop(loop, "design", BalloonParams(), study.weights(loop)[0], R)
        sv = rb.return_difference_sv(rb.loop_response(transfer.A, transfer.B, transfer.K, np.logspace(-4, 3, 3000)))
        assert sv[:, -1].min() >= 1 - 1e-12
        m = rb.lehtomaki_margins(sv[:, -1].min())
        # s is 1 to round-off at high frequency, so the upper margin is infinite or astronomically large
        assert m.gain_margin_db[1] > 200 and m.gain_margin_db[0] >= -6.0206 - 1e-9


def test_lehtomaki_formulas():
    m = rb.lehtomaki_margins(10 ** (-0.9 / 20))
    assert m.gain_margin_db[0] == pytest.approx(-5.58, abs=0.005)
    assert m.gain_margin_db[1] == pytest.approx(20.14, abs=0.005)
    assert m.phase_margin_deg == pytest.approx(53.59, abs=0.005)
    assert rb.lehtomaki_margins(1.0).gain_margin_db == (pytest.approx(-6.0206, abs=1e-4), np.inf)
    assert rb.lehtomaki_margins(1.0).phase_margin_deg == pytest.approx(60.0)
    assert rb.lehtomaki_margins(2.5).phase_margin_deg == 180.0
    with pytest.raises(ValueError, match=r"s = min σ\(I \+ L\) must be finite and > 0, got 0.0"):
        rb.lehtomaki_margins(0.0)


def test_error_model_eq51_matches_direct_computation():
    p = BalloonParams()
    for loop, (Q, R) in (("mimo", MIMO), ("siso", SISO)):
        for loop_model in loops.LOOP_MODELS:
            transfer = loops.build_loop(loop, loop_model, p, Q, R)
            star = models.design_model(loop, study.case_params(p, "mimo", "P"), motor=loop_model != "design")
            Lp = rb.multiplicative_error(transfer.A, transfer.B, transfer.K, transfer.A - star.A, transfer.B - star.B, W)
            direct = rb.multiplicative_error_direct(transfer.A, transfer.B, transfer.K, star.A, star.B, W)
            scale = np.max(np.abs(direct), axis=(1, 2))[:, None, None]
            assert np.max(np.abs(Lp - direct) / scale) < 1e-8


@pytest.mark.parametrize("args, message", [
    ((0, 10, 100), r"omega_min must be a finite frequency > 0 rad/s, got 0 \(at ω = 0"),
    ((1e-3, -1, 100), r"omega_max must be a finite frequency > 0 rad/s, got -1"),
    ((10, 1, 100), r"omega_max must exceed omega_min, got 1 <= 10"),
    ((1e-3, 1e3, 1), r"the number of frequencies must be an integer >= 2, got 1"),
    ((1e-3, 1e3, 10.5), r"the number of frequencies must be an integer >= 2, got 10.5"),
])
def test_bad_frequency_grid(args, message):
    with pytest.raises(ValueError, match=message):
        rb.frequency_grid(*args)


def test_bad_inputs():
    transfer = loops.build_loop("siso", "design", BalloonParams(), *SISO)
    with pytest.raises(ValueError, match="omega must be a non-empty 1-D array"):
        rb.loop_response(transfer.A, transfer.B, transfer.K, [])
    with pytest.raises(ValueError, match=r"omega must be > 0, got 0.0: at ω = 0 the loop's integrators"):
        rb.loop_response(transfer.A, transfer.B, transfer.K, [0.0, 1.0])
    with pytest.raises(ValueError, match=r"omega must be > 0, got -1.0"):
        rb.loop_response(transfer.A, transfer.B, transfer.K, [-1.0])
    with pytest.raises(ValueError, match="omega must hold finite frequencies"):
        rb.loop_response(transfer.A, transfer.B, transfer.K, [np.nan])
    with pytest.raises(ValueError, match=r"K must be 1x3 to match A and B, got shape \(1, 2\)"):
        rb.loop_response(transfer.A, transfer.B, [[1, 2]], [1.0])
    with pytest.raises(ValueError, match=r"ΔA must have the shape of A"):
        rb.multiplicative_error(transfer.A, transfer.B, transfer.K, np.zeros((2, 2)), transfer.B, [1.0])
    with pytest.raises(ValueError, match="singular at a frequency of the grid"):
        rb.loop_response(np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]]), [[1.0, 0.0]], [1.0])


def test_frequency_grid_check_names_the_parameter():
    rb.check_frequency_grid(1e-4, 1e3, rb.min_grid_points(1e-4, 1e3))
    with pytest.raises(ValueError, match=r"n_omega = 350: too coarse a grid: at least 351 frequencies"):
        rb.check_frequency_grid(1e-4, 1e3, 350)
    with pytest.raises(ValueError, match=r"n = 10.0: must be an integer number of frequencies"):
        rb.check_frequency_grid(1e-4, 1e3, 10.0, name="n")
    with pytest.raises(ValueError, match=r"omega_max must exceed omega_min"):
        rb.check_frequency_grid(1.0, 1.0, 400)
