"""The figures' layout check (issue 30, item 13): no two texts overlap, no text shown under 8 pt, and the
provenance stamp in a strip of its own.  The check runs in :func:`balloonlqr.book.plotting.show`: a figure that
fails it is shown with a warning in its cell, so a rerun never fails over its labels, while the book's own
figures must all pass (the last test reads every executed chapter; nbval compares every output).  The other
tests drive the check directly and execute no notebook."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from balloonlqr.book import plotting  # noqa: E402

SOURCE = "balloonlqr · notebooks/06_pointing_accuracy.ipynb · " + ", ".join(f"p{i}={i / 3:.4f}" for i in range(12))


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _normal(width=plotting.WIDTH):
    fig, axes = plt.subplots(1, 2, figsize=(width, 3.4))
    t = np.linspace(0, 300, 50)
    for ax in axes:
        ax.plot(t, np.sin(t / 30), label="azimuth")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("ψ (deg)")
        ax.legend(fontsize=8)
    axes[0].set_title("a normal figure")
    fig.tight_layout()
    return fig


def test_a_normal_figure_passes_with_its_stamp():
    with plotting.style():
        fig = _normal()
        stamp = plotting.stamp(fig, SOURCE)
        plotting.check_layout(fig)                      # no error
    assert "\n" in stamp.get_text()                     # the long stamp wraps to the figure's width
    renderer = fig.canvas.get_renderer()
    box = stamp.get_window_extent(renderer)
    assert box.x1 <= fig.bbox.width and box.y0 >= 0
    for ax in fig.axes:                                 # every axes and its labels lie above the stamp's strip
        assert ax.get_tightbbox(renderer).y0 > box.y1


def test_the_stamp_grows_the_figure_and_keeps_the_axes_heights():
    with plotting.style():
        fig = _normal()
        before = [ax.get_position().height * fig.get_figheight() for ax in fig.axes]
        h = fig.get_figheight()
        plotting.stamp(fig, "balloonlqr · notebooks/01_dynamics.ipynb · defaults")
    assert fig.get_figheight() > h
    after = [ax.get_position().height * fig.get_figheight() for ax in fig.axes]
    assert np.allclose(before, after)


def test_overlapping_labels_are_refused_naming_the_figure():
    with plotting.style():
        fig, ax = plt.subplots(figsize=(5, 3))
        ax.plot([0, 1], [0, 1])
        ax.set_title("crowded figure")
        ax.set_xlabel("feed-forward T_C estimate / true T_C")
        fig.text(0.5, 0.01, "a footer drawn over the label", ha="center", va="bottom")
        with pytest.raises(ValueError, match=r"crowded figure.*overlaps"):
            plotting.check_layout(fig)


def test_crowded_tick_labels_are_refused():
    with plotting.style():
        fig, ax = plt.subplots(figsize=(3, 2.5))
        ax.set_xticks(np.arange(12), [f"label {i}" for i in range(12)])
        ax.set_title("ticks")
        fig.tight_layout()
        with pytest.raises(ValueError, match="overlaps"):
            plotting.check_layout(fig)


def test_a_tiny_font_is_refused():
    with plotting.style():
        fig, ax = plt.subplots(figsize=(5, 3))
        ax.plot([0, 1], [0, 1], label="small")
        ax.legend(fontsize=6)
        ax.set_title("tiny legend")
        fig.tight_layout()
        with pytest.raises(ValueError, match=r"tiny legend.*'small' shown at 6\.0 pt"):
            plotting.check_layout(fig)


def test_a_wide_figure_shrinks_its_fonts_below_the_minimum():
    """10 pt in a 10 in figure is shown at 10 · 688 / 1000 = 6.9 pt in the 688 px column."""
    with plotting.style():
        fig = _normal(width=10.0)
        assert plotting.display_scale(fig) == pytest.approx(0.688)
        with pytest.raises(ValueError, match=r"a normal figure.*6\.9 pt"):
            plotting.check_layout(fig)


def test_texts_of_one_legend_may_touch_and_empty_texts_are_ignored():
    with plotting.style():
        fig, ax = plt.subplots(figsize=(5, 3))
        for i in range(3):
            ax.plot([0, 1], [i, i + 1], label=f"curve {i}")
        ax.legend(fontsize=8, labelspacing=-0.6, title="tight legend")   # entries drawn into one another
        ax.set_xlabel("")
        ax.text(0.5, 0.5, "   ", transform=ax.transAxes)
        ax.set_title("legend")
        fig.tight_layout()
        plotting.check_layout(fig)


def test_tick_labels_outside_the_view_are_not_counted():
    with plotting.style():
        fig, ax = plt.subplots(figsize=(4, 3))
        ax.plot([0.05, 0.95], [0.05, 0.95])
        ax.set_xlim(0.1, 0.9)                   # the locator's ticks at 0 and 1 are not drawn
        ax.set_title("limits")
        fig.tight_layout()
        plotting.check_layout(fig)


def test_show_warns_of_a_figure_that_does_not_lay_out_and_still_shows_it(monkeypatch):
    """A rerun at unusual parameters gets its figure with a warning in the cell, not a failed run."""
    shown = []
    monkeypatch.setattr(plt, "show", lambda *a, **k: shown.append(True))
    with plotting.style():
        fig, ax = plt.subplots(figsize=(5, 3))
        ax.set_title("shown")
        ax.legend(handles=ax.plot([0, 1], label="x"), fontsize=5)
        with pytest.warns(plotting.LayoutWarning, match="figure 'shown' does not lay out"):
            plotting.show(fig, "balloonlqr · notebooks/01_dynamics.ipynb · defaults")
        fig2 = _normal()
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            plotting.show(fig2, "balloonlqr · notebooks/01_dynamics.ipynb · defaults")
    assert shown == [True, True]


def test_crowded_minor_labels_of_a_log_axis_are_dropped():
    with plotting.style():
        fig, ax = plt.subplots(figsize=(3, 2))
        ax.semilogx([300, 7000], [0, 1])
        plotting.fit_ticks(fig)
        plotting.stamp(fig, "balloonlqr · notebooks/07_monte_carlo.ipynb · defaults")
        plotting.check_layout(fig)
        plt.close(fig)


BOOK = Path(__file__).resolve().parents[1] / "book"


@pytest.mark.parametrize("path", sorted(BOOK.glob("[0-9][0-9]_*.ipynb")), ids=lambda p: p.stem)
def test_the_books_figures_all_lay_out(path):
    """Every figure of the book's executed chapters passed :func:`check_layout`: no cell holds its warning."""
    nb = json.loads(path.read_text(encoding="utf-8"))
    warned = [i for i, c in enumerate(nb["cells"]) if c["cell_type"] == "code" for o in c.get("outputs", [])
              if "LayoutWarning" in "".join(o.get("text", "")) or "does not lay out" in "".join(o.get("text", ""))]
    assert warned == [], f"cells whose figure does not lay out: {warned}"


@pytest.mark.parametrize("n", [1, 2, 4])
def test_the_envelope_figure_lays_out(n):
    x, y = [0.1, 0.2, 0.4, 0.6, 0.8], [0, 1, 2, 3, 4, 5, 8, 15, 30]
    panels = [(f"design {i}", np.random.default_rng(i).random((len(y), len(x)))) for i in range(n)]
    with plotting.style():
        fig = plotting.envelope_figure(panels, x=x, y=y, xlabel="balloon rate Ω_B (°/s)",
                                       ylabel="torsion amplitude a (°)", lines={"a = Ω_B P/(2π)": (x, y[:5])})
        plotting.stamp(fig, SOURCE)
        plotting.check_layout(fig)


def test_the_budget_legend_sits_above_the_bars():
    rows = [(f"source {i} alone", {"mimo": 10.0 ** i, "decoupler_only": 2 * 10.0 ** i, "elevation": None})
            for i in range(-3, 5)]
    with plotting.style():
        fig = plotting.budget_figure(rows, requirement_arcsec=360.0)
        plotting.stamp(fig, SOURCE)
        plotting.check_layout(fig)
        ax = fig.axes[0]
        renderer = fig.canvas.get_renderer()
        assert ax.get_legend().get_window_extent(renderer).y0 >= ax.get_window_extent(renderer).y1 - 1


def test_the_sobol_figure_lays_out_at_the_column_width():
    names = ["I_G", "I_W", "mu_D", "mu_W", "K_D", "K_W", "L_D", "L_W", "R_D", "R_W", "I_B", "I_D", "I_BH", "k_BD",
             "k_GBH"]
    rng = np.random.default_rng(0)
    sens = {"metrics": {m: {"indices": {n: {"ST": rng.random() / 3, "ST_conf": 0.02, "S1": rng.random() / 4}
                                        for n in names}, "jumps": m == "settling_time_s"}
                        for m in ("overshoot_deg", "iae_deg_s", "settling_time_s", "max_abs_voltage",
                                  "flywheel_range_rpm")}}
    with plotting.style():
        fig = plotting.sobol_figure(sens)
        plotting.stamp(fig, SOURCE)
        plotting.check_layout(fig)
    assert fig.get_figwidth() <= plotting.WIDTH
