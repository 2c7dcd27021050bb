"""The paper's six experiments end to end: every controller runs to the end, FAPID stays in its certified box."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.control.spec import LOOPS
from auvtrack.experiments import run_experiment, summary_json, tracked_error
from auvtrack.scenarios.loader import PAPER_EXPERIMENTS, load_scenario

GAINS = ("kp", "ki", "kd")


@pytest.fixture(scope="module")
def outcomes():
    return {name: run_experiment(f"paper/{name}") for name in PAPER_EXPERIMENTS}


def test_the_six_experiments_are_the_papers():
    assert PAPER_EXPERIMENTS == ("speed", "depth", "horizontal", "comprehensive", "added_mass", "waves")


@pytest.mark.parametrize("name", PAPER_EXPERIMENTS)
def test_every_controller_runs_to_the_end(outcomes, name):
    o = outcomes[name]
    sc = o.scenario
    assert list(o.results) == sc.compare
    for ctl, r in o.results.items():
        assert not r.diverged, ctl
        assert r.summary["simulated_time"] == pytest.approx(sc.simulation.duration, abs=1e-9), ctl
        assert len(r.time) == sc.simulation.n_steps
        assert np.isfinite(r.states).all() and np.isfinite(r.signals).all(), ctl
        # physically sane to the end: no runaway speed, pitch or rates
        assert np.max(np.abs(r["u"])) < 5.0 and np.max(np.abs(r["theta"])) < math.radians(60.0), ctl
        assert np.isfinite(o.table[ctl]["rmse"]) and o.table[ctl]["rmse"] > 0, ctl


@pytest.mark.parametrize("name", [n for n in PAPER_EXPERIMENTS if "FAPID" in load_scenario(f"paper/{n}").compare])
def test_fapid_gains_stay_in_the_certified_box_and_vary(outcomes, name):
    o = outcomes[name]
    sc = o.scenario
    ap = sc.autopilot("FAPID")
    r = o.results["FAPID"]
    fapid_loops = [loop for loop in LOOPS if getattr(ap, loop).type == "FAPID"]
    assert set(fapid_loops) == {lp for lp in sc.compared_loops if lp != "pitch"}
    for loop in fapid_loops:
        spec = getattr(ap, loop)
        box = spec.reachable_box()
        bounds = spec.gain_bounds
        for g in GAINS:
            lo, hi = getattr(box, g)
            assert lo <= hi
            # the box is K0 +- dK inside the projection bounds
            assert lo >= getattr(bounds, g)[0] and hi <= getattr(bounds, g)[1]
            k = r[f"{g}_{loop}"]
            assert np.all(k >= lo) and np.all(k <= hi), (loop, g, k.min(), k.max(), lo, hi)
        # the scheduler actually schedules: Kp changes at every sample in every FAPID loop ...
        kp = r[f"kp_{loop}"]
        assert len(np.unique(kp)) > 100, loop
        # ... and by a visible fraction of its box in the loops the experiment excites. In the 3-D cases the
        # speed loop starts in trim and its set-point never changes, and the depth ramps at 0.1 m/s, so their
        # errors (and scheduling) stay small; the heading loop turns through every bend
        width = box.kp[1] - box.kp[0]
        if loop == "heading" or name == loop:
            assert np.ptp(kp) > 0.1 * width, (loop, np.ptp(kp), width)


@pytest.mark.parametrize("name", PAPER_EXPERIMENTS)
def test_fixed_gain_loops_record_their_fixed_gains(outcomes, name):
    """PID loops record their constant gains, and inactive loops record zeros (so the FAPID check is not vacuous)."""
    o = outcomes[name]
    sc = o.scenario
    r = o.results["PID"]
    for loop in LOOPS:
        spec = getattr(sc.autopilot("PID"), loop)
        for g in GAINS:
            expected = getattr(spec, g) if loop in sc.loops else 0.0
            assert np.all(r[f"{g}_{loop}"] == expected), (loop, g)


def _independent_error(r, sc):
    if sc.metric == "speed":
        return r["u_ref"] - r["u"]
    if sc.metric == "depth":
        return r["z_ref"] - r["z"]
    path = sc.reference.path
    if path.kind == "sinusoid":
        f = path.y0 + path.amplitude * np.sin(2 * np.pi * np.maximum(r["x"] - path.x0, 0) / path.wavelength)
    else:  # pulse
        f = path.y0 + path.amplitude * (np.mod(np.maximum(r["x"] - path.x0, 0) / path.wavelength, 1.0) >= 0.5)
    if sc.metric == "cross_track":
        return r["y"] - f
    assert sc.metric == "tracking_3d"
    return np.sqrt((r["y"] - f) ** 2 + (r["z_ref"] - r["z"]) ** 2)


@pytest.mark.parametrize("name", PAPER_EXPERIMENTS)
def test_tracked_error_and_table(outcomes, name):
    o = outcomes[name]
    sc = o.scenario
    rmses = {}
    for ctl, r in o.results.items():
        e = _independent_error(r, sc)
        np.testing.assert_allclose(tracked_error(r, sc), e, rtol=0, atol=1e-12)
        rmses[ctl] = math.sqrt(float(np.mean(e**2)))
        assert o.table[ctl]["rmse"] == pytest.approx(rmses[ctl], rel=1e-12)
    # the paper's sum-to-one normalisation runs over its three controllers; PIDpaper is reported beside them
    three = list(sc.paper_nrmse)
    assert len(three) == 3 and "PIDpaper" not in three and "nrmse" not in o.table["PIDpaper"]
    total = sum(rmses[c] for c in three)
    for ctl in three:
        assert o.table[ctl]["nrmse"] == pytest.approx(rmses[ctl] / total, rel=1e-12)
    assert math.fsum(o.table[c]["nrmse"] for c in three) == pytest.approx(1.0, abs=1e-12)


def test_summary_json_in_process(outcomes):
    s = summary_json([outcomes["speed"], outcomes["waves"]])
    assert isinstance(s["version"], str) and s["version"]
    assert [e["name"] for e in s["experiments"]] == ["speed", "waves"]
    waves = s["experiments"][1]
    assert list(waves["controllers"]) == ["PIDpaper", "PID", "DFFL", "FAPID", "FLC"]
    assert waves["paper"] == {"PID": 0.361, "DFFL": 0.450, "FAPID": 0.189}
    # every experiment carries its comparison over the seeded draws
    draws = waves["draws"]
    assert draws["n_draws"] >= 2 and set(draws["controllers"]) == set(waves["controllers"])
    assert len(draws["pairs"]) == 10  # 5 controllers
    for c in draws["controllers"].values():
        lo, hi = c["ci95"]
        assert lo <= c["mean"] <= hi
    # tau63 is defined for the step experiments only
    assert all(c["tau63"] is None for c in waves["controllers"].values())
    assert all(isinstance(c["tau63"], float) for c in s["experiments"][0]["controllers"].values())


@pytest.mark.parametrize("name", ["horizontal", "comprehensive", "waves"])
def test_kernel_accumulates_the_paper_tracked_error_without_trajectories(name):
    """The metrics-only accumulators (used by campaigns) equal the RMSE of the recorded tracked error."""
    from auvtrack.experiments import run_experiment

    outcome = run_experiment(f"paper/{name}")
    key = "rms_cross_track" if outcome.scenario.metric == "cross_track" else "rms_tracking_3d"
    for ctrl, r in outcome.results.items():
        assert r.summary[key] == pytest.approx(outcome.table[ctrl]["rmse"], rel=1e-12, abs=1e-12), ctrl
