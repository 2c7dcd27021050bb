"""The suite block of reproduce: the experiments' replicates x draws as runs of tasks, scored against the PID."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from rliable import metrics as rl_metrics

from auvtrack.comparison import compare_over_draws
from auvtrack.plots.suite import plot_suite_profiles
from auvtrack.scenarios.loader import load_scenario
from auvtrack.suite_report import suite_markdown, suite_scores, suite_summary


@pytest.fixture(scope="module")
def outcomes():
    out = []
    for name, controllers in (("speed", ["PID", "FLC", "DFFL"]), ("depth", ["PID", "FLC"])):
        sc = load_scenario(f"paper/{name}", {"simulation.duration": 80.0})
        out.append(SimpleNamespace(scenario=sc, draws=compare_over_draws(sc, controllers, n_draws=4, n_boot=200)))
    return out


def test_scores_are_the_pid_mean_over_each_run_and_leave_out_a_family_missing_a_task(outcomes):
    scores = suite_scores(outcomes)
    assert set(scores) == {"PID", "FLC"}  # DFFL did not run the depth task
    for j, o in enumerate(outcomes):
        ref = o.draws.replicate_values["PID"].mean()
        np.testing.assert_allclose(scores["FLC"][:, j], ref / o.draws.replicate_values["FLC"].ravel(), rtol=1e-12)
    assert scores["PID"].mean(axis=0) == pytest.approx([1.0, 1.0], rel=0.5)


def test_the_summary_uses_rliable_point_estimates(outcomes):
    suite = suite_summary(outcomes, seed=1)
    scores = suite_scores(outcomes)
    for c in ("PID", "FLC"):
        m, lo, hi = suite["iqm"][c]
        assert m == pytest.approx(rl_metrics.aggregate_iqm(scores[c]), rel=1e-12) and lo <= m <= hi
    p, q = suite["probability_of_improvement"]["FLC vs PID"][0], suite["probability_of_improvement"]["PID vs FLC"][0]
    assert p + q == pytest.approx(1.0)
    assert suite["tasks"] == ["speed", "depth"] and suite["reference"] == "PID"
    text = suite_markdown(suite)
    assert f"| FLC | {suite['iqm']['FLC'][0]:.3f}" in text
    fig = plot_suite_profiles(suite)
    assert {ln.get_label() for ln in fig.axes[0].lines if not ln.get_label().startswith("_")} >= {"PID", "FLC"}


def test_no_suite_without_two_drawn_experiments(outcomes):
    assert suite_summary(outcomes[:1]) is None
