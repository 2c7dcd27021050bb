"""Scenarios as data: the paper's six experiments and the schema any scenario file follows."""

from auvtrack.guidance.paths import Path
from auvtrack.guidance.profiles import Profile
from auvtrack.scenarios.loader import (
    PAPER_EXPERIMENTS,
    apply_overrides,
    load_scenario,
    scenario_from_dict,
    scenario_runs,
    shipped_scenarios,
)
from auvtrack.scenarios.schema import Scenario

__all__ = [
    "PAPER_EXPERIMENTS",
    "Path",
    "Profile",
    "Scenario",
    "apply_overrides",
    "load_scenario",
    "scenario_from_dict",
    "scenario_runs",
    "shipped_scenarios",
]
