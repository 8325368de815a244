"""Simulation: the sampled-data engine, its compiled paths, the reference integrators and the metrics."""
