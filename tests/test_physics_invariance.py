"""Physics every registered vehicle model must obey, checked from the laws, not from the models' code.

Cases: ``paper5dof``, ``horizontal3dof`` (the paper's vehicle) and ``remus100`` with both coefficient sets.

- Rest: a neutrally buoyant vehicle at rest, level, inputs zero, has a zero derivative (anywhere, any heading); a
  buoyant one accelerates as ``nu' = M^-1 [0, 0, W - B, 0, 0, 0]`` with M built here from the set's definition.
- Restoring: released at rest from a small pitch (REMUS: and roll), the angle oscillates about level at the
  frequency of ``k / m_eff`` and decays.
- Dissipation: with zero inputs the mechanical energy ``1/2 nu^T M nu + V(eta)`` never increases (C(nu) is skew,
  g(eta) = grad V, D dissipates), at random states and along kernel runs.
- Relative flow: a vehicle drifting with a uniform current feels nothing; the same relative flow gives the same
  relative motion (Galilean invariance of a uniform current), straight and turning, through the kernel.
- Fin and rudder signs (REMUS, both sets) and input signs (paper models).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.control.spec import Autopilot, OpenSpec
from auvtrack.disturbance.current import Current
from auvtrack.disturbance.waves import N_DIST
from auvtrack.model.actuators import ActuatorConfig, FinActuatorConfig
from auvtrack.model.dynamics import derivatives
from auvtrack.model.params import paper_auv
from auvtrack.model.registry import MODELS
from auvtrack.model.remus_params import remus100
from auvtrack.sim.config import Simulation
from auvtrack.sim.kernel import N_REF, _rhs
from auvtrack.sim.runner import RunSpec, run_batch_specs

# (model, coefficient set): every registered model, REMUS with both sets
CASES = [("paper5dof", None), ("horizontal3dof", None), ("remus100", "fossen2021"), ("remus100", "prestero2001")]
IDS = ["paper5dof", "horizontal3dof", "remus100-fossen2021", "remus100-prestero2001"]


def test_every_registered_model_is_covered():
    assert {name for name, _ in CASES} == set(MODELS)


def _params(name, cs=None, **overrides):
    if name == "remus100":
        return remus100(cs, **overrides)
    return paper_auv()


def _neutral(name, cs):
    """The vehicle, made neutrally buoyant where the set is not (Prestero's 7 N: B/W = 306/299)."""
    return _params(name, cs, buoyancy_ratio=1.0) if name == "remus100" else _params(name)


def _rot(phi, theta, psi):
    """R(Theta), body to NED, zyx Euler angles."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi),
                              math.sin(psi))  # fmt: skip
    return np.array([
        [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
        [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
        [-st, ct * sf, ct * cf],
    ])  # fmt: skip


def _col(names, s, key):
    return s[..., names.index(key)] if key in names else np.zeros(np.shape(s)[:-1])


def _spec(name, par, x0, autopilot=None, current=None, actuators=None, n_steps=100_000, label="run"):
    act = actuators or (FinActuatorConfig() if name == "remus100" else ActuatorConfig())
    return RunSpec(
        label=label, plant=par, model=par, actuators=act, autopilot=autopilot or Autopilot(),
        x0=np.asarray(x0, dtype=float), reference=np.zeros((n_steps, N_REF)), current=current or Current(),
        start="cold", vehicle_model=MODELS[name],
    )  # fmt: skip


def _run(specs, duration, ts, substeps=1):
    return run_batch_specs(specs, Simulation(duration=duration, sample_time=ts, substeps=substeps))


# --- 1. rest -----------------------------------------------------------------------------------------------------


def _level_rest_states(vm, n, rng):
    """States at rest and level, anywhere, any heading and depth."""
    s = np.zeros((n, vm.n_states))
    for key, lo, hi in (("x", -100, 100), ("y", -100, 100), ("z", 0, 100), ("psi", -math.pi, math.pi)):
        if key in vm.state_names:
            s[:, vm.state_names.index(key)] = rng.uniform(lo, hi, n)
    return s


@pytest.mark.parametrize(("name", "cs"), CASES[:3], ids=IDS[:3])
def test_neutral_vehicle_at_rest_stays_at_rest(name, cs):
    vm = MODELS[name]
    p = vm.pack(_params(name, cs))
    f = derivatives(_level_rest_states(vm, 20, np.random.default_rng(1)), np.zeros(3), p, vm)
    assert np.all(f == 0.0)


def _mass_matrix_by_definition(par):
    """M = M_RB + M_A about the CO from a derivative-form set (Fossen 2021, eq. 3.44; SNAME added mass)."""
    m = par.mass
    rg = np.array([0.0, 0.0, par.z_g])
    s = np.array([[0.0, -rg[2], rg[1]], [rg[2], 0.0, -rg[0]], [-rg[1], rg[0], 0.0]])
    mrb = np.zeros((6, 6))
    mrb[:3, :3] = m * np.eye(3)
    mrb[:3, 3:] = -m * s
    mrb[3:, :3] = m * s
    mrb[3:, 3:] = np.diag(par.inertia)  # Prestero's inertia is about his origin, the CB = our CO
    a = par.added_mass
    ma = -np.diag([a["X_udot"], a["Y_vdot"], a["Z_wdot"], a["K_pdot"], a["M_qdot"], a["N_rdot"]])
    ma[1, 5], ma[5, 1], ma[2, 4], ma[4, 2] = -a["Y_rdot"], -a["N_vdot"], -a["Z_qdot"], -a["M_wdot"]
    return mrb + ma


def test_buoyant_prestero_vehicle_at_rest_accelerates_upward_as_m_inverse_says():
    """At rest and level only g(eta) acts: M nu' = -g = [0, 0, W - B, 0, 0, 0] (z down, so W - B < 0 rises).

    Prestero's set is 7 N buoyant (W = 299 N, B = 306 N); the heave acceleration is about (B - W) / (m - Z_wdot),
    a little more through the heave-pitch coupling Z_qdot = M_wdot.
    """
    vm = MODELS["remus100"]
    par = remus100("prestero2001")
    weight, buoyancy = par.mass * par.g, par.mass * par.g * par.buoyancy_ratio
    assert buoyancy - weight == pytest.approx(7.0, abs=0.01)
    m = _mass_matrix_by_definition(par)
    np.testing.assert_allclose(vm.mass_matrix(vm.pack(par)), m, rtol=1e-12, atol=1e-12)
    want = np.linalg.solve(m, [0.0, 0.0, weight - buoyancy, 0.0, 0.0, 0.0])
    for s in _level_rest_states(vm, 5, np.random.default_rng(2)):
        f = derivatives(s, np.zeros(3), vm.pack(par), vm)
        assert np.all(f[:6] == 0.0)  # at rest: no motion yet
        np.testing.assert_allclose(f[6:], want, rtol=1e-10, atol=1e-14)
        assert f[8] < 0.0  # w' < 0: up
        assert -f[8] == pytest.approx((buoyancy - weight) / (par.mass - par.added_mass["Z_wdot"]), rel=0.02)


def test_buoyant_fossen_vehicle_at_rest_accelerates_upward():
    """The same law for the geometry-derived set made 2 % buoyant (its M from the interface)."""
    vm = MODELS["remus100"]
    par = remus100("fossen2021", buoyancy_ratio=1.02)
    p = vm.pack(par)
    geo = par.geometry()
    want = np.linalg.solve(vm.mass_matrix(p), [0.0, 0.0, -0.02 * geo["weight"], 0.0, 0.0, 0.0])
    f = derivatives(np.zeros(12), np.zeros(3), p, vm)
    np.testing.assert_allclose(f[6:], want, rtol=1e-10, atol=1e-14)
    assert f[8] < 0.0


# --- 2. restoring ------------------------------------------------------------------------------------------------

RESTORING = [
    ("paper5dof", None, "theta"),
    ("remus100", "fossen2021", "theta"),
    ("remus100", "fossen2021", "phi"),
    ("remus100", "prestero2001", "theta"),
    ("remus100", "prestero2001", "phi"),
]


def _oscillator(name, cs, angle, par, p):
    """Restoring stiffness k [N m/rad], effective inertia 1 / (M^-1)_ii (the other DOF free) and damping ratio.

    Damping ratio: paper, its linear M_q over 2 sqrt(k m); Fossen's set, the documented relative damping; Prestero's
    set has only quadratic damping (zero at small amplitude).
    """
    vm = MODELS[name]
    i = vm.state_names.index({"theta": "q", "phi": "p"}[angle]) - vm.dof_start
    m_eff = 1.0 / np.linalg.inv(vm.mass_matrix(p))[i, i]
    if name == "paper5dof":
        k = par.GM_L * par.B
        return k, m_eff, -par.M_q / (2 * math.sqrt(k * m_eff))
    weight = (par.mass or par.geometry()["m"]) * par.g
    k = weight * (par.z_g - par.z_b)  # B = W: the righting arm is BG
    zeta = {"fossen2021": {"theta": par.zeta_pitch, "phi": par.zeta_roll}, "prestero2001": {"theta": 0, "phi": 0}}
    return k, m_eff, zeta[cs][angle]


@pytest.mark.parametrize(("name", "cs", "angle"), RESTORING, ids=[f"{n}-{c}-{a}" for n, c, a in RESTORING])
def test_restoring_moment_oscillates_about_level_and_decays(name, cs, angle):
    vm = MODELS[name]
    par = _neutral(name, cs)
    p = vm.pack(par)
    x0 = np.zeros(vm.n_states)
    x0[vm.state_names.index(angle)] = 0.1
    r = _run([_spec(name, par, x0)], duration=40.0, ts=0.02)[0]
    a = r[angle]
    crossings = np.flatnonzero(np.diff(np.sign(a)) != 0)
    assert len(crossings) >= 3  # it swings through level, back and through again
    # complete swings (the last segment is cut by the end of the run) above 1e-3 of the release angle (below, the
    # slow coupled modes, e.g. the lightly damped sway drift of REMUS, are as large as the swing)
    peaks = np.array([seg.max() for seg in np.split(np.abs(a), crossings + 1)[:-1]])
    peaks = peaks[peaks > 1e-3 * 0.1]
    assert len(peaks) >= 2
    assert np.all(np.diff(peaks) < 0.0)  # every swing smaller than the last
    assert peaks[-1] < 0.8 * peaks[0]
    # half period = pi / omega_d with omega_d = sqrt(k / m_eff) sqrt(1 - zeta^2)
    k, m_eff, zeta = _oscillator(name, cs, angle, par, p)
    half = math.pi / (math.sqrt(k / m_eff) * math.sqrt(1.0 - zeta * zeta))
    assert r.time[crossings[1]] - r.time[crossings[0]] == pytest.approx(half, rel=0.1)


# --- 3. dissipation ----------------------------------------------------------------------------------------------


def _potential(name, par, s):
    """V(eta) of weight at the CG and buoyancy at the CB (z down): V = -W z_G + B z_B, z_X = z + e3^T R r_X."""
    vm = MODELS[name]
    names = vm.state_names
    if name == "horizontal3dof":
        return np.zeros(np.shape(s)[:-1])
    if name == "paper5dof":
        return par.GM_L * par.B * (1.0 - np.cos(_col(names, s, "theta")))
    geo = par.geometry()
    weight, buoyancy, rg, rb = geo["weight"], geo["buoyancy"], geo["r_bg"], geo["r_bb"]
    phi, th, z = _col(names, s, "phi"), _col(names, s, "theta"), _col(names, s, "z")
    e3r = np.stack([-np.sin(th), np.cos(th) * np.sin(phi), np.cos(th) * np.cos(phi)], axis=-1)  # e3^T R
    return -(weight - buoyancy) * z - e3r @ (weight * rg - buoyancy * rb)


def _energy(name, par, p, s):
    vm = MODELS[name]
    nu = s[..., vm.dof_start :]
    return 0.5 * np.einsum("...i,ij,...j->...", nu, vm.mass_matrix(p), nu) + _potential(name, par, s)


def _random_moving_states(vm, n, rng, level=False):
    s = np.zeros((n, vm.n_states))
    k = vm.dof_start
    s[:, :k] = rng.uniform(-0.6, 0.6, (n, k))  # attitudes up to ~35 deg
    if level:
        for key in ("phi", "theta"):
            if key in vm.state_names:
                s[:, vm.state_names.index(key)] = 0.0
    for key, lim in (("u", 2.0), ("v", 1.0), ("w", 1.0), ("p", 1.0), ("q", 0.7), ("r", 0.7)):
        if key in vm.state_names:
            s[:, vm.state_names.index(key)] = rng.uniform(-lim, lim, n)
    return s


@pytest.mark.parametrize(("name", "cs"), CASES, ids=IDS)
def test_mechanical_energy_decreases_at_random_states(name, cs):
    """dE/dt = nu^T M nu' + grad V . eta' < 0 for any moving state with zero inputs (forward and backward flow)."""
    vm = MODELS[name]
    par = _params(name, cs)
    p = vm.pack(par)
    s = _random_moving_states(vm, 400, np.random.default_rng(3))
    f = derivatives(s, np.zeros(3), p, vm)
    nu, nu_dot = s[:, vm.dof_start :], f[:, vm.dof_start :]
    eps = 1e-6  # V along the trajectory's direction, central difference (V is smooth)
    dv = (_potential(name, par, s + eps * f) - _potential(name, par, s - eps * f)) / (2 * eps)
    de = np.einsum("ni,ij,nj->n", nu, vm.mass_matrix(p), nu_dot) + dv
    kinetic = 0.5 * np.einsum("ni,ij,nj->n", nu, vm.mass_matrix(p), nu)
    assert np.all(de < -1e-6 * kinetic)


@pytest.mark.parametrize(("name", "cs"), CASES, ids=IDS)
def test_kinetic_energy_decreases_at_level_states_without_restoring(name, cs):
    """Level and neutral, g(eta) = 0: d/dt (1/2 nu^T M nu) = nu^T M nu' < 0 (C skew, D dissipative)."""
    vm = MODELS[name]
    p = vm.pack(_neutral(name, cs))
    s = _random_moving_states(vm, 400, np.random.default_rng(4), level=True)
    f = derivatives(s, np.zeros(3), p, vm)
    nu = s[:, vm.dof_start :]
    de = np.einsum("ni,ij,nj->n", nu, vm.mass_matrix(p), f[:, vm.dof_start :])
    assert np.all(de < 0.0)


@pytest.mark.parametrize(("name", "cs"), CASES, ids=IDS)
def test_mechanical_energy_never_increases_along_a_run(name, cs):
    """All loops off, from random moving states: E(t) is non-increasing along the kernel's RK4 trajectory.

    RK4 is not exactly dissipative: each step may gain at most 1e-9 E(0) (its local error at h = 0.02 s is far
    smaller for these time scales).
    """
    vm = MODELS[name]
    par = _params(name, cs)
    p = vm.pack(par)
    x0s = _random_moving_states(vm, 3, np.random.default_rng(5))
    runs = _run([_spec(name, par, x0, label=str(i)) for i, x0 in enumerate(x0s)], duration=10.0, ts=0.02)
    for r in runs:
        assert not r.diverged
        e = _energy(name, par, p, r.states)
        assert np.all(np.diff(e) <= 1e-9 * e[0])
        assert e[-1] < 0.9 * e[0]


# --- 4. relative flow --------------------------------------------------------------------------------------------

CURRENT = Current(speed=0.5, direction_deg=30.0, vertical=0.1)


def _ned_current(vm, current):
    v = current.ned()
    return v if "z" in vm.state_names else v * [1.0, 1.0, 0.0]  # the 3-DOF model has no heave


def _with_body_current(vm, x, current, sign=1.0):
    """x with nu -> nu + sign R(Theta)^T v_c (rows of any model; absent angles are zero)."""
    names = vm.state_names
    out = np.array(x, dtype=float)
    for row in np.atleast_2d(out):
        nu_c = _rot(*(float(_col(names, row, a)) for a in ("phi", "theta", "psi"))).T @ current.ned()
        for i, a in enumerate("uvw"):
            if a in names:
                row[names.index(a)] += sign * nu_c[i]
    return out


def _water_frame(vm, r, current):
    """A current run's states seen from the water: positions minus v_c t, velocities minus R^T v_c."""
    names = vm.state_names
    s = _with_body_current(vm, r.states, current, sign=-1.0)
    v = _ned_current(vm, current)
    for i, a in enumerate("xyz"):
        if a in names:
            s[:, names.index(a)] -= v[i] * r.time
    return s


@pytest.mark.parametrize(("name", "cs"), CASES, ids=IDS)
@pytest.mark.parametrize("current", [Current(speed=0.7, direction_deg=-60.0), CURRENT], ids=["horizontal", "3d"])
def test_vehicle_drifting_with_the_current_feels_no_force(name, cs, current):
    vm = MODELS[name]
    par = _neutral(name, cs)
    x_rel = np.zeros(vm.n_states)  # at rest in the water: a RunSpec's initial velocities are through the water
    x_rel[vm.state_names.index("psi")] = 2.0
    x0 = _with_body_current(vm, x_rel, current)
    r = _run([_spec(name, par, x_rel, current=current)], duration=20.0, ts=0.1)[0]
    # the absolute body velocity stays the current's, the attitude level, the positions move at v_c (NED)
    np.testing.assert_allclose(
        r.states[:, vm.dof_start :],
        np.broadcast_to(x0[vm.dof_start :], (len(r.time), vm.n_states - vm.dof_start)),
        atol=1e-12,
    )
    np.testing.assert_allclose(
        _water_frame(vm, r, current),
        np.broadcast_to(_with_body_current(vm, x0, current, -1.0), r.states.shape),
        atol=1e-9,
    )


def _two_flows(name, cs, x0, autopilot, actuators=None, duration=10.0, ts=0.05):
    """The same relative initial state in still water and in CURRENT; returns (still, current seen from the water)."""
    vm = MODELS[name]
    par = _params(name, cs)
    still = _spec(name, par, x0, autopilot, actuators=actuators, label="still")
    moving = _spec(name, par, x0, autopilot, CURRENT, actuators, label="current")  # x0's velocities: through the water
    a, b = _run([still, moving], duration, ts)
    return a, b, _water_frame(vm, b, CURRENT)


def _cruise(name, theta=0.0):
    vm = MODELS[name]
    x0 = np.zeros(vm.n_states)
    x0[vm.state_names.index("u")] = 1.0
    x0[vm.state_names.index("psi")] = 0.7
    if "theta" in vm.state_names:
        x0[vm.state_names.index("theta")] = theta
    return x0


def _commands(name, pitch=0.0, yaw=0.0):
    """Open-loop commands: thrust (paper 150 N, REMUS 1200 rpm) and the given pitch and yaw commands."""
    thrust = 1200.0 if name == "remus100" else 150.0
    return Autopilot(speed=OpenSpec(before=thrust), pitch=OpenSpec(before=pitch), heading=OpenSpec(before=yaw))


# RK4 integrates nu_c' = -omega x nu_c in the current run, so the two runs agree to the integrator's error, O(h^4)
GALILEO_ATOL = 1e-6


@pytest.mark.parametrize(("name", "cs"), CASES, ids=IDS)
def test_same_relative_flow_same_motion_in_straight_flight(name, cs):
    """Thrust on, fins/moments zero, constant heading: still water with nu_r = current with nu_r + nu_c."""
    a, b, seen = _two_flows(name, cs, _cruise(name), _commands(name))
    if cs != "prestero2001":  # Prestero's set turns by itself (propeller roll torque couples into yaw)
        assert np.ptp(a["psi"]) < 1e-2
    assert np.ptp(a["x"]) > 5.0
    np.testing.assert_allclose(seen, a.states, rtol=0, atol=GALILEO_ATOL)
    np.testing.assert_array_equal(b.signals[:, :3], a.signals[:, :3])  # the same applied inputs


@pytest.mark.parametrize(
    ("name", "cs"),
    [
        pytest.param("paper5dof", None, id="paper5dof"),
        *(pytest.param(*c, id=i) for c, i in zip(CASES[1:], IDS[1:], strict=True)),
    ],
)
def test_same_relative_flow_same_motion_while_turning(name, cs):
    """Rudder (yaw moment) and plane on, pitched: the body-frame current turns with the body and must be followed."""
    pitch, yaw = (0.05, 0.1) if name == "remus100" else (20.0, 50.0)
    a, _, seen = _two_flows(name, cs, _cruise(name, theta=0.2), _commands(name, pitch, yaw), ts=0.025)
    assert np.ptp(a["psi"]) > 0.3  # it really turns
    np.testing.assert_allclose(seen, a.states, rtol=0, atol=GALILEO_ATOL)


@pytest.mark.parametrize(
    ("name", "cs"),
    [
        pytest.param("paper5dof", None, id="paper5dof"),
        *(pytest.param(*c, id=i) for c, i in zip(CASES[1:], IDS[1:], strict=True)),
    ],
)
def test_kernel_rhs_in_a_current_is_the_relative_model_plus_the_frame_rate(name, cs):
    """At random states: x' = f(x_r) + [v_c; 0; d/dt (R^T v_c)], the last along the model's own Euler-angle rates.

    ``x_r`` is the state with nu - R^T v_c; d/dt (R^T v_c) is a central difference of R(Theta)^T v_c along the
    Euler-angle rates that f gives (the rotation of the body frame as the model itself defines it).
    """
    vm = MODELS[name]
    names = vm.state_names
    p = vm.pack(_params(name, cs))
    v_c = CURRENT.ned()
    tau = np.array([1000.0, 0.05, -0.05]) if name == "remus100" else np.array([100.0, 10.0, 10.0])
    rng = np.random.default_rng(6)
    out, rel = np.empty(vm.n_states), np.empty(vm.n_states)
    for s in rng.uniform(-0.5, 0.5, (50, vm.n_states)):
        _rhs(vm.code, 0.0, s, tau[0], tau[1], tau[2], p, np.zeros(N_DIST), 0.0, v_c[0], v_c[1], v_c[2], rel, out)
        f = derivatives(_with_body_current(vm, s, CURRENT, -1.0), tau, p, vm)
        eps = 1e-6

        def nu_c(x):
            return _rot(*(float(_col(names, x, a)) for a in ("phi", "theta", "psi"))).T @ v_c

        want = f.copy()
        rate = (nu_c(s + eps * f) - nu_c(s - eps * f)) / (2 * eps)
        for i, a in enumerate("xyz"):
            if a in names:
                want[names.index(a)] += _ned_current(vm, CURRENT)[i]
        for i, a in enumerate("uvw"):
            if a in names:
                want[names.index(a)] += rate[i]
        np.testing.assert_allclose(out, want, rtol=0, atol=1e-8)


def test_plane_authority_follows_the_relative_flow():
    act = ActuatorConfig(plane_map="speed_squared")
    x0 = _cruise("paper5dof")
    a, b, _ = _two_flows("paper5dof", None, x0, _commands("paper5dof", pitch=400.0), act, duration=1.0)
    # the same flow speed, up to the rounding of (u_r + u_c) - u_c, which the closed loop then carries (~1e-8
    # relative after 1 s); taken from the absolute speed the current run would apply 400 N m instead of 262
    np.testing.assert_allclose(b["tau_q"], a["tau_q"], rtol=1e-6)
    assert np.max(np.abs(a["tau_q"])) < 0.7 * 400.0


# --- 5. fin, rudder and input signs ------------------------------------------------------------------------------


@pytest.mark.parametrize("cs", ["fossen2021", "prestero2001"])
def test_remus_fin_rudder_and_propeller_signs(cs):
    """At cruise (1.5 m/s, level): +stern plane -> q' < 0 (nose down), +rudder -> r' > 0 (starboard), +rpm -> u' > 0.

    Each is the change against the same state with that input at zero (the state's own accelerations removed).
    """
    vm = MODELS["remus100"]
    p = vm.pack(remus100(cs))
    s = np.zeros(12)
    s[6] = 1.5
    base = derivatives(s, [0.0, 0.0, 0.0], p, vm)
    d_plane = derivatives(s, [0.0, math.radians(5.0), 0.0], p, vm) - base
    d_rudder = derivatives(s, [0.0, 0.0, math.radians(5.0)], p, vm) - base
    d_rpm = derivatives(s, [1000.0, 0.0, 0.0], p, vm) - base
    assert d_plane[10] < 0.0 and d_rudder[11] > 0.0 and d_rpm[6] > 0.0
    # each fin acts mainly on its own channel
    assert abs(d_plane[10]) > 10 * abs(d_plane[11]) and abs(d_rudder[11]) > 10 * abs(d_rudder[10])
    assert tuple(np.sign([d_rpm[6], d_plane[10], d_rudder[11]])) == vm.input_signs
    # and in motion, through the kernel: 3 s of +5 deg plane pitches the nose down, +5 deg rudder turns to starboard
    par = remus100(cs)
    prop, fin = OpenSpec(before=1200.0), OpenSpec(before=math.radians(5.0))
    autopilots = (Autopilot(speed=prop, pitch=fin), Autopilot(speed=prop, heading=fin), Autopilot(speed=prop))
    runs = _run([_spec("remus100", par, s, ap, label=str(i)) for i, ap in enumerate(autopilots)], 3.0, 0.02)
    plane, rudder, none = runs
    assert plane["theta"][-1] < none["theta"][-1] - math.radians(1.0)
    assert rudder["psi"][-1] > none["psi"][-1] + math.radians(1.0)


@pytest.mark.parametrize("name", ["paper5dof", "horizontal3dof"])
def test_paper_input_signs(name):
    """tau_u, tau_q, tau_r accelerate u, q, r positive by exactly tau / M_ii (M diagonal; 3-DOF has no pitch)."""
    vm = MODELS[name]
    par = paper_auv()
    p = vm.pack(par)
    s = _random_moving_states(vm, 1, np.random.default_rng(7))[0]
    base = derivatives(s, [0.0, 0.0, 0.0], p, vm)
    inertia = par.inertia()
    for k, (row, m) in enumerate((("u", "m11"), ("q", "m55"), ("r", "m66"))):
        tau = np.zeros(3)
        tau[k] = 10.0
        d = derivatives(s, tau, p, vm) - base
        if row not in vm.state_names:
            assert np.all(d == 0.0)  # tau_q is ignored in the horizontal plane
            continue
        assert d[vm.state_names.index(row)] == pytest.approx(10.0 / inertia[m], rel=1e-12)
        others = np.delete(d, vm.state_names.index(row))
        assert np.all(others == 0.0)
