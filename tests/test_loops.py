"""The loops of the singular-value chapter: loop models, the Sec. V margins, Eq. (46), disk margins."""

import control as ct
import numpy as np
import pytest

from balloonlqr.design import loops, robustness as rb, study
from balloonlqr.model.params import BalloonParams

MIMO = study.weights("mimo")
SISO = study.weights("siso")


@pytest.mark.parametrize("loop_model", loops.LOOP_MODELS)
def test_siso_margins_equal_disk_margins_with_skew_plus_one(loop_model):
    """For one loop, the σ-based margins are the disk margins of S = (1 + L)⁻¹ (skew +1)."""
    transfer = loops.build_loop("siso", loop_model, BalloonParams(), *SISO)
    w = np.logspace(-3, 3, 4000)
    sv = rb.return_difference_sv(rb.loop_response(transfer.A, transfer.B, transfer.K, w))
    s, _ = rb.min_singular_value(sv, w)
    dm, dgm, dpm = ct.disk_margins(ct.ss(transfer.A, transfer.B, transfer.K, 0), w, skew=1.0)
    assert dm == pytest.approx(s, rel=1e-8)
    m = rb.lehtomaki_margins(s)
    assert m.phase_margin_deg == pytest.approx(dpm, rel=1e-7)
    assert -m.gain_margin_db[0] == pytest.approx(dgm, rel=1e-7)
    d = loops.disk_margins(transfer, w, skew=1.0)
    assert d["alpha"] == dm and d["gain_margin_db"][0] == pytest.approx(m.gain_margin_db[0], rel=1e-7)


def test_mimo_disk_margins_need_slycot_and_are_less_conservative():
    transfer = loops.build_loop("mimo", "motor", BalloonParams(), *MIMO)
    w = np.logspace(-3, 3, 3000)
    d = loops.disk_margins(transfer, w)  # balanced (skew 0), via slycot's structured singular value
    sv = rb.return_difference_sv(rb.loop_response(transfer.A, transfer.B, transfer.K, w))
    m = rb.lehtomaki_margins(rb.min_singular_value(sv, w)[0])
    assert d["phase_margin_deg"] > m.phase_margin_deg
    assert d["gain_margin_db"][0] == pytest.approx(-d["gain_margin_db"][1])


def test_paper_fig10_case_passes():
    p = BalloonParams()
    transfer = loops.build_loop("mimo", "motor", p, *MIMO)
    r = loops.analyse(transfer, np.logspace(-4, 3, 3000), study.case_params(p, "mimo", "P"))
    assert r["test"].passed and r["test"].min_gap_db > 1.0


def test_paper_quoted_margins_from_the_motor_loop():
    """The 7-state loop with its own LQR gains gives the quoted -0.9 dB, +20 dB and ±53°."""
    transfer = loops.build_loop("mimo", "motor", BalloonParams(), *MIMO)
    r = loops.analyse(transfer, np.logspace(-4, 3, 20000))
    assert round(rb.db(r["min_sv"]), 1) == -0.9
    assert round(r["margins"].gain_margin_db[1]) == 20
    assert round(r["margins"].phase_margin_deg) == 53


def test_unknown_loop_model_is_named():
    message = r"loop_model must be one of \('design', 'motor', 'design_gains_on_motor'\), got 'rigid'"
    with pytest.raises(ValueError, match=message):
        loops.build_loop("siso", "rigid", BalloonParams(), *SISO)
    assert loops.check_loop_model("motor") == "motor"


def test_summary_is_the_scalars_of_analyse():
    p = BalloonParams()
    transfer = loops.build_loop("siso", "design", p, *SISO)
    assert (transfer.loop, transfer.loop_model, transfer.K.shape) == ("siso", "design", (1, 3))
    assert transfer.states == ("E_psi", "E_psidot", "psiddot")
    w = rb.frequency_grid(1e-3, 1e3, 301)
    r = loops.analyse(transfer, w, p.varied(friction=1.0))
    s = loops.summary(r, "design")
    assert list(s) == ["loop_model", "min_sv_return_difference", "min_sv_return_difference_db",
                       "omega_at_min_rad_s", "gain_margin_db", "phase_margin_deg",
                       "robustness_test_passed", "min_gap_db", "omega_at_min_gap_rad_s"]
    assert s["min_sv_return_difference"] == r["min_sv"] == r["sv_return_difference"][:, -1].min()
    assert s["min_sv_return_difference_db"] == pytest.approx(20 * np.log10(r["min_sv"]), rel=1e-15)
    assert s["gain_margin_db"] == list(r["margins"].gain_margin_db)
    assert s["robustness_test_passed"] is r["test"].passed and s["min_gap_db"] == r["test"].min_gap_db
    assert "robustness_test_passed" not in loops.summary(loops.analyse(transfer, w), "design")


def test_analyse_models_is_analyse_of_each_loop_model():
    p = BalloonParams()
    w = rb.frequency_grid(1e-3, 1e3, 301)
    case = study.case_params(p, "siso", "P")
    both = loops.analyse_models("siso", p, *SISO, w, case)
    assert list(both) == list(loops.LOOP_MODELS)
    for m, r in both.items():
        one = loops.analyse(loops.build_loop("siso", m, p, *SISO), w, case)
        assert r["min_sv"] == one["min_sv"] and r["test"] == one["test"]
    assert "test" not in loops.analyse_models("elevation", p, *study.weights("elevation"), w)["motor"]
