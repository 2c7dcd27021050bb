"""The benchmark's pure-Python loop reproduces the kernel's speed-PID trajectory (a like-for-like timing)."""

from __future__ import annotations

import numpy as np
import pytest
from benchmarks.bench_closed_loop import check_same_trajectory, pure_python_states

from auvtrack.scenarios import load_scenario, scenario_runs
from auvtrack.sim.runner import pack_runs, run_packed


def test_pure_python_matches_kernel_speed_pid():
    sc = load_scenario("paper/speed")  # 200 s: trimmed at 1 m/s, then steps to 2, 1.5, 0.5 m/s; thruster lag + rate
    spec = scenario_runs(sc, ["PID"])[0]
    _, rec_s, _, _, _ = run_packed(pack_runs([spec]), sc.simulation, record=True)
    py = pure_python_states(spec, sc.simulation)
    assert py.shape == rec_s[0].shape == (20000, 10)
    np.testing.assert_allclose(py, rec_s[0], atol=1e-9, rtol=0)
    assert np.ptp(py[:, 5]) > 1.0  # a real transient was compared, not a state at rest


def test_check_detects_a_difference(monkeypatch):
    import benchmarks.bench_closed_loop as bench

    assert check_same_trajectory(duration=5.0) <= 1e-9
    real = bench.pure_python_states
    monkeypatch.setattr(bench, "pure_python_states", lambda spec, sim: real(spec, sim) + 1e-6)
    with pytest.raises(AssertionError):
        check_same_trajectory(duration=5.0)
