"""balloonlqr: a reproducible study of White & Etter's LQR balloon pointing control system.

Rooms (the data flows one way, model → design → sim → studies → chapters, with the cli on top;
``book`` is the presentation toolbox the chapters and the cli use)
----------------------------------------------------------------------------------------------
model      Table 1, the equations of motion (Eqs. (1)-(31)), friction, torsion, the design
           models (Eqs. (38)-(40)) and the paper's printed numbers.
design     LQR synthesis (continuous, ZOH dlqr, lqrd), the loop models, robustness
           (Eqs. (44)-(51)), stability maps and μ.
sim        One simulation core: loop builders, discretisation, the plain engine, the metrics,
           the compiled streaming and stick/slip engines, the solve_ivp references.
studies    Claims judged, the overshoot budget, pointing accuracy, the Monte Carlo study.
chapters   One module per chapter: its Params, tables, figures, verdict texts, results record.
book       Precision policy, plotting, results files, verify, book pages.
cli        The ``balloonlqr`` command.
"""

__version__ = "0.1.0"

from . import lazy as _lazy

# Once for every process that imports the package (the command, a notebook's kernel), before anything
# imports nbformat: the modules of lazy.UNUSED cost seconds and are never used.
_lazy.skip_unused()
