"""The Explore page's grids: figures of the source chapters computed ahead of time over stated grids.

* :mod:`~.grids`: the Fig. 6 step over weight scales, command entries and drives (one batched
  engine call per entry and drive), the Figs. 9-10 curves and the Eq. (46) verdict per loop model and
  Sec. V variation, and the stability maps with their certified boxes;
* :mod:`~.checks`: the validators of the grids' parameters.

Every point equals what the source chapter computes with those parameters (``tests/test_explore.py``
checks five random points against ``balloonlqr run``).
"""

from . import checks
from .grids import (FIG6_METRICS, STATE_NAMES, check_scales, fig6_grid, fig6_weights, return_difference_grid,
                    stability_maps)

__all__ = ["FIG6_METRICS", "STATE_NAMES", "check_scales", "checks", "fig6_grid", "fig6_weights",
           "return_difference_grid", "stability_maps"]
