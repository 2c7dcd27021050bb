"""Sensors and the EKF inside the closed loop: what the controllers see, what is scored, determinism under a seed."""

from __future__ import annotations

import copy
import math
import subprocess
import sys

import numpy as np
import pytest

from auvtrack.errors import ConfigError
from auvtrack.scenarios.loader import load_scenario, scenario_from_dict
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.runner import run_batch_specs

U = 1.5


def _line(sensors: dict | None, duration: float = 300.0, current: float = 0.0) -> dict:
    data = {
        "name": "line", "controllers_from": "remus100/controllers", "compare": ["PIDfossen", "PID"],
        "loops": ["speed", "depth", "pitch", "heading"], "metric": "cross_track", "vehicle": {"preset": "remus100"},
        "simulation": {"duration": duration, "sample_time": 0.02}, "initial": {"z": 10.0, "u": U, "y": -5.0},
        "reference": {"speed": {"kind": "constant", "value": U}, "depth": {"kind": "constant", "value": 10.0},
                      "path": {"kind": "line", "speed": U}},
        "guidance": {"mode": "ilos", "lookahead": 20.0},
        "disturbance": {"current": {"speed": current, "direction_deg": 90.0}},
    }  # fmt: skip
    if sensors is not None:
        data["sensors"] = sensors
    return data


def _run(data: dict, controllers=("PIDfossen",)):
    sc = scenario_from_dict(data)
    specs = scenario_runs(sc, list(controllers))
    return run_batch_specs(specs, sc.simulation)


NOISY = {
    "enabled": True, "seed": 7, "estimator": "ekf",
    "depth": {"noise": 0.05, "rate": 10.0}, "pitch": {"noise": 0.2}, "heading": {"noise": 1.0, "rate": 10.0},
    "gyro": {"noise": 0.1}, "dvl": {"noise": 0.02, "rate": 5.0}, "position": {"noise": 2.0, "rate": 1.0},
}  # fmt: skip


def test_perfect_sensors_are_the_true_state_bit_for_bit():
    # sensors on, no noise, no bias, every sample, no estimator: the controllers see exactly the truth
    off = _run(_line(None))[0]
    on = _run(_line({"enabled": True}))[0]
    assert np.array_equal(off.states, on.states)
    assert np.array_equal(off.signals, on.signals, equal_nan=True)


def test_noisy_ekf_loop_is_deterministic_under_its_seed_and_independent_of_the_batch():
    a = _run(_line(NOISY), controllers=("PIDfossen", "PID"))
    b = _run(_line(NOISY), controllers=("PID",))  # PID alone, in another position of another batch
    assert np.array_equal(a[1].states, b[0].states)
    other = copy.deepcopy(NOISY)
    other["seed"] = 8
    c = _run(_line(other), controllers=("PID",))[0]
    assert not np.array_equal(a[1].states, c.states)
    # the noise reached the controllers: their view differs from the truth, by about the fix noise or less
    err = a[1]["nav_y"] - a[1]["y"]
    assert 0.0 < np.sqrt(np.mean(err**2)) < 2.0


def test_the_ekf_sees_better_than_the_raw_measurements():
    raw = {**NOISY, "estimator": "none"}
    r_raw = _run(_line(raw))[0]
    r_ekf = _run(_line(NOISY))[0]
    for name, nav in (("y", "nav_y"), ("psi", "nav_psi")):
        e_raw = np.angle(np.exp(1j * (r_raw[nav] - r_raw[name]))) if name == "psi" else r_raw[nav] - r_raw[name]
        e_ekf = r_ekf[nav] - r_ekf[name]
        # raw: a fix held for a second (sigma 2 m) and a 1 deg compass; the filter blends them with dead reckoning
        assert np.sqrt(np.mean(e_ekf**2)) < 0.6 * np.sqrt(np.mean(e_raw**2)), name


def test_scores_are_the_truth_a_biased_fix_moves_the_vehicle_off_the_path():
    # a position fix reading 3 m east of the truth, no estimator: the guidance puts the seen vehicle on the line,
    # so the true vehicle settles 3 m west of it, and the scored cross-track error says so
    biased = {"enabled": True, "position": {"bias": 3.0}}
    r = _run(_line(biased))[0]
    late = r.time > 200.0
    assert np.mean(r["cross_track"][late]) == pytest.approx(-3.0, abs=0.05)
    assert np.mean(r["nav_y"][late]) == pytest.approx(0.0, abs=0.05)
    assert r.summary["rms_cross_track"] > 2.0


def test_surface_fixes_only_leave_dead_reckoning_below():
    # fixes only shallower than 0.5 m: at 10 m the EKF dead-reckons on the DVL and the compass, and its position
    # error grows (the filter's own covariance would say so); with fixes at any depth it stays bounded
    deep = copy.deepcopy(NOISY)
    deep["position"] = {"noise": 2.0, "rate": 1.0, "max_depth": 0.5}
    r_dr = _run(_line(deep, duration=600.0))[0]
    r_fix = _run(_line(NOISY, duration=600.0))[0]
    e_dr = np.abs(r_dr["nav_y"] - r_dr["y"])
    e_fix = np.abs(r_fix["nav_y"] - r_fix["y"])
    n = len(e_dr)
    assert np.mean(e_dr[-n // 4 :]) > np.mean(e_dr[: n // 4])  # drift grows
    assert np.mean(e_fix[-n // 4 :]) < np.mean(e_dr[-n // 4 :])


def test_shipped_noisy_variants_extend_their_base():
    base = load_scenario("remus100/alos_waypoints")
    noisy = load_scenario("remus100/alos_waypoints_noisy")
    assert noisy.sensors.enabled and noisy.sensors.estimator == "ekf"
    assert noisy.reference == base.reference and noisy.guidance == base.guidance and noisy.actuators == base.actuators
    assert not base.sensors.enabled


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("sensors.dvl.rate=100", "sensors.dvl.rate"),  # above the 50 Hz controller
        ("sensors.depth.noise=-1", "sensors.depth.noise"),
        ("sensors.estimator=ukf", "sensors.estimator"),
        ("sensors.compass.noise=1", "sensors.compass"),
    ],
)
def test_bad_sensor_input_names_the_field(override, field):
    with pytest.raises(ConfigError) as exc:
        load_scenario("remus100/lawnmower", [override])
    assert exc.value.field == field


def test_cli_bad_sensor_input_exits_2_with_one_line(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "auvtrack.cli", "run", "remus100/lawnmower", "--set", "sensors.dvl.rate=100",
         "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 2
    assert "sensors.dvl.rate" in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists() or not any(out.iterdir())


def test_heading_noise_is_what_the_controllers_see_without_an_estimator():
    # compass noise 1 deg at every sample, no estimator: nav_psi - psi is that noise (wrapped), mean 0, std 1 deg
    r = _run(_line({"enabled": True, "seed": 3, "heading": {"noise": 1.0}}))[0]
    e = np.degrees(np.angle(np.exp(1j * (r["nav_psi"] - r["psi"]))))
    n = len(e)
    assert abs(e.mean()) < 5.0 / math.sqrt(n)  # 5 sigma of the mean of n unit-variance draws
    assert e.std() == pytest.approx(1.0, abs=5.0 * math.sqrt(0.5 / n))  # 5 sigma of the sample std


def test_gym_refuses_sensors_and_the_c_export_checks_its_code_on_the_true_state():
    from auvtrack.export.closed_loop import export_run
    from auvtrack.gym import make

    with pytest.raises(ConfigError) as exc:
        make("remus100/lawnmower_noisy", controlled=["heading"])
    assert exc.value.field == "sensors.enabled"

    class _Export:  # the two attributes export_run reads
        family, autopilot = "PID", load_scenario("remus100/lawnmower").autopilot("PID")

    assert not export_run(_Export(), "remus100/lawnmower_noisy").sensors.enabled
