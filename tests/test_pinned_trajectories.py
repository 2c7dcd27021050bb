"""Shipped runs reproduce the trajectories recorded before the kernel redesign (issue 10: named layouts, the
vehicle-model interface). On the machine that recorded them they are bit-identical (checked when the redesign
landed); the tolerance here only allows another CPU or libm to round sin/cos differently in the last bit.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from auvtrack.scenarios import load_scenario, scenario_runs
from auvtrack.sim.runner import pack_runs, run_packed

DATA = Path(__file__).parent / "data"
PINNED = json.loads((DATA / "pinned_trajectories.json").read_text())


def _pinned_scenario(name: str, tmp_path: Path):
    """The shipped scenario with the controller library the trajectories were pinned with (not today's tuning)."""
    path = tmp_path / "pinned.toml"
    path.write_text(f'extends = "{name}"\ncontrollers_from = "{(DATA / "pinned_controllers.toml").as_posix()}"\n')
    return load_scenario(path)


@pytest.mark.parametrize("case", PINNED["cases"], ids=lambda c: f"{c['scenario']}-{c['controller']}")
def test_shipped_run_reproduces_the_pinned_trajectory(case, tmp_path):
    sc = _pinned_scenario(case["scenario"], tmp_path)
    spec = scenario_runs(sc, [case["controller"]], check_stability=False)[0]
    _, states, _, acc, _ = run_packed(pack_runs([spec]), sc.simulation, record=True)
    np.testing.assert_allclose(states[0][case["rows"]], np.array(case["states"]), rtol=1e-10, atol=1e-9)
    # the pinned accumulators predate the late-window ones (auvtrack.failures), which were appended at the end of
    # the layout: every accumulator that was pinned keeps its index, so the pinned prefix is compared
    pinned = np.array(case["accumulators"])
    np.testing.assert_allclose(acc[0][: pinned.size], pinned, rtol=1e-10, atol=1e-9)
