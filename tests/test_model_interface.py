"""The vehicle-model interface: terms, derived linearisation and DFFL inverse, and a second model in the kernel.

The paper's 5-DOF model is written once as Fossen's terms (``auvtrack.model.paper5dof``). Checked here against
independent references: a hand-derived Jacobian (the equations of paper-notes section 1 differentiated by hand,
kept below as a test reference only), the terms composed in numpy, the inverse property of the DFFL input, and
the 3-DOF horizontal model against the 5-DOF model held in the horizontal plane, through the same kernel.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from auvtrack.errors import ConfigError
from auvtrack.model import derivatives, linearize, paper_auv
from auvtrack.model.autodiff import as_python
from auvtrack.model.registry import HORIZONTAL_3DOF, MODEL_PAPER5, PAPER_5DOF, input_for_acceleration, vehicle_model

RNG = np.random.default_rng(7)


def hand_jacobian(params, x):
    """A (10x10), B (10x3) of the 5-DOF model, differentiated by hand (the first version's linearize)."""
    _, _, _, th, ps, u, v, w, q, r = x
    inertia = params.inertia()
    m11, m22, m33, m55, m66 = (inertia[k] for k in ("m11", "m22", "m33", "m55", "m66"))
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    dd11 = -params.X_u - 2 * params.X_uu * abs(u)
    dd22 = -params.Y_v - 2 * params.Y_vv * abs(v)
    dd33 = -params.Z_w - 2 * params.Z_ww * abs(w)
    dd55 = -params.M_q - 2 * params.M_qq * abs(q)
    dd66 = -params.N_r - 2 * params.N_rr * abs(r)
    k = params.restoring
    A = np.zeros((10, 10))
    A[0, 3] = -u * cp * st + w * cp * ct
    A[0, 4] = -u * sp * ct - v * cp - w * sp * st
    A[0, 5], A[0, 6], A[0, 7] = cp * ct, -sp, cp * st
    A[1, 3] = -u * sp * st + w * sp * ct
    A[1, 4] = u * cp * ct - v * sp + w * cp * st
    A[1, 5], A[1, 6], A[1, 7] = sp * ct, cp, sp * st
    A[2, 3] = -u * ct - w * st
    A[2, 5], A[2, 7] = -st, ct
    A[3, 8] = 1.0
    A[4, 3] = r * st / ct**2
    A[4, 9] = 1.0 / ct
    A[5, 5] = -dd11 / m11
    A[5, 6], A[5, 9] = m22 * r / m11, m22 * v / m11
    A[5, 7], A[5, 8] = -m33 * q / m11, -m33 * w / m11
    A[6, 5], A[6, 9], A[6, 6] = -m11 * r / m22, -m11 * u / m22, -dd22 / m22
    A[7, 5], A[7, 8], A[7, 7] = m11 * q / m33, m11 * u / m33, -dd33 / m33
    A[8, 5], A[8, 7] = (m33 - m11) * w / m55, (m33 - m11) * u / m55
    A[8, 8], A[8, 3] = -dd55 / m55, -k * ct / m55
    A[9, 5], A[9, 6], A[9, 9] = (m11 - m22) * v / m66, (m11 - m22) * u / m66, -dd66 / m66
    B = np.zeros((10, 3))
    B[5, 0], B[8, 1], B[9, 2] = 1.0 / m11, 1.0 / m55, 1.0 / m66
    return A, B


def random_state(n=10):
    s = RNG.uniform(-1.0, 1.0, n)
    if n == 10:
        s[3] *= 0.6  # pitch well away from 90 deg
    return s


@pytest.mark.parametrize("trial", range(5))
def test_derived_jacobian_equals_the_hand_derivation(trial):
    params = paper_auv()
    x = random_state()
    if trial == 0:
        x[5:] = 0.0  # at rest: the |nu| nu kinks
    A, B = linearize(params, x, np.array([100.0, -10.0, 5.0]))
    Ah, Bh = hand_jacobian(params, x)
    assert_allclose(A, Ah, rtol=1e-13, atol=1e-15)
    assert_allclose(B, Bh, rtol=1e-13, atol=1e-15)


def test_rhs_is_the_composition_of_the_terms():
    """x' = J(eta) nu and M nu' = B tau - C(nu) nu - D(nu) nu - g(eta), the terms evaluated one by one."""
    params = paper_auv()
    p = params.pack()
    for _ in range(20):
        x = random_state()
        tau = RNG.uniform(-300.0, 300.0, 3)
        t = PAPER_5DOF.terms(p, x)
        m = np.diag(PAPER_5DOF.mass_matrix(p))
        b_tau = np.array([tau[0], 0.0, 0.0, tau[1], tau[2]])
        nu_dot = (b_tau - t["coriolis"] - t["damping"] - t["restoring"]) / m
        f = derivatives(x, tau, params)
        assert_allclose(f[:5], t["kinematics"], rtol=1e-14, atol=1e-15)
        assert_allclose(f[5:], nu_dot, rtol=1e-12, atol=1e-14)
        # the restoring term is GM_L B sin(theta) in pitch only, the damping opposes every velocity
        assert t["restoring"][3] == pytest.approx(params.restoring * math.sin(x[3]))
        assert np.all(t["damping"] * x[5:] >= 0.0)


@pytest.mark.parametrize("k, row", [(0, 5), (1, 8), (2, 9)])
def test_dffl_inverse_gives_the_requested_acceleration(k, row):
    """The DFFL input of the model, applied to the same model, produces exactly the wanted acceleration."""
    params = paper_auv()
    p = params.pack()
    inverse = as_python(input_for_acceleration)
    for _ in range(10):
        x = random_state()
        want = float(RNG.uniform(-0.5, 0.5))
        tau = np.zeros(3)
        tau[k] = inverse(MODEL_PAPER5, x, p, k, want)
        assert derivatives(x, tau, params)[row] == pytest.approx(want, rel=1e-12, abs=1e-12)


def _horizontal_runs(scenario):
    """The same run with the 5-DOF and the 3-DOF model: depth and pitch loops off, in the horizontal plane."""
    from auvtrack.control.spec import OffSpec
    from auvtrack.scenarios import load_scenario, scenario_runs

    sc = load_scenario(scenario, {"simulation.duration": 60.0})
    spec = scenario_runs(sc, ["PID"], check_stability=False)[0]
    autopilot = spec.autopilot.model_copy(update={"depth": OffSpec(), "pitch": OffSpec()})
    five = dataclasses.replace(spec, autopilot=autopilot, start="cold")
    keep = [PAPER_5DOF.state_names.index(n) for n in HORIZONTAL_3DOF.state_names]
    three = dataclasses.replace(five, vehicle_model=HORIZONTAL_3DOF, x0=np.asarray(five.x0)[keep])
    return sc, five, three, keep


@pytest.mark.parametrize("scenario", ["paper/horizontal", "paper/waves"])
def test_three_dof_model_runs_through_the_same_kernel_as_the_five_dof_model(scenario):
    from auvtrack.sim.runner import run_batch_specs

    sc, five, three, keep = _horizontal_runs(scenario)
    r5, r3 = run_batch_specs([five], sc.simulation)[0], run_batch_specs([three], sc.simulation)[0]
    assert r3.states.shape == (r5.states.shape[0], 6)
    assert r3.state_names == ("x", "y", "psi", "u", "v", "r")
    # the 5-DOF vehicle never leaves the horizontal plane here, so both models integrate the same equations
    assert_array_equal(r5.states[:, [2, 3, 7, 8]], 0.0)
    assert_array_equal(r3.states, r5.states[:, keep])
    assert_array_equal(r3.signals, r5.signals)
    assert r3["x"][-1] > 40.0 and np.ptp(r3["psi"]) > 0.05  # it goes somewhere and turns
    for key in ("rms_e_speed", "rms_e_heading", "rms_position_error"):
        assert r3.summary[key] == r5.summary[key]


def test_a_batch_has_one_vehicle_model():
    from auvtrack.sim.runner import pack_runs

    _, five, three, _ = _horizontal_runs("paper/horizontal")
    with pytest.raises(ConfigError, match=r"vehicle\.model"):
        pack_runs([five, three])


def test_three_dof_linearisation_is_the_horizontal_block_of_the_five_dof_one():
    params = paper_auv()
    x5 = np.zeros(10)
    x5[[0, 1, 4, 5, 6, 9]] = [1.0, 2.0, 0.3, 1.4, -0.2, 0.05]
    keep = [0, 1, 4, 5, 6, 9]
    A5, B5 = linearize(params, x5)
    A3, B3 = linearize(params, x5[keep], model="horizontal3dof")
    assert_allclose(A3, A5[np.ix_(keep, keep)], rtol=1e-14, atol=1e-15)
    assert_allclose(B3, B5[keep], rtol=1e-14, atol=1e-15)


def test_unknown_vehicle_model_is_named():
    with pytest.raises(ConfigError, match=r"vehicle\.model"):
        vehicle_model("remus")


@pytest.mark.parametrize("speed", [0.0, 1.5, -0.8])
def test_channel_plants_of_the_certificate_come_from_the_terms(speed):
    """m, d, k of the surge, pitch and yaw channels at cruise: the hand values of paper-notes section 1."""
    params = paper_auv()
    state = np.zeros(10)
    state[5] = speed
    inertia = params.inertia()
    surge = PAPER_5DOF.channel_plant(params.pack(), state, 0)
    pitch = PAPER_5DOF.channel_plant(params.pack(), state, 1)
    yaw = PAPER_5DOF.channel_plant(params.pack(), state, 2)
    assert surge == pytest.approx({"m": inertia["m11"], "d": -params.X_u - 2 * params.X_uu * abs(speed), "k": 0.0})
    assert pitch == pytest.approx({"m": inertia["m55"], "d": -params.M_q, "k": params.restoring})
    assert yaw == pytest.approx({"m": inertia["m66"], "d": -params.N_r, "k": 0.0})


def test_a_scenario_file_chooses_the_vehicle_model():
    """``vehicle.model = "horizontal3dof"``: the paper's surface experiment in 6 states, the same answer."""
    from auvtrack.scenarios import load_scenario, scenario_runs
    from auvtrack.sim.runner import run_batch_specs

    over = {"simulation.duration": 60.0}
    sc5 = load_scenario("paper/horizontal", over)
    sc3 = load_scenario("paper/horizontal", {**over, "vehicle.model": "horizontal3dof"})
    r5 = run_batch_specs(scenario_runs(sc5), sc5.simulation)
    r3 = run_batch_specs(scenario_runs(sc3), sc3.simulation)
    for a, b in zip(r5, r3, strict=True):
        assert b.state_names == HORIZONTAL_3DOF.state_names
        assert_array_equal(b.states, a.states[:, [PAPER_5DOF.state_names.index(n) for n in b.state_names]])
        assert b.summary["rms_cross_track"] == a.summary["rms_cross_track"]


@pytest.mark.parametrize(
    "scenario, override, field",
    [("paper/depth", {}, "loops"), ("paper/horizontal", {"initial.z": 5.0}, r"initial\.z")],
)
def test_the_horizontal_model_refuses_what_it_cannot_simulate(scenario, override, field):
    from auvtrack.scenarios import load_scenario

    with pytest.raises(ConfigError, match=field):
        load_scenario(scenario, {"vehicle.model": "horizontal3dof", **override})
