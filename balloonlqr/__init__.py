"""balloonlqr: a reproducible study of White & Etter's LQR balloon pointing control system.

Modules
-------
params      Table 1 and the assumed parameter values.
models      Design state spaces, Eqs. (38)-(40), and the PBH controllability test.
synthesis   Continuous LQR, discrete LQR on the ZOH plant, and lqrd (Van Loan).
paper       The paper's printed numbers, for comparisons.
report      Fixed-precision tables for the notebooks.
results     The results JSON written by every notebook.
plotting    The figure style.
verify      Results compared by tolerance; displayed outputs compared exactly.
cli         The ``balloonlqr`` command.
"""

__version__ = "0.1.0"
