"""Consistency of the navigation EKF: the normalised innovation squared (NIS) of each scalar channel is near 1.

The statistic (:func:`auvtrack.navigation.mean_nis`): per view component ``j``, the time average of
``nu_k^2 / S_k`` over the samples ``k`` at which ``j`` is measured, after a transient of ``TRANSIENT`` s, with
``nu_k`` the measurement minus the filter's prediction and ``S_k = P_{k|k-1, jj} + R_j`` the variance the filter
assigns to it. It is 1 for a filter whose ``Q`` and ``R`` are the truth's. The innovations are not recorded by the
kernel: :func:`auvtrack.navigation.innovations` replays the package's own navigation step on the run's true view
(recorded at every sample), which reproduces the in-loop filter bit for bit (checked below).

Band: every channel's mean within ``BAND`` = [0.5, 2] on every shipped noisy run. The chi-square interval of the mean
of n samples of a consistent filter is much tighter (99.9 %: [0.85, 1.16] for the 890 position fixes of a helix
run, [0.98, 1.02] for its 44 500 gyro samples), but the shipped truth is not the filter's model: its velocities and
rates change smoothly, as the controllers drive them, not as random walks, so even the best constant ``Q`` leaves a
deterministic bias that more samples do not shrink. A factor 2 either way says the filter's own variance of what it
will see next is within a factor 2 of the actual one (its standard deviation within 1.4), and each channel is
neither passed through nearly unfiltered (the old defaults: 0.25-0.36 for the DVL, 0.04 for the gyros) nor trusted
to a prediction that lags.

The transient: the filter starts at the true view with the default initial covariance (1 m, 1 deg, 0.1 m/s,
1 deg/s), larger than its error, so its first innovations are smaller than their ``S``; 10 s are ten position
fixes and fifty DVL samples, after which the covariance has settled.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2

from auvtrack.model import paper5dof
from auvtrack.navigation import (
    N_VIEW,
    NAV,
    VIEW,
    EkfSettings,
    Sensors,
    innovations,
    mean_nis,
    model_error_psd,
    true_views,
)
from auvtrack.navigation.config import _GROUPS
from auvtrack.navigation.consistency import VIEW_NAMES
from auvtrack.scenarios.loader import load_scenario
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.runner import run_batch_specs

NOISY = ("remus100/helix_noisy", "remus100/lawnmower_noisy", "remus100/alos_waypoints_noisy")
BAND = (0.5, 2.0)
TRANSIENT = 10.0  # s


def statistics(name: str, overrides: dict | None = None) -> list[dict]:
    """Every compared controller of a shipped noisy scenario: its NIS per channel and the rule's densities.

    ``overrides`` go to the scenario (e.g. other ``sensors.ekf`` settings); the run is recorded at every sample.
    """
    sc = load_scenario(name, {"simulation.record_every": 1, **(overrides or {})})
    ts = sc.simulation.sample_time
    periods = sc.sensors.pack(ts)[NAV.period : NAV.period + N_VIEW]
    out = []
    for res in run_batch_specs(scenario_runs(sc), sc.simulation):
        truth = true_views(res)
        nu, s, x_hat = innovations(sc.sensors, truth, ts)
        recorded = {VIEW.x: "nav_x", VIEW.y: "nav_y", VIEW.z: "nav_z", VIEW.psi: "nav_psi"}
        out.append({
            "run": f"{name} {res.label}",
            "replayed": all(np.array_equal(x_hat[:, j], res[col]) for j, col in recorded.items()),
            "nis": mean_nis(nu, s, ts, TRANSIENT),
            "psd": model_error_psd(truth, ts, periods),
        })  # fmt: skip
    return out


@pytest.fixture(scope="module")
def shipped() -> list[dict]:
    return [row for name in NOISY for row in statistics(name)]


def test_the_replay_is_the_filter_in_the_loop(shipped):
    # the replayed estimate is what the controllers saw, bit for bit: the innovations are the in-loop filter's
    assert len(shipped) >= 3 * 5
    assert all(row["replayed"] for row in shipped)


def test_every_channel_is_consistent_on_the_shipped_noisy_scenarios(shipped):
    outside = []
    for row in shipped:
        assert set(row["nis"]) == set(VIEW_NAMES)  # the whole suite measures every component
        outside += [(row["run"], ch, round(v, 3)) for ch, v in row["nis"].items() if not BAND[0] <= v <= BAND[1]]
    assert not outside, outside


def test_the_default_process_noise_follows_its_rule(shipped):
    # the rule (EkfSettings' doc): a group's density is the largest model error per second of its components over
    # the shipped noisy runs, rounded up to one significant figure, so the default covers it by less than 2x
    ekf = EkfSettings()
    for group, (comps, factor) in _GROUPS.items():
        rule = max(float(np.max(row["psd"][list(comps)])) for row in shipped) / factor**2  # configured units
        default = getattr(ekf, f"{group}_psd")
        assert rule <= default < 2.0 * rule, (group, rule, default)


# --- a truth that is the filter's model: the statistic is 1 within the chi-square interval ------------------------
TS = 0.02
N = 20_000  # 400 s
TRUE = {"position_psd": 1e-4, "attitude_psd": 1e-3, "velocity_psd": 1e-3, "rate_psd": 2e-5}  # |theta| << 85 deg
# the shipped suite but for the gyros: a rate random walk slow enough to keep the pitch small changes by far less
# than a 0.1 deg/s gyro's noise between two 50 Hz readings, and then no Q makes a difference the statistic can see;
# a precise gyro read at 5 Hz sees it (q T / R = 0.16, as for the DVL: 0.5)
SUITE = {
    "enabled": True, "seed": 3, "estimator": "ekf",
    "depth": {"noise": 0.05, "rate": 10.0}, "pitch": {"noise": 0.2}, "heading": {"noise": 1.0, "rate": 10.0},
    "gyro": {"noise": 0.005, "rate": 5.0}, "dvl": {"noise": 0.02, "rate": 5.0}, "position": {"noise": 2.0, "rate": 1.0},
}  # fmt: skip
EXACT_START = {f"{g}_sigma": 0.0 for g in ("position", "attitude", "velocity", "rate")}  # the start is known exactly


def model_truth(seed: int = 11) -> np.ndarray:
    """A truth drawn from the filter's own model: forward-Euler kinematics plus white noise of density TRUE."""
    q = EkfSettings(**TRUE).process_psd()  # SI and radians, per component
    rng = np.random.default_rng(seed)
    w = rng.standard_normal((N, N_VIEW)) * np.sqrt(q * TS)
    x = np.empty((N, N_VIEW))
    x[0] = (0.0, 0.0, 10.0, 0.0, 0.3, 1.5, 0.0, 0.0, 0.0, 0.02)
    for k in range(N - 1):
        x[k + 1] = x[k] + w[k]
        x[k + 1, :5] += TS * np.array(paper5dof.kinematics(x[k]))
    return x


@pytest.fixture(scope="module")
def truth() -> np.ndarray:
    x = model_truth()
    assert np.max(np.abs(x[:, VIEW.theta])) < math.radians(60.0)  # far from the kinematics' singularity
    return x


def _nis(truth: np.ndarray, scale: float) -> dict[str, tuple[float, int]]:
    """Mean NIS and sample count per channel of a filter whose Q is ``scale`` times the truth's, R the truth's."""
    ekf = {key: value * scale for key, value in TRUE.items()} | EXACT_START
    nu, s, _ = innovations(Sensors(**SUITE, ekf=ekf), truth, TS)
    counts = {name: int(np.count_nonzero(~np.isnan(nu[:, j]))) for j, name in enumerate(VIEW_NAMES)}
    return {name: (value, counts[name]) for name, value in mean_nis(nu, s, TS, 0.0).items()}


def _interval(n: int, p: float = 1e-3) -> tuple[float, float]:
    """Two-sided interval of the mean of n independent chi-square(1) samples, probability 1 - p."""
    return chi2.ppf(p / 2, n) / n, chi2.ppf(1 - p / 2, n) / n


def test_a_filter_with_the_true_q_and_r_has_a_statistic_of_one_within_the_chi_square_interval(truth):
    # Q and R are the truth's and the start is exact, so every innovation is N(0, S) and independent of the
    # others: n times the mean is chi-square with n degrees of freedom (the EKF's linearisation aside, negligible
    # at these small steps). 99.9 % per channel; every channel is measured
    stats = _nis(truth, 1.0)
    assert set(stats) == set(VIEW_NAMES)
    for name, (value, n) in stats.items():
        lo, hi = _interval(n)
        assert lo <= value <= hi, (name, value, n, lo, hi)


@pytest.mark.parametrize(("scale", "low"), [(100.0, True), (0.01, False)])
def test_a_filter_with_the_wrong_q_leaves_the_interval(truth, scale, low):
    # the statistic sees a wrong Q: 100 times too much makes the filter pass its rate and velocity measurements
    # through (mean below the interval, as the old defaults did), 100 times too little makes it lag (above)
    stats = _nis(truth, scale)
    for name in ("u", "v", "w", "q", "r"):
        value, n = stats[name]
        lo, hi = _interval(n)
        assert (value < lo) if low else (value > hi), (name, value, lo, hi)
