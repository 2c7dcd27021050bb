"""Each metric has one definition: the kernel's accumulators (campaigns) equal metrics.py on the recorded run."""

from __future__ import annotations

import numpy as np
import pytest

import auvtrack
from auvtrack import metrics
from auvtrack.integrals import abs_integral, abs_interval_integral, held_abs_integral

CASES = ["paper/comprehensive", "paper/waves"]  # every loop active, steps of the actuators, sign changes


@pytest.mark.parametrize("scenario", CASES)
def test_kernel_accumulators_equal_metrics_of_the_recorded_run(scenario):
    for r in auvtrack.simulate_all(scenario, overrides={"simulation.duration": 60.0}):
        s, t = r.summary, r.time
        for loop in ("speed", "depth", "pitch", "heading"):
            e = r[f"e_{loop}"]
            assert s[f"rms_e_{loop}"] == pytest.approx(float(metrics.rmse(e)), rel=1e-10, abs=1e-14), loop
            assert s[f"iae_{loop}"] == pytest.approx(float(metrics.iae(e, t)), rel=1e-10, abs=1e-14), loop
        for name in ("tau_u", "tau_q", "tau_r"):
            u = r[name]
            assert s[f"effort_{name}"] == pytest.approx(float(metrics.control_effort(u, t)), rel=1e-10), name
        # the experiment table reports the same values under the same names
    from auvtrack.experiments import run_experiment

    o = run_experiment(scenario, n_draws=0)
    for name, row in o.table.items():
        summary = o.results[name].summary
        for key in ("effort_tau_u", "effort_tau_q", "effort_tau_r", "saturated_tau_u", "saturated_tau_r"):
            assert row[key] == summary[key], (name, key)


def test_integral_helpers_on_known_answers():
    # e goes 1 -> -1 over 2 s: two triangles of area 0.5 each
    assert abs_interval_integral(1.0, -1.0, 2.0) == pytest.approx(1.0)
    assert abs_interval_integral(1.0, 3.0, 2.0) == pytest.approx(4.0)  # trapezoid
    t = np.array([0.0, 1.0, 3.0])
    np.testing.assert_allclose(abs_integral(np.array([[1.0, -1.0, -1.0]]), t), [0.5 + 2.0])
    # a held input: 2 for 1 s, then -1 for 2 s, and the last sample held one more interval (2 s)
    assert held_abs_integral(np.array([2.0, -1.0, 4.0]), t) == pytest.approx(2.0 + 2.0 + 8.0)


def test_campaign_without_a_path_reports_no_position_errors():
    from auvtrack.campaign.runner import _metrics
    from auvtrack.sim.kernel import N_ACC

    acc = np.ones(N_ACC)
    assert np.isnan(_metrics(acc, 0.01, tracks_path=False)["rms_position_error"])
    assert np.isfinite(_metrics(acc, 0.01, tracks_path=True)["rms_position_error"])
