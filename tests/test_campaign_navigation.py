"""The shipped navigation campaign (campaigns/navigation): sensor noise and ILOS parameters drawn per run.

A small version of it (6 runs in 2 chunks, 100 s) is run once for the module; the checks are that every varied
parameter lands in its result column inside its range, that the three controllers of one run share its draws,
that the draws reach the kernel (the position-fix noise changes what the navigation sees, the cross-track error
differs from run to run), and that a rerun gives the same table to the last bit.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from auvtrack.campaign import build_plan, build_specs, load_campaign, run_campaign, sample_run
from auvtrack.campaign.report import parameters_of, resimulate
from auvtrack.campaign.spec import NOISE_SEED
from auvtrack.sim.runner import run_batch_specs

NAME = "campaigns/navigation"
SMALL = {"runs": 6, "chunk_size": 3, "overrides.simulation.duration": 100.0}
RANGES = {  # result column -> (lo, hi) of the brief
    "scenario.sensors.position.noise": (0.5, 5.0),
    "scenario.sensors.heading.noise": (0.2, 3.0),
    "scenario.sensors.dvl.noise": (0.005, 0.05),
    "scenario.guidance.lookahead": (10.0, 40.0),
    "scenario.guidance.ilos_gain": (0.1, 1.0),
    "current.speed": (0.0, 0.5),
    "current.direction_deg": (0.0, 360.0),
}


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The small campaign and its outcome (run once for the module)."""
    campaign = load_campaign(NAME, SMALL)
    out = run_campaign(campaign, tmp_path_factory.mktemp("navigation") / "a", progress=False)
    return campaign, out


def test_shipped_file_varies_what_it_says():
    c = load_campaign(NAME)
    plan = build_plan(c)
    assert plan.scenario.name == "lawnmower_noisy" and plan.scenario.sensors.estimator == "ekf"
    assert plan.scenario.guidance.mode == "ilos"
    assert c.controllers == ["PIDfossen", "PID", "FAPID"] and 200 <= c.runs <= 1000 and c.n_chunks >= 2
    cols = c.vary.columns()
    assert set(cols) == set(RANGES)
    for col, (lo, hi) in RANGES.items():
        assert (cols[col].dist, cols[col].lo, cols[col].hi) == ("uniform", lo, hi), col


def test_small_version_is_the_shipped_one_shortened(small):
    campaign, out = small
    full = build_plan(load_campaign(NAME))
    assert out.plan.scenario.simulation.duration == 100.0 and full.scenario.simulation.duration > 100.0
    assert campaign.vary == full.campaign.vary and campaign.seed == full.campaign.seed
    df = out.results
    assert len(df) == 6 * 3 and not df.duplicated(["run", "controller"]).any()
    assert not df["failed"].any() and np.isfinite(df["rms_cross_track"]).all()
    assert np.allclose(df["simulated_time"], 100.0)


def test_result_columns_hold_the_draws_within_their_ranges(small):
    campaign, out = small
    df = out.results
    for col, (lo, hi) in RANGES.items():
        assert col in df.columns, col
        assert df[col].between(lo, hi).all(), (col, df[col].min(), df[col].max())
        assert df.groupby("run")[col].first().nunique() == campaign.runs, col  # a draw per run, not a constant
    for run, rows in df.groupby("run"):  # the recorded values are the campaign's draws for that run
        drawn = sample_run(campaign, int(run))
        assert {c: rows[c].iloc[0] for c in [*RANGES, NOISE_SEED]} == drawn


def test_runs_with_the_same_index_share_their_draws_across_controllers(small):
    campaign, out = small
    df = out.results
    assert (df.groupby("run")[[*RANGES, NOISE_SEED]].nunique() == 1).all().all()
    assert df.groupby("run")[NOISE_SEED].first().nunique() == campaign.runs  # each run its own sensor noise
    assert (df.groupby("run")["controller"].apply(list) == pd.Series([campaign.controllers] * campaign.runs)).all()


def test_draws_reach_the_kernel(small):
    campaign, out = small
    df = out.results
    for ctrl, rows in df.groupby("controller"):  # different draws give different tracking
        assert rows["rms_cross_track"].nunique() == campaign.runs, ctrl
    # the same draws with only the position-fix noise changed: the navigation error grows with it
    params = parameters_of(df[df.run == 0].iloc[0], df.columns)
    errors, xtrack = [], []
    for noise in (0.5, 2.0, 5.0):
        specs = build_specs(out.plan, {**params, "scenario.sensors.position.noise": noise})[:1]  # PIDfossen
        (res,) = run_batch_specs(specs, out.plan.scenario.simulation, record=True)
        errors.append(float(np.sqrt(np.mean((res["nav_x"] - res["x"]) ** 2 + (res["nav_y"] - res["y"]) ** 2))))
        xtrack.append(res.summary["rms_cross_track"])
    assert errors[0] < errors[1] < errors[2], errors
    assert errors[2] > 2.0 * errors[0], errors
    assert len(set(xtrack)) == 3, xtrack  # the guidance sees the navigation's position: the true track moves


def test_rerun_gives_identical_results_whatever_the_chunking(small, tmp_path):
    campaign, out = small
    again = run_campaign(campaign, tmp_path / "b", progress=False, chunk_size=6)
    assert again.computed == [0]  # one chunk of six runs, not the original two of three
    pd.testing.assert_frame_equal(
        again.results.drop(columns="chunk"), out.results.drop(columns="chunk"), check_exact=True
    )


def test_report_resimulates_a_run_with_its_drawn_current_and_noise(small):
    campaign, out = small
    df = out.results
    rows = df[df.run == 1].set_index("controller")
    results = resimulate(out.plan, parameters_of(rows.iloc[0], df.columns))
    assert [r.summary["rms_cross_track"] for r in results] == list(rows.loc[campaign.controllers, "rms_cross_track"])
