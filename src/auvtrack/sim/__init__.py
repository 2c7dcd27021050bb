"""Simulation: the compiled closed-loop kernel, the batch runner and the labelled Result."""
