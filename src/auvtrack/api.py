"""``auvtrack.simulate``: run a scenario (one controller or several) and get labelled results.

Top of the layers (GUIDE.md, Architecture): it reads scenario files and runs them, so it sits above both
:mod:`auvtrack.scenarios` and :mod:`auvtrack.sim` (``auvtrack.sim.simulate`` still works, forwarded here).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from auvtrack.scenarios.loader import apply_overrides, load_scenario, scenario_from_dict
from auvtrack.scenarios.schema import Scenario
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.result import Result
from auvtrack.sim.runner import run_batch_specs


def _as_scenario(scenario: Scenario | str | Path, overrides) -> Scenario:
    if isinstance(scenario, Scenario):
        if overrides:
            return scenario_from_dict(apply_overrides(scenario.model_dump(), overrides))
        return scenario
    return load_scenario(scenario, overrides)


def simulate(
    scenario: Scenario | str | Path,
    controller: str = "PID",
    *,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
) -> Result:
    """Run one controller of a scenario.

    Parameters
    ----------
    scenario : Scenario, shipped name (e.g. ``"paper/speed"``) or path to a TOML file
    controller : str
        A controller family of the scenario (``"PID"``, ``"FLC"``, ``"FAPID"``, ``"DFFL"``...).
    overrides : mapping or list of ``"key.path=value"``, optional
        Changes applied before validation, e.g. ``{"simulation.duration": 50}``.
    """
    return simulate_all(scenario, [controller], overrides=overrides)[0]


def simulate_all(
    scenario: Scenario | str | Path,
    controllers: Iterable[str] | None = None,
    *,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
) -> list[Result]:
    """Run several controllers of a scenario in one batch.

    Parameters
    ----------
    scenario : Scenario, shipped name (e.g. ``"paper/speed"``) or path to a TOML file
    controllers : iterable of str, optional
        Controller families of the scenario (default: its ``compare`` list).
    overrides : mapping or list of ``"key.path=value"``, optional
        Changes applied before validation, e.g. ``{"simulation.duration": 50}``.
    """
    sc = _as_scenario(scenario, overrides)
    return run_batch_specs(scenario_runs(sc, controllers), sc.simulation)
