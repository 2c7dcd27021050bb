"""The shipped tuning: the library's tuned section is its record, and a shipped replicate reruns from its seed."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import pytest

from auvtrack import tuning
from auvtrack import tuning_replicates as tr


def _library_text(vehicle: str) -> str:
    path = Path(str(resources.files("auvtrack.scenarios").joinpath(*tuning.SUITES[vehicle].library)))
    return path.read_text()


@pytest.mark.parametrize("vehicle", sorted(tuning.SUITES))
def test_the_shipped_library_is_its_tuning_record(vehicle):
    records = tr.read_record(tr.record_path(vehicle))
    budget = {r["settings"]["budget"] for r in records}
    replicates = sorted({r["replicate"] for r in records})
    assert len(budget) == 1 and replicates == list(range(tr.REPLICATES))  # R >= 5, one budget
    stages = {(r["family"], r["loop"]) for r in records}
    assert stages == {(f, lp) for f in tuning.FAMILIES for lp in tr.LOOPS}
    section = tuning.tuned_section(tr.tune_results(records), tuning.SUITES[vehicle].baseline,
                                   budget=budget.pop(), replicates=len(replicates))  # fmt: skip
    assert _library_text(vehicle).split(tuning.TUNED_MARKER, 1)[1] == section.split(tuning.TUNED_MARKER, 1)[1]


@pytest.mark.parametrize("vehicle", sorted(tuning.SUITES))
def test_the_record_was_tuned_on_todays_cases_and_protocol(vehicle):
    records = tr.read_record(tr.record_path(vehicle))
    settings = records[0]["settings"]
    hashes = {lp: tr.case_hash(vehicle, lp) for lp in tr.LOOPS}
    assert settings == tr.protocol_settings(vehicle, settings["budget"], hashes)
    assert all(r["settings"] == settings for r in records)


def test_a_shipped_replicate_reruns_from_its_seed():
    """Replicate 1 of the paper's PID speed stage, rerun from its seed at the shipped budget: the shipped record."""
    records = {(r["family"], r["loop"], r["replicate"]): r for r in tr.read_record(tr.record_path("paper"))}
    shipped = records[("PID", "speed", 1)]
    again = tr.run_stage("paper", tr.Stage(1, "PID", "speed"), shipped["settings"]["budget"], {}, json.dumps({}))
    assert again["seed"] == shipped["seed"] == tr.replicate_seed("paper", "PID", "speed", 1)
    assert again["params"] == shipped["params"] and again["cost"] == shipped["cost"]
