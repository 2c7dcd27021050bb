"""Suite-level statistics (auvtrack.suite_stats): scores, IQM, probability of improvement, performance profiles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure
from rliable import metrics as rl_metrics
from scipy import integrate, stats

from auvtrack.errors import ConfigError
from auvtrack.plots.suite import plot_performance_profiles
from auvtrack.suite_stats import (
    _poi,
    iqm,
    iqm_intervals,
    normalised_scores,
    performance_profile,
    probability_of_improvement,
)


def test_scores_are_the_reference_mean_over_the_rmse_and_zero_when_diverged():
    rmse = {"PID": {"depth": [1.0, 3.0], "speed": [0.1, 0.1]}, "FLC": {"depth": [4.0, math.nan], "speed": [0.05, 0.2]}}
    s = normalised_scores(rmse)
    np.testing.assert_allclose(s["PID"], [[2.0, 1.0], [2.0 / 3.0, 1.0]])  # columns: tasks in the reference's order
    np.testing.assert_allclose(s["FLC"], [[0.5, 2.0], [0.0, 0.5]])
    with pytest.raises(ConfigError, match=r"^reference:"):
        normalised_scores(rmse, reference="FAPID")
    with pytest.raises(ConfigError, match=r"^rmse\.FLC:"):
        normalised_scores({"PID": {"a": [1.0]}, "FLC": {"b": [1.0]}})


def test_iqm_and_probability_of_improvement_agree_with_rliable():
    rng = np.random.default_rng(0)
    x = rng.integers(0, 5, size=(7, 4)).astype(float)  # integer scores: ties between X and Y
    y = rng.integers(0, 5, size=(9, 4)).astype(float)
    y[:, 2] = 3.0
    x[:, 2] = 3.0  # identical columns: rliable's 0.5
    assert iqm(x) == rl_metrics.aggregate_iqm(x)
    # the vectorised form the bootstrap uses is rliable's Mann-Whitney form
    assert _poi(x, y) == pytest.approx(rl_metrics.probability_of_improvement(x, y), abs=1e-12)
    assert _poi(y, x) == pytest.approx(rl_metrics.probability_of_improvement(y, x), abs=1e-12)
    out = probability_of_improvement({"X": x, "Y": y}, n_boot=200)
    assert out[("X", "Y")][0] == pytest.approx(rl_metrics.probability_of_improvement(x, y))
    assert out[("X", "Y")][0] + out[("Y", "X")][0] == pytest.approx(1.0)
    assert iqm_intervals({"X": x}, n_boot=200)["X"][0] == rl_metrics.aggregate_iqm(x)


def test_bootstrap_is_stratified_by_task():
    # each task's runs all score the same: a stratified resample is the same multiset every time, a pooled one is not
    s = np.column_stack([np.full(4, 1.0), np.full(4, 3.0)])
    m, lo, hi = iqm_intervals({"A": s}, n_boot=500)["A"]
    assert lo == hi == m == 2.0
    p = performance_profile(s, [0.5, 2.0, 3.5], n_boot=500)
    np.testing.assert_array_equal(p.fraction, [1.0, 0.5, 0.0])
    np.testing.assert_array_equal(p.low, p.high)


def _trimmed_mean_sd(n, alpha=0.25):
    """Asymptotic standard deviation of the alpha-trimmed mean of n standard normal values."""
    c = stats.norm.ppf(1 - alpha)
    inner = integrate.quad(lambda t: t * t * stats.norm.pdf(t), -c, c)[0]
    return math.sqrt((inner + 2 * alpha * c * c) / (1 - 2 * alpha) ** 2 / n)


def test_iqm_interval_has_the_width_of_the_trimmed_mean_and_covers_it():
    rng = np.random.default_rng(11)
    n, sd = 400, 0.2
    s = 1.0 + sd * rng.standard_normal((n, 1))  # one task; the population IQM is 1 (symmetric)
    m, lo, hi = iqm_intervals({"A": s}, n_boot=4000, seed=3)["A"]
    assert lo < 1.0 < hi and lo < m < hi
    assert hi - lo == pytest.approx(2 * 1.96 * sd * _trimmed_mean_sd(n), rel=0.15)


def test_probability_of_improvement_interval_covers_the_known_value():
    rng = np.random.default_rng(12)
    mu = 0.5
    x, y = mu + rng.standard_normal((300, 2)), rng.standard_normal((300, 2))
    p, lo, hi = probability_of_improvement({"X": x, "Y": y}, n_boot=1000, seed=1)[("X", "Y")]
    truth = stats.norm.cdf(mu / math.sqrt(2))  # P(X > Y) for X ~ N(mu, 1), Y ~ N(0, 1)
    assert lo < truth < hi and lo < p < hi
    assert hi - lo < 0.12  # 600 runs per controller resolve it to a few hundredths
    disjoint = probability_of_improvement({"X": x + 10, "Y": y}, n_boot=200)[("X", "Y")]
    assert disjoint == (1.0, 1.0, 1.0)


def test_performance_profile_counts_runs_above_each_tau():
    rng = np.random.default_rng(4)
    s = rng.uniform(0.0, 2.0, size=(50, 3))
    taus = np.linspace(0, 2, 11)
    p = performance_profile(s, taus, n_boot=300)
    np.testing.assert_allclose(p.fraction, [(s > t).mean() for t in taus])
    assert np.all(np.diff(p.fraction) <= 0) and np.all(p.low <= p.fraction + 1e-12)
    assert np.all(p.fraction <= p.high + 1e-12) and np.any(p.high > p.low)
    with pytest.raises(ConfigError, match=r"^taus:"):
        performance_profile(s, [])


def test_plot_performance_profiles_draws_one_curve_per_controller():
    s = np.linspace(0.5, 1.5, 20).reshape(10, 2)
    profiles = {"PID": performance_profile(s, n_boot=50), "FLC": performance_profile(1.2 * s, n_boot=50)}
    fig = plot_performance_profiles(profiles)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["PID", "FLC"]
    np.testing.assert_allclose(ax.lines[1].get_ydata(), profiles["FLC"].fraction)
    fig2 = Figure()
    ax2 = fig2.add_subplot()
    assert plot_performance_profiles(profiles, ax=ax2) is fig2
    with pytest.raises(ConfigError, match=r"^profiles:"):
        plot_performance_profiles({})
