"""Wave disturbance (paper Section 5.6): the window, the sinusoids, and its effect on a closed-loop run."""

from __future__ import annotations

import math

import numpy as np
import pytest

import auvtrack
from auvtrack.disturbance.waves import wave_accelerations
from auvtrack.scenarios.loader import load_scenario
from auvtrack.scenarios.schema import Waves

PAPER = Waves(enabled=True, amplitude_u=0.3, amplitude_v=0.5, frequency=0.1, phase_u_deg=0.0, phase_v_deg=90.0)


def test_zero_outside_the_window_for_any_time():
    t = np.linspace(0.0, 40.0, 401)
    for x in (-1e3, -10.0, 0.0, 59.999999, np.nextafter(60.0, 0.0), np.nextafter(120.0, 200.0), 120.001, 500.0):
        au, av = wave_accelerations(PAPER.pack(), t, x)
        assert np.all(au == 0.0) and np.all(av == 0.0), x


@pytest.mark.parametrize(
    ("t", "x", "au", "av"),
    [
        (2.5, 60.0, 0.3, 0.0),  # 2 pi f t = pi/2; the window edge x_min is inside
        (0.0, 90.0, 0.0, 0.5),  # sway leads by 90 deg
        (5.0, 120.0, 0.0, -0.5),  # 2 pi f t = pi; the window edge x_max is inside
        (7.5, 100.0, -0.3, 0.0),  # 3 pi / 2
        (10.0, 61.0, 0.0, 0.5),  # one full period later
    ],
)
def test_hand_values_inside_the_window(t, x, au, av):
    a_u, a_v = wave_accelerations(PAPER.pack(), np.array([t]), x)
    assert a_u[0] == pytest.approx(au, abs=1e-15)
    assert a_v[0] == pytest.approx(av, abs=1e-15)


def test_phase_and_formula_inside_the_window():
    w = Waves(enabled=True, amplitude_u=0.7, amplitude_v=0.2, frequency=0.25, phase_u_deg=30.0, phase_v_deg=-45.0)
    au, av = wave_accelerations(w.pack(), np.array([0.0]), 80.0)
    assert au[0] == pytest.approx(0.35, rel=1e-14)  # 0.7 sin(30 deg)
    assert av[0] == pytest.approx(-0.2 * math.sqrt(0.5), rel=1e-14)
    t = np.linspace(0.0, 30.0, 301)
    x = np.linspace(60.0, 120.0, 301)
    au, av = wave_accelerations(w.pack(), t, x)
    np.testing.assert_allclose(au, 0.7 * np.sin(2 * np.pi * 0.25 * t + np.radians(30.0)), rtol=0, atol=1e-14)
    np.testing.assert_allclose(av, 0.2 * np.sin(2 * np.pi * 0.25 * t - np.radians(45.0)), rtol=0, atol=1e-14)


def test_disabled_waves_are_zero_inside_the_window():
    au, av = wave_accelerations(PAPER.model_copy(update={"enabled": False}).pack(), np.linspace(0, 20, 41), 90.0)
    assert np.all(au == 0.0) and np.all(av == 0.0)


def test_shipped_waves_scenario_uses_the_paper_values():
    w = load_scenario("paper/waves").disturbance.waves
    assert w.enabled
    assert (w.amplitude_u, w.amplitude_v, w.frequency, w.x_min, w.x_max) == (0.3, 0.5, 0.1, 60.0, 120.0)


def test_closed_loop_identical_until_the_window_then_different():
    """The PID run of paper/waves equals the same run without waves, bit for bit, at every sample before the
    vehicle first reaches x = 60 m, and differs at every sample after it."""
    waves = auvtrack.simulate("paper/waves", "PID")
    calm = auvtrack.simulate("paper/waves", "PID", overrides={"disturbance.waves.enabled": False})
    x = waves["x"]
    assert x[0] < 60.0 and x.max() > 120.0
    k = int(np.argmax(x >= 60.0))
    assert k > 100  # the window is reached well into the run
    assert np.array_equal(waves.states[:k], calm.states[:k])
    assert np.array_equal(waves.signals[:k], calm.signals[:k])
    differs = np.any(waves.states != calm.states, axis=1)
    assert differs[k + 1 :].all()
    # the sway disturbance acts: the lateral motion inside the window is visibly different
    inside = (x >= 60.0) & (x <= 120.0)
    assert np.max(np.abs(waves["v"][inside] - calm["v"][inside])) > 0.05
