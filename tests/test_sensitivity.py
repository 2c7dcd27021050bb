"""Sensitivity of the verdicts to the open choices (auvtrack.sensitivity) and its CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from auvtrack.cli import app
from auvtrack.comparison import PairVerdict
from auvtrack.scenarios.loader import load_scenario
from auvtrack.sensitivity import (
    CHOICES,
    OUTCOMES,
    Alternative,
    Choice,
    classify,
    pair_outcome,
    plot_sensitivity,
    sensitivity,
)

A, B = "A better", "B better"
EQ, ND = "equivalent", "not distinguishable"


@pytest.mark.parametrize(
    ("baseline", "variant", "expected"),
    [
        (A, A, "survives"),
        (B, B, "survives"),
        (EQ, EQ, "survives"),
        (ND, ND, "survives"),
        (A, B, "flips"),
        (B, A, "flips"),
        (A, EQ, "weakens"),
        (A, ND, "weakens"),
        (B, ND, "weakens"),
        (EQ, ND, "weakens"),
        (EQ, A, "appears"),
        (ND, B, "appears"),
        (ND, EQ, "appears"),
    ],
)
def test_classify_every_case(baseline, variant, expected):
    assert classify(baseline, variant) == expected


def test_pair_outcome_diverged_and_unstable_come_first():
    base = PairVerdict("A", "B", -1.0, (-2.0, -0.5), A)
    same = PairVerdict("A", "B", -1.0, (-2.0, -0.5), A)
    nan = PairVerdict("A", "B", math.nan, (math.nan, math.nan), "not distinguishable (no finite pairs)")
    assert pair_outcome(base, same) == "survives"
    assert pair_outcome(base, nan, diverged=True) == "diverged"
    assert pair_outcome(base, same, unstable=True) == "unstable"
    assert pair_outcome(base, same, diverged=True, unstable=True) == "diverged"


def test_choices_are_documented():
    assert {c.name for c in CHOICES} >= {
        "sample_time", "derivative_filter", "plane_map", "depth_steps", "cruise_speed", "start", "wave_phase",
        "actuators",
    }  # fmt: skip
    for c in CHOICES:
        assert c.description and c.alternatives
    labels = [a.label for c in CHOICES for a in c.alternatives]
    assert len(labels) == len(set(labels))


NOOP = (
    Choice("noop", "as shipped", (Alternative("same Ts", {"simulation.sample_time": 0.01}),)),
    Choice("noop2", "start as shipped", (Alternative("trim", {"initial.start": "trim"}),), gate=False),
)


def test_a_choice_that_changes_nothing_survives_everywhere():
    report = sensitivity(["speed"], n_draws=3, choices=NOOP, gate=False)
    rows = report.table()
    n = len(load_scenario("paper/speed").compare)
    assert len(rows) == n * (n - 1) // 2  # every pair of the experiment's controllers
    assert all(r["same Ts"] == "survives" and r["trim"] == "survives" for r in rows)
    assert report.summary_counts()["survives"] == 2 * len(rows)
    assert set(report.summary_counts()) == set(OUTCOMES)


def test_choice_applicability_and_overrides():
    from auvtrack.scenarios.loader import load_scenario

    depth, speed, waves = (load_scenario(f"paper/{n}") for n in ("depth", "speed", "waves"))
    by = {c.name: c for c in CHOICES}
    assert by["depth_steps"].applies(depth) and not by["depth_steps"].applies(waves)
    assert by["wave_phase"].applies(waves) and not by["wave_phase"].applies(depth)
    assert not by["cruise_speed"].applies(speed)  # speed steps: no constant cruise speed
    assert not by["plane_map"].applies(speed)
    fast = by["cruise_speed"].alternatives[1].overrides_for(waves)
    assert fast["reference.speed.value"] == 1.8 and fast["initial.u"] == 1.8
    assert fast["reference.path.speed"] == pytest.approx(1.45 / 1.5 * 1.8)
    tf = by["derivative_filter"].alternatives[0].overrides_for(waves)
    assert tf["controllers.PID.heading.derivative_filter"] == 0.05
    assert not any(".pitch." in k for k in tf)  # the inner pitch loop keeps its designed filter
    assert by["depth_steps"].alternatives[0].overrides_for(depth) == {"reference.depth.values": [6.0, 12.0, 2.0, 8.0]}


def test_same_seed_same_report():
    choices = (CHOICES[0],)  # sample time: includes the 0.05 s alternative
    r1 = sensitivity(["speed"], n_draws=3, seed=7, choices=choices, gate=False)
    r2 = sensitivity(["speed"], n_draws=3, seed=7, choices=choices, gate=False)
    d1, d2 = r1.to_dict(), r2.to_dict()
    d1.pop("elapsed_s"), d2.pop("elapsed_s")
    assert d1 == d2
    json.dumps(d1)  # JSON-ready
    assert plot_sensitivity(r1).axes


def test_unknown_experiment_is_refused():
    from auvtrack.errors import ConfigError

    with pytest.raises(ConfigError, match="nonsense"):
        sensitivity(["nonsense"], n_draws=2)


def test_cli_writes_json_and_png(tmp_path):
    out = tmp_path / "sens"
    res = CliRunner().invoke(app, ["sensitivity", "--only", "speed", "--draws", "4", "--out", str(out)])
    assert res.exit_code == 0, res.output
    data = json.loads((out / "sensitivity.json").read_text())
    assert data["n_draws"] == 4 and data["experiments"][0]["experiment"] == "speed"
    assert (out / "sensitivity.png").stat().st_size > 1000
    assert "PIDpaper vs PID" in res.output


def test_cli_bad_only_exits_2_naming_it(tmp_path):
    res = CliRunner().invoke(app, ["sensitivity", "--only", "nonsense", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2
    assert "nonsense" in res.output
    assert not (tmp_path / "x").exists()


def _replicated_speed(tmp_path):
    from auvtrack.scenarios.loader import load_scenario

    path = tmp_path / "speed_replicates.toml"
    pinned = (Path(__file__).parent / "data" / "pinned_controllers.toml").as_posix()  # no replicates of its own
    path.write_text(
        f'extends = "paper/speed"\ncontrollers_from = "{pinned}"\ncompare = ["PID", "FAPID"]\n\n'
        '[controllers.PID_r1.speed]\ntype = "PID"\nkp = 150.0\nki = 60.0\n'
    )
    return load_scenario(path, {"simulation.duration": 60.0})


def test_the_tuning_seed_choice_runs_one_replicate_alone(tmp_path):
    from auvtrack.comparison import compare_over_draws
    from auvtrack.scenarios.loader import load_scenario

    choice = next(c for c in CHOICES if c.name == "tuning_seed")
    assert not choice.replicates and [a.label for a in choice.alternatives][:2] == ["seed r0", "seed r1"]
    sc = _replicated_speed(tmp_path)
    untuned = load_scenario("paper/speed", {"compare": ["PIDpaper", "DFFL"]})  # neither is a tuned family
    assert choice.applies(sc) and not choice.applies(untuned)
    assert choice.alternatives[0].overrides_for(sc) == {}  # r0: the shipped family alone
    over = choice.alternatives[1].overrides_for(sc)
    assert set(over) == {"controllers.PID.speed"}  # FAPID has no r1 here: it stays as it is
    variant = load_scenario(tmp_path / "speed_replicates.toml", {"simulation.duration": 60.0, **over})
    assert variant.controllers["PID"].speed == sc.controllers["PID_r1"].speed
    one = compare_over_draws(variant, ["PID"], n_draws=3, n_boot=100, replicates=False)
    alone = compare_over_draws(sc, ["PID_r1"], n_draws=3, n_boot=100, replicates=False)
    assert one.values["PID"] == pytest.approx(alone.values["PID_r1"], rel=1e-12)
