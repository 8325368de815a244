"""A design that meets 0.1° over the envelope (beyond the paper): remedies for the decoupler bearing's reversals.

The pointing chapter finds the cause of the error: the decoupler bearing reverses whenever the flight
train's twist swings faster than the balloon turns (``a > Ω_B P/(2π)``), and every reversal is a
stick/slip transient that the gondola feels.  Each remedy here is a named, parameterised
:class:`~.designs.Design` flown on the same nonlinear plant by the compiled engine:

* :mod:`.designs`: the designs (the paper's LQR as designed, a driven race that keeps the bearing
  turning one way, the friction feed-forward on the encoder, a re-weighted LQR), their gains and the
  settings of their runs;
* :mod:`.draws`: the Monte Carlo samples: the Monte Carlo chapter's plant spread, with the
  disturbances' magnitudes drawn from stated distributions;
* :mod:`.evaluate`: each design's yield over the envelope and over the samples (with a
  Clopper-Pearson interval), its disk margins and its flywheel and voltage budgets, the
  recommendation, and for the results record the envelope cells' medians and how far round-off can
  move a yield;
* :mod:`.bounds`: each design's yield as a function of the bound assumed on the twist's amplitude;
* :mod:`.race`: the race to its limits (its map past its own line, race rate × friction ripple) and
  what it costs;
* :mod:`.dither`: the dither's settings, by a small search within the amplifier's limit;
* :mod:`.backup`: the decoupler-only loop, which flies when the flywheel fails, with and without the race;
* :mod:`.reference`: the engine against the event-based reference on the race, the ripple and the dither.
"""

from .designs import DESIGN_NAMES, Design, designs
from .draws import DisturbanceSpec, Sample, check_range, draw_samples, worst_corner
from .evaluate import (CRITERION_YIELD, budgets, compare, design_margins, envelope_yield, monte_carlo_yield,
                       recommend, yield_tolerance, envelope_medians)
from .bounds import (RACE_AT_CHOSEN_RATE, bound_designs, bound_samples_seed, holds_up_to, recommendation,
                     yield_by_amplitude_bound)
from .race import choose_race_rate, race_boundary_amplitude_deg, race_budget, race_limits, ripple_sweep
from .dither import breakaway_current_A, dither_search
from .backup import BACKUP_LOOP, backup_envelopes
from .reference import REFERENCE_SOURCES, reference_cells, reference_checks

__all__ = ["DESIGN_NAMES", "Design", "designs", "DisturbanceSpec", "Sample", "check_range", "draw_samples",
           "CRITERION_YIELD", "budgets", "compare", "design_margins", "envelope_yield", "monte_carlo_yield",
           "recommend", "yield_tolerance", "envelope_medians", "worst_corner", "bound_samples_seed", "bound_designs",
           "RACE_AT_CHOSEN_RATE", "holds_up_to", "yield_by_amplitude_bound", "recommendation", "choose_race_rate",
           "race_boundary_amplitude_deg", "race_budget", "race_limits", "ripple_sweep", "breakaway_current_A",
           "dither_search", "BACKUP_LOOP", "backup_envelopes", "REFERENCE_SOURCES", "reference_cells",
           "reference_checks"]
