"""What every sample flies: the scenario, the nominal design, and what the nominal plant gives.

The controller is designed once, on the nominal plant (:func:`nominal_design`);
each sample's plant is flown with it in the loop of :func:`azimuth_loop`.  The
nominal plant's own figures (:func:`nominal_step`), its neutral modes
(:func:`neutral_modes`) and the boxes that μ and the eigenvalues certify
around it (:func:`mu_boxes`) are computed here once, for the chapter.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...design import lft, loops, stability, study, synthesis
from ...design.loops import LoopTransfer
from ...model.params import BalloonParams
from ...sim import closed_loop as cl, discretize, engine, mcengine

__all__ = ["GROWTH_TOLERANCE_PER_S", "NEUTRAL_RATE_PER_S", "OMEGA_RANGE", "OMEGA_LIMIT", "MU_OMEGA_RANGE", "Scenario",
           "Design", "eq46_omega", "certificate_grid", "population_median",
           "azimuth_loop", "nominal_design", "nominal_step", "mu_boxes", "neutral_modes", "rerun"]

#: Growth rate (1/s) below which a mode of the sampled loop counts as not growing.  The loop has
#: neutral modes that no feedback reaches (:func:`neutral_modes`): the flywheel's angle, on which
#: nothing depends, and the balloon turning together with the decoupler body.  No external torque
#: acts, so the total angular momentum is conserved and that rotation is a double eigenvalue at 1
#: (a Jordan block), which floating point splits into 1 ± O(√ε): rates of order 1e-7/s either
#: side of 0.  An instability the controller causes grows far faster: the slowest of the stress test's
#: unstable samples grows at 3.6e-4/s (three of them below 1e-3/s), 36 times the tolerance.
GROWTH_TOLERANCE_PER_S = 1e-5

#: Growth rates below this (1/s) in magnitude are counted as neutral by :func:`neutral_modes` (the engine's,
#: which the slowest decay of each sample also skips).
NEUTRAL_RATE_PER_S = mcengine.NEUTRAL_RATE_PER_S

#: Frequency range of the Eq. (46) test, rad/s.  It must hold at every frequency: from 1e-8 rad/s, where every
#: margin has reached its limit (in the stress test the margins are flat from 1e-7 rad/s down to 1e-12 to 4
#: digits, by LU on the plant), to 1e5 rad/s, three decades past the fastest mode.  The old range, 1e-4 to
#: 1e3, certified 36 stress samples whose margin falls below 0 only under 1e-4 rad/s.
OMEGA_RANGE = (1e-8, 1e5)
#: The frequency that stands for ω → 0 in the Eq. (46) grid, rad/s: the limit, evaluated (the loops have
#: integrators, so ω = 0 itself is singular).
OMEGA_LIMIT = 1e-12
#: Frequency range of the μ bound, rad/s: the Eq. (46) test's, with ω = 0 itself (the closed loop's LFT is
#: finite there) and its maxima refined (:func:`balloonlqr.design.mu.mu_peak`).  Past 1e5 rad/s the bound is
#: below 1e-7 and falling (the LFT is strictly proper); the peak, 1.2321 at 0.141 rad/s, is the same on the
#: old range (1e-4 to 1e3) and on a grid ten times finer (``tests/test_stability.py``).
MU_OMEGA_RANGE = OMEGA_RANGE


@dataclass(frozen=True)
class Scenario:
    """What each sample runs, and the specifications it is judged by.

    Attributes
    ----------
    loop : {"mimo", "siso"}
        The azimuth loop (Fig. 6 or Fig. 8).
    t_final, dt, substeps : float, float, int
        The step run: length, controller interval, engine steps per interval.
    command_deg, flywheel_rpm : float
        The step and the flywheel speed (Sec. V), absolute.
    command_entry, drive : str
        As in the time-response chapter.
    overshoot_limit_deg : float
        The overshoot specification, deg.
    voltage_limit_V : float
        The amplifier limit: the step's peak voltage must stay within it.
    hold_samples, n_samples : int
        ``hold_samples`` of the ``n_samples`` samples also run the pointing
        hold, evenly spread: those with index ``⌊k n / h⌋``, k = 0 … h − 1;
        0 runs none.
    hold_duration_s : float
        Length of the hold (statistics after the first 60 s).
    hold_seed : int
        Seed of the hold's noise, the same for every sample (common random
        numbers: samples differ by their plant only).
    growth_tolerance_per_s : float
        See :data:`GROWTH_TOLERANCE_PER_S`.
    omega : tuple
        Frequency grid of the Eq. (46) test, rad/s.
    """

    loop: str = "mimo"
    t_final: float = study.RUN["t_final"]
    dt: float = study.RUN["dt"]
    substeps: int = 1
    command_deg: float = study.RUN["command_deg"]
    flywheel_rpm: float = study.RUN["flywheel_rpm"]
    command_entry: str = study.RUN["command_entry"]
    drive: str = study.RUN["drive"]
    overshoot_limit_deg: float = 4.0
    voltage_limit_V: float = 24.0
    hold_samples: int = 0
    n_samples: int = 1
    hold_duration_s: float = 360.0
    hold_seed: int = 2026
    growth_tolerance_per_s: float = GROWTH_TOLERANCE_PER_S
    omega: tuple = field(default_factory=tuple)

    @property
    def hold_loop(self) -> str:
        """The pointing chapter's name of the loop."""
        return "mimo" if self.loop == "mimo" else "decoupler_only"


@dataclass(frozen=True)
class Design:
    """The nominal design every sample flies: the discrete gain, and the loop of the Eq. (46) test."""

    K_discrete: np.ndarray
    loop_transfer: LoopTransfer


def eq46_omega(points_per_decade: int) -> tuple:
    """The Eq. (46) grid: the limit :data:`OMEGA_LIMIT`, then ``points_per_decade`` log-spaced frequencies per
    decade over :data:`OMEGA_RANGE` (every local minimum is refined between its neighbours,
    :func:`balloonlqr.design.eq46.eq46_plant_gaps`)."""
    return (OMEGA_LIMIT,) + tuple(stability.per_decade_grid(*OMEGA_RANGE, int(points_per_decade)))


def certificate_grid(omega) -> dict:
    """The results file's record of the Eq. (46) grid: its ends, its points, the limit and the refinement."""
    from ...design import eq46
    w = np.asarray(omega, dtype=float)
    return {"omega_min": float(w[1]), "omega_max": float(w[-1]), "points": int(w.size),
            "omega_limit": float(w[0]),
            "refined_minima": {"below_db": eq46.EQ46_REFINE_BELOW_DB, "points_per_pass": eq46._ZOOM_POINTS,
                               "passes": eq46._ZOOM_PASSES}}


def azimuth_loop(scenario: Scenario, plants, K) -> cl.ClosedLoop:
    """The scenario's azimuth loop for a batch of plants, with the gain ``K``."""
    return cl.azimuth_loop(scenario.loop, plants, K, command_deg=scenario.command_deg,
                           flywheel_rpm=scenario.flywheel_rpm, command_entry=scenario.command_entry,
                           drive=scenario.drive)


def nominal_design(params: BalloonParams, weights: dict, loop: str, dt: float, loop_model: str) -> Design:
    """The design every sample flies: the nominal plant's discrete gain, and its ``loop_model`` loop."""
    d = synthesis.design_loops(params, weights, dt)
    return Design(d[loop].K_discrete_zoh, loops.build_loop(loop, loop_model, params, *weights[loop]))


def nominal_step(scenario: Scenario, nominal: BalloonParams, design: Design) -> dict:
    """The step figures of the nominal plant (one run of the same engine)."""
    r = mcengine.step_batch(azimuth_loop(scenario, [nominal], design.K_discrete), scenario.t_final, scenario.dt,
                            substeps=scenario.substeps)
    return {k: float(v[0]) for k, v in r.items()}


def population_median(spec, nominal: BalloonParams) -> BalloonParams:
    """The sampled population's median plant: every varied parameter at the median of its factor's distribution
    (back-emf constants following their motor constants as the samples' do).

    The project's nominal lies outside the sampled population where a distribution excludes factor 1 (k_BD's
    58-79 s torsion periods: factors 0.032-0.059), so the plant that a yield is judged against is this one.
    """
    from .. import uncertainty as uq
    return uq.params_from_factors(spec, np.array([[d.ppf(0.5) for d in spec.distributions.values()]]), nominal)[0]


def mu_boxes(design: Design, nominal: BalloonParams, points_per_decade: int = 10) -> dict:
    """The μ-certified box and the exact box, for independent friction and motor-constant changes.

    ``k_mu = 1/μ_peak`` (:func:`balloonlqr.design.stability.mu_peak`, SLICOT AB13MD, over ω = 0 and
    :data:`MU_OMEGA_RANGE`, the grid recorded as ``mu_grid``)
    and ``k_exact_independent`` of the robustness chapter: every motor's
    friction and motor constant varies on its own within ``±k``.
    """
    pl = lft.parametric_loop(design.loop_transfer, nominal)
    grid = stability.per_decade_grid(*MU_OMEGA_RANGE, points_per_decade)
    peak, w_peak, w, _ = stability.mu_peak(pl, grid)
    return {"mu_peak": float(peak), "omega_at_peak": float(w_peak), "k_mu": stability.k_mu(peak),
            "k_exact_independent": stability.k_exact_independent(pl),
            "mu_grid": {"omega_min": float(grid[0]), "omega_max": float(grid[-1]), "with_zero": bool(w[0] == 0),
                        "points": int(w.size), "points_per_decade": int(points_per_decade)},
            "blocks": [f"{p} {m}" for p, m in pl.blocks]}


def neutral_modes(scenario: Scenario, nominal: BalloonParams, design: Design) -> list[list[str]]:
    """The nominal sampled loop's neutral modes: for each eigenvalue with ``|growth rate|`` below
    :data:`NEUTRAL_RATE_PER_S`, the states that make up most of its eigenvector (``|component| > 0.5``
    of the unit vector), sorted by name.

    The map is :func:`balloonlqr.sim.mcengine.interval_map`.  Returned sorted, so
    that the two computed halves of a split double eigenvalue appear as two equal entries.
    """
    lp = azimuth_loop(scenario, [nominal], design.K_discrete)
    aug, steps, _ = discretize.discretize(lp, "sampled", scenario.dt, scenario.substeps)
    lam, vec = np.linalg.eig(mcengine.interval_map(steps, aug.ns, scenario.substeps)[0])
    m = len(lp.inputs)
    n_int = aug.ns - 1 - len(lp.states) - m
    names = [*lp.states, *(f"held {u}" for u in lp.inputs), *(f"integrator {i + 1}" for i in range(n_int))]
    with np.errstate(divide="ignore"):
        rate = np.log(np.abs(lam)) / scenario.dt
    out = []
    for i in np.nonzero(np.abs(rate) < NEUTRAL_RATE_PER_S)[0]:
        v = np.abs(vec[:, i]) / np.linalg.norm(vec[:, i])
        out.append(sorted(names[j] for j in np.nonzero(v > 0.5)[0]))
    return sorted(out)


def rerun(scenario: Scenario, design: Design, plants) -> engine.SimResult:
    """The step of ``plants`` again with :func:`balloonlqr.sim.engine.simulate`, trajectories kept (for a figure)."""
    return engine.simulate(azimuth_loop(scenario, list(plants), design.K_discrete), scenario.t_final, scenario.dt,
                           substeps=scenario.substeps)
