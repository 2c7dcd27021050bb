"""Actuators: saturation, plane maps, rate limits and the first-order lag of ``actuator_step``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.model.actuators import ActuatorConfig, actuator_step

TS = 0.05
M_DELTA = 1000.0 / math.radians(30.0)  # 1909.86 N m/rad: 30 deg -> 1000 N m


def step(cfg, cmd_u, cmd_q, cmd_r, u=1.0, act=None, ts=TS):
    a = cfg.pack()
    act = np.zeros(3) if act is None else act
    achievable = np.zeros(3)
    out = actuator_step(a, cmd_u, cmd_q, cmd_r, u, act, ts, achievable)
    return np.array(out), act, achievable


@pytest.mark.parametrize(("cmd", "expected"), [(1e4, 700.0), (-1e4, -700.0), (699.0, 699.0), (-12.5, -12.5)])
def test_thrust_saturation(cmd, expected):
    out, act, ach = step(ActuatorConfig(), cmd, 0.0, 0.0)
    assert out[0] == expected and act[0] == expected and ach[0] == expected


@pytest.mark.parametrize(("cmd", "expected"), [(5e3, 1000.0), (-5e3, -1000.0), (999.0, 999.0)])
def test_rudder_saturation(cmd, expected):
    out, _, ach = step(ActuatorConfig(), 0.0, 0.0, cmd)
    assert out[2] == expected and ach[2] == expected


def test_plane_constant_map_and_limit():
    cfg = ActuatorConfig()
    assert cfg.pack()[4] == pytest.approx(M_DELTA)
    # inside the limit: delta = cmd / M_delta, moment = cmd
    out, act, _ = step(cfg, 0.0, 400.0, 0.0)
    assert act[1] == pytest.approx(400.0 / M_DELTA, rel=1e-15)
    assert out[1] == pytest.approx(400.0, rel=1e-14)
    # beyond: the plane stops at 30 deg and gives 1000 N m, independent of speed
    for u in (0.0, 0.5, 2.0):
        out, act, ach = step(cfg, 0.0, -5000.0, 0.0, u=u)
        assert act[1] == pytest.approx(-math.radians(30.0), rel=1e-15)
        assert out[1] == pytest.approx(-1000.0, rel=1e-13)
        assert ach[1] == pytest.approx(-1000.0, rel=1e-13)
    assert cfg.pitch_moment_limit(0.0) == pytest.approx(1000.0)


def test_plane_speed_squared_map():
    cfg = ActuatorConfig(plane_map="speed_squared", plane_moment_per_rad_u2=500.0)
    out, act, ach = step(cfg, 0.0, 300.0, 0.0, u=0.0)
    assert out[1] == 0.0 and ach[1] == 0.0  # no authority at rest
    assert abs(act[1]) <= math.radians(30.0)
    # at u = 2: moment = 500 * 4 * delta; 300 N m needs delta = 0.15 rad (inside 30 deg)
    out, act, _ = step(cfg, 0.0, 300.0, 0.0, u=2.0)
    assert act[1] == pytest.approx(0.15, rel=1e-14)
    assert out[1] == pytest.approx(300.0, rel=1e-14)
    # saturated: 500 * 1 * 30 deg
    out, act, _ = step(cfg, 0.0, 1e4, 0.0, u=1.0)
    assert out[1] == pytest.approx(500.0 * math.radians(30.0), rel=1e-14)
    assert cfg.pitch_moment_limit(0.0) == 0.0


def test_rate_limits_one_sample():
    cfg = ActuatorConfig(tau_u_rate=100.0, plane_rate_deg=10.0, tau_r_rate=200.0)
    _, act, ach = step(cfg, 600.0, 1000.0, -900.0)
    assert act[0] == pytest.approx(100.0 * TS)  # moved exactly rate * Ts toward the command
    assert act[1] == pytest.approx(math.radians(10.0) * TS)
    assert act[2] == pytest.approx(-200.0 * TS)
    assert ach[0] == 600.0  # the achievable command (for anti-windup) is the saturated command
    # a small change is not rate limited
    act = np.array([10.0, 0.0, 0.0])
    _, act, _ = step(cfg, 12.0, 0.0, 0.0, act=act)
    assert act[0] == 12.0
    # many samples: never more than rate * Ts per sample, and reaches the saturated command
    a = cfg.pack()
    act = np.zeros(3)
    ach = np.zeros(3)
    prev = act.copy()
    for _ in range(400):
        actuator_step(a, 1e4, 1e4, -1e4, 1.0, act, TS, ach)
        assert np.all(np.abs(act - prev) <= np.array([100.0, math.radians(10.0), 200.0]) * TS * (1 + 1e-12))
        prev = act.copy()
    assert act[0] == 700.0 and act[2] == -1000.0
    assert act[1] == pytest.approx(math.radians(30.0))


def test_first_order_lag_exact_at_samples():
    T = 0.4
    cfg = ActuatorConfig(tau_u_lag=T, plane_lag=T, tau_r_lag=2 * T)
    a = cfg.pack()
    act = np.zeros(3)
    ach = np.zeros(3)
    cmd_q = 500.0
    for k in range(1, 60):
        out = actuator_step(a, 300.0, cmd_q, 800.0, 1.0, act, TS, ach)
        t = k * TS
        assert act[0] == pytest.approx(300.0 * (1 - math.exp(-t / T)), rel=1e-12)
        assert act[1] == pytest.approx(cmd_q / M_DELTA * (1 - math.exp(-t / T)), rel=1e-12)
        assert act[2] == pytest.approx(800.0 * (1 - math.exp(-t / (2 * T))), rel=1e-12)
        assert out[1] == pytest.approx(cmd_q * (1 - math.exp(-t / T)), rel=1e-12)
