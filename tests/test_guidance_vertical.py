"""3-D line-of-sight guidance with a known answer: a level line in a downward current (REMUS 100).

To hold its depth while the water sinks at w_c, the vehicle must climb through the water: it flies nose up at a
steady pitch theta_ss. The 3-D LOS law theta_d = pi_v + atan(z_e / Delta_v) (level path: pi_v = 0) can only give
that pitch with a vertical-track error, so it settles where atan(z_e / Delta_v) = theta_ss: the offset
z_e = Delta_v tan(theta_ss) below the path (the pitch loop has an integral, so theta = theta_d in steady state).
The flow over the body is then at the climb angle asin(w_c / V_r) plus the small angle of attack the stern plane's
trim needs, so theta_ss lies a little above atan(w_c / U). ILOS and ALOS remove the offset.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.errors import ConfigError
from auvtrack.scenarios.loader import scenario_from_dict
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.runner import run_batch_specs

U, WC, DELTA_V = 1.5, 0.1, 20.0


def _data(mode: str, **guidance) -> dict:
    return {
        "name": "level", "controllers_from": "remus100/controllers", "compare": ["PIDfossen"],
        "loops": ["speed", "pitch", "heading"], "metric": "tracking_3d", "vehicle": {"preset": "remus100"},
        "simulation": {"duration": 400.0, "sample_time": 0.02}, "initial": {"z": 20.0, "u": U},
        "reference": {"speed": {"kind": "constant", "value": U},
                      "path": {"kind": "line", "z0": 20.0, "speed": U}},
        "guidance": {"mode": mode, "lookahead": 20.0, "vertical": "los", "vertical_lookahead": DELTA_V,
                     "alos_gain": 0.002, **guidance},
        "disturbance": {"current": {"vertical": WC}},
    }  # fmt: skip


def _run(data: dict):
    sc = scenario_from_dict(data)
    (spec,) = scenario_runs(sc, ["PIDfossen"])
    return run_batch_specs([spec], sc.simulation)[0]


@pytest.fixture(scope="module")
def runs():
    return {mode: _run(_data(mode)) for mode in ("los", "ilos", "alos")}


def test_vertical_los_leaves_the_offset_of_its_fixed_point(runs):
    r = runs["los"]
    late = r.time > 300.0
    ze = r["vertical_track"][late]
    theta = r["theta"][late].mean()
    assert np.ptp(ze) < 1e-3  # settled
    # the law's fixed point with the pitch loop's integral: z_e = Delta_v tan(theta_ss)
    assert ze.mean() == pytest.approx(DELTA_V * math.tan(theta), rel=1e-4)
    # nose up, at the climb angle through the sinking water plus a small angle of attack (< 1 deg)
    climb = math.atan(WC / U)
    assert climb < theta < climb + math.radians(1.0)
    assert ze.mean() > 1.0  # below the path: a real offset (1.46 m here)
    # the depth reference recorded is the path's depth, and the scored depth error is the offset
    assert np.allclose(r["z_ref"][late], 20.0) and np.allclose(r["e_depth"][late], -ze)


@pytest.mark.parametrize("mode", ["ilos", "alos"])
def test_vertical_ilos_and_alos_remove_the_offset(runs, mode):
    late = runs[mode].time > 300.0
    offset = runs["los"]["vertical_track"][late].mean()
    assert np.max(np.abs(runs[mode]["vertical_track"][late])) < 0.01 * offset


def test_vertical_los_follows_a_glide_slope():
    # a descending line (grade 0.05: 2.9 deg) in still water: pi_v = -atan(0.05), the pitch follows it nose down
    r = _run({**_data("ilos"), "disturbance": {}, "reference": {
        "speed": {"kind": "constant", "value": U},
        "path": {"kind": "line", "z0": 20.0, "grade": 0.05, "speed": U}}})  # fmt: skip
    late = r.time > 300.0
    assert np.max(np.abs(r["vertical_track"][late])) < 0.05
    assert np.degrees(r["theta"][late]).mean() == pytest.approx(-math.degrees(math.atan(0.05)), abs=0.5)
    # depth gained per metre of path
    dz = np.diff(r["z"][late]) / np.diff(r["along_track"][late])
    assert np.median(dz) == pytest.approx(0.05, rel=0.02)


def test_vertical_guidance_bad_input():
    with pytest.raises(ConfigError, match=r"guidance\.vertical"):
        scenario_from_dict({**_data("los"), "guidance": {"mode": "pursuit", "vertical": "los"}})
    with pytest.raises(ConfigError, match=r"^loops"):
        scenario_from_dict({**_data("los"), "loops": ["speed", "depth", "pitch", "heading"]})
    with pytest.raises(ConfigError, match=r"guidance\.vertical"):
        data = _data("los")
        data["reference"] = {"speed": {"kind": "constant", "value": U}}
        data["metric"], data["guidance"] = "speed", {"vertical": "path"}  # the path's depth, but no path
        scenario_from_dict(data)
    with pytest.raises(ConfigError, match=r"guidance\.vertical_lookahead"):
        scenario_from_dict(_data("los", vertical_lookahead=-1.0))
