"""The stress set: failure rate and RMSE ratio of every controller, off design, on the verdicts' draws."""

from __future__ import annotations

import math

import pytest

from auvtrack.comparison import compare_over_draws
from auvtrack.failures import count_failures
from auvtrack.scenarios.loader import load_scenario
from auvtrack.stress import STRESS_SET, StressCase, StressRow, run_stress, stress_markdown

SHORT = {"simulation.duration": 60.0}


def _case(stress, nominal=None):
    return StressCase("t", "paper/speed", lambda sc: {**SHORT, **stress}, "test", nominal={**SHORT, **(nominal or {})})


def test_an_unchanged_scenario_has_ratio_one_and_no_failure():
    rows = run_stress([_case({})], n_draws=3)
    assert [r.controller for r in rows] == load_scenario("paper/speed").compare
    for r in rows:
        assert r.ratio == pytest.approx(1.0, rel=1e-12) and r.failure_rate == 0.0


def test_the_ratio_and_failures_are_those_of_the_two_comparisons():
    stress = {"actuators.tau_u_max": 120.0}  # a thruster too weak to follow the steps: it saturates
    rows = {r.controller: r for r in run_stress([_case(stress)], n_draws=3)}
    nominal = compare_over_draws(load_scenario("paper/speed", SHORT), n_draws=3)
    stressed = compare_over_draws(load_scenario("paper/speed", {**SHORT, **stress}), n_draws=3)
    for name, r in rows.items():
        assert r.nominal == pytest.approx(nominal.replicate_values[name].mean(), rel=1e-12)
        assert r.stressed == pytest.approx(stressed.replicate_values[name].mean(), rel=1e-12)
        assert r.ratio == pytest.approx(r.stressed / r.nominal, rel=1e-12)
        assert r.failures == stressed.failures[name]
        assert r.failure_rate == r.failures["failed"] / r.runs
    assert any(r.failures["saturation"] for r in rows.values())
    assert all(r.ratio > 1.0 for r in rows.values())


def test_rows_round_trip_through_json_and_print_as_a_table():
    row = StressRow("c", "PID", "speed", 1.0, math.nan, math.nan, 0.25, count_failures([("saturation",)]), 4)
    d = row.to_dict()
    assert d["stressed"] is None
    back = StressRow.from_dict(d)
    assert back.case == "c" and math.isnan(back.stressed)
    assert "| c | PID | 1 | nan | nan | 25.0 % (4): saturation |" in stress_markdown([back])


def test_the_shipped_set_has_the_cases_the_issue_names():
    names = {c.name for c in STRESS_SET}
    assert {"added_mass_x1.5", "waves_x1.5", "cross_current", "sensor_noise", "depth_small_steps",
            "depth_large_steps"} <= names  # fmt: skip
    for case in STRESS_SET:  # every case is a valid scenario that differs from its nominal counterpart
        base = load_scenario(case.base)
        stressed = load_scenario(case.base, case.stress(base))
        nominal = load_scenario(case.base, case.nominal or None)
        assert stressed.model_dump() != nominal.model_dump()
    waves = next(c for c in STRESS_SET if c.name == "waves_x1.5")
    sc = load_scenario(waves.base, waves.stress(load_scenario(waves.base)))
    assert sc.disturbance.waves.amplitude_v == pytest.approx(
        1.5 * load_scenario("paper/waves").disturbance.waves.amplitude_v
    )
