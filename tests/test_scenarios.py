"""Scenario data: reference profiles, paths, the autopilot composition rule and overrides."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.control.spec import OffSpec
from auvtrack.errors import ConfigError
from auvtrack.scenarios.loader import PAPER_EXPERIMENTS, load_scenario, parse_override, shipped_scenarios
from auvtrack.scenarios.references import Path, Profile

# --- profiles -----------------------------------------------------------------------------------------------------


def test_constant_profile():
    t = np.array([0.0, 1.0, 2.5])
    assert np.array_equal(Profile(kind="constant", value=1.5).sample(t, 0.5), [1.5, 1.5, 1.5])


def test_steps_profile_hand_values():
    p = Profile(kind="steps", times=[0.0, 10.0, 20.0], values=[1.0, 2.0, -3.0])
    t = np.array([0.0, 9.99, 10.0, 15.0, 19.999, 20.0, 100.0])
    assert np.array_equal(p.sample(t, 0.05), [1.0, 1.0, 2.0, 2.0, 2.0, -3.0, -3.0])


def test_ramp_profile_hand_values():
    p = Profile(kind="ramp", times=[0.0, 10.0, 30.0], values=[0.0, 20.0, 10.0])
    t = np.array([0.0, 2.5, 10.0, 20.0, 30.0, 45.0])
    np.testing.assert_allclose(p.sample(t, 0.05), [0.0, 5.0, 20.0, 15.0, 10.0, 10.0], rtol=0, atol=1e-12)


def test_sinusoid_profile_hand_values():
    p = Profile(kind="sinusoid", mean=1.0, amplitude=2.0, period=4.0, phase_deg=90.0)
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    np.testing.assert_allclose(p.sample(t, 0.05), [3.0, 1.0, -1.0, 1.0, 3.0], rtol=0, atol=1e-12)


def test_prefilter_starts_at_the_first_value_and_converges_monotonically():
    ts, tau = 0.5, 1.0
    p = Profile(kind="steps", times=[0.0, 1.0], values=[2.0, 3.0], prefilter=tau)
    t = np.arange(0.0, 20.0, ts)
    y = p.sample(t, ts)
    assert y[0] == 2.0 and y[1] == 2.0  # no step yet
    assert np.all(np.diff(y) >= 0) and np.all(y <= 3.0)
    assert y[-1] == pytest.approx(3.0, abs=1e-6)
    # one sample of the filter moves a fraction 1 - exp(-Ts / tau) of the remaining distance
    a = math.exp(-ts / tau)
    np.testing.assert_allclose(3.0 - y[3:], (3.0 - y[2:-1]) * a, rtol=0, atol=1e-14)


def test_prefilter_is_the_exact_discretisation_of_a_first_order_filter():
    ts, tau = 0.5, 1.0
    p = Profile(kind="steps", times=[0.0, 1.0], values=[0.0, 1.0], prefilter=tau)
    t = np.arange(0.0, 10.0, ts)
    expected = np.where(t >= 1.0, 1.0 - np.exp(-(t - 1.0) / tau), 0.0)
    np.testing.assert_allclose(p.sample(t, ts), expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"kind": "steps", "times": [0.0, 1.0]},  # values missing
        {"kind": "steps", "times": [1.0], "values": [1.0]},  # steps must start at 0
        {"kind": "ramp", "times": [0.0, 5.0, 5.0], "values": [0.0, 1.0, 2.0]},  # not strictly increasing
        {"kind": "ramp"},
        {"kind": "sinusoid", "period": 0.0},
        {"kind": "steps", "times": [0.0], "values": [1.0], "prefilter": -1.0},
        {"kind": "square"},
    ],
)
def test_bad_profiles_are_rejected(kwargs):
    with pytest.raises(ConfigError):
        Profile(**kwargs)


# --- paths --------------------------------------------------------------------------------------------------------


def test_line_path():
    p = Path(kind="line", y0=-2.0, x0=10.0)
    assert np.array_equal(p.y_of_x([-5.0, 0.0, 10.0, 1e4]), [-2.0, -2.0, -2.0, -2.0])


def test_sinusoid_path_hand_values_including_before_x0():
    p = Path(kind="sinusoid", x0=10.0, y0=1.0, amplitude=10.0, wavelength=100.0)
    x = np.array([-50.0, 0.0, 10.0, 35.0, 60.0, 85.0, 110.0])
    np.testing.assert_allclose(p.y_of_x(x), [1.0, 1.0, 1.0, 11.0, 1.0, -9.0, 1.0], rtol=0, atol=1e-12)


def test_pulse_path_hand_values_including_before_x0():
    p = Path(kind="pulse", x0=10.0, y0=1.0, amplitude=10.0, wavelength=100.0)
    x = np.array([-100.0, 0.0, 10.0, 59.99, 60.0, 109.99, 110.0, 160.0, 210.0])
    assert np.array_equal(p.y_of_x(x), [1.0, 1.0, 1.0, 1.0, 11.0, 11.0, 1.0, 11.0, 1.0])


def test_path_reference_point_moves_at_its_speed_after_start():
    p = Path(kind="sinusoid", speed=1.5, x0=10.0, start=4.0, amplitude=2.0, wavelength=60.0)
    xr, yr = p.point(np.array([0.0, 4.0, 14.0]))
    np.testing.assert_allclose(xr, [10.0, 10.0, 25.0])
    np.testing.assert_allclose(yr, [0.0, 0.0, 2.0], atol=1e-12)  # x - x0 = 15 = a quarter wavelength


# --- autopilot composition ----------------------------------------------------------------------------------------


def test_autopilot_compared_loop_takes_the_family_spec_others_the_pid_baseline():
    sc = load_scenario("paper/depth")  # loops speed, depth, pitch; compared: depth
    pid = sc.controllers["PID"]
    ap = sc.autopilot("FAPID")
    assert ap.depth == sc.controllers["FAPID"].depth and ap.depth.type == "FAPID"
    assert ap.speed == pid.speed and ap.pitch == pid.pitch  # FAPID defines speed too, but it is not compared here
    assert ap.heading == OffSpec()
    flc = sc.autopilot("FLC")
    assert flc.depth.type == "FLC" and flc.speed == pid.speed


def test_autopilot_family_without_a_loop_falls_back_to_pid():
    sc = load_scenario("paper/waves")  # every loop compared
    pid = sc.controllers["PID"]
    dffl = sc.autopilot("DFFL")
    assert (dffl.speed.type, dffl.pitch.type, dffl.heading.type) == ("DFFL", "DFFL", "DFFL")
    assert dffl.depth == pid.depth  # DFFL has no depth loop
    fapid = sc.autopilot("FAPID")
    assert fapid.pitch == pid.pitch  # FAPID has no pitch loop: the PID inner loop
    assert (fapid.speed.type, fapid.depth.type, fapid.heading.type) == ("FAPID", "FAPID", "FAPID")


def test_autopilot_inactive_loops_are_off_and_pidpaper_is_the_papers():
    sc = load_scenario("paper/horizontal", {"compared_loops": ["speed", "heading"]})
    ap = sc.autopilot("PIDpaper")
    assert ap.depth.type == "off" and ap.pitch.type == "off"
    assert (ap.speed.kp, ap.speed.ki, ap.speed.kd) == (100.0, 20.0, 0.0)
    assert (ap.heading.kp, ap.heading.ki, ap.heading.kd) == (100.0, 20.0, 100.0)
    d = load_scenario("paper/depth").autopilot("PIDpaper")
    assert (d.depth.kp, d.depth.ki, d.depth.kd) == (2.0, 0.1, 1.0)
    # the inner pitch gains read per degree (paper/controllers.toml): 200 N m/deg, 1 N m/(deg s), 100 N m s/deg
    deg = math.degrees(1.0)
    assert (d.pitch.kp, d.pitch.ki, d.pitch.kd) == pytest.approx((200.0 * deg, 1.0 * deg, 100.0 * deg), rel=1e-7)
    # in the depth case only the depth loop is compared: the speed loop is the retuned PID baseline
    assert d.speed == load_scenario("paper/depth").autopilot("PID").speed


def test_fapid_starts_from_the_pid_baseline():
    sc = load_scenario("paper/comprehensive")
    for loop in ("speed", "depth", "heading"):
        f, p = getattr(sc.controllers["FAPID"], loop), getattr(sc.controllers["PID"], loop)
        assert (f.kp, f.ki, f.kd) == (p.kp, p.ki, p.kd), loop


def test_autopilot_unknown_family():
    with pytest.raises(ConfigError, match="NOPE"):
        load_scenario("paper/speed").autopilot("NOPE")


# --- loading and overrides ----------------------------------------------------------------------------------------


def test_shipped_scenarios_load():
    assert {f"paper/{n}" for n in PAPER_EXPERIMENTS} <= set(shipped_scenarios())
    assert "paper/controllers" not in shipped_scenarios()  # the library is not a scenario
    for n in PAPER_EXPERIMENTS:
        sc = load_scenario(f"paper/{n}")
        # the paper's three controllers, the paper's printed gains beside them, and the families the paper left
        # out of this experiment where they apply (DFFL, FLC)
        assert sc.name == n and sc.paper_nrmse and set(sc.paper_nrmse) | {"PIDpaper"} <= set(sc.compare)
        assert set(sc.compare) - set(sc.paper_nrmse) - {"PIDpaper"} <= {"DFFL", "FLC"}
        assert math.fsum(sc.paper_nrmse.values()) == pytest.approx(1.0, abs=1.5e-3)


def test_overrides_mapping_and_strings_agree():
    a = load_scenario("paper/speed", {"simulation.duration": 50.0, "initial.u": 0.25, "guidance.min_distance": 2})
    b = load_scenario("paper/speed", ["simulation.duration=50", "initial.u = 0.25", "guidance.min_distance=2"])
    assert a == b
    assert a.simulation.duration == 50.0 and a.initial.u == 0.25 and a.guidance.min_distance == 2.0
    assert a.simulation.sample_time == 0.01  # untouched


def test_override_values_are_read_as_toml():
    sc = load_scenario(
        "paper/speed", ['compare=["PID"]', "reference.speed.values=[1, 2, 3, 4]", "disturbance.waves.enabled=true"]
    )
    assert sc.compare == ["PID"]
    assert sc.reference.speed.values == [1.0, 2.0, 3.0, 4.0]
    assert sc.disturbance.waves.enabled is True
    assert parse_override("guidance.mode=pursuit") == ("guidance.mode", "pursuit")  # a bare word is a string
    assert parse_override("a.b = 1e-3") == ("a.b", 0.001)


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ({"simulation.bogus": 1}, "simulation.bogus"),
        ({"simulation.duration": -1.0}, "simulation.duration"),
        (["initial.u=fast"], "initial.u"),
        (["simulation.duration"], "--set"),
        ({"simulation.duration.x": 1}, "simulation.duration.x"),
    ],
)
def test_bad_overrides_name_the_field(override, field):
    with pytest.raises(ConfigError) as info:
        load_scenario("paper/speed", override)
    assert info.value.field == field


def test_override_does_not_touch_the_shipped_file():
    load_scenario("paper/speed", {"simulation.duration": 1.0})
    assert load_scenario("paper/speed").simulation.duration == 200.0


def test_a_variant_extends_its_base_and_a_cycle_is_named(tmp_path):
    from auvtrack.errors import ConfigError
    from auvtrack.scenarios.loader import load_scenario

    base = load_scenario("paper/speed")
    variant = tmp_path / "variant.toml"
    variant.write_text('extends = "paper/speed"\nname = "variant"\n[simulation]\nduration = 7.0\n')
    v = load_scenario(str(variant))
    assert v.name == "variant" and v.simulation.duration == 7.0
    assert v.simulation.sample_time == base.simulation.sample_time  # a table merges key by key
    assert v.reference == base.reference and v.controllers == base.controllers
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text(f'extends = "{b}"\nname = "a"\n')
    b.write_text(f'extends = "{a}"\nname = "b"\n')
    with pytest.raises(ConfigError, match="cycle through extends"):
        load_scenario(str(a))


def test_files_named_by_a_scenario_are_found_beside_it(tmp_path, monkeypatch):
    from auvtrack.scenarios.loader import load_scenario

    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "lib.toml").write_text('controllers_from = "paper/controllers"\n[controllers.PID.speed]\ntype = "PID"\n'
                                  "kp = 123.0\nki = 1.0\nkd = 0.0\n")  # fmt: skip
    (sub / "base.toml").write_text('extends = "paper/speed"\nname = "base"\ncontrollers_from = "lib.toml"\n')
    (sub / "variant.toml").write_text('extends = "base.toml"\nname = "variant"\n')
    monkeypatch.chdir(tmp_path)  # not the files' directory
    v = load_scenario("sub/variant.toml")
    assert v.name == "variant" and v.controllers["PID"].speed.kp == 123.0
