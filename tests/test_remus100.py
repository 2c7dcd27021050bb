"""The REMUS 100 model against the published implementation, and its scenarios, manoeuvres and inputs.

The reference points (tests/data/remus100_pvs_reference.json) are PythonVehicleSimulator's ``remus100.dynamics``
(commit c717e07) evaluated once at random states and inputs; the file says how. Our model is a separate
transcription through the compiled kernel's right-hand side.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from auvtrack.control.spec import Autopilot, OpenSpec, RelaySpec
from auvtrack.disturbance.current import N_CURRENT, Current
from auvtrack.disturbance.waves import N_DIST
from auvtrack.errors import ConfigError
from auvtrack.model.actuators import FinActuatorConfig
from auvtrack.model.dynamics import derivatives
from auvtrack.model.linearize import linearize, trim_inputs, trim_point
from auvtrack.model.registry import MODEL_REMUS100, REMUS_100
from auvtrack.model.remus_params import COEFFICIENT_SETS, remus100
from auvtrack.scenarios import load_scenario
from auvtrack.sim.config import Simulation
from auvtrack.sim.kernel import _rhs
from auvtrack.sim.runner import RunSpec, run_batch_specs

DATA = json.loads((Path(__file__).parent / "data" / "remus100_pvs_reference.json").read_text())


def _derivative_in_current(state, inputs, p, speed, direction_deg):
    """The kernel's right-hand side (the one the closed loop integrates), with a current."""
    out = np.empty(12)
    beta = math.radians(direction_deg)
    _rhs(MODEL_REMUS100, 0.0, np.asarray(state, float), inputs[0], inputs[1], inputs[2], p, np.zeros(N_DIST), 0.0,
         speed * math.cos(beta), speed * math.sin(beta), 0.0, np.empty(12), out)  # fmt: skip
    return out


@pytest.mark.parametrize("point", DATA["points"], ids=lambda pt: pt["source"][:9])
def test_accelerations_equal_the_published_model(point):
    p = remus100().pack()
    state = np.concatenate([point["eta"], point["nu"]])
    inputs = (point["n_rpm"], point["delta_s"], point["delta_r"])
    ours = _derivative_in_current(state, inputs, p, point["current_speed"], point["current_direction_deg"])[6:]
    # the reference is nu[k+1] - nu[k] of one Euler step of 1 s: rounding of that subtraction is ~1e-16 |nu|
    np.testing.assert_allclose(ours, point["nu_dot"], rtol=1e-11, atol=1e-12)


def test_still_water_points_also_match_through_the_pure_derivatives():
    p = remus100()
    for point in (pt for pt in DATA["points"] if pt["current_speed"] == 0.0):
        state = np.concatenate([point["eta"], point["nu"]])
        ours = derivatives(state, [point["n_rpm"], point["delta_s"], point["delta_r"]], p, "remus100")
        np.testing.assert_allclose(ours[6:], point["nu_dot"], rtol=1e-11, atol=1e-12)


def test_kinematics_are_the_zyx_euler_transform():
    rng = np.random.default_rng(3)
    phi, theta, psi = rng.normal(0, 0.4, 3)
    nu = rng.normal(0, 1, 6)
    state = np.concatenate([[0, 0, 0, phi, theta, psi], nu])
    rate = derivatives(state, [0.0, 0.0, 0.0], remus100(), "remus100")[:6]

    def rot(axis, a):
        c, s = math.cos(a), math.sin(a)
        m = {"x": [[1, 0, 0], [0, c, -s], [0, s, c]], "y": [[c, 0, s], [0, 1, 0], [-s, 0, c]],
             "z": [[c, -s, 0], [s, c, 0], [0, 0, 1]]}[axis]  # fmt: skip
        return np.array(m)

    r = rot("z", psi) @ rot("y", theta) @ rot("x", phi)
    np.testing.assert_allclose(rate[:3], r @ nu[:3], rtol=1e-12, atol=1e-14)
    # Euler-angle rates: omega_body = [phi', 0, 0] + Rx^T [0, theta', 0] + Rx^T Ry^T [0, 0, psi']
    e = rate[3:]
    omega = np.array([e[0], 0, 0]) + rot("x", phi).T @ [0, e[1], 0] + rot("x", phi).T @ rot("y", theta).T @ [0, 0, e[2]]
    np.testing.assert_allclose(omega, nu[3:], rtol=1e-12, atol=1e-14)


def test_mass_is_the_published_spheroid():
    # m = 4/3 pi rho a b^2 with a = 0.8 m, b = 0.095 m (the published file's 31.03 kg before MSS's 1.0096 scaling)
    m = 4.0 / 3.0 * math.pi * 1026 * 0.8 * 0.095**2
    mm = REMUS_100.mass_matrix(remus100().pack())
    assert mm.shape == (6, 6)
    assert mm[0, 0] > m and mm[0, 0] < 1.2 * m  # rigid body plus surge added mass (k1 ~ 0.03)
    np.testing.assert_allclose(mm, mm.T, atol=1e-9)
    assert mm[0, 4] == pytest.approx(m * 0.02, rel=1e-9)  # the CG 2 cm below the CO couples surge and pitch
    assert np.all(np.linalg.eigvalsh(0.5 * (mm + mm.T)) > 0)


def test_both_coefficient_sets_are_registered_with_their_source():
    assert set(COEFFICIENT_SETS) == {"fossen2021", "prestero2001"}
    for name, info in COEFFICIENT_SETS.items():
        p = remus100(name)
        assert p.coefficient_set == name
        assert info["source"]
    with pytest.raises(ConfigError, match=r"vehicle\.coefficients"):
        remus100("nonesuch")


def test_trim_holds_the_actuated_degrees_of_freedom_in_a_current():
    p = remus100()
    current = Current(speed=0.5, direction_deg=30.0).ned()
    x0 = np.zeros(12)
    x0[2], x0[6] = 10.0, 1.5
    tau = trim_inputs(p, x0, REMUS_100, current=current)
    assert 500 < tau[0] < 1525  # rpm for 1.5 m/s through the water
    out = _derivative_in_current(x0, tau, p.pack(), 0.5, 30.0)
    # u, q, r are held (the unactuated sway, heave and roll are free: the current crosses the vehicle)
    # the kernel's current enters as nu_r = nu - nu_c, so evaluate at the relative state the trim solved for
    assert abs(out[6]) < 0.2 and abs(out[10]) < 0.2 and abs(out[11]) < 0.2


def test_level_trim_point_and_linearisation():
    p = remus100()
    state, tau = trim_point(p, REMUS_100, 1.5)
    rate = derivatives(state, tau, p, "remus100")
    assert np.max(np.abs(rate[6:])) < 1e-9 and abs(rate[2]) < 1e-9  # steady and level
    a, b = linearize(p, state, tau, model="remus100")
    assert a.shape == (12, 12) and b.shape == (12, 3)
    # signs of the input columns: stern plane pitches nose down, rudder yaws to starboard, rpm pushes forward
    assert b[10, 1] < 0 and b[11, 2] > 0 and b[6, 0] > 0
    # the channel plants of the coupled model come from the Jacobians and are positive (the loop sign absorbs -1)
    plants = [REMUS_100.channel_plant(p.pack(), state, k) for k in range(3)]
    assert all(pl["m"] > 0 for pl in plants)
    assert plants[1]["k"] > 0  # metacentric restoring in pitch (CG below CB)


def _run(autopilot, x0=None, duration=20.0, current=None, ts=0.02):
    x = np.zeros(12)
    x[2], x[6] = 20.0, 1.5
    spec = RunSpec(
        label="run", plant=remus100(), model=remus100(), actuators=FinActuatorConfig(), autopilot=autopilot,
        x0=x if x0 is None else x0, reference=np.zeros((round(duration / ts), 6)), vehicle_model=REMUS_100,
        current=current or Current(),
    )  # fmt: skip
    return run_batch_specs([spec], Simulation(duration=duration, sample_time=ts, substeps=1))[0]


def test_open_loop_step_commands_the_actuators_at_the_step_time():
    ap = Autopilot(speed=OpenSpec(before=1000.0), heading=OpenSpec(before=0.05, after=-0.05, step_time=5.0))
    r = _run(ap, duration=10.0)
    t = r.time
    # the rudder's 0.1 s lag: a few tenths of a second after the step the applied rudder has reversed
    assert np.all(r["tau_r"][(t > 1.0) & (t < 4.9)] > 0.04)
    assert np.all(r["tau_r"][t > 6.0] < -0.04)
    assert np.allclose(r["tau_u"][t > 8.0], 1000.0, rtol=0.01)  # 1 s propeller lag, then the command


def test_zigzag_relay_switches_at_the_heading_threshold():
    switch = math.radians(10.0)
    ap = Autopilot(speed=OpenSpec(before=1300.0), heading=RelaySpec(amplitude=math.radians(10.0), switch=switch))
    r = _run(ap, duration=60.0)
    psi, rudder = r["psi"], r["tau_r"]
    assert np.max(psi) > switch and np.min(psi) < -switch  # it turns past the threshold both ways
    assert np.max(psi) < 2.5 * switch  # and reverses: the overshoot is bounded
    flips = np.flatnonzero(np.diff(np.sign(rudder)) != 0)
    assert len(flips) >= 4
    for i in flips[1:]:  # each reversal happens once the heading has passed the threshold on that side
        assert abs(psi[i]) >= switch * 0.95


def test_depth_hold_with_pid_in_a_current():
    scenario = load_scenario("remus100/depth_heading", ["simulation.duration=300"])
    from auvtrack.sim.build import scenario_runs

    (spec,) = scenario_runs(scenario, ["PID"])
    r = run_batch_specs([spec], scenario.simulation)[0]
    assert r.config["vehicle_model"] == "remus100"
    assert r.units["tau_u"] == "rpm" and r.units["tau_r"] == "rad" and r.units["z"] == "m"
    late = r.time > 280
    assert np.max(np.abs(r["z"][late] - 30.0)) < 1.0  # the step to 30 m is reached
    assert np.max(np.abs(np.degrees(r["psi"][late]) + 60.0)) < 3.0  # and the heading -60 deg, in the current
    assert np.all(np.abs(r["current_n"] - 0.5 * math.cos(math.radians(30))) < 1e-12)


def test_remus_scenarios_load_and_refuse_paper_fields():
    for name in ("depth_heading", "zigzag", "turning_circle", "fin_step"):
        sc = load_scenario(f"remus100/{name}")
        assert sc.vehicle.model == "remus100"
        assert isinstance(sc.actuators, FinActuatorConfig)
    with pytest.raises(ConfigError, match=r"actuators\.tau_u_max"):
        load_scenario("remus100/zigzag", ["actuators.tau_u_max=700"])
    with pytest.raises(ConfigError, match=r"vehicle\.model"):
        load_scenario("remus100/zigzag", ["vehicle.model=paper5dof"])
    with pytest.raises(ConfigError, match=r"vehicle\.coefficients"):
        load_scenario("remus100/zigzag", ["vehicle.coefficients=nonesuch"])
    with pytest.raises(ConfigError, match="vehicle"):
        load_scenario("remus100/zigzag", ["vehicle.length=-1"])
    with pytest.raises(ConfigError, match=r"initial\.phi_deg"):
        load_scenario("paper/horizontal", ["vehicle.model=horizontal3dof", "initial.phi_deg=5"])
    sc = load_scenario("remus100/zigzag", ["vehicle.coefficients=prestero2001", "vehicle.cl_rudder=0.6"])
    assert sc.vehicle.build().coefficient_set == "prestero2001" and sc.vehicle.build().cl_rudder == 0.6


def test_packed_current_row_has_its_fields():
    c = Current(speed=0.5, direction_deg=90.0, vertical=0.1).pack()
    assert c.shape == (N_CURRENT,)
    np.testing.assert_allclose(Current(speed=0.5, direction_deg=90.0, vertical=0.1).ned(), [0.0, 0.5, 0.1],
                               atol=1e-15)  # fmt: skip


@pytest.mark.parametrize("family", ["PID", "FAPID", "FLC", "DFFL"])
def test_the_gate_certifies_every_family_on_remus(family):
    from auvtrack.control.gate import gate

    sc = load_scenario("remus100/depth_heading")
    report = gate(sc.autopilot(family), sc.vehicle.nominal(), sc.actuators, sample_time=0.02, speed=1.5)
    assert report.stable and report.spectral_radius < 1.0


def test_the_gate_verdict_on_remus_agrees_with_the_simulation():
    """A pitch gain the gate rejects grows an oscillation in the kernel; the shipped one decays."""
    from auvtrack.sim.build import scenario_runs

    with pytest.raises(ConfigError, match=r"controllers\.PID\.depth/pitch: gains outside the stable set"):
        scenario_runs(load_scenario("remus100/depth_heading", ["controllers.PID.pitch.kp=50"]), ["PID"])
    growth = {}
    for kp in (5.0, 50.0):
        sc = load_scenario(
            "remus100/depth_heading",
            [f"controllers.PID.pitch.kp={kp}", "stability_gate=report", "simulation.duration=190"],
        )
        (spec,) = scenario_runs(sc, ["PID"], check_stability=False)
        r = run_batch_specs([spec], sc.simulation)[0]
        theta, t = r["theta"], r.time
        # against the first 10 s: at 1.5 m/s through the water (the trimmed start) the stern plane's authority
        # makes kp = 50 saturate into its limit cycle within ~20 s, so a later window would compare two saturated ones
        growth[kp] = np.ptp(theta[(t > 140) & (t < 180)]) / np.ptp(theta[t < 10])
    assert growth[5.0] < 0.5 < 2.0 < growth[50.0]


def test_manoeuvres_have_no_gate_and_say_so():
    from auvtrack.control.gate import gate

    sc = load_scenario("remus100/zigzag")
    with pytest.raises(ConfigError, match="open-loop manoeuvre"):
        gate(sc.autopilot("ZIGZAG"), sc.vehicle.nominal(), sc.actuators, sample_time=0.02, speed=1.9)


def _remus_campaign(**vary):
    from auvtrack.campaign.spec import campaign_from_dict

    return campaign_from_dict({
        "name": "remus", "scenario": "remus100/depth_heading", "controllers": ["PID"], "runs": 40, "seed": 3,
        "overrides": {"simulation.duration": 20.0}, "vary": vary,
    })  # fmt: skip


def test_campaigns_vary_the_current_the_coefficient_set_and_remus_coefficients():
    from auvtrack.campaign.plan import build_plan, build_specs
    from auvtrack.campaign.spec import sample_run

    campaign = _remus_campaign(
        current={"speed": {"dist": "uniform", "lo": 0.0, "hi": 1.0}, "direction_deg": 45.0},
        vehicle={"cl_rudder": {"dist": "uniform", "lo": 0.8, "hi": 1.2}, "added_mass": 1.1},
        scenario={"vehicle.coefficients": {"dist": "choice", "values": ["fossen2021", "prestero2001"]}},
    )
    plan = build_plan(campaign)
    draws = [sample_run(campaign, i) for i in range(campaign.runs)]
    assert {d["scenario.vehicle.coefficients"] for d in draws} == {0.0, 1.0}  # both sets are drawn
    for d in draws[:6]:
        (spec,) = build_specs(plan, d)
        assert spec.current.speed == d["current.speed"] and spec.current.direction_deg == 45.0
        expected_set = ["fossen2021", "prestero2001"][int(d["scenario.vehicle.coefficients"])]
        assert spec.plant.coefficient_set == expected_set
        base = remus100(expected_set)
        assert spec.plant.cl_rudder == pytest.approx(base.cl_rudder * d["vehicle.cl_rudder"], rel=1e-12)
        assert spec.plant.added_mass_scale == pytest.approx(1.1, rel=1e-12)


def test_campaign_errors_name_the_remus_field():
    from auvtrack.campaign.plan import build_plan

    with pytest.raises(ConfigError, match=r"vary\.vehicle\.X_udot: is not a coefficient of the remus100 vehicle"):
        build_plan(_remus_campaign(vehicle={"X_udot": 1.1}))
    with pytest.raises(ConfigError, match=r"vary\.current\.speed"):
        _remus_campaign(current={"speed": {"dist": "uniform", "lo": -1.0, "hi": 1.0}})
    with pytest.raises(ConfigError, match=r"vary\.scenario\.vehicle\.coefficients"):
        build_plan(_remus_campaign(scenario={"vehicle.coefficients": {"dist": "choice", "values": ["x"]}}))
