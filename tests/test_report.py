"""balloonlqr.book.report: the precision policy's formatters."""

import math

import numpy as np
import pytest

from balloonlqr.book import report


@pytest.mark.parametrize("x, digits, text", [
    (294.77561, 4, "294.776"),          # capped at six significant digits
    (0.493054, 4, "0.4931"),
    (-0.00001, 3, "0.000"),             # no -0
    (39200000.0, 2, "39200000"),
    (math.nan, 2, "—"),
])
def test_num(x, digits, text):
    assert report.num(x, digits) == text


def test_round_sig_and_sig():
    assert report.round_sig(0.36495790836768116) == 0.364958
    assert report.round_sig(0.3649579083679185) == 0.364958   # the same after round-off
    assert report.round_sig(-8.007354800430856e-05) == -8.00735e-05
    assert report.round_sig(0.0) == 0.0
    assert report.sig(310.0) == "310"
    assert report.sig(-1e-20, 3) == "-1e-20"


def test_below():
    assert report.below(2.3e-10, 1e-8) == "< 1e-8"
    assert report.below(-2.3e-10, 1e-8) == "< 1e-8"
    assert report.below(2.0e-8, 1e-8) == "2.0e-08 (not < 1e-8)"
    with pytest.raises(ValueError, match="a bound must be a power of ten, got 3e-08"):
        report.below(1.0, 3e-8)


def test_condition_number_digits_shrink_with_kappa():
    assert report.condition_number(3.036e6) == "3.04e+06"
    assert report.condition_number(5.16e10) == "5.2e+10"
    assert report.condition_number(9.3047e13) == "9e+13"
    assert report.condition_number(1.64e22) == "> 1/ε"
    assert report.condition_value(9.3047e13) == 9e13
    assert report.condition_value(np.inf) == {"above": report.round_sig(1 / report.EPS, 3)}


def test_accuracy_floor():
    assert report.accuracy_floor(3.04e6) == 1e-8
    assert report.accuracy_floor(10.7) == 1e-13
    assert report.accuracy_floor(0.5) == 1e-14


def test_markdown_table():
    assert report.markdown_table(["a", "b"], [[1, "x"]]) == "| a | b |\n|---|---|\n| 1 | x |"


def test_markdown_table_escapes_bars_inside_cells():
    table = report.markdown_table(["case", "max |u_W| (V)"], [["P", "|λ| = 2"], ["M", "a\\|b"]])
    assert table.splitlines() == ["| case | max \\|u_W\\| (V) |", "|---|---|",
                                  "| P | \\|λ\\| = 2 |", "| M | a\\|b |"]
    # every row has exactly as many unescaped separators as the header
    for line in table.splitlines():
        assert line.replace("\\|", "").count("|") == 3
