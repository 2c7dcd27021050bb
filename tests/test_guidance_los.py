"""Line-of-sight guidance (LOS, ILOS, ALOS) with known answers: a straight line in a constant cross current.

Theory for the heading loop on LOS: in steady straight flight the vehicle's flow is along its body axis (v_r = 0),
so its course is its heading plus the crab angle beta = asin(V_c / u_r); the LOS heading psi_d = -atan(e / Delta)
then settles where atan(e / Delta) = beta, the offset e = Delta tan(beta). The speed loop holds the absolute surge
speed U = u_r + u_c with u_c = -V_c sin(beta) = -V_c^2 / u_r, so u_r solves u_r - V_c^2 / u_r = U. ILOS and ALOS
remove the offset.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.errors import ConfigError
from auvtrack.scenarios.loader import load_scenario, scenario_from_dict
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.runner import run_batch_specs

U, VC, DELTA = 1.5, 0.3, 20.0


def _line(mode: str, current: float = VC, duration: float = 600.0, y0: float = 0.0):
    data = {
        "name": "line", "controllers_from": "remus100/controllers", "compare": ["PIDfossen"],
        "loops": ["speed", "depth", "pitch", "heading"], "metric": "cross_track", "vehicle": {"preset": "remus100"},
        "simulation": {"duration": duration, "sample_time": 0.02}, "initial": {"z": 10.0, "u": U, "y": y0},
        "reference": {"speed": {"kind": "constant", "value": U}, "depth": {"kind": "constant", "value": 10.0},
                      "path": {"kind": "line", "y0": 0.0, "speed": U}},
        "guidance": {"mode": mode, "lookahead": DELTA},
        "disturbance": {"current": {"speed": current, "direction_deg": 90.0}},  # toward east, across the line
    }  # fmt: skip
    sc = scenario_from_dict(data)
    (spec,) = scenario_runs(sc, ["PIDfossen"])
    return run_batch_specs([spec], sc.simulation)[0]


@pytest.fixture(scope="module")
def runs():
    return {mode: _line(mode) for mode in ("los", "ilos", "alos")}


def test_los_leaves_the_offset_theory_predicts(runs):
    r = runs["los"]
    late = r.time > 500.0
    u_r = U  # the speed loop holds the surge through the water
    predicted = DELTA * math.tan(math.asin(VC / u_r))  # 4.08 m
    assert np.ptp(r["y"][late]) < 0.01  # settled
    assert r["y"][late].mean() == pytest.approx(predicted, rel=0.01)
    # and the heading crabs into the current by beta (west of north for an eastward current)
    assert np.degrees(r["psi"][late]).mean() == pytest.approx(-np.degrees(math.asin(VC / u_r)), abs=0.2)


@pytest.mark.parametrize("mode", ["ilos", "alos"])
def test_ilos_and_alos_remove_the_offset(runs, mode):
    r = runs[mode]
    late = r.time > 500.0
    assert abs(r["y"][late].mean()) < 0.02 * runs["los"]["y"][late].mean()  # < 2 % of the LOS offset
    assert np.max(np.abs(r["y"][late])) < 0.1


def test_without_current_every_los_law_converges_to_the_line():
    for mode in ("los", "ilos", "alos"):
        r = _line(mode, current=0.0, duration=200.0, y0=-10.0)
        assert abs(r["y"][-1]) < 0.1, mode


def test_los_on_the_paper_sinusoid_and_its_errors():
    sc = load_scenario("paper/horizontal", ["guidance.mode=los", "guidance.lookahead=10", "simulation.duration=200"])
    (spec,) = scenario_runs(sc, ["PID"])
    r = run_batch_specs([spec], sc.simulation)[0]
    assert not r.diverged and r.summary["rms_cross_track"] < 3.0
    with pytest.raises(ConfigError, match=r"guidance\.mode"):
        load_scenario("paper/comprehensive", ["guidance.mode=los"])  # a pulse train has no tangent at its steps
    with pytest.raises(ConfigError, match=r"guidance\.lookahead"):
        load_scenario("paper/horizontal", ["guidance.mode=los", "guidance.lookahead=-1"])
    with pytest.raises(ConfigError, match=r"guidance\.mode"):
        load_scenario("paper/speed", ["guidance.mode=ilos"])  # needs a path


def _late_cross_track_rms(mode: str) -> float:
    sc = load_scenario("paper/horizontal", [f"guidance.mode={mode}", "guidance.lookahead=10"])
    (spec,) = scenario_runs(sc, ["PID"])
    r = run_batch_specs([spec], sc.simulation)[0]
    late = r.time > 60.0  # after the rise from the 10 m initial offset
    return float(np.sqrt(np.mean(r["cross_track"][late] ** 2)))


def test_readme_claim_most_of_the_paper_horizontal_steady_error_is_pursuit():
    # docs (results, "Path following"): after the first 60 s the PID's cross-track RMSE is 0.63 m under the paper's
    # pursuit and 0.31 m under LOS (Delta = 10 m): pursuit cutting the bends of the sinusoid is half of it
    pursuit, los = _late_cross_track_rms("pursuit"), _late_cross_track_rms("los")
    assert pursuit == pytest.approx(0.63, abs=0.005)
    assert los == pytest.approx(0.31, abs=0.005)
