"""Simulation: the compiled closed-loop kernel, the batch runner, a scenario turned into runs, the labelled Result."""

from __future__ import annotations

from typing import Any

from auvtrack.sim.build import sample_references, scenario_runs
from auvtrack.sim.config import Simulation
from auvtrack.sim.result import Result, summarize_accumulators
from auvtrack.sim.runner import RunSpec, pack_runs, run_batch_specs, run_packed

__all__ = [
    "Result",
    "RunSpec",
    "Simulation",
    "pack_runs",
    "run_batch_specs",
    "run_packed",
    "sample_references",
    "scenario_runs",
    "simulate",
    "simulate_all",
    "summarize_accumulators",
]


def __getattr__(name: str) -> Any:
    # simulate/simulate_all read scenario files, so they live above this layer in auvtrack.api; the old names
    # auvtrack.sim.simulate(_all) are forwarded on first use (the one exception tests/test_imports.py allows)
    if name in ("simulate", "simulate_all"):
        from auvtrack import api

        return getattr(api, name)
    raise AttributeError(f"module 'auvtrack.sim' has no attribute {name!r}")
