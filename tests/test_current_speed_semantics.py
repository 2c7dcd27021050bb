"""In a current, ``initial.u`` and the speed reference are surge speeds through the water (issue 22).

The model's state is over ground; the speed through the water is computed here from the recorded state and the
configured (constant) current, ``u_w = u - u_c`` with ``u_c`` the first row of ``R(Theta)^T v_c`` written out
below, independently of the kernel's own helper. In still water nothing changes (tests/test_pinned_trajectories.py
and tests/test_c_reference.py pin those runs bit for bit).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.scenarios.loader import load_scenario
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.runner import run_batch_specs


def _current_surge(vn, ve, vd, phi, theta, psi):
    """First row of R(Theta)^T (zyx Euler angles) times the NED current [m/s]."""
    del phi  # the surge axis does not depend on roll
    return math.cos(psi) * math.cos(theta) * vn + math.sin(psi) * math.cos(theta) * ve - math.sin(theta) * vd


def _water_speed(result, current_ned):
    """Surge through the water at every recorded sample [m/s], from the recorded state."""
    phi = result["phi"] if "phi" in result.names else np.zeros_like(result["u"])
    angles = zip(phi, result["theta"], result["psi"], strict=True)
    uc = np.array([_current_surge(*current_ned, f, t, p) for f, t, p in angles])
    return result["u"] - uc


def _run(name, controller, overrides):
    scenario = load_scenario(name, overrides)
    (spec,) = scenario_runs(scenario, [controller])
    return scenario, run_batch_specs([spec], scenario.simulation)[0]


def test_remus_trimmed_start_is_initial_u_through_the_water_and_holds_it():
    """depth_heading in its 0.5 m/s current toward 030: starts at 1.5 m/s through the water and stays there.

    Before the fix the start was 1.5 m/s over ground, 1.07 m/s through the water.
    """
    scenario, r = _run("remus100/depth_heading", "PIDfossen", ["simulation.duration=150", "simulation.record_every=5"])
    cn = scenario.disturbance.current.ned()
    uw = _water_speed(r, cn)
    assert scenario.initial.u == 1.5
    assert abs(uw[0] - 1.5) < 1e-9
    # over ground the vehicle starts faster by the current's surge component (0.5 cos 30 deg)
    assert r["u"][0] == pytest.approx(1.5 + 0.5 * math.cos(math.radians(30.0)), abs=1e-9)
    # held until the references step at t = 200 s: the trim holds u (the current only pushes sway and heave)
    assert np.max(np.abs(uw - 1.5)) < 1e-3
    # the recorded speed error is the one through the water, the one the loop regulates
    np.testing.assert_allclose(r["e_speed"], r["u_ref"] - uw, rtol=0, atol=1e-12)


@pytest.mark.parametrize("controller", ["PIDfossen", "FAPID"])
def test_speed_loop_settles_to_the_reference_through_the_water(controller):
    """A speed step 1.5 -> 1.2 m/s in a 0.4 m/s current along the heading: u_w -> 1.2, u over ground -> 1.6."""
    overrides = [
        "simulation.duration=200",
        "simulation.record_every=5",
        "reference.speed.kind=steps",
        "reference.speed.times=[0.0, 20.0]",
        "reference.speed.values=[1.5, 1.2]",
        "reference.heading_deg.values=[0.0, 0.0]",  # no heading step: the current stays along the body axis
        "reference.depth.values=[10.0, 10.0]",
        "disturbance.current.speed=0.4",
        "disturbance.current.direction_deg=0.0",
    ]
    scenario, r = _run("remus100/depth_heading", controller, overrides)
    uw = _water_speed(r, scenario.disturbance.current.ned())
    late = r.time > 150.0
    assert np.max(np.abs(uw[late] - 1.2)) < 5e-3
    assert np.max(np.abs(r["u"][late] - 1.6)) < 5e-3  # over ground: the reference plus the current
    assert np.max(np.abs(r["e_speed"][late])) < 5e-3
    # before the step (t < 20 s) the trimmed start holds 1.5 through the water
    early = r.time < 19.0
    assert np.max(np.abs(uw[early] - 1.5)) < 1e-3


def test_with_sensors_the_speed_loop_still_regulates_the_speed_through_the_water():
    """lawnmower_noisy (EKF in the loop) in its current: the late mean of u_w is the reference, not u over ground.

    The loop measures the EKF's surge estimate minus the current's surge component (a water-track speed sensor).
    The 0.3 m/s current toward 045 is about 45 deg off the first leg's heading: u_c is about 0.2 m/s.
    """
    scenario, r = _run("remus100/lawnmower_noisy", "PIDfossen", ["simulation.duration=200"])
    cn = scenario.disturbance.current.ned()
    assert np.hypot(cn[0], cn[1]) > 0.2  # the scenario has a current
    uw = _water_speed(r, cn)
    late = (r.time > 100.0) & (r.time < 200.0)
    gap = np.mean(r["u"][late] - uw[late])  # the current's surge component on this leg [m/s]
    assert gap > 0.1  # far from zero: ground and water speeds are distinguishable here
    assert abs(np.mean(uw[late]) - 1.5) < 0.02
    assert abs(np.mean(r["u"][late]) - 1.5) > 0.08
