"""Simulation: the compiled closed-loop kernel, the batch runner and the labelled Result."""

from auvtrack.sim.api import simulate, simulate_all
from auvtrack.sim.result import Result, summarize_accumulators
from auvtrack.sim.runner import RunSpec, pack_runs, run_batch_specs, run_packed, sample_references

__all__ = [
    "Result",
    "RunSpec",
    "pack_runs",
    "run_batch_specs",
    "run_packed",
    "sample_references",
    "simulate",
    "simulate_all",
    "summarize_accumulators",
]
