"""balloonlqr: a reproducible study of White & Etter's LQR balloon pointing control system.

Modules
-------
params      Table 1 and the assumed parameter values.
models      Design state spaces, Eqs. (38)-(40), and the PBH controllability test.
synthesis   Continuous LQR, discrete LQR on the ZOH plant, and lqrd (Van Loan).
dynamics    The nonlinear five-body azimuth model and the elevation axis, Eqs. (1)-(31).
simulate    The mechanized controllers of Figs. 3-5 on the nonlinear plant.
robustness  Singular values, margins and the error model of Sec. IV, Eqs. (44)-(51).
loops       The loops of the singular-value chapter (loop models) and their analysis.
paper       The paper's printed numbers, for comparisons.
report      Fixed-precision tables for the notebooks.
results     The results JSON written by every notebook.
plotting    The figure style.
verify      Results compared by tolerance; displayed outputs compared exactly.
cli         The ``balloonlqr`` command.
"""

__version__ = "0.1.0"
