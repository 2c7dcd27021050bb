"""The ``[sensors]`` section (:class:`auvtrack.navigation.Sensors`): what it packs, and every bad input refused.

Bad input is one :class:`ConfigError` naming the field (nested fields by their dotted path).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.errors import ConfigError
from auvtrack.layout import unpack
from auvtrack.navigation import ESTIMATOR_EKF, ESTIMATOR_NONE, N_NAV, NAV, VIEW, Sensors


def test_defaults_are_off_ideal_and_every_sample():
    row = unpack(NAV, Sensors().pack(0.1))
    assert row["active"] == 0.0 and row["estimator"] == ESTIMATOR_NONE
    assert np.all(row["measured"] == 1.0) and np.all(row["period"] == 1.0)
    assert np.all(row["noise"] == 0.0) and np.all(row["bias"] == 0.0)
    assert row["max_fix_depth"] == 1e9


def test_pack_expands_channels_to_view_components_in_si_and_radians():
    s = Sensors(
        enabled=True,
        seed=42,
        estimator="ekf",
        depth={"noise": 0.05, "bias": 0.1, "rate": 5.0},
        pitch={"noise": 0.5, "bias": -1.0},
        heading={"noise": 2.0, "bias": 3.0, "rate": 1.0},
        gyro={"noise": 0.3, "bias": 0.1, "enabled": False},
        dvl={"noise": 0.02, "bias": 0.01, "rate": 3.0},
        position={"noise": 1.5, "rate": 1.0, "max_depth": 0.5},
        ekf={"attitude_psd": 4.0, "rate_sigma": 2.0, "velocity_psd": 0.5, "position_sigma": 3.0},
    )
    nav = s.pack(0.1)
    assert nav.shape == (N_NAV,) and np.all(np.isfinite(nav))
    row = unpack(NAV, nav)
    deg = math.pi / 180
    assert row["active"] == 1.0 and row["estimator"] == ESTIMATOR_EKF and row["seed"] == 42.0
    assert row["max_fix_depth"] == 0.5
    expect_noise = {VIEW.z: 0.05, VIEW.theta: 0.5 * deg, VIEW.psi: 2.0 * deg, VIEW.q: 0.3 * deg, VIEW.r: 0.3 * deg,
                    VIEW.u: 0.02, VIEW.v: 0.02, VIEW.w: 0.02, VIEW.x: 1.5, VIEW.y: 1.5}  # fmt: skip
    for j, value in expect_noise.items():
        assert row["noise"][j] == pytest.approx(value, rel=1e-15)
    assert row["bias"][VIEW.psi] == pytest.approx(3.0 * deg, rel=1e-15)
    assert row["bias"][VIEW.theta] == pytest.approx(-1.0 * deg, rel=1e-15)
    assert row["bias"][VIEW.q] == row["bias"][VIEW.r] == pytest.approx(0.1 * deg, rel=1e-15)
    # periods: 5 Hz -> 2, 1 Hz -> 10, 3 Hz -> round(3.33) = 3, rate 0 -> 1 (every sample)
    assert row["period"][VIEW.z] == 2 and row["period"][VIEW.psi] == 10 and row["period"][VIEW.x] == 10
    assert row["period"][VIEW.u] == row["period"][VIEW.w] == 3 and row["period"][VIEW.theta] == 1
    assert row["measured"][VIEW.q] == row["measured"][VIEW.r] == 0.0 and row["measured"][VIEW.u] == 1.0
    # EKF groups in SI and radians: attitude 4 deg^2/s, velocity 0.5 m^2/s^3, sigma 3 m and 2 deg/s
    assert row["process_psd"][VIEW.psi] == pytest.approx(4.0 * deg**2, rel=1e-15)
    assert row["process_psd"][VIEW.v] == 0.5
    assert row["initial_var"][VIEW.y] == 9.0
    assert row["initial_var"][VIEW.r] == pytest.approx((2.0 * deg) ** 2, rel=1e-15)


def test_a_rate_of_exactly_the_sample_rate_is_accepted():
    assert unpack(NAV, Sensors(dvl={"rate": 10.0}).pack(0.1))["period"][VIEW.u] == 1.0
    assert unpack(NAV, Sensors(dvl={"rate": 1e-3}).pack(0.1))["period"][VIEW.u] == 10000.0


BAD = [
    ({"depth": {"noise": -0.1}}, "depth.noise"),
    ({"heading": {"noise": math.nan}}, "heading.noise"),
    ({"pitch": {"bias": math.inf}}, "pitch.bias"),
    ({"gyro": {"bias": -math.inf}}, "gyro.bias"),
    ({"dvl": {"rate": -1.0}}, "dvl.rate"),
    ({"dvl": {"rate": math.nan}}, "dvl.rate"),
    ({"position": {"max_depth": -0.5}}, "position.max_depth"),
    ({"position": {"max_depth": math.inf}}, "position.max_depth"),
    ({"seed": -1}, "seed"),
    ({"seed": 2**53}, "seed"),
    ({"seed": 1.5}, "seed"),
    ({"estimator": "ukf"}, "estimator"),
    ({"enabled": "yes"}, "enabled"),
    ({"colour": 1}, "colour"),
    ({"dvl": {"nosie": 0.1}}, "dvl.nosie"),
    ({"ekf": {"velocity_psd": -1.0}}, "ekf.velocity_psd"),
    ({"ekf": {"rate_sigma": math.nan}}, "ekf.rate_sigma"),
    ({"ekf": {"q": 1.0}}, "ekf.q"),
]


@pytest.mark.parametrize(("data", "field"), BAD, ids=[f for _, f in BAD])
def test_bad_input_names_the_field(data, field):
    with pytest.raises(ConfigError) as err:
        Sensors(**data)
    assert err.value.field == field
    assert str(err.value).startswith(f"{field}: ")


@pytest.mark.parametrize("channel", ["depth", "pitch", "heading", "gyro", "dvl", "position"])
def test_a_rate_above_the_sample_rate_is_refused_when_packed(channel):
    s = Sensors(**{channel: {"rate": 10.5}})
    with pytest.raises(ConfigError) as err:
        s.pack(0.1)
    assert err.value.field == f"sensors.{channel}.rate" and err.value.value == 10.5
    assert "10 Hz" in err.value.reason
    s.pack(0.05)  # the same rate is fine at 20 Hz


@pytest.mark.parametrize("ts", [0.0, -0.1, math.nan, math.inf])
def test_a_bad_sample_time_is_refused(ts):
    with pytest.raises(ConfigError) as err:
        Sensors().pack(ts)
    assert err.value.field == "sample_time"


def test_the_config_is_frozen():
    s = Sensors()
    with pytest.raises(Exception, match="frozen"):
        s.seed = 3
