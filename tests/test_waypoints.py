"""Waypoint paths: segment errors and the switching rule by hand, bad input, and ILOS/ALOS on REMUS 100 in a current.

References: hand-computed segment errors on a small example; the switching rule ``L - x_e < R`` at the float
boundary; an independent numpy re-implementation of the segment bookkeeping run on the recorded trajectory; the
steady crab angle of a vehicle holding a straight course in a current (solved with scipy's brentq).
"""

from __future__ import annotations

import math
from importlib import resources

import numpy as np
import pytest
from scipy.optimize import brentq

from auvtrack.errors import ConfigError
from auvtrack.guidance.config import Guidance
from auvtrack.guidance.laws import GSTATE, N_GSTATE, track_path
from auvtrack.guidance.paths import Path
from auvtrack.guidance.row import MAX_WAYPOINTS
from auvtrack.guidance.waypoints import next_segment, segment, segment_errors
from auvtrack.scenarios.loader import load_scenario, scenario_from_dict
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.runner import run_batch_specs

# segments: 0 east 100 m diving 10 m, 1 north 100 m diving 20 m, 2 east 150 m level
WP = [[0.0, 0.0, 0.0], [0.0, 100.0, 10.0], [100.0, 100.0, 30.0], [100.0, 250.0, 30.0]]
R_SWITCH = 5.0


def _row(waypoints=WP, switch_radius=R_SWITCH):
    return Guidance(mode="los", switch_radius=switch_radius).pack(Path(kind="waypoints", waypoints=waypoints))


# --- segments and errors by hand ------------------------------------------------------------------------------------


def test_segments_by_hand():
    g = _row()
    assert segment(g, 0) == pytest.approx((0.0, 0.0, 0.0, math.pi / 2, 100.0, 10.0), abs=1e-12)
    assert segment(g, 1) == pytest.approx((0.0, 100.0, 10.0, 0.0, 100.0, 20.0), abs=1e-12)
    assert segment(g, 2) == pytest.approx((100.0, 100.0, 30.0, math.pi / 2, 150.0, 0.0), abs=1e-12)
    # beyond the last waypoint: from it, on the last bearing, without end and without depth change
    for k in (3, 4, 10):
        assert segment(g, k) == pytest.approx((100.0, 250.0, 30.0, math.pi / 2, math.inf, 0.0), abs=1e-12)


def test_segment_errors_by_hand():
    g = _row()
    # 40 m along the eastward segment 0 and 5 m south of it: south is to starboard of east, so y_e = +5; the
    # depth is 40 % of the way from 0 to 10 m; the segment descends 10 m over 100 m: pi_v = atan2(-10, 100) < 0
    x_e, y_e, z, chi, pi_v, length = segment_errors(g, 0, -5.0, 40.0)
    assert (x_e, y_e, z) == pytest.approx((40.0, 5.0, 4.0), abs=1e-12)
    assert chi == pytest.approx(math.pi / 2, abs=1e-15) and length == pytest.approx(100.0, abs=1e-12)
    assert pi_v == pytest.approx(math.atan2(-10.0, 100.0), abs=1e-15) and pi_v < 0
    # 30 m along the northward segment 1, 3 m west of it (port): y_e = -3; depth 10 + 0.3 * 20 = 16 m
    x_e, y_e, z, chi, *_ = segment_errors(g, 1, 30.0, 97.0)
    assert (x_e, y_e, z, chi) == pytest.approx((30.0, -3.0, 16.0, 0.0), abs=1e-12)
    # the depth is held at the segment's end depths outside it (interpolation clipped to the segment)
    assert segment_errors(g, 1, -20.0, 100.0)[2] == pytest.approx(10.0, abs=1e-12)
    assert segment_errors(g, 1, 130.0, 100.0)[2] == pytest.approx(30.0, abs=1e-12)
    # depth linear along the segment: at every fraction of it
    for frac in np.linspace(0.0, 1.0, 11):
        assert segment_errors(g, 0, 2.0, 100.0 * frac)[2] == pytest.approx(10.0 * frac, abs=1e-12)
    # after the last waypoint: along the last bearing (east) at the last depth, forever
    x_e, y_e, z, chi, pi_v, length = segment_errors(g, 3, 90.0, 400.0)
    assert (x_e, y_e, z, chi, pi_v) == pytest.approx((150.0, 10.0, 30.0, math.pi / 2, 0.0), abs=1e-12)
    assert length == math.inf


def test_path_points_of_a_waypoint_path_are_the_polyline_continued():
    p = Path(kind="waypoints", waypoints=WP)
    x, y, z = p.at_arc_length(np.array([0.0, 40.0, 100.0, 130.0, 275.0, 350.0, 400.0]))
    np.testing.assert_allclose(x, [0.0, 0.0, 0.0, 30.0, 100.0, 100.0, 100.0], atol=1e-12)
    np.testing.assert_allclose(y, [0.0, 40.0, 100.0, 100.0, 175.0, 250.0, 300.0], atol=1e-12)
    np.testing.assert_allclose(z, [0.0, 4.0, 10.0, 16.0, 30.0, 30.0, 30.0], atol=1e-12)  # last depth beyond
    # a missing depth is the path's z0
    q = Path(kind="waypoints", waypoints=[[0.0, 0.0], [10.0, 0.0, 4.0]], z0=2.0)
    assert q.waypoint_array()[:, 2].tolist() == [2.0, 4.0]


def test_switching_happens_when_less_than_the_radius_is_left():
    g = _row()
    at = 100.0 - R_SWITCH  # L - x_e == R exactly (both exact in binary)
    assert next_segment(g, 0, np.nextafter(at, -np.inf), 100.0) == 0
    assert next_segment(g, 0, at, 100.0) == 0  # not at equality: the rule is strict
    assert next_segment(g, 0, np.nextafter(at, np.inf), 100.0) == 1
    assert next_segment(g, 1, 99.0, 100.0) == 2
    assert next_segment(g, 2, 146.0, 150.0) == 3  # onto the extension past the last waypoint...
    assert next_segment(g, 3, 1e9, math.inf) == 3  # ...which it never leaves
    # the radius is the row's: with 20 m, 81 m along a 100 m segment switches
    assert next_segment(_row(switch_radius=20.0), 0, 81.0, 100.0) == 1
    assert next_segment(_row(switch_radius=20.0), 0, 80.0, 100.0) == 0


def test_track_path_walks_the_segments_with_continuous_progress():
    g = _row()
    gs = np.zeros(N_GSTATE)
    track_path(g, gs, 0.0, 94.9, 0.0)
    assert gs[GSTATE.segment] == 0 and gs[GSTATE.along] == pytest.approx(94.9, abs=1e-12)
    assert gs[GSTATE.z_path] == pytest.approx(9.49, abs=1e-12)
    track_path(g, gs, 0.0, 95.0, 0.0)  # exactly the switching radius left: stays
    assert gs[GSTATE.segment] == 0
    track_path(g, gs, 0.0, 95.25, 0.0)  # less left: this sample still reports segment 0, then switches
    assert gs[GSTATE.segment] == 1 and gs[GSTATE.along] == pytest.approx(95.25, abs=1e-12)
    assert gs[GSTATE.along_base] == pytest.approx(100.0, abs=1e-12)
    track_path(g, gs, 0.0, 95.5, 0.0)  # now on segment 1 (north from (0, 100)): 4.5 m to port of it
    assert gs[GSTATE.along] == pytest.approx(100.0, abs=1e-12) and gs[GSTATE.cross] == pytest.approx(-4.5)
    assert gs[GSTATE.gamma] == pytest.approx(0.0, abs=1e-15) and gs[GSTATE.z_path] == pytest.approx(10.0)
    for x, seg in ((50.0, 1), (94.0, 1), (96.0, 2)):
        track_path(g, gs, x, 100.0, 0.0)
        assert gs[GSTATE.segment] == seg
    track_path(g, gs, 100.0, 180.0, 0.0)
    assert gs[GSTATE.along] == pytest.approx(200.0 + 80.0, abs=1e-12) and gs[GSTATE.z_path] == pytest.approx(30.0)
    track_path(g, gs, 100.0, 248.0, 0.0)  # 2 m before the last waypoint: switches onto the extension
    assert gs[GSTATE.segment] == 3
    track_path(g, gs, 97.0, 900.0, 0.0)  # far beyond it: the last bearing (east), the last depth, 3 m south
    assert gs[GSTATE.segment] == 3 and gs[GSTATE.along] == pytest.approx(350.0 + 650.0, abs=1e-9)
    assert gs[GSTATE.cross] == pytest.approx(3.0, abs=1e-12) and gs[GSTATE.z_path] == 30.0  # south: starboard


# --- bad input --------------------------------------------------------------------------------------------------------


BAD_WAYPOINTS = {
    "one": ([[0.0, 0.0]], "at least two"),
    "none": ([], "at least two"),
    "repeated": ([[0.0, 0.0], [10.0, 5.0], [10.0, 5.0, 3.0]], "repeats waypoint 1"),
    "too many": ([[float(i), 0.0] for i in range(MAX_WAYPOINTS + 1)], f"at most {MAX_WAYPOINTS}"),
    "nan": ([[0.0, 0.0], [math.nan, 1.0]], "nan"),
    "inf": ([[0.0, 0.0], [1.0, math.inf]], "inf"),
    "four numbers": ([[0.0, 0.0], [1.0, 2.0, 3.0, 4.0]], "[x, y] or [x, y, z]"),
    "one number": ([[0.0], [1.0, 1.0]], "[x, y] or [x, y, z]"),
}


@pytest.mark.parametrize("case", list(BAD_WAYPOINTS))
def test_bad_waypoints_name_the_field(case):
    wps, words = BAD_WAYPOINTS[case]
    with pytest.raises(ConfigError) as info:
        Path(kind="waypoints", waypoints=wps)
    msg = str(info.value)
    assert msg.startswith("waypoints") and words in msg and "\n" not in msg, msg
    # and inside a scenario the field's full name
    with pytest.raises(ConfigError) as info:
        scenario_from_dict(_scenario({"kind": "waypoints", "waypoints": wps}, {"mode": "los"}, 10.0))
    assert str(info.value).startswith("reference.path.waypoints"), str(info.value)


def test_the_bad_waypoint_lists_are_one_change_from_good_ones():
    Path(kind="waypoints", waypoints=[[0.0, 0.0], [1.0, 0.0]])
    Path(kind="waypoints", waypoints=[[0.0, 0.0], [10.0, 5.0], [10.0, 5.5, 3.0]])
    Path(kind="waypoints", waypoints=[[float(i), 0.0] for i in range(MAX_WAYPOINTS)])
    Path(kind="waypoints", waypoints=[[0.0, 0.0], [1.0, 2.0, 3.0]])
    with pytest.raises(ConfigError, match="waypoints"):
        Path(kind="line", waypoints=[[0.0, 0.0], [1.0, 0.0]])  # only the waypoint kind takes them


def test_switch_radius_must_be_shorter_than_the_shortest_segment():
    path = {"kind": "waypoints", "waypoints": WP}  # shortest segment 100 m
    with pytest.raises(ConfigError) as info:
        scenario_from_dict(_scenario(path, {"mode": "los", "switch_radius": 100.0}, 10.0))
    msg = str(info.value)
    assert msg.startswith("guidance.switch_radius") and "100" in msg
    scenario_from_dict(_scenario(path, {"mode": "los", "switch_radius": 99.5}, 10.0))  # just shorter: fine


SHIPPED_WP = "waypoints = [[0, 0, 0], [-20, 200, 10],"
BAD_FILES = {
    "four numbers": ("waypoints = [[0, 0, 0], [-20, 200, 10, 5],", "error: reference.path.waypoints: "),
    "repeated": ("waypoints = [[0, 0, 0], [0, 0, 10],", "error: reference.path.waypoints: "),
    "text": ('waypoints = [[0, 0, 0], [-20, "north", 10],', "error: reference.path.waypoints"),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_malformed_waypoint_file_exits_2_with_one_line(cli, tmp_path, case):
    replacement, start = BAD_FILES[case]
    text = resources.files("auvtrack.scenarios").joinpath("remus100", "alos_waypoints.toml").read_text()
    assert SHIPPED_WP in text
    src = tmp_path / "bad.toml"
    src.write_text(text.replace(SHIPPED_WP, replacement))
    out = tmp_path / "out"
    code, stdout, err = cli("run", src, "--out", out)
    assert code == 2, (stdout, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(start), err
    assert "Traceback" not in err + stdout
    assert not out.exists() and not any(cli.cwd.iterdir())


GUIDANCE_BAD = [
    # (overrides, scenario, field the message starts with)
    (["guidance.vertical=los", "guidance.mode=pursuit"], "remus100/alos_waypoints", "guidance.vertical"),
    (["guidance.vertical=path"], "remus100/depth_heading", "guidance.vertical"),  # no path
    (["guidance.vertical=los"], "remus100/depth_heading", "guidance.vertical"),
    (["guidance.vertical=los"], "remus100/alos_waypoints", "loops"),  # the depth loop is active
    (["guidance.vertical_lookahead=-1"], "remus100/alos_waypoints", "guidance.vertical_lookahead"),
    (["guidance.switch_radius=-1"], "remus100/alos_waypoints", "guidance.switch_radius"),
    (["guidance.switch_radius=0"], "remus100/alos_waypoints", "guidance.switch_radius"),
]


@pytest.mark.parametrize(("overrides", "name", "field"), GUIDANCE_BAD)
def test_bad_guidance_section_names_the_field(overrides, name, field):
    with pytest.raises(ConfigError) as info:
        load_scenario(name, overrides)
    assert str(info.value).startswith(f"{field}: "), str(info.value)


def test_the_guidance_section_checks_pass_once_the_field_is_fixed():
    pitch_loop_only = ['loops=["speed", "pitch", "heading"]', 'compared_loops=["heading"]']
    sc = load_scenario("remus100/alos_waypoints", ["guidance.vertical=los", "guidance.mode=ilos", *pitch_loop_only])
    assert sc.guidance.vertical == "los" and "depth" not in sc.loops
    load_scenario("remus100/alos_waypoints", ["guidance.vertical_lookahead=1", "guidance.switch_radius=1"])
    load_scenario("remus100/depth_heading", ["guidance.vertical=profile"])


# --- closed loop on REMUS 100 ----------------------------------------------------------------------------------------

U, VC, DELTA = 1.5, 0.3, 20.0  # speed [m/s], current toward east [m/s], lookahead [m]
TS = 0.02
CURRENT_DIR = math.pi / 2
LEGS = [[0.0, 0.0], [300.0, 0.0], [500.0, 200.0], [1000.0, 200.0]]  # north 300 m, north-east 283 m, north 500 m


def _scenario(path: dict, guidance: dict, duration: float, initial: dict | None = None) -> dict:
    return {
        "name": "waypoints", "controllers_from": "remus100/controllers", "compare": ["PIDfossen"],
        "loops": ["speed", "depth", "pitch", "heading"], "metric": "cross_track", "vehicle": {"preset": "remus100"},
        "simulation": {"duration": duration, "sample_time": TS}, "initial": {"z": 10.0, "u": U, **(initial or {})},
        "reference": {"speed": {"kind": "constant", "value": U}, "depth": {"kind": "constant", "value": 10.0},
                      "path": {"speed": U, **path}},
        "guidance": {"lookahead": DELTA, **guidance},
        "disturbance": {"current": {"speed": VC, "direction_deg": math.degrees(CURRENT_DIR)}},
    }  # fmt: skip


def _run(data: dict):
    sc = scenario_from_dict(data)
    (spec,) = scenario_runs(sc, ["PIDfossen"])
    res = run_batch_specs([spec], sc.simulation)[0]
    assert not res.diverged
    return res


def _crab_theory(bearing: float, speed: float = U, current: float = VC) -> tuple[float, float]:
    """Steady crab angle beta and flow speed u_r holding a straight course ``bearing`` in the current.

    In steady straight flight the flow is along the body axis (v_r = 0): the ground velocity is u_r along the
    heading psi = bearing - beta plus the current. No drift off the course: u_r sin(beta) = V_c sin(theta_c -
    bearing); the speed loop holds the surge through the water, u_r = U.
    """
    return math.asin(current * math.sin(CURRENT_DIR - bearing) / speed), speed


def _crab_over_ground(bearing: float, speed: float = U, current: float = VC) -> float:
    """The crab angle a speed loop on the surge over ground would give: u = u_r + V_c cos(theta_c - psi) = U."""
    rel = CURRENT_DIR - bearing
    across = current * math.sin(rel)
    u_r = brentq(lambda ur: ur - (speed - current * math.cos(rel + math.asin(across / ur))), abs(across) + 1e-9, 5.0)
    return math.asin(across / u_r)


def _segments(wps):
    pts = np.asarray(wps, dtype=float)
    d = np.diff(pts, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    return pts, np.arctan2(d[:, 1], d[:, 0]), lengths, np.concatenate([[0.0], np.cumsum(lengths)])


def _replay(wps, x, y, radius):
    """The segment bookkeeping re-done in numpy on a recorded trajectory: (along, cross, active segment).

    Each sample: errors on the active segment (the last one extended beyond its end), then switch when
    L - x_e < radius; the along-track progress is the length of the segments left plus x_e.
    """
    pts, chi, lengths, cum = _segments(wps)
    n_seg = len(lengths)
    k = 0
    along, cross, active = (np.empty(x.size) for _ in range(3))
    for i in range(x.size):
        if k < n_seg:
            o, c, s = pts[k], math.cos(chi[k]), math.sin(chi[k])
        else:
            o, c, s = pts[-1], math.cos(chi[-1]), math.sin(chi[-1])
        x_e = (x[i] - o[0]) * c + (y[i] - o[1]) * s
        cross[i] = -(x[i] - o[0]) * s + (y[i] - o[1]) * c
        along[i] = cum[min(k, n_seg)] + x_e
        active[i] = k
        if k < n_seg and lengths[k] - x_e < radius:
            k += 1
    return along, cross, active


@pytest.fixture(scope="module")
def waypoint_runs():
    data = {mode: _scenario({"kind": "waypoints", "waypoints": LEGS}, {"mode": mode}, 720.0)
            for mode in ("los", "ilos", "alos")}  # fmt: skip
    return {mode: _run(d) for mode, d in data.items()}


@pytest.mark.parametrize("mode", ["los", "ilos", "alos"])
def test_recorded_progress_follows_the_switching_rule_through_every_waypoint(waypoint_runs, mode):
    r = waypoint_runs[mode]
    along, cross, active = _replay(LEGS, r["x"], r["y"], Guidance().switch_radius)
    # the kernel's along- and cross-track errors are the replay's (rounding of ~1e3 m sums: 1e-9 m is generous)
    np.testing.assert_allclose(r["along_track"], along, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r["cross_track"], cross, rtol=0, atol=1e-9)
    # every segment became active in turn and the run ends beyond the last waypoint, on its extension
    assert list(np.unique(active)) == list(range(len(LEGS)))
    assert np.all(np.diff(active) >= 0)
    assert r["along_track"][-1] > _segments(LEGS)[3][-1]


@pytest.mark.parametrize("mode", ["ilos", "alos"])
def test_ilos_and_alos_progress_monotonically_and_remove_the_cross_track_offset(waypoint_runs, mode):
    """Late in every segment the cross-track error is a small fraction of the offset plain LOS leaves.

    Plain LOS in the cross current settles at e = Delta tan(beta) (beta the segment's crab angle). Linearised
    about the path, ALOS gives e'' + (U / Delta) e' + U gamma e = 0 and ILOS e'' + (U / Delta) e' + U sigma /
    Delta^2 e = 0: near-critically damped with a time constant of about 2 Delta / U = 27 s for the default gains
    (gamma = 0.001 1/s, sigma = 0.5). The window starts 0.6 L / U >= 110 s (4 time constants) after a turn, when
    a transient of the size of the LOS offset has decayed to (1 + 4) e^-4 = 9 % of it: the bound is 10 %.
    """
    r = waypoint_runs[mode]
    along, e = r["along_track"], r["cross_track"]
    # monotonic progress up to rounding (1e-9 m: far above the 1e-13 m of a ~1e3 m sum, far below the 0.02 m
    # the vehicle moves per sample); a large cross-track error at a switch could step it back (see the LOS run)
    assert np.min(np.diff(along)) > -1e-9
    _, chi, lengths, cum = _segments(LEGS)
    for k in range(len(lengths)):
        beta, _ = _crab_theory(chi[k])
        window = (along > cum[k] + 0.6 * lengths[k]) & (along < cum[k + 1] - 2 * R_SWITCH)
        assert window.sum() * TS > 60.0
        assert np.max(np.abs(e[window])) < 0.1 * DELTA * math.tan(abs(beta)), k


def test_plain_los_keeps_the_offset_the_others_remove(waypoint_runs):
    """The bound above means something: LOS on the final segment sits at Delta tan(beta) (2 % as on a line)."""
    r = waypoint_runs["los"]
    _, chi, lengths, cum = _segments(LEGS)
    beta, _ = _crab_theory(chi[-1])
    window = (r["along_track"] > cum[-2] + 0.6 * lengths[-1]) & (r["along_track"] < cum[-1] - 2 * R_SWITCH)
    assert r["cross_track"][window].mean() == pytest.approx(DELTA * math.tan(beta), rel=0.02)
    # and its progress steps back where it switches off-track onto a segment turning away from its offset: by
    # R (1 - cos dchi) + e sin dchi (the vehicle at (L - R, e) seen from the new segment, dchi = -45 deg), give or
    # take one sample's travel (U + V_c) TS = 0.036 m
    step = np.diff(r["along_track"])
    i = int(np.argmin(step))
    dchi = chi[2] - chi[1]
    predicted = R_SWITCH * (1.0 - math.cos(dchi)) + r["cross_track"][i] * math.sin(dchi)
    assert predicted < -0.5 and step[i] == pytest.approx(predicted, abs=(U + VC) * TS)


def test_crab_angle_and_its_alos_estimate_match_the_cross_current_theory():
    """A straight 30 deg segment in the eastward current (across and along it): crab and crab_hat vs theory.

    ALOS steers psi_d = gamma - beta_hat - atan(e / Delta); once e and the heading error e_h settle near zero the
    course equals the heading plus the crab angle only if beta_hat = beta. The tolerance is a tenth of the gap
    between the theory (the speed loop holds u_r = U through the water) and the crab angle of a loop holding the
    surge over ground at U, so the test resolves which speed the loop holds; the slow settling left after 450 s is
    well inside it.
    """
    bearing = math.radians(30.0)
    beta, u_r = _crab_theory(bearing)
    tol = 0.1 * abs(beta - _crab_over_ground(bearing))
    assert tol > 1e-3  # 0.07 deg: a sharp test (beta = 10.7 deg)
    end = [1200.0 * math.cos(bearing), 1200.0 * math.sin(bearing)]
    r = _run(_scenario({"kind": "waypoints", "waypoints": [[0.0, 0.0], end]}, {"mode": "alos"}, 600.0,
                       initial={"psi_deg": 30.0}))  # fmt: skip
    t = r.time
    late = t > 450.0
    np.testing.assert_allclose(r["crab"][late], beta, rtol=0, atol=tol)
    np.testing.assert_allclose(r["crab_hat"][late], beta, rtol=0, atol=tol)
    assert np.max(np.abs(r["cross_track"][late])) < 0.01 * DELTA * math.tan(beta)
    # the estimate converged to it from zero (it is not the crab angle by construction)
    assert r["crab_hat"][0] == 0.0 and abs(r["crab_hat"][t < 20.0][-1] - beta) > 10 * tol
    # the heading crabs into the current: psi = bearing - beta (the course stays on the bearing)
    np.testing.assert_allclose(r["psi"][late], bearing - beta, rtol=0, atol=tol)
    # over ground it makes u_r cos(beta) along the course plus the current's along-track part
    progress = np.gradient(r["along_track"], t)[late].mean()
    assert progress == pytest.approx(u_r * math.cos(beta) + VC * math.cos(CURRENT_DIR - bearing), abs=2e-3)
