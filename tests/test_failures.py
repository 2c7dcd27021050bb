"""One failure definition (auvtrack.failures): what it flags on shipped runs, and that every summary counts it."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from auvtrack.campaign.chunks import run_chunk
from auvtrack.campaign.plan import build_plan, build_specs, metric_names
from auvtrack.campaign.report import summarize
from auvtrack.campaign.spec import load_campaign, sample_run
from auvtrack.comparison import compare_over_draws, replicate_names
from auvtrack.failures import FAILURE_KINDS, SATURATION_CAP, count_failures, failure_kinds
from auvtrack.scenarios import load_scenario
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.runner import run_batch_specs

PAPER = ["paper/speed", "paper/depth", "paper/horizontal", "paper/comprehensive", "paper/added_mass", "paper/waves"]
# the closed-loop REMUS scenarios (fin_step, turning_circle and zigzag are open-loop manoeuvres: auvtrack.failures)
REMUS = [
    "remus100/alos_waypoints",
    "remus100/alos_waypoints_noisy",
    "remus100/depth_heading",
    "remus100/helix",
    "remus100/helix_noisy",
    "remus100/lawnmower",
    "remus100/lawnmower_noisy",
]
# the REMUS DFFL's heading loop oscillates (docs/vehicles-and-guidance.md says so of the waypoints) with its rudder
# saturated: the definition must say so, not call it healthy
DFFL_FAILS = {
    "remus100/alos_waypoints": {"sustained oscillation", "saturation"},
    "remus100/alos_waypoints_noisy": {"sustained oscillation", "saturation"},
    "remus100/depth_heading": {"sustained oscillation", "saturation"},
    "remus100/lawnmower": {"saturation"},
}
AT_THE_CAP = {("remus100/lawnmower_noisy", "DFFL")}  # rudder saturated 25.01 % of the time: not asserted either way


def _summaries(scenario, controllers=None):
    return {r.label: r.summary for r in run_batch_specs(scenario_runs(scenario, controllers, check_stability=False),
                                                        scenario.simulation, record=False)}  # fmt: skip


@pytest.mark.parametrize("name", PAPER + REMUS)
def test_nominal_shipped_runs_fail_only_where_known(name):
    for ctrl, summary in _summaries(load_scenario(name)).items():
        if (name, ctrl) in AT_THE_CAP:
            continue
        expected = DFFL_FAILS.get(name, set()) if ctrl == "DFFL" else set()
        assert set(failure_kinds(summary)) == expected, (name, ctrl, summary)


def _pinned_hydrodynamic(tmp_path, overrides=None):
    """The shipped hydrodynamic campaign on the controllers whose FLC oscillated in run 671 (the library of
    tests/data/pinned_controllers.toml, from before the FLC was gated over its slope sector and retuned)."""
    pinned = tmp_path / "pinned_comprehensive.toml"
    library = (Path(__file__).parent / "data" / "pinned_controllers.toml").as_posix()
    pinned.write_text(f'extends = "paper/comprehensive"\ncontrollers_from = "{library}"\n')
    return load_campaign("campaigns/hydrodynamic", {"scenario": str(pinned), **(overrides or {})})


def test_the_hydrodynamic_flc_run_671_is_a_sustained_oscillation_and_pid_is_healthy(tmp_path):
    campaign = _pinned_hydrodynamic(tmp_path)
    plan = build_plan(campaign, check_stability=False)
    specs = dict(zip(campaign.controllers, build_specs(plan, sample_run(campaign, 671)), strict=True))
    flc, pid = run_batch_specs([specs["FLC"], specs["PID"]], plan.scenario.simulation, record=False)
    assert not flc.diverged
    assert set(failure_kinds(flc.summary)) == {"sustained oscillation", "path lost"}
    assert math.degrees(flc.summary["late_rms_e_heading"]) > 90.0  # the +-150 deg swing, not a marginal case
    assert failure_kinds(pid.summary) == ()


def test_constructed_divergence_and_saturation_are_classified():
    diverging = load_scenario(
        "paper/comprehensive",
        {"simulation.duration": 10.0, "actuators.tau_r_max": 1e9, "controllers.PID.heading.kp": 1e5},
    )
    (summary,) = _summaries(diverging, ["PID"]).values()
    assert summary["diverged"] and failure_kinds(summary) == ("divergence",)
    # a thruster of 5 N cannot hold 1 m/s against the drag: at its limit nearly all the time, and only that
    starved = load_scenario("paper/speed", {"simulation.duration": 60.0, "actuators.tau_u_max": 5.0})
    (summary,) = _summaries(starved, ["PID"]).values()
    assert summary["saturated_tau_u"] > SATURATION_CAP and not summary["diverged"]
    assert failure_kinds(summary) == ("saturation",)


def test_count_failures_counts_each_run_once_and_each_kind():
    counts = count_failures([(), ("path lost", "sustained oscillation"), "saturation", "", ("divergence",)])
    assert counts == {"failed": 3, "divergence": 1, "path lost": 1, "sustained oscillation": 1, "saturation": 1}
    assert list(counts)[1:] == list(FAILURE_KINDS)


def test_campaign_rows_and_summary_count_the_oscillating_run(tmp_path):
    # chunks of one run: chunk 671 is run 671 alone, the worst FLC run of the shipped campaign
    campaign = _pinned_hydrodynamic(tmp_path, {"chunk_size": 1})
    plan = build_plan(campaign, check_stability=False)
    df = run_chunk(plan, 671)
    assert set(df["run"]) == {671}
    failure = dict(zip(df["controller"], df["failure"], strict=True))
    assert failure == {"PID": "", "FLC": "path lost, sustained oscillation", "FAPID": ""}
    assert not df["failed"].any()  # its metrics exist: they stay in the statistics (and show its 8 m RMSE)
    summary = summarize(df, campaign.controllers, ["rms_tracking_3d"], seed=1, n_boot=50)
    flc, pid = summary["controllers"]["FLC"], summary["controllers"]["PID"]
    assert flc["failure_rate"] == 1.0 and flc["failed"] == 1
    assert flc["failures"]["sustained oscillation"] == 1 and flc["failures"]["divergence"] == 0
    assert pid["failure_rate"] == 0.0 and pid["failures"]["failed"] == 0
    assert flc["metrics"]["rms_tracking_3d"]["mean"] > 5.0
    assert "late_rms_e_heading" in metric_names()


def test_draw_summaries_count_failures_without_changing_the_values():
    starved = load_scenario("paper/speed", {"simulation.duration": 60.0, "actuators.tau_u_max": 5.0})
    cmp = compare_over_draws(starved, ["PID", "FLC"], n_draws=2, n_boot=50)
    d = cmp.to_dict()
    for ctrl in ("PID", "FLC"):
        runs = cmp.replicate_values[ctrl].size  # every tuning replicate on every draw
        assert runs == 2 * len(replicate_names(starved, ctrl))
        assert d["controllers"][ctrl]["failures"]["saturation"] == runs
        assert d["controllers"][ctrl]["failures"]["failed"] == runs
        assert all(math.isfinite(v) for v in cmp.values[ctrl])  # a failed draw keeps its RMSE (only counted)
    healthy = compare_over_draws(load_scenario("paper/speed", {"simulation.duration": 60.0}), ["PID"], n_draws=2,
                                 n_boot=50).to_dict()  # fmt: skip
    assert healthy["controllers"]["PID"]["failures"]["failed"] == 0
