"""The plant: Table 1, the equations of motion (Eqs. (1)-(31)), friction, the design models (Eqs. (38)-(40)) and the printed data."""
