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
  move a yield.
"""

from .designs import DESIGN_NAMES, Design, designs
from .draws import DisturbanceSpec, Sample, check_range, draw_samples
from .evaluate import (CRITERION_YIELD, budgets, compare, design_margins, envelope_yield, monte_carlo_yield,
                       recommend, yield_tolerance, envelope_medians)

__all__ = ["DESIGN_NAMES", "Design", "designs", "DisturbanceSpec", "Sample", "check_range", "draw_samples", "CRITERION_YIELD",
           "budgets", "compare", "design_margins", "envelope_yield", "monte_carlo_yield", "recommend",
           "yield_tolerance", "envelope_medians"]
