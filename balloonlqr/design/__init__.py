"""Controller design: LQR synthesis, loop transfers, robustness (Eqs. (44)-(51)) and stability certificates."""
