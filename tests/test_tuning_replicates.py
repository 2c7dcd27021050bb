"""Replicated tuning (auvtrack.tuning_replicates): seeds, replicate 0 = the protocol, resume, refusal, spread, CLI.

Every stage runs on a shortened speed case (60 s: the trim plateau and the first step) with a budget of 4
admissible candidates, so a stage takes seconds once the kernel is compiled.
"""

from __future__ import annotations

import json
import shutil

import pytest

from auvtrack import tuning
from auvtrack import tuning_replicates as tr
from auvtrack.errors import ConfigError

SHORT = {"simulation.duration": 60.0}
BUDGET = 4
KW = dict(budget=BUDGET, families=("PID", "FAPID"), loops=("speed",), overrides=SHORT)


@pytest.fixture(scope="module")
def two_replicates(tmp_path_factory):
    """An uninterrupted run: 2 replicates of PID and FAPID (FAPID's K0: its replicate's PID) on the speed loop."""
    return tr.tune_replicates(tmp_path_factory.mktemp("stages"), replicates=2, **KW)


def _without_timing(record):
    return {k: v for k, v in record.items() if k != "seconds"}


def test_replicate_zero_is_tune_loop_with_todays_seed(two_replicates):
    case = tuning.tuning_case("speed", overrides=SHORT)
    pid = tuning.tune_loop("PID", "speed", n_admissible=BUDGET, case=case)
    fapid = tuning.tune_loop("FAPID", "speed", others={"speed": pid.spec}, n_admissible=BUDGET, case=case)
    for family, expected in (("PID", pid), ("FAPID", fapid)):
        record = two_replicates.records[tr.Stage(0, family, "speed")]
        assert record["seed"] == tuning.TUNE_SEED
        assert tr.spec_of(record) == expected.spec and record["cost"] == expected.cost, family
        assert (record["admissible"], record["rejected"]) == (expected.evaluations, expected.rejected)


def test_a_replicate_is_reproducible_from_its_seed(two_replicates):
    """Rerunning replicate 1's FAPID stage alone, from its seed and its replicate's PID, gives the same record."""
    pid = two_replicates.records[tr.Stage(1, "PID", "speed")]
    again = tr.run_stage("paper", tr.Stage(1, "FAPID", "speed"), BUDGET, {"speed": pid}, json.dumps(SHORT))
    first = two_replicates.records[tr.Stage(1, "FAPID", "speed")]
    assert again["seed"] == tr.replicate_seed("paper", "FAPID", "speed", 1) != tuning.TUNE_SEED
    assert tr.spec_of(again) == tr.spec_of(first) and again["cost"] == first["cost"]
    assert again["params"]["kp"] == pid["params"]["kp"]  # K0 is replicate 1's PID


def test_replicates_have_independent_seeds_and_differ(two_replicates):
    r0, r1 = (two_replicates.records[tr.Stage(k, "PID", "speed")] for k in (0, 1))
    assert r0["seed"] != r1["seed"] and r0["params"] != r1["params"] and r0["cost"] != r1["cost"]
    seeds = {tr.replicate_seed(v, f, lp, k) for v in tuning.SUITES for f in tuning.FAMILIES for lp in tr.LOOPS
             for k in range(1, 6)}  # fmt: skip
    assert len(seeds) == len(tuning.SUITES) * len(tuning.FAMILIES) * len(tr.LOOPS) * 5  # no two stages share one


def test_an_interrupted_run_resumes_with_only_the_missing_stages(two_replicates, tmp_path):
    def stop_after_first(stage, n_done, n_total):
        if stage is not None:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        tr.tune_replicates(tmp_path, replicates=2, on_stage=stop_after_first, **KW)
    assert [p.name for p in tmp_path.iterdir()] == ["PID_speed_r00.json"]  # the finished stage, nothing half-written
    seen = []
    resumed = tr.tune_replicates(tmp_path, replicates=2, on_stage=lambda s, n, total: seen.append((n, total)), **KW)
    assert resumed.reused == [tr.Stage(0, "PID", "speed")]
    assert sorted(resumed.computed) == sorted(set(two_replicates.records) - {tr.Stage(0, "PID", "speed")})
    assert seen == [(1, 4), (2, 4), (3, 4), (4, 4)]  # the plan counts the reused stage as done
    assert {s: _without_timing(r) for s, r in resumed.records.items()} == {
        s: _without_timing(r) for s, r in two_replicates.records.items()
    }


def test_a_directory_tuned_with_other_settings_is_refused(two_replicates, tmp_path):
    shutil.copytree(two_replicates.out, tmp_path, dirs_exist_ok=True)
    before = {p.name: p.read_text() for p in tmp_path.iterdir()}
    with pytest.raises(ConfigError) as info:
        tr.tune_replicates(tmp_path, replicates=2, **{**KW, "budget": BUDGET + 1})
    assert info.value.field == "budget" and "budget = 4" in info.value.reason
    with pytest.raises(ConfigError) as info:
        tr.tune_replicates(tmp_path, replicates=2, **{**KW, "overrides": {"simulation.duration": 50.0}})
    assert info.value.field == "case.speed"
    assert {p.name: p.read_text() for p in tmp_path.iterdir()} == before  # refused before any work
    # the same settings: everything is reused, nothing recomputed, and more replicates only add stages
    again = tr.tune_replicates(tmp_path, replicates=2, **KW)
    assert again.computed == [] and len(again.reused) == 4


def test_dependent_stages_wait_for_their_replicates_pid():
    stages = tr.plan_stages(("FLC", "FAPID"), ("speed", "heading"), 2)
    assert stages[:2] == [tr.Stage(0, "PID", "speed"), tr.Stage(0, "PID", "heading")]  # PID first, every replicate
    active = ("speed", "heading")  # the heading case's loops: FLC heading runs with the tuned speed PID
    assert tr._dependencies(tr.Stage(1, "FLC", "heading"), ("speed", "heading"), active) == ["speed"]
    assert tr._dependencies(tr.Stage(1, "FAPID", "heading"), ("speed", "heading"), active) == ["speed", "heading"]
    assert tr._dependencies(tr.Stage(1, "FLC", "speed"), ("speed", "heading"), ("speed",)) == []


def _record(cost, k):
    return {"family": "PID", "loop": "depth", "replicate": k, "cost": cost, "seed": k}


def test_spread_answers_whether_the_replicates_agree_within_the_margin():
    agree = tr.spread_report([_record(c, k) for k, c in enumerate([1.0, 1.009, 1.004])])[0]
    assert (agree.min, agree.median, agree.max) == (1.0, 1.004, 1.009)
    assert agree.spread == pytest.approx(0.009 / 1.004) and agree.agree is True
    apart = tr.spread_report([_record(c, k) for k, c in enumerate([0.913, 0.945, 0.899])])[0]  # the costs
    assert apart.agree is False and apart.costs == (0.913, 0.945, 0.899)
    assert tr.spread_report([_record(1.0, 0)])[0].agree is None  # one replicate cannot tell
    assert "| PID depth | 3 | 0.899 | 0.913 | 0.945 | 5.04% | no |" in tr.format_spread([apart])


@pytest.mark.parametrize(
    "args, option",
    [(("--replicates", "0"), "--replicates"), (("--budget", "-1"), "--budget"), (("--dask-local", "0"), "--dask-local"),
     (("--family", "FLC", "--write"), "--write")],
)  # fmt: skip
def test_cli_validates_the_replicate_options_before_any_work(cli, args, option):
    code, _, err = cli("tune", *args)
    assert code == 2 and err.startswith(f"error: {option}:") and len(err.strip().splitlines()) == 1
    assert not (cli.cwd / "tune").exists()


def test_cli_resumes_a_stage_directory_and_prints_the_spread(cli, two_replicates, monkeypatch):
    """A finished directory is read back (nothing tuned) and answered per stage."""
    target = cli.cwd / "stages"
    shutil.copytree(two_replicates.out, target)
    real = tr.tune_replicates
    monkeypatch.setattr(
        tr, "tune_replicates", lambda *a, **k: real(*a, **{**k, "loops": ("speed",), "overrides": SHORT})
    )
    code, out, _ = cli("tune", "--replicates", "2", "--budget", "4", "--family", "FAPID", "--out", target)
    assert code == 0, out
    assert "| PID speed | 2 |" in out and "| FAPID speed | 2 |" in out and "0 stages tuned, 4 reused" in out


def test_on_dask_the_stages_wait_for_their_pid_and_give_the_same_records(two_replicates, tmp_path):
    """Replicate 0's PID is read from its file, replicate 1's is a future FAPID waits for: the same records."""
    from dask.distributed import Client

    shutil.copy(two_replicates.out / "PID_speed_r00.json", tmp_path)
    with Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None) as client:
        on_dask = tr.tune_replicates(tmp_path, replicates=2, client=client, **KW)
    assert on_dask.reused == [tr.Stage(0, "PID", "speed")] and len(on_dask.computed) == 3
    assert {s: _without_timing(r) for s, r in on_dask.records.items()} == {
        s: _without_timing(r) for s, r in two_replicates.records.items()
    }


def test_the_case_hash_ignores_the_library_but_not_the_baseline():
    base = tr.case_hash("paper", "speed")
    rewritten = {"controllers.FLC.speed.ku": 123.0, "controllers.PID.speed.kp": 1.0}  # as --write rewrites them
    assert tr.case_hash("paper", "speed", rewritten) == base
    assert tr.case_hash("paper", "speed", {"controllers.PIDpaper.speed.kp": 50.0}) != base  # what is simulated
    assert tr.case_hash("paper", "speed", {"simulation.duration": 150.0}) != base


def test_range_edges_name_the_parameters_that_stop_at_their_range():
    records = tr.read_record(tr.record_path("paper"))
    pid = next(r for r in records if (r["family"], r["loop"], r["replicate"]) == ("PID", "speed", 0))
    base = tr._baseline_spec("paper", "speed")
    at_top = {**pid, "params": {**pid["params"], "ki": base.ki * tuning.PID_RANGE, "kp": base.kp}}
    inside = {**pid, "params": {**pid["params"], "ki": base.ki, "kp": base.kp}}
    assert tr.range_edges([at_top])[("PID", "speed")] == ["ki at hi (1 of 1)"]
    assert tr.range_edges([inside])[("PID", "speed")] == []
    assert "at a range edge" in tr.format_spread(tr.spread_report([at_top]), tr.range_edges([at_top]))
