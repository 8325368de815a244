"""The table cells' break points (issue 30, item 14; the layout itself is tested in browser_tests/)."""

from docutils import nodes

from balloonlqr.book.sphinx_tables import NOWRAP, _cell_text, break_points


def test_long_identifiers_break_after_their_separators_and_numbers_never():
    assert break_points("flight_train_torsion") == ["flight_", "train_", "torsion"]
    assert break_points("(friction.STATIC_RATIO_RANGE)") == ["(friction.", "STATIC_", "RATIO_", "RANGE)"]
    assert break_points("tests/test_a.py::test_b") == ["tests/", "test_", "a.", "py::", "test_", "b"]
    for number in ("0.00244141", "3.132e-04", "-6.5839e-01", "19.7754"):
        assert break_points(number) == [number]
    assert break_points("u_W") == ["u_W"]                     # a short word is left alone
    text = "why: design_gains_on_motor, as is"
    assert "".join(break_points(text)) == text


def test_a_number_with_a_minus_inside_is_kept_on_one_line():
    out = _cell_text("value -6.5839e-01, and (3.132e-04)")
    kept = [n.astext() for n in out if isinstance(n, nodes.inline) and NOWRAP in n["classes"]]
    assert kept == ["-6.5839e-01", "3.132e-04"]
    assert "".join(n.astext() for n in out if not isinstance(n, nodes.raw)) == "value -6.5839e-01, and (3.132e-04)"
    assert [type(n) for n in _cell_text("-0.00040")] == [nodes.Text]
