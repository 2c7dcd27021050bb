"""The comparison protocol of issue 9: trimmed start, seeded draws, verdicts, wave phase, the paper's scenarios."""

from __future__ import annotations

import math

import numpy as np
import pytest

import auvtrack
from auvtrack.comparison import compare_over_draws, draw_overrides, draw_scenarios
from auvtrack.model import paper_auv, trim_inputs
from auvtrack.scenarios import load_scenario
from auvtrack.scenarios.loader import PAPER_EXPERIMENTS
from auvtrack.verdicts import verdict


def test_trim_inputs_at_cruise_is_the_drag_and_at_pitch_the_restoring_moment():
    v = paper_auv()
    x = np.zeros(10)
    x[5] = 1.5
    x[3] = math.radians(4.0)
    tau = trim_inputs(v, x)
    d11 = -v.X_u - v.X_uu * 1.5
    assert tau[0] == pytest.approx(d11 * 1.5, rel=1e-12)  # hand-derived: d11(U) U
    assert tau[1] == pytest.approx(v.GM_L * v.B * math.sin(x[3]), rel=1e-12)  # GM_L B sin(theta)
    assert tau[2] == pytest.approx(0.0, abs=1e-9)
    xdot = auvtrack.model.derivatives(x, tau, v)
    np.testing.assert_allclose(xdot[5:], 0.0, atol=1e-12)  # the velocities are held


@pytest.mark.parametrize("family", ["PID", "FLC", "FAPID", "PIDpaper"])
def test_trimmed_start_holds_trim_and_cold_start_sags(family):
    over = {"reference.depth.values": [0.0, 0.0, 0.0, 0.0], "simulation.duration": 20.0}
    warm = auvtrack.simulate("paper/depth", family, overrides=over)
    cold = auvtrack.simulate("paper/depth", family, overrides={**over, "initial.start": "cold"})
    # nothing moves in a trimmed start: speed and depth stay at their initial values
    assert np.max(np.abs(warm["u"] - 1.5)) < 1e-6
    assert np.max(np.abs(warm["z"])) < 1e-6
    assert warm["tau_u"][0] == pytest.approx(trim_inputs(paper_auv(), [0, 0, 0, 0, 0, 1.5, 0, 0, 0, 0])[0])
    # a cold start begins with zero thrust: the vehicle slows down first
    assert cold["tau_u"][0] == 0.0
    assert np.min(cold["u"]) < 1.5 - 0.01


@pytest.mark.parametrize("name", PAPER_EXPERIMENTS)
def test_speed_at_5_s_within_3_percent_of_initial_speed(name):
    sc = load_scenario(f"paper/{name}")
    for r in auvtrack.simulate_all(sc, overrides={"simulation.duration": 6.0}):
        i = round(5.0 / sc.simulation.sample_time)
        assert r["u"][i] == pytest.approx(sc.initial.u, rel=0.03), (name, r.label)


def test_depth_plateaus_are_held_without_limit_cycle():
    sc = load_scenario("paper/depth")
    times = [*sc.reference.depth.times[1:], sc.simulation.duration]
    for r in auvtrack.simulate_all(sc, ["PID", "FLC", "FAPID", "PIDpaper"]):
        pitch = np.degrees(r["theta"])
        for end in times:
            seg = (r.time > end - 40.0) & (r.time < end)
            assert np.max(np.abs(pitch[seg])) < 2.0, (r.label, end)


def test_radian_reading_limit_cycles():
    """The finding kept as a named variant: the paper's depth gains read per radian hold no plateau quietly."""
    r = auvtrack.simulate("paper/depth_radian", "PIDpaper", overrides={"simulation.duration": 100.0})
    seg = r.time > 60.0
    assert np.ptp(np.degrees(r["theta"][seg])) > 20.0


def test_draws_are_deterministic_and_seeded():
    sc = load_scenario("paper/waves")
    a = draw_overrides(sc, np.random.default_rng([7, 3]))
    b = draw_overrides(sc, np.random.default_rng([7, 3]))
    c = draw_overrides(sc, np.random.default_rng([8, 3]))
    assert a == b and a != c
    # the sway phase keeps its offset from the surge phase
    assert a["disturbance.waves.phase_v_deg"] - a["disturbance.waves.phase_u_deg"] == pytest.approx(90.0)
    d = draw_scenarios(load_scenario("paper/depth"), 3, seed=11)
    times = [s.reference.depth.times for s in d]
    assert times[0] != times[1] and all(t[0] == 0.0 for t in times)
    assert all(abs(x - y) <= 2.5 for t in times for x, y in zip(t[1:], [100.0, 200.0, 300.0], strict=True))


def test_compare_over_draws_is_repeatable_and_paired():
    sc = load_scenario("paper/horizontal", {"simulation.duration": 60.0})
    one = compare_over_draws(sc, ["PID", "FLC"], n_draws=4, seed=5, n_boot=200)
    two = compare_over_draws(sc, ["PID", "FLC"], n_draws=4, seed=5, n_boot=200)
    for k in one.values:
        np.testing.assert_array_equal(one.values[k], two.values[k])
    assert one.intervals == two.intervals
    # each draw differs (the initial offset moved), so the draws are really different cases
    assert np.ptp(one.values["PID"]) > 0.01
    (pair,) = one.pairs
    assert pair.mean_difference == pytest.approx(float(np.mean(one.values["PID"] - one.values["FLC"])))


@pytest.mark.parametrize(
    ("lo", "hi", "delta", "expected"),
    [
        (-0.5, -0.2, 0.1, "A better"),
        (0.2, 0.5, 0.1, "B better"),
        (-0.05, 0.05, 0.1, "equivalent"),
        (-0.2, 0.05, 0.1, "not distinguishable"),
        (-0.09, -0.02, 0.1, "equivalent"),  # resolved but below the practical margin
        (math.nan, 1.0, 0.1, "not distinguishable (no finite pairs)"),
    ],
)
def test_verdict_rules(lo, hi, delta, expected):
    assert verdict("A", "B", lo, hi, delta) == expected


def test_step_time_shift_does_not_flip_a_significant_depth_verdict():
    """The first version's depth ranking flipped when steps 2-4 moved by 2.5 s; with the draws it must not."""
    base = load_scenario("paper/depth")
    shifted = load_scenario("paper/depth", {"reference.depth.times": [0.0, 102.5, 202.5, 302.5]})
    a = compare_over_draws(base, n_draws=8, n_boot=500)
    b = compare_over_draws(shifted, n_draws=8, n_boot=500)
    for pa, pb in zip(a.pairs, b.pairs, strict=True):
        if pa.significant and pb.significant:
            assert pa.verdict == pb.verdict, (pa, pb)


@pytest.mark.parametrize(("reference", "same"), [("window_entry", True), ("time", False)])
def test_wave_phase_is_referenced_to_window_entry(reference, same):
    """Two identical vehicles reaching the window 9 m apart (600 samples at 1.5 m/s, so both cross x = 30 m at the
    same point of a sample) meet the same wave only with the entry reference."""
    over = {
        "reference.path.kind": "line", "reference.path.amplitude": 0.0, "initial.y": 0.0, "reference.path.speed": 1.5,
        "reference.depth.values": [0.0, 0.0], "disturbance.waves.x_min": 30.0, "simulation.duration": 60.0,
        "disturbance.waves.phase_reference": reference,
    }  # fmt: skip
    traces = []
    for x0 in (0.0, -9.0):
        o = {**over, "initial.x": x0, "reference.path.x0": x0 + 10.0}
        r = auvtrack.simulate("paper/waves", "PID", overrides=o)
        k = int(np.argmax(r["x"] >= 30.0))  # first sample inside the window
        traces.append(r["v"][k : k + 1500])  # 15 s of sway after entry
    assert np.max(np.abs(traces[0])) > 0.05  # the wave really pushes the vehicle
    gap = float(np.max(np.abs(traces[0] - traces[1])))
    if same:
        assert gap < 1e-9
    else:
        assert gap > 0.1 * np.max(np.abs(traces[0]))


def test_membership_width_scaling_hand_values_and_default():
    from auvtrack.fuzzy import table1
    from auvtrack.fuzzy.table1 import scaled_widths
    from auvtrack.fuzzy.variable import END_SIGMA_FACTOR

    assert scaled_widths((-3.0, 3.0), 1.0) is None  # the default systems, exactly
    w = scaled_widths((-3.0, 3.0), 1.5)  # spacing h = 1
    assert w[1:6] == [1.5] * 5 and w[0] == w[6] == pytest.approx(1.5 * END_SIGMA_FACTOR)
    z = table1(input_width=1.5)[0].inputs[0].terms["Z"]
    assert (z.a, z.b, z.c) == (-1.5, 0.0, 1.5)
    assert table1(input_width=1.0)[0].to_dict() == table1()[0].to_dict()
    with pytest.raises(Exception, match="input_width"):
        scaled_widths((-3.0, 3.0), 0.4)  # the triangles would leave gaps


def test_membership_width_changes_the_fuzzy_loops_only_and_batches_must_agree():
    from dataclasses import replace

    from auvtrack.errors import ConfigError
    from auvtrack.scenarios import scenario_runs
    from auvtrack.sim.runner import run_batch_specs

    over = {"simulation.duration": 40.0, "compare": ["PID", "FAPID"]}  # 1.5x wider sets leave the FLC's sector
    wide = {**over, "fuzzy_mf_width": 1.5}  # unstable where it operates: the gate refuses it there
    base = {r.label: r for r in auvtrack.simulate_all("paper/horizontal", overrides=over)}
    varied = {r.label: r for r in auvtrack.simulate_all("paper/horizontal", overrides=wide)}
    assert np.array_equal(base["PID"].states, varied["PID"].states)  # no fuzzy system in a PID
    assert not np.array_equal(base["FAPID"].states, varied["FAPID"].states)
    sc = load_scenario("paper/horizontal", over)
    a = scenario_runs(sc, ["FLC"])[0]
    b = replace(a, autopilot=a.autopilot.model_copy(update={"mf_width": 1.5}))
    with pytest.raises(ConfigError, match="mf_width"):
        run_batch_specs([a, b], sc.simulation)
