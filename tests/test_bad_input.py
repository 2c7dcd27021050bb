"""A user's mistake raises one ConfigError whose message names the field and the value."""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import pytest

import auvtrack
from auvtrack.errors import ConfigError
from auvtrack.model import ActuatorConfig, load_vehicle, make_vehicle, paper_auv
from auvtrack.scenarios import load_scenario

BASE = paper_auv().model_dump()


def _message(fn) -> str:
    with pytest.raises(ConfigError) as info:
        fn()
    return str(info.value)


@pytest.mark.parametrize(
    ("field", "value", "shown"),
    [
        ("m", -185.0, "-185.0"),
        ("I_y", math.nan, "nan"),
        ("X_u", 70.0, "70.0"),  # SNAME: damping derivatives are negative
        ("N_rr", 5.0, "5.0"),
        ("GM_L", 0.0, "0.0"),
        ("B", "heavy", "heavy"),  # wrong type
    ],
)
def test_bad_vehicle_value(field, value, shown):
    msg = _message(lambda: make_vehicle({**BASE, field: value}))
    assert f"vehicle.{field}" in msg and shown in msg


def test_missing_vehicle_value():
    data = dict(BASE)
    del data["m"]
    msg = _message(lambda: make_vehicle(data))
    assert "vehicle.m" in msg and "missing" in msg


def test_missing_value_message_shows_no_bogus_value():
    data = dict(BASE)
    del data["m"]
    msg = _message(lambda: make_vehicle(data))
    assert "(got" not in msg


def test_unknown_vehicle_key():
    msg = _message(lambda: make_vehicle({**BASE, "X_udott": -3.0}))
    assert "vehicle.X_udott" in msg and "unknown key" in msg and "-3.0" in msg


def test_unknown_vehicle_key_in_file(tmp_path):
    f = tmp_path / "v.toml"
    f.write_text("\n".join(f"{k} = {v!r}" if isinstance(v, str) else f"{k} = {v}" for k, v in BASE.items())
                 + "\nwings = 2.0\n")  # fmt: skip
    assert load_vehicle_ok(tmp_path)  # the file without the extra key loads
    msg = _message(lambda: load_vehicle(f))
    assert "vehicle.wings" in msg and "2.0" in msg


def load_vehicle_ok(tmp_path: Path) -> bool:
    f = tmp_path / "ok.toml"
    f.write_text("\n".join(f"{k} = {v!r}" if isinstance(v, str) else f"{k} = {v}" for k, v in BASE.items()))
    return load_vehicle(f) == paper_auv()


@pytest.mark.parametrize("k", [-1, 0, math.nan, math.inf])
def test_bad_added_mass_scale(k):
    msg = _message(lambda: paper_auv().with_added_mass_scale(k))
    assert "added_mass_scale" in msg and repr(k) in msg


def test_bad_actuator_limit():
    msg = _message(lambda: ActuatorConfig(tau_u_max=-1))
    assert "tau_u_max" in msg and "-1" in msg


def test_bad_actuator_limit_in_scenario():
    msg = _message(lambda: load_scenario("paper/speed", {"actuators.tau_u_max": -1}))
    assert "actuators.tau_u_max" in msg and "-1" in msg


def test_negative_duration_override():
    msg = _message(lambda: load_scenario("paper/speed", {"simulation.duration": -5}))
    assert "simulation.duration" in msg and "-5" in msg


def test_wrong_type_override():
    msg = _message(lambda: load_scenario("paper/speed", {"simulation.substeps": "many"}))
    assert "simulation.substeps" in msg and "many" in msg


def _shipped_text() -> str:
    return resources.files("auvtrack.scenarios").joinpath("paper", "speed.toml").read_text()


def test_unknown_key_in_scenario_file(tmp_path):
    text = _shipped_text().replace("[simulation]\n", "[simulation]\nstep_size = 0.01\n")
    f = tmp_path / "speed.toml"
    f.write_text(text)
    msg = _message(lambda: load_scenario(f))
    assert "simulation.step_size" in msg and "unknown key" in msg and "0.01" in msg
    # the unmodified copy loads (so the key alone caused the error)
    (tmp_path / "ok.toml").write_text(_shipped_text())
    assert load_scenario(tmp_path / "ok.toml").simulation.duration == 200.0


def test_missing_required_value_in_scenario_file(tmp_path):
    text = _shipped_text().replace('name = "speed"\n', "")
    f = tmp_path / "noname.toml"
    f.write_text(text)
    msg = _message(lambda: load_scenario(f))
    assert "name" in msg and "missing" in msg


def test_unknown_controller_in_compare():
    msg = _message(lambda: load_scenario("paper/speed", {"compare": ["PID", "LQR"]}))
    assert "compare" in msg and "LQR" in msg


def test_unknown_controller_in_simulate():
    msg = _message(lambda: auvtrack.simulate("paper/speed", "LQR"))
    assert "controller" in msg and "LQR" in msg


def test_nonexistent_file(tmp_path):
    missing = tmp_path / "nope.toml"
    msg = _message(lambda: load_scenario(missing))
    assert "scenario" in msg and str(missing) in msg
    msg = _message(lambda: load_vehicle(missing))
    assert "vehicle file" in msg and str(missing) in msg


def test_invalid_toml(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("name = \n")
    msg = _message(lambda: load_scenario(f))
    assert str(f) in msg and "TOML" in msg


@pytest.mark.parametrize(("key", "value"), [("vehicle.wings", 2.0), ("vehicle.X_u", 70.0)])
def test_bad_vehicle_in_scenario_fails_at_load(key, value):
    msg = _message(lambda: load_scenario("paper/speed", {key: value}))
    assert key in msg and repr(value) in msg


@pytest.mark.parametrize(("key", "value"), [("vehicle.wings", 2.0), ("vehicle.X_u", 70.0)])
def test_bad_vehicle_in_scenario_fails_before_simulating(key, value):
    msg = _message(lambda: auvtrack.simulate("paper/speed", "PID", overrides={key: value}))
    assert key in msg and repr(value) in msg
