"""Seeded sensors (:mod:`auvtrack.navigation.sensors`, :func:`auvtrack.navigation.navigation_sample`).

- The noise of component j at sample k is draw number ``k * N_VIEW + j`` of the splitmix64 + Box-Muller stream
  from ``base(seed)``, checked against an independent Python implementation of the algorithms, bit for bit.
- Its statistics: the mean of the error is the bias and its standard deviation the noise, within five standard
  deviations of the estimators' sampling distributions; components and consecutive samples are uncorrelated.
- Reproducible from the seed, different seeds differ; a draw does not depend on calling order or on which other
  channels are on; a channel's rate holds its value between its samples, exactly.
- Sensors with default settings show the truth bit for bit; a disabled channel shows the truth; a position fix
  deeper than ``max_depth`` is unavailable (held with no estimator, no EKF update).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.control.laws import wrap_angle
from auvtrack.navigation import (
    N_NAVSTATE,
    N_VIEW,
    NAVSTATE,
    VIEW,
    Sensors,
    navigation_init,
    navigation_sample,
    noise_base,
    sensor_noise,
)
from auvtrack.navigation.sensors import NOISE_TAG
from rng_reference import splitmix64_ref, standard_normal_ref

TS = 0.1
DEG = math.pi / 180


def normal_stream_ref(state: int, count: int) -> list[float]:
    """The first ``count`` Box-Muller draws (cosine branch, u1 in (0, 1]) of the splitmix64 stream from ``state``."""
    out = []
    for _ in range(count):
        state, z = standard_normal_ref(state)
        out.append(z)
    return out


@pytest.mark.parametrize("seed", [0, 1, 987654321, 2**53 - 1])
def test_the_draw_of_sample_k_and_component_j_is_draw_k_n_plus_j_of_the_seeded_stream(seed):
    base = splitmix64_ref(seed ^ int(NOISE_TAG))[1]
    assert int(noise_base(seed)) == base
    ref = normal_stream_ref(base, 40 * N_VIEW)
    for k in range(40):
        for j in range(N_VIEW):
            assert sensor_noise(np.uint64(base), k, j) == ref[k * N_VIEW + j]  # bit for bit


# --- helpers ---------------------------------------------------------------------------------------------------------
def run(sensors: Sensors, truths: np.ndarray, ks=None) -> tuple[np.ndarray, np.ndarray]:
    """Seen views (n, N_VIEW) and navigation states (n, N_NAVSTATE) of samples ``ks`` (default 0..n-1)."""
    nav = sensors.pack(TS)
    ns = np.zeros(N_NAVSTATE)
    navigation_init(nav, ns, truths[0])
    ks = range(len(truths)) if ks is None else ks
    seen, states = np.empty((len(truths), N_VIEW)), np.empty((len(truths), N_NAVSTATE))
    out = np.empty(N_VIEW)
    for i, k in enumerate(ks):
        navigation_sample(nav, ns, truths[i], k, TS, out)
        seen[i], states[i] = out, ns
    return seen, states


def moving_truths(n: int, seed: int = 0) -> np.ndarray:
    """A view that changes at every sample (random, heading inside (-pi, pi], depth 1 +- 0.3 m)."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(-1.0, 1.0, (n, N_VIEW))
    t[:, VIEW.psi] *= 3.0
    t[:, VIEW.z] = 1.0 + 0.3 * t[:, VIEW.z]
    return t


NOISY = {
    "depth": {"noise": 0.05, "bias": 0.2},
    "pitch": {"noise": 0.5, "bias": -0.3},
    "heading": {"noise": 2.0, "bias": 1.5},
    "gyro": {"noise": 0.3, "bias": 0.05},
    "dvl": {"noise": 0.02, "bias": -0.01},
    "position": {"noise": 1.5, "bias": 0.4},
}


def noisy(**extra) -> Sensors:
    return Sensors(**{"enabled": True, "seed": 2024, **NOISY, **extra})


def sigma_bias() -> tuple[np.ndarray, np.ndarray]:
    """Per view component: the configured noise and bias in SI units and radians."""
    sigma, bias = np.zeros(N_VIEW), np.zeros(N_VIEW)
    comps = {"depth": [VIEW.z], "pitch": [VIEW.theta], "heading": [VIEW.psi], "gyro": [VIEW.q, VIEW.r],
             "dvl": [VIEW.u, VIEW.v, VIEW.w], "position": [VIEW.x, VIEW.y]}  # fmt: skip
    for name, idx in comps.items():
        f = DEG if name in ("pitch", "heading", "gyro") else 1.0
        sigma[idx], bias[idx] = NOISY[name]["noise"] * f, NOISY[name]["bias"] * f
    return sigma, bias


# --- statistics ------------------------------------------------------------------------------------------------------
N_STAT = 20000


@pytest.fixture(scope="module")
def errors() -> np.ndarray:
    truth = np.tile([3.0, -2.0, 0.3, 0.05, 0.4, 1.5, 0.1, -0.05, 0.01, -0.02], (N_STAT, 1))  # inside every range
    seen, _ = run(noisy(), truth)
    return seen - truth


def test_the_error_has_mean_bias_and_standard_deviation_noise(errors):
    sigma, bias = sigma_bias()
    n = len(errors)
    # sample mean ~ N(bias, sigma^2 / n); sample std of normal data ~ N(sigma, sigma^2 / (2 (n - 1))): 5 sigma bounds
    assert np.all(np.abs(errors.mean(axis=0) - bias) <= 5.0 * sigma / math.sqrt(n))
    assert np.all(np.abs(errors.std(axis=0, ddof=1) - sigma) <= 5.0 * sigma / math.sqrt(2.0 * (n - 1)))


def test_components_and_consecutive_samples_are_uncorrelated(errors):
    n = len(errors)
    corr = np.corrcoef(errors.T)
    off = corr[~np.eye(N_VIEW, dtype=bool)]
    # a sample correlation of independent data has standard deviation ~ 1 / sqrt(n)
    assert np.all(np.abs(off) <= 5.0 / math.sqrt(n))
    e = errors - errors.mean(axis=0)
    lag1 = (e[1:] * e[:-1]).sum(axis=0) / (e * e).sum(axis=0)
    assert np.all(np.abs(lag1) <= 5.0 / math.sqrt(n))
    # gyro q and r (one channel) and the DVL's u, v, w draw independently, not one number per channel
    assert abs(corr[VIEW.q, VIEW.r]) <= 5.0 / math.sqrt(n) and abs(corr[VIEW.u, VIEW.w]) <= 5.0 / math.sqrt(n)


# --- reproducibility and independence ------------------------------------------------------------------------------
def test_a_seed_reproduces_its_run_and_different_seeds_differ():
    truth = moving_truths(200)
    a, _ = run(noisy(), truth)
    b, _ = run(noisy(), truth)
    c, _ = run(noisy(seed=2025), truth)
    assert np.array_equal(a, b)
    assert np.all(a != c)  # every component of every sample (all channels are noisy)


def test_a_draw_does_not_depend_on_which_other_channels_are_on():
    truth = moving_truths(200)
    everything, _ = run(noisy(), truth)
    off = {name: {**NOISY[name], "enabled": False} for name in NOISY if name != "dvl"}
    dvl_only, _ = run(Sensors(enabled=True, seed=2024, **{**NOISY, **off}), truth)
    dvl = [VIEW.u, VIEW.v, VIEW.w]
    assert np.array_equal(everything[:, dvl], dvl_only[:, dvl])
    # the other channels' rates do not move it either
    slow = {name: {**NOISY[name], "rate": 1.0} for name in NOISY if name != "dvl"}
    dvl_slow_others, _ = run(Sensors(enabled=True, seed=2024, **{**NOISY, **slow}), truth)
    assert np.array_equal(everything[:, dvl], dvl_slow_others[:, dvl])


def test_a_draw_does_not_depend_on_calling_order_or_on_another_run_in_between():
    truth = moving_truths(60)
    sequential, _ = run(noisy(), truth)
    order = np.random.default_rng(5).permutation(60)
    shuffled, _ = run(noisy(), truth[order], ks=order)
    assert np.array_equal(shuffled, sequential[order])
    # two runs with different seeds interleaved, sample by sample, as in a batch
    nav_a, nav_b = noisy().pack(TS), noisy(seed=77).pack(TS)
    ns_a, ns_b, out = np.zeros(N_NAVSTATE), np.zeros(N_NAVSTATE), np.empty(N_VIEW)
    navigation_init(nav_a, ns_a, truth[0])
    navigation_init(nav_b, ns_b, truth[0])
    for k in range(60):
        navigation_sample(nav_b, ns_b, truth[k], k, TS, out)
        navigation_sample(nav_a, ns_a, truth[k], k, TS, out)
        assert np.array_equal(out, sequential[k])


def test_a_channel_holds_its_value_between_its_samples():
    truth = moving_truths(100)
    # dvl 2 Hz at 10 Hz: period 5; heading 3 Hz: period round(3.33) = 3
    seen, states = run(noisy(dvl={**NOISY["dvl"], "rate": 2.0}, heading={**NOISY["heading"], "rate": 3.0}), truth)
    every, _ = run(noisy(), truth)
    for k in range(100):
        for j, period in ((VIEW.u, 5), (VIEW.v, 5), (VIEW.w, 5), (VIEW.psi, 3)):
            due = k - k % period
            assert seen[k, j] == every[due, j]  # the measurement of the last due sample, exactly
            assert states[k, NAVSTATE.fresh + j] == (1.0 if k % period == 0 else 0.0)
        assert seen[k, VIEW.z] == every[k, VIEW.z]  # rate 0: every sample
    assert len(np.unique(seen[:, VIEW.u])) == 20  # it did change at each of its samples


# --- ideal and missing measurements --------------------------------------------------------------------------------
def test_default_sensors_show_the_truth_bit_for_bit():
    truth = moving_truths(300)
    truth[5, VIEW.psi] = math.pi  # the edge of (-pi, pi] is kept
    truth[6, :] = -0.0
    seen, _ = run(Sensors(enabled=True, seed=9), truth)
    assert np.array_equal(seen.view(np.int64), truth.view(np.int64))


def test_a_compass_reads_the_wrapped_heading():
    truth = moving_truths(50)
    truth[:, VIEW.psi] += np.linspace(-20.0, 20.0, 50)
    seen, _ = run(Sensors(enabled=True), truth)
    assert np.all((seen[:, VIEW.psi] > -math.pi) & (seen[:, VIEW.psi] <= math.pi))
    assert np.array_equal(seen[:, VIEW.psi], [wrap_angle(p) for p in truth[:, VIEW.psi]])


def test_a_disabled_channel_shows_the_truth_with_no_estimator():
    truth = moving_truths(100)
    seen, states = run(noisy(gyro={**NOISY["gyro"], "enabled": False}), truth)
    gyro = [VIEW.q, VIEW.r]
    assert np.array_equal(seen[:, gyro], truth[:, gyro])
    assert np.all(states[:, NAVSTATE.fresh + VIEW.q] == 0.0)
    assert np.all(seen[:, VIEW.u] != truth[:, VIEW.u])  # the others are still measured


def test_sensors_off_compute_nothing():
    truth = moving_truths(20)
    nav = noisy(enabled=False, estimator="ekf").pack(TS)
    ns, out = np.full(N_NAVSTATE, np.nan), np.empty(N_VIEW)
    for k in range(20):
        navigation_sample(nav, ns, truth[k], k, TS, out)
        assert np.array_equal(out, truth[k])
    assert np.all(np.isnan(ns))  # the state was never touched


def _dive_and_surface(n: int) -> np.ndarray:
    """A vehicle moving north at 1 m per sample: deep (2 m) for k < 30 and 60 <= k < 90, at 0.2 m otherwise."""
    truth = np.zeros((n, N_VIEW))
    truth[:, VIEW.x] = np.arange(n, dtype=float)
    truth[:, VIEW.y] = 5.0
    truth[:, VIEW.u] = 1.0 / TS
    k = np.arange(n)
    truth[:, VIEW.z] = np.where((k < 30) | ((k >= 60) & (k < 90)), 2.0, 0.2)
    return truth


def test_a_position_fix_below_max_depth_is_held_with_no_estimator():
    truth = _dive_and_surface(120)
    position = {"noise": 1.5, "rate": 1.0, "max_depth": 0.5}  # period 10
    seen, states = run(Sensors(enabled=True, seed=3, position=position), truth)
    xy = [VIEW.x, VIEW.y]
    assert np.array_equal(seen[:30, xy], np.tile(truth[0, xy], (30, 1)))  # the true initial position, held
    assert np.all(states[:30, NAVSTATE.fresh + VIEW.x] == 0.0)
    fixes = [k for k in range(120) if k % 10 == 0 and truth[k, VIEW.z] <= 0.5]
    assert fixes == [30, 40, 50, 90, 100, 110]
    for k in range(30, 120):
        last = max(f for f in fixes if f <= k)
        assert np.array_equal(seen[k, xy], seen[last, xy])  # held from the last available fix
        assert states[k, NAVSTATE.fresh + VIEW.x] == (1.0 if k == last else 0.0)
    assert np.all(seen[fixes][:, xy] != truth[fixes][:, xy])  # fixes are noisy measurements


def test_a_position_fix_below_max_depth_gives_no_ekf_update():
    truth = _dive_and_surface(120)
    common = {"enabled": True, "seed": 3, "estimator": "ekf", **NOISY}
    with_fix, s_fix = run(Sensors(**{**common, "position": {"noise": 1.5, "rate": 1.0, "max_depth": 0.5}}), truth)
    no_fix, s_none = run(Sensors(**{**common, "position": {"noise": 1.5, "rate": 1.0, "enabled": False}}), truth)
    cov = slice(NAVSTATE.cov, NAVSTATE.cov + N_VIEW * N_VIEW)
    # deep from the start: the filter with the fix channel on is the filter without it, bit for bit
    assert np.array_equal(with_fix[:30], no_fix[:30]) and np.array_equal(s_fix[:30, cov], s_none[:30, cov])
    # the first fix at the surface (k = 30) is an update: in information form it adds e_x e_x^T / R (and the same
    # for y) to the inverse of the fix-free posterior, so P_xx <= P R / (P + R) with P the fix-free P_xx
    # (Sherman-Morrison; 1e-12: rounding of a few operations on numbers of order 1)
    pxx = NAVSTATE.cov + VIEW.x * (N_VIEW + 1)
    p, r = s_none[30, pxx], 1.5**2
    assert s_fix[30, pxx] <= p * r / (p + r) * (1.0 + 1e-12)
    assert np.all(s_fix[:30, pxx] == s_none[:30, pxx])
    assert not np.array_equal(with_fix[30], no_fix[30])
