"""LoopController: one loop's compiled law stepped by hand equals what the kernel did, with explicit state."""

from __future__ import annotations

import numpy as np
import pytest

import auvtrack
from auvtrack.control import DFFLSpec, LoopController, PIDSpec
from auvtrack.errors import ConfigError
from auvtrack.scenarios import load_scenario

IDEAL = {"actuators": {}, "simulation.duration": 60.0}  # applied = saturated command: the recorded tau_u is the command


@pytest.mark.parametrize("family", ["PID", "FAPID", "FLC"])
def test_stepping_by_hand_reproduces_the_kernels_commands(family):
    sc = load_scenario("paper/speed", IDEAL)
    r = auvtrack.simulate(sc, family)
    spec = sc.autopilot(family).speed
    ctl = LoopController.build(spec, "speed", actuators=sc.actuators, trim=float(r["tau_u"][0]))
    state = ctl.init()
    commands = []
    for e, y in zip(r["e_speed"], r["u"], strict=True):
        u, state = ctl.step(state, e, y, sc.simulation.sample_time)
        commands.append(u)
    np.testing.assert_array_equal(np.array(commands), r["tau_u"])  # the same compiled law, bit for bit
    assert np.ptp(r["tau_u"]) > 100.0  # a real transient (the step at 50 s), not a constant


def test_step_returns_a_new_state_and_integrates_by_hand_values():
    ctl = LoopController.build(PIDSpec(kp=2.0, ki=3.0, kd=0.0), "speed")
    s0 = ctl.init()
    u1, s1 = ctl.step(s0, 1.0, 0.0, 0.1)
    assert np.all(s0 == 0.0)  # the state given is not modified
    assert u1 == pytest.approx(2.0)  # kp e, the integrator still at its initial 0
    u2, _ = ctl.step(s1, 1.0, 0.0, 0.1)
    assert u2 == pytest.approx(2.0 + 0.1 * 3.0)  # I += Ts ki e
    u_again, _ = ctl.step(s1, 1.0, 0.0, 0.1)
    assert u_again == u2  # same state in, same command out


def test_dffl_and_unknown_loops_are_refused():
    with pytest.raises(ConfigError, match="DFFL"):
        LoopController.build(DFFLSpec(k1=1.5), "speed")
    with pytest.raises(ConfigError, match="loop"):
        LoopController.build(PIDSpec(kp=1.0), "roll")
