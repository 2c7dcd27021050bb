"""Monte Carlo campaigns: sampling, common random numbers, errors, resume, divergence, report."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from auvtrack.campaign import (
    bootstrap_paired_difference,
    build_plan,
    campaign_from_dict,
    load_campaign,
    report,
    run_campaign,
    run_chunk,
    sample_run,
    sample_table,
    shipped_campaigns,
)
from auvtrack.campaign.runner import chunk_path, finished_chunks
from auvtrack.cli_campaign import campaign_command
from auvtrack.errors import ConfigError
from auvtrack.model.paper5dof import STATE

U = {"dist": "uniform", "lo": 0.8, "hi": 1.2}


def small(**changes):
    """A short campaign on the comprehensive scenario: 24 runs in 4 chunks, 10 s each."""
    data = dict(
        name="small", scenario="paper/comprehensive", controllers=["PID", "FLC", "FAPID"], runs=24, seed=7,
        chunk_size=6, overrides={"simulation.duration": 10.0},
        vary={"vehicle": {"X_udot": U, "damping": U}, "initial": {"y": {"dist": "normal", "mean": -5, "std": 1}}},
    )  # fmt: skip
    data.update(changes)
    return campaign_from_dict(data)


# ------------------------------------------------------------------ sampling
def test_sampling_follows_declared_distributions():
    c = campaign_from_dict(dict(
        name="s", scenario="paper/comprehensive", controllers=["PID"], runs=3000, seed=11,
        vary={"vehicle": {"X_udot": {"dist": "uniform", "lo": 0.8, "hi": 1.2}, "GM_L": 1.5},
              "initial": {"y": {"dist": "normal", "mean": -5.0, "std": 2.0, "lo": -6.0, "hi": -2.0},
                          "x": {"dist": "normal", "mean": 3.0, "std": 0.5}}},
    ))  # fmt: skip
    df = sample_table(c)
    u, tn, n = df["vehicle.X_udot"], df["initial.y"], df["initial.x"]
    assert stats.kstest(u, stats.uniform(0.8, 0.4).cdf).pvalue > 0.01
    a, b = (-6.0 + 5.0) / 2.0, (-2.0 + 5.0) / 2.0
    assert stats.kstest(tn, stats.truncnorm(a, b, loc=-5.0, scale=2.0).cdf).pvalue > 0.01
    assert stats.kstest(n, stats.norm(3.0, 0.5).cdf).pvalue > 0.01
    assert tn.min() >= -6.0 and tn.max() <= -2.0  # truncation respected
    assert (df["vehicle.GM_L"] == 1.5).all()  # a bare number is a fixed value
    # the tests have power: a slightly different distribution is rejected
    assert stats.kstest(u, stats.uniform(0.8, 0.45).cdf).pvalue < 1e-6
    assert stats.kstest(tn, stats.norm(-5.0, 2.0).cdf).pvalue < 1e-6


def test_truncated_normal_in_the_far_tail_stays_inside_its_window():
    c = campaign_from_dict(
        dict(
            name="s",
            scenario="paper/comprehensive",
            controllers=["PID"],
            runs=500,
            seed=1,
            vary={"initial": {"y": {"dist": "normal", "mean": 0, "std": 1, "lo": 9, "hi": 9.5}}},
        )
    )
    y = sample_table(c)["initial.y"]
    assert y.min() >= 9.0 and y.max() <= 9.5 and y.std() > 0.05
    assert stats.kstest(y, stats.truncnorm(9.0, 9.5).cdf).pvalue > 0.01


def test_samples_depend_only_on_seed_run_and_name():
    c = small()
    again = small(vary={**c.vary.model_dump(), "waves": {}, "scenario": {"actuators.tau_u_max": 650.0}})
    for i in (0, 5, 23):
        s, t = sample_run(c, i), sample_run(again, i)
        assert s == {k: t[k] for k in s}  # adding a parameter changes no other draw
    assert sample_run(c, 3) != sample_run(c, 4)
    assert sample_run(small(seed=8), 3) != sample_run(c, 3)


def test_common_random_numbers_across_controllers_and_chunkings():
    c6, c8 = small(), small(chunk_size=8)
    p6, p8 = build_plan(c6), build_plan(c8)
    a = pd.concat([run_chunk(p6, k) for k in range(c6.n_chunks)], ignore_index=True).drop(columns="chunk")
    b = pd.concat([run_chunk(p8, k) for k in range(c8.n_chunks)], ignore_index=True).drop(columns="chunk")
    params = [col for col in a.columns if col.startswith(("vehicle.", "initial."))]
    # every controller of one run index sees the same sampled vehicle and initial state
    assert (a.groupby("run")[params].nunique() == 1).all().all()
    assert a.groupby("run")[params].first()["vehicle.X_udot"].nunique() == c6.runs
    pd.testing.assert_frame_equal(a, b, check_exact=True)  # chunking changes nothing, to the last bit


def test_sampled_parameters_reach_the_plant():
    c = small(runs=2, chunk_size=2)
    plan = build_plan(c)
    from auvtrack.campaign import build_specs

    p = sample_run(c, 1)
    specs = build_specs(plan, p)
    nominal = plan.base_specs[0].plant
    assert specs[0].plant.X_udot == pytest.approx(nominal.X_udot * p["vehicle.X_udot"], rel=1e-15)
    for f in ("X_u", "Y_vv", "N_rr"):  # the damping group scales every member by one factor
        assert getattr(specs[0].plant, f) == pytest.approx(getattr(nominal, f) * p["vehicle.damping"], rel=1e-15)
    assert specs[0].model == plan.base_specs[0].model  # the controllers' model stays nominal
    assert specs[2].x0[STATE.y] == pytest.approx(p["initial.y"])
    assert all(s.plant is specs[0].plant for s in specs)


# ------------------------------------------------------------------ malformed files
BAD = [
    ({"runs": 0}, "runs"),
    ({"seed": -1}, "seed"),
    ({"bogus": 1}, "bogus"),
    ({"controllers": ["PID", "NOPE"]}, "controllers"),
    ({"controllers": []}, "controllers"),
    ({"vary": {"vehicle": {"X_foo": U}}}, "vary.vehicle.X_foo"),
    ({"vary": {"vehicle": {"X_udot": {"dist": "uniform", "lo": 1.2, "hi": 0.8}}}}, "vary.vehicle.X_udot"),
    ({"vary": {"vehicle": {"X_udot": {"dist": "normal", "mean": 1.0, "std": 0.1}}}}, "vary.vehicle.X_udot"),
    ({"vary": {"vehicle": {"X_udot": {"dist": "normal", "mean": 1.0, "std": -0.1, "lo": 0.5}}}}, "vary.vehicle.X_udot"),
    ({"vary": {"vehicle": {"X_udot": {"dist": "beta", "a": 1}}}}, "vary.vehicle.X_udot"),
    ({"vary": {"vehicle": {"added_mass": U, "Y_vdot": U}}}, "vary.vehicle.Y_vdot"),
    ({"vary": {"initial": {"speed": U}}}, "vary.initial.speed"),
    ({"vary": {"waves": {"amplitude_u": U}}}, "vary.waves.amplitude_u"),  # comprehensive has no waves
    ({"vary": {"waves": {"amplitude_u": {"dist": "uniform", "lo": -1, "hi": 1}}}}, "vary.waves.amplitude_u"),
    ({"vary": {"scenario": {"actuators.tau_u_maxx": U}}}, "vary.scenario.actuators.tau_u_maxx"),
    ({"vary": {"scenario": {"simulation.duration": U}}}, "vary.scenario.simulation.duration"),
    ({"metrics": ["rms_nothing"]}, "metrics"),
]


@pytest.mark.parametrize(("change", "field"), BAD)
def test_malformed_campaign_names_the_field(change, field):
    with pytest.raises(ConfigError) as err:
        build_plan(small(**change))
    assert err.value.field.startswith(field), err.value


def test_malformed_file_and_missing_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nscenario = "paper/comprehensive"\ncontrollers = ["PID"]\nruns = "many"\nseed = 1\n')
    with pytest.raises(ConfigError) as err:
        load_campaign(bad)
    assert err.value.field == "runs"
    (tmp_path / "broken.toml").write_text("name = [")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_campaign(tmp_path / "broken.toml")
    with pytest.raises(ConfigError, match="no such file"):
        load_campaign(tmp_path / "nothing.toml")
    with pytest.raises(ConfigError) as err:
        campaign_command(str(bad))
    assert err.value.field == "runs"


def test_relative_scenario_path_is_read_beside_the_campaign_file(tmp_path):
    from importlib import resources

    src = Path(str(resources.files("auvtrack.scenarios").joinpath("paper", "comprehensive.toml")))
    (tmp_path / "mine.toml").write_text(src.read_text())
    (tmp_path / "c.toml").write_text('name = "x"\nscenario = "mine.toml"\ncontrollers = ["PID"]\nruns = 2\nseed = 1\n')
    c = load_campaign(tmp_path / "c.toml")
    assert Path(c.scenario) == (tmp_path / "mine.toml").resolve()
    assert build_plan(c).scenario.name == "comprehensive"


_MOUNT = (
    "import sys; from auvtrack.cli import app, main; from auvtrack.cli_campaign import campaign_command; "
    "app.command(name='campaign')(campaign_command); sys.argv = ['auvtrack', *sys.argv[1:]]; main()"
)


def _bad_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nscenario = "paper/comprehensive"\ncontrollers = ["PID"]\nruns = 10\nseed = 1\n'
                   '[vary.vehicle]\nX_udot = { dist = "uniform", lo = 1.2, hi = 0.8 }\n')  # fmt: skip
    return bad


def test_cli_exit_code_2_on_a_malformed_campaign(tmp_path):
    # through the main entry point with the command mounted as the lead mounts it
    res = subprocess.run([sys.executable, "-c", _MOUNT, "campaign", str(_bad_file(tmp_path))],
                         capture_output=True, text=True, cwd=tmp_path)  # fmt: skip
    assert res.returncode == 2, res.stderr
    assert res.stderr.startswith("error: vary.vehicle.X_udot") and "Traceback" not in res.stderr
    res = subprocess.run([sys.executable, "-c", _MOUNT, "campaign", "report", str(tmp_path / "nowhere")],
                         capture_output=True, text=True, cwd=tmp_path)  # fmt: skip
    assert res.returncode == 2 and "not a campaign directory" in res.stderr


def test_registered_cli_command_exit_code_2(tmp_path):
    from auvtrack import cli

    names = [c.name for c in cli.app.registered_commands]
    if "campaign" not in names:
        pytest.skip("the campaign command is not mounted on auvtrack.cli.app yet")
    res = subprocess.run([sys.executable, "-m", "auvtrack.cli", "campaign", str(_bad_file(tmp_path))],
                         capture_output=True, text=True, cwd=tmp_path)  # fmt: skip
    assert res.returncode == 2 and "vary.vehicle.X_udot" in res.stderr


# ------------------------------------------------------------------ running, resume, refusal
def test_resume_after_interruption_recomputes_no_chunk(tmp_path):
    c = small()

    def stop_after_two(k, n_done, n_total):
        if n_done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(c, tmp_path / "a", progress=False, on_chunk=stop_after_two)
    first = sorted(finished_chunks(tmp_path / "a"))
    assert first == [0, 1] and not (tmp_path / "a" / "results.parquet").exists()
    mtimes = {k: os.stat(chunk_path(tmp_path / "a", k)).st_mtime_ns for k in first}
    again = run_campaign(c, tmp_path / "a", progress=False)
    assert again.reused == [0, 1] and sorted(again.computed) == [2, 3]  # no chunk twice
    assert {k: os.stat(chunk_path(tmp_path / "a", k)).st_mtime_ns for k in first} == mtimes
    straight = run_campaign(c, tmp_path / "b", progress=False)
    pd.testing.assert_frame_equal(again.results, straight.results, check_exact=True)
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "a" / "results.parquet"), straight.results)
    # every run of every controller exactly once, with its parameters and metrics
    df = straight.results
    assert len(df) == c.runs * 3 and not df.duplicated(["run", "controller"]).any()
    assert set(df["run"]) == set(range(c.runs)) and np.isfinite(df["rms_tracking_3d"]).all()
    assert not df["failed"].any()
    done = run_campaign(c, tmp_path / "a", progress=False)  # a finished campaign: nothing to compute
    assert done.computed == [] and done.reused == [0, 1, 2, 3]
    assert not list((tmp_path / "a" / "chunks").glob(".*"))  # no temporary file left behind


def test_rerun_with_a_different_spec_is_refused(tmp_path):
    run_campaign(small(runs=6), tmp_path / "a", progress=False)
    with pytest.raises(ConfigError) as err:
        run_campaign(small(runs=6, seed=99), tmp_path / "a", progress=False)
    assert err.value.field == "out" and "different campaign" in str(err.value)
    with pytest.raises(ConfigError) as err:
        run_campaign(small(runs=6), tmp_path / "a", progress=False, chunk_size=3)
    assert err.value.field == "chunk_size"
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not a campaign directory"):
        run_campaign(small(runs=6), tmp_path / "other", progress=False)


def test_diverging_and_invalid_runs_are_recorded_and_never_stop_the_campaign(tmp_path):
    c = small(
        runs=12, chunk_size=4, controllers=["PID", "FAPID"],
        overrides={"simulation.duration": 10.0, "actuators.tau_r_max": 1e9},
        vary={"scenario": {"controllers.PID.heading.kp": {"dist": "uniform", "lo": 1e2, "hi": 1e5},
                           "actuators.tau_u_max": {"dist": "normal", "mean": 600, "std": 800}}},
    )  # fmt: skip
    out = run_campaign(c, tmp_path / "d", progress=False)
    df = out.results
    assert len(df) == 24 and not df.duplicated(["run", "controller"]).any()
    pid, fapid = df[df.controller == "PID"], df[df.controller == "FAPID"]
    assert pid["diverged"].any() and (~pid["failed"]).any()  # some runs diverge, others do not
    assert not fapid["diverged"].any()  # only the PID heading gain was perturbed
    # the failed rows keep their sampled parameters
    assert pid.loc[pid.diverged, "scenario.controllers.PID.heading.kp"].notna().all()
    bad = df[df.invalid]  # a negative thrust limit is not a valid scenario: recorded, not raised
    assert len(bad) > 0 and (bad["scenario.actuators.tau_u_max"] <= 0).all()
    assert bad["failed"].all() and bad["error"].str.contains("tau_u_max").all() and bad["rms_e_speed"].isna().all()
    r = report(tmp_path / "d", figures=False)
    pid_stats = r["summary"]["controllers"]["PID"]
    # the summary counts every failure of auvtrack.failures (a run that saturates or loses the path, not only the
    # diverged and invalid rows, whose metrics are missing: the row's `failed`)
    failed = pid["failed"] | (pid["failure"] != "")
    assert failed.sum() > pid["failed"].sum()  # here a perturbed heading gain saturates the rudder without diverging
    assert pid_stats["failed"] == int(failed.sum())
    assert pid_stats["failure_rate"] == pytest.approx(failed.mean())


# ------------------------------------------------------------------ report
def test_bootstrap_ci_is_seeded_and_covers_the_shift():
    rng = np.random.default_rng(0)
    base = rng.normal(5.0, 2.0, 400)
    a, b = base + 1.0 + rng.normal(0, 0.1, 400), base  # paired: the shift is 1, the common part cancels
    mean, lo, hi = bootstrap_paired_difference(a, b, n_boot=2000, seed=3)
    assert lo < 1.0 < hi and lo > 0.95 and hi < 1.05
    assert (mean, lo, hi) == bootstrap_paired_difference(a, b, n_boot=2000, seed=3)
    _, lo2, hi2 = bootstrap_paired_difference(base, base + rng.normal(0, 1, 400), seed=3)
    assert lo2 < 0 < hi2
    assert np.isnan(bootstrap_paired_difference(np.array([np.nan]), np.array([1.0]))[0])


def test_report_summary_figures_and_worst_case_resimulation(tmp_path):
    c = small(metrics=["rms_tracking_3d", "rms_e_speed"], worst_cases=1)
    run_campaign(c, tmp_path / "r", progress=False)
    r = report(tmp_path / "r")
    s = r["summary"]
    assert s["complete"] and s["runs"] == c.runs
    df = pd.read_parquet(tmp_path / "r" / "results.parquet")
    pid = df[df.controller == "PID"]["rms_tracking_3d"]
    st = s["controllers"]["PID"]["metrics"]["rms_tracking_3d"]
    assert st["mean"] == pytest.approx(pid.mean()) and st["p95"] == pytest.approx(np.percentile(pid, 95))
    assert st["std"] == pytest.approx(pid.std(ddof=1))
    pairs = {(p["a"], p["b"], p["metric"]): p for p in s["paired"]}
    assert len(pairs) == 3 * 2
    p = pairs[("PID", "FAPID", "rms_tracking_3d")]
    d = pid.to_numpy() - df[df.controller == "FAPID"]["rms_tracking_3d"].to_numpy()
    assert p["mean_diff"] == pytest.approx(d.mean()) and p["ci_low"] <= p["mean_diff"] <= p["ci_high"]
    assert (tmp_path / "r" / "distributions.png").stat().st_size > 1000
    assert len(r["worst"]) == 3
    for w in r["worst"]:  # re-simulated from the recorded parameters, with recording on: the same numbers
        assert w["resimulated"] == w["recorded"]
        assert (tmp_path / "r" / f"worst_{w['controller']}_run{w['run']}.png").is_file()
        assert w["recorded"] == df[df.controller == w["controller"]]["rms_tracking_3d"].max()
    assert (tmp_path / "r" / "summary.json").is_file()
    assert report(tmp_path / "r", figures=False)["summary"]["paired"] == s["paired"]  # seeded bootstrap


def test_shipped_campaigns_are_valid():
    assert shipped_campaigns() == ["campaigns/hydrodynamic", "campaigns/navigation", "campaigns/sea_state"]
    hydro = load_campaign("campaigns/hydrodynamic")
    assert hydro.controllers == ["PID", "FLC", "FAPID"] and len(hydro.vary.vehicle) == 15
    assert all(d.lo == 0.8 and d.hi == 1.2 for d in hydro.vary.vehicle.values())
    sea = load_campaign("campaigns/sea_state")
    assert sea.controllers == ["PID", "FLC", "FAPID"] and set(sea.vary.waves) >= {"amplitude_u", "phase_v_deg"}
    for c in (hydro, sea):
        plan = build_plan(c)
        assert [s.label for s in plan.base_specs] == c.controllers
    assert build_plan(sea).scenario.disturbance.waves.enabled
