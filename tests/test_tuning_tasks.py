"""Tune on tuning tasks, test on test tasks: no scenario that reports a verdict is seen by the tuning."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import pytest

from auvtrack.io import read_toml_file
from auvtrack.scenarios.loader import PAPER_EXPERIMENTS, load_scenario, shipped_scenarios
from auvtrack.stress import STRESS_SET
from auvtrack.tuning import SUITES

TUNING = sorted({case for suite in SUITES.values() for case in suite.cases.values()})


def _campaign_scenarios() -> set[str]:
    root = Path(str(resources.files("auvtrack.scenarios").joinpath("campaigns")))
    return {read_toml_file(p, "campaign")["scenario"] for p in root.glob("*.toml")}


# every scenario whose results are reported: the paper's experiments, the REMUS 100 comparisons, the campaigns'
# scenarios and the stress set's bases
REPORTED = sorted(
    {f"paper/{n}" for n in PAPER_EXPERIMENTS}
    | {n for n in shipped_scenarios() if n.startswith("remus100/")}
    | _campaign_scenarios()
    | {case.base for case in STRESS_SET}
)


def test_the_two_sets_are_disjoint_by_name():
    assert TUNING and REPORTED
    assert not set(TUNING) & set(REPORTED)
    assert all(name.startswith("tuning/") for name in TUNING)
    assert not any(name.startswith("tuning/") for name in REPORTED)


def _task(name: str) -> dict:
    """What a controller is asked to do: references, start, disturbances (the sea, currents)."""
    sc = load_scenario(name)
    return {
        "reference": sc.reference.model_dump(mode="json"),
        "initial": sc.initial.model_dump(mode="json"),
        "disturbance": sc.disturbance.model_dump(mode="json"),
    }


@pytest.mark.parametrize("tuning_case", TUNING)
def test_no_tuning_case_is_a_reported_task_under_another_name(tuning_case):
    task = _task(tuning_case)
    for name in REPORTED:
        other = _task(name)
        assert task["reference"] != other["reference"] or task["disturbance"] != other["disturbance"], (
            f"{tuning_case} asks what {name} asks"
        )


def test_the_protocol_tunes_each_loop_on_a_tuning_case():
    for suite in SUITES.values():
        assert set(suite.cases) == {"speed", "depth", "heading"}
        for loop, case in suite.cases.items():
            sc = load_scenario(case)
            assert loop in sc.loops and sc.compared_loops == [loop]
            assert not sc.paper_nrmse  # a tuning case reports nothing beside the paper
