"""The ocean current (``[disturbance.current]``), checked from its definition, not from its implementation.

- A constant current carries a vehicle that drifts with the water at exactly the current's NED velocity, through
  the closed-loop kernel (all loops off), and a vehicle released at rest is carried toward it.
- The Gauss-Markov current is reproducible from its seed, independent of the batch it runs in, follows the
  recursion ``x_{k+1} = mean + a (x_k - mean) + sigma sqrt(1 - a^2) xi_k`` with ``xi`` from an independent
  splitmix64 + Box-Muller written here from the algorithms' definitions, and has the configured statistics.
- Bad input is one :class:`ConfigError` naming the field, and exit code 2 with one line from the CLI.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from auvtrack.control.spec import Autopilot
from auvtrack.disturbance.current import Current, standard_normal
from auvtrack.errors import ConfigError
from auvtrack.model.actuators import ActuatorConfig, FinActuatorConfig
from auvtrack.model.params import paper_auv
from auvtrack.model.registry import MODELS
from auvtrack.model.remus_params import remus100
from auvtrack.scenarios import load_scenario
from auvtrack.sim.config import Simulation
from auvtrack.sim.kernel import N_REF
from auvtrack.sim.runner import RunSpec, run_batch_specs
from rng_reference import MASK64, splitmix64_ref, standard_normal_ref


def test_reference_splitmix64_matches_the_published_vector():
    # Vigna's splitmix64.c seeded with 0: the first output is 0xE220A8397B1DCDAF
    assert splitmix64_ref(0)[1] == 0xE220A8397B1DCDAF


@pytest.mark.parametrize("seed", [0, 1, 12345, 2**52 + 7, 2**63 + 11, MASK64])
def test_kernel_standard_normal_is_splitmix64_box_muller_to_the_bit(seed):
    # the state goes back in as np.uint64 each time (numba boxes it as a Python int, and would type that as int64)
    state_k, state_r = seed, seed
    for _ in range(200):
        state_k, z_k = standard_normal(np.uint64(state_k))
        state_r, z_r = standard_normal_ref(state_r)
        assert int(state_k) == state_r
        assert z_k == z_r  # bit for bit, not approximately


# --- runs through the kernel -------------------------------------------------------------------------------------


def _vehicle(name: str):
    if name == "remus100":
        return remus100(), FinActuatorConfig()
    return paper_auv(), ActuatorConfig()


def _spec(name, x0, current, label="run", n_steps=200_000):
    par, act = _vehicle(name)
    return RunSpec(
        label=label, plant=par, model=par, actuators=act, autopilot=Autopilot(), x0=np.asarray(x0, dtype=float),
        reference=np.zeros((n_steps, N_REF)), current=current, start="cold", vehicle_model=MODELS[name],
    )  # fmt: skip


def _rot_t(phi, theta, psi, v):
    """R(Theta)^T v (zyx Euler angles), written out here."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi),
                              math.sin(psi))  # fmt: skip
    r = np.array([
        [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
        [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
        [-st, ct * sf, ct * cf],
    ])  # fmt: skip
    return r.T @ v


@pytest.mark.parametrize("name", list(MODELS))
def test_constant_current_carries_a_drifting_vehicle_at_its_ned_velocity(name):
    """Level, neutrally buoyant, at rest in the water, no inputs: no hydrodynamic force, NED drift = v_c.

    The initial body velocities are through the water (zero here): the state starts over ground at R^T v_c.
    """
    vm = MODELS[name]
    names = vm.state_names
    current = Current(speed=0.6, direction_deg=-120.0, vertical=0.15)
    v_c = current.ned() if "z" in names else current.ned() * [1.0, 1.0, 0.0]  # the 3-DOF model has no heave
    x0 = np.zeros(vm.n_states)
    x0[names.index("psi")] = 0.9
    sim = Simulation(duration=20.0, sample_time=0.1, substeps=1)
    r = run_batch_specs([_spec(name, x0, current)], sim)[0]
    nu_c = _rot_t(0.0, 0.0, 0.9, current.ned())
    for i, a in enumerate("uvw"):
        if a in names:
            np.testing.assert_allclose(r[a][0], nu_c[i], rtol=0, atol=1e-12)  # over ground: the water's velocity
    for i, a in enumerate("xyz"):
        if a in names:
            np.testing.assert_allclose(r[a], v_c[i] * r.time, rtol=0, atol=1e-9)
    # and the recorded current is the configured one
    np.testing.assert_allclose(r["current_n"], v_c[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(r["current_e"], v_c[1], rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["paper5dof", "horizontal3dof"])
def test_a_vehicle_released_at_rest_is_carried_toward_the_current(name):
    """From rest over ground in a constant horizontal current, the relative speed |v - v_c| decays monotonically to ~0.

    The paper's vehicle is level and neutral, so only drag acts (surge and sway time constants m/d of a few s). At
    rest over ground means moving through the water at -R^T v_c (heading 0: minus the current's NED components).
    """
    vm = MODELS[name]
    current = Current(speed=0.8, direction_deg=45.0)
    v_c = current.ned()[:2]
    names = vm.state_names
    x0 = np.zeros(vm.n_states)
    x0[names.index("u")], x0[names.index("v")] = -v_c
    sim = Simulation(duration=40.0, sample_time=0.1, substeps=1)
    r = run_batch_specs([_spec(name, x0, current)], sim)[0]
    assert r["u"][0] == 0.0 and r["v"][0] == 0.0  # the state starts at rest over ground
    v_ned = np.stack([np.diff(r["x"]), np.diff(r["y"])], axis=1) / 0.1
    gap = np.linalg.norm(v_ned - v_c, axis=1)
    assert gap[0] > 0.7
    assert np.all(np.diff(gap) < 0.0)
    assert gap[-1] < 0.02


def _signal(r, name):
    return r[name]


def _gm_current(seed=7, **kw):
    values = dict(speed=0.5, direction_deg=30.0, time_constant=4.0, speed_sigma=0.05, direction_sigma_deg=10.0)
    return Current(**{**values, "seed": seed, **kw})


def _gm_run(currents, duration=60.0, ts=1.0, name="horizontal3dof"):
    vm = MODELS[name]
    sim = Simulation(duration=duration, sample_time=ts, substeps=1)
    specs = [_spec(name, np.zeros(vm.n_states), c, label=f"r{i}") for i, c in enumerate(currents)]
    return run_batch_specs(specs, sim)


def test_gauss_markov_current_is_reproducible_from_its_seed():
    a, b, c = _gm_run([_gm_current(7), _gm_current(7), _gm_current(8)])
    for key in ("current_n", "current_e"):
        assert np.array_equal(_signal(a, key), _signal(b, key))
        assert not np.array_equal(_signal(a, key), _signal(c, key))
        assert np.ptp(_signal(a, key)) > 0.0  # it varies
    assert np.array_equal(a.states, b.states)


def test_gauss_markov_current_is_independent_of_its_batch():
    alone = _gm_run([_gm_current(7)])[0]
    batch = _gm_run([_gm_current(3), _gm_current(11, speed=0.2), _gm_current(7)])
    for key in ("current_n", "current_e"):
        assert np.array_equal(_signal(batch[2], key), _signal(alone, key))
    assert np.array_equal(batch[2].states, alone.states)


def test_gauss_markov_current_follows_its_recursion_with_the_reference_generator():
    """The recorded current is the exact AR(1) sampling of the module's definition, with xi from the generator above.

    The generator starts at ``seed * 0x94D049BB133111EB + golden`` (mod 2^64), draws xi for the speed then the
    direction at each sample, and the speed is clipped to ``[0, speed_max]``.
    """
    c = _gm_current(123)
    ts = 1.0
    r = _gm_run([c], duration=200.0, ts=ts)[0]
    a = math.exp(-ts / c.time_constant)
    k = math.sqrt(1.0 - a * a)
    mean_v, mean_b = c.speed, math.radians(c.direction_deg)
    sig_v, sig_b = c.speed_sigma, math.radians(c.direction_sigma_deg)
    state = (c.seed * 0x94D049BB133111EB + 0x9E3779B97F4A7C15) & MASK64
    v, b = mean_v, mean_b
    want = []
    for _ in range(len(r.time)):
        want.append((v * math.cos(b), v * math.sin(b)))
        state, xi = standard_normal_ref(state)
        v = min(max(mean_v + a * (v - mean_v) + sig_v * k * xi, 0.0), c.speed_max)
        state, xi = standard_normal_ref(state)
        b = mean_b + a * (b - mean_b) + sig_b * k * xi
    want = np.array(want)
    np.testing.assert_allclose(_signal(r, "current_n"), want[:, 0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(_signal(r, "current_e"), want[:, 1], rtol=0, atol=1e-14)


def _acf(x, lag):
    d = x - x.mean()
    return float(np.dot(d[:-lag], d[lag:]) / np.dot(d, d))


def test_gauss_markov_current_statistics():
    """Sample mean, std and lag-k autocorrelation of speed and direction against the configured process.

    Bounds (5 standard errors, derived for an AR(1) with coefficient a = exp(-Ts/T) and N samples, not tuned):
    var(mean) = sigma^2 (1 + a) / (N (1 - a)) (N_eff = N (1 - a) / (1 + a) independent samples);
    var(s) = sigma^2 (1 + a^2) / (2 N (1 - a^2)) (the sample variance's variance 2 sigma^4 (1 + a^2) / (N (1 - a^2))
    by the delta method); var(r_k) = [(1 + a^2)(1 - a^(2k)) / (1 - a^2) - 2 k a^(2k)] / N (Bartlett's formula).
    With T = 4 s, Ts = 1 s (a = 0.78) and N = 40000, N_eff ~ 5000. The speed stays 10 sigma away from its clip
    bounds, so clipping does not bias it. The run is seeded: the check is deterministic, the bounds are what a
    correct generator would pass with probability ~1 - 6e-7 each.
    """
    c = _gm_current(2024)
    ts, n = 1.0, 40_000
    r = _gm_run([c], duration=n * ts, ts=ts)[0]
    vn, ve = _signal(r, "current_n"), _signal(r, "current_e")
    assert len(vn) == n
    a = math.exp(-ts / c.time_constant)
    for x, mean, sigma in (
        (np.hypot(vn, ve), c.speed, c.speed_sigma),
        (np.arctan2(ve, vn), math.radians(c.direction_deg), math.radians(c.direction_sigma_deg)),
    ):
        se_mean = sigma * math.sqrt((1 + a) / (n * (1 - a)))
        se_std = sigma * math.sqrt((1 + a * a) / (2 * n * (1 - a * a)))
        assert abs(x.mean() - mean) < 5 * se_mean
        assert abs(x.std(ddof=1) - sigma) < 5 * se_std
        for lag in (1, 2, 4, 8):
            rho = math.exp(-lag * ts / c.time_constant)
            var = ((1 + a * a) * (1 - a ** (2 * lag)) / (1 - a * a) - 2 * lag * a ** (2 * lag)) / n
            assert abs(_acf(x, lag) - rho) < 5 * math.sqrt(var), lag


def test_constant_current_ignores_its_sigmas():
    """time_constant = 0: the current is constant even with sigmas set (they describe a varying current only)."""
    r = _gm_run([_gm_current(5, time_constant=0.0)], duration=30.0)[0]
    assert np.ptp(_signal(r, "current_n")) == 0.0 and np.ptp(_signal(r, "current_e")) == 0.0
    np.testing.assert_allclose(_signal(r, "current_n")[0], 0.5 * math.cos(math.radians(30.0)), rtol=1e-15)


# --- bad input ---------------------------------------------------------------------------------------------------

BAD = [
    ("disturbance.current.speed=-0.5", "disturbance.current.speed"),
    ("disturbance.current.speed_sigma=3", "disturbance.current.speed_sigma"),
    ("disturbance.current.speed_sigma=-0.1", "disturbance.current.speed_sigma"),
    ("disturbance.current.direction_sigma_deg=200", "disturbance.current.direction_sigma_deg"),
    ("disturbance.current.gust=1", "disturbance.current.gust"),
    ("disturbance.current.speed=nan", "disturbance.current.speed"),
    ("disturbance.current.vertical=inf", "disturbance.current.vertical"),
    ("disturbance.current.time_constant=-1", "disturbance.current.time_constant"),
    ("disturbance.current.seed=-1", "disturbance.current.seed"),
]


@pytest.mark.parametrize(("override", "field"), BAD)
def test_bad_current_is_one_config_error_naming_the_field(override, field):
    with pytest.raises(ConfigError) as info:
        load_scenario("remus100/depth_heading", overrides=[override])
    assert str(info.value).startswith(f"{field}: ")
    assert "\n" not in str(info.value)


def test_mean_speed_above_its_bound_is_rejected():
    with pytest.raises(ConfigError, match=r"disturbance\.current\.speed"):
        load_scenario(
            "remus100/depth_heading", overrides=["disturbance.current.speed=3", "disturbance.current.speed_max=1"]
        )


@pytest.mark.parametrize(("override", "field"), [BAD[0], BAD[5]])
def test_bad_current_through_the_cli_exits_2_with_one_line(override, field, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "auvtrack.cli", "run", "remus100/depth_heading", "--set", override,
         "--out", str(tmp_path / "out")],
        capture_output=True, text=True, cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {field}: ")
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()
