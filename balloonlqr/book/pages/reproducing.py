"""The reproducing chapter's page: the worked example's figure and table, and the environment table."""

from __future__ import annotations

from .. import plotting, report
from ... import lazy

plt = lazy.module("matplotlib.pyplot")  # executed at first use (balloonlqr.lazy)

__all__ = ["weight_label", "example_rows", "show_example", "show_environment"]


def weight_label(R) -> str:
    """``diag(1, 10)``: control weights as the example's table and legend name them."""
    return "diag(" + ", ".join(f"{x:g}" for x in R) + ")"


def example_rows(weights: list, steps: list[dict]) -> list[list[str]]:
    """One row per weight: overshoot, settling time, largest decoupler voltage, largest wheel speed
    (``steps``: the :func:`balloonlqr.sim.metrics.step_metrics` of each run)."""
    return [[weight_label(R), report.num(m["overshoot_deg"], 3), report.settling(m["settling_time_s"]),
             report.num(m["max_abs_drive"]["u_D"], 2), report.num(m["max_flywheel_rpm"], 2)]
            for R, m in zip(weights, steps)]


def show_example(weights: list, runs: list, rows: list[list[str]], source: str) -> None:
    """Fig. 6's azimuth step for each weight (``runs``: the simulations), then the table of ``rows``."""
    with plotting.style():
        fig, ax = plt.subplots()
        plotting.response_plot(ax, runs[-1].t, {f"R = {weight_label(R)}": r.angle_deg[0] for R, r in zip(weights, runs)},
                               ylabel="azimuth ψ (deg)", title="Fig. 6 with new MIMO control weights")
        plotting.show(fig, source)
    report.show(report.markdown_table(
        ["R", "overshoot (deg)", "settling (s)", "max |u_D| (V)", "max wheel (rpm)"], rows), source)


def show_environment(env: dict, source: str) -> None:
    """The Python version, the lock file's hash and the package versions of
    :func:`balloonlqr.book.bookpages.environment_record`."""
    print(f"Python {env['python']}; environment.lock SHA-256 {env['environment_lock_sha256']}")
    report.show(report.markdown_table(["package", "version"], [[k, v] for k, v in env["versions"].items()]), source)
