"""Suite-level statistics over several tasks (experiments), after Agarwal et al., "Deep Reinforcement Learning at the
Edge of the Statistical Precipice" (NeurIPS 2021).

**Normalised score.** A controller's score on one run of a task is ``reference RMSE / its RMSE``, where the reference
is the mean RMSE of the baseline (the tuned PID) over its runs of that task: higher is better, 1 = the baseline's
mean, 2 = half its error; a run that diverged (non-finite RMSE) scores 0. Scores make tasks with errors in metres and
in radians, and of very different sizes, comparable.

**Statistics** (all over a matrix ``scores[run, task]`` per controller, every task with the same number of runs):

* the interquartile mean (IQM: the mean of the middle 50 % of all runs and tasks) with a stratified-bootstrap
  interval (:func:`iqm_intervals`);
* the probability of improvement ``P(X > Y)``: the probability that a run of X on a task scores higher than a run
  of Y on the same task (ties count one half), averaged over the tasks, with an interval
  (:func:`probability_of_improvement`);
* the performance profile: the fraction of runs (over all tasks) scoring above tau, over a grid of tau, with an
  interval band (:func:`performance_profile`; figure: :func:`auvtrack.plots.suite.plot_performance_profiles`).

The point estimates are rliable's (``rliable.metrics.aggregate_iqm`` and ``probability_of_improvement``; the tests
check the vectorised forms used in the bootstrap against them). The bootstrap and the profile are implemented here
because ``rliable.library`` (its ``StratifiedBootstrap`` and ``create_performance_profile``) imports ``arch``, which
does not import with pandas 3. The bootstrap is rliable's stratified one: each resample draws the runs of every
task independently, with replacement, within that task (the set of tasks is fixed, not resampled), and, for a pair,
independently for X and Y. This module depends on numpy, scipy, rliable.metrics and :mod:`auvtrack.errors` only.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.stats
from rliable import metrics as rl_metrics

from auvtrack.errors import ConfigError

__all__ = [
    "LEVEL",
    "N_BOOT",
    "TAUS",
    "PerformanceProfile",
    "iqm",
    "iqm_intervals",
    "normalised_scores",
    "performance_profile",
    "probability_of_improvement",
    "stratified_indices",
]

N_BOOT = 2000  # bootstrap resamples
LEVEL = 0.95  # confidence level
TAUS = np.linspace(0.0, 2.0, 81)  # default grid of the performance profile (normalised score)


def normalised_scores(
    rmse: Mapping[str, Mapping[str, Sequence[float]]], reference: str = "PID"
) -> dict[str, np.ndarray]:
    """Normalised scores ``mean RMSE of reference on the task / RMSE of the run`` (higher is better; module doc).

    Parameters
    ----------
    rmse : mapping
        ``{controller: {task: RMSEs of its runs}}`` (m or rad, one unit per task); every controller has the same
        tasks, and all its tasks the same number of runs (e.g. tuning replicates x draws, flattened).
    reference : str
        The baseline controller whose mean RMSE on each task is score 1.

    Returns
    -------
    dict
        ``{controller: ndarray (runs, tasks)}``, the tasks in the order of the reference's mapping; a non-finite
        RMSE (a diverged run) scores 0.
    """
    if reference not in rmse:
        raise ConfigError("reference", reference, f"must be one of the controllers {sorted(rmse)}")
    tasks = list(rmse[reference])
    if not tasks:
        raise ConfigError("rmse", reference, "the reference has no task")
    ref = {}
    for t in tasks:
        v = np.asarray(rmse[reference][t], dtype=float)
        v = v[np.isfinite(v)]
        if not v.size or v.mean() <= 0:
            raise ConfigError(f"rmse.{reference}.{t}", None, "the reference needs finite RMSEs with a positive mean")
        ref[t] = float(v.mean())
    out = {}
    for name, by_task in rmse.items():
        if set(by_task) != set(tasks):
            raise ConfigError(f"rmse.{name}", sorted(by_task), f"must have the reference's tasks {tasks}")
        cols = [np.asarray(by_task[t], dtype=float) for t in tasks]
        if len({c.size for c in cols}) != 1 or cols[0].size == 0:
            raise ConfigError(f"rmse.{name}", [c.size for c in cols], "every task needs the same number (> 0) of runs")
        m = np.stack(cols, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.array([ref[t] for t in tasks]) / m
        out[name] = np.where(np.isfinite(m) & (m > 0), s, 0.0)
    return out


def _matrix(scores: np.ndarray, name: str = "scores") -> np.ndarray:
    s = np.asarray(scores, dtype=float)
    if s.ndim != 2 or s.shape[0] < 1 or s.shape[1] < 1:
        raise ConfigError(name, s.shape, "must be a matrix (runs, tasks) with at least one run and one task")
    if not np.isfinite(s).all():
        raise ConfigError(name, None, "must be finite (a diverged run scores 0, see normalised_scores)")
    return s


def stratified_indices(rng: np.random.Generator, n_runs: int, n_tasks: int, n_boot: int) -> np.ndarray:
    """Run indices of ``n_boot`` stratified resamples: for each task, ``n_runs`` runs drawn with replacement.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of the resampling.
    n_runs, n_tasks : int
        Shape of the score matrix.
    n_boot : int
        Number of resamples.

    Returns
    -------
    ndarray (n_boot, n_runs, n_tasks) of int
        ``scores[idx[k], arange(n_tasks)]`` is resample k: run indices stay within their task's column.
    """
    return rng.integers(0, n_runs, size=(n_boot, n_runs, n_tasks))


def _resample(scores: np.ndarray, idx: np.ndarray) -> np.ndarray:
    return scores[idx, np.arange(scores.shape[1])]  # (n_boot, runs, tasks)


def _interval(samples: np.ndarray, level: float) -> tuple[float, float]:
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(samples, [alpha, 1.0 - alpha], axis=0)
    return lo, hi


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean of all runs and tasks (rliable's ``aggregate_iqm``: the 25 % trimmed mean).

    Parameters
    ----------
    scores : ndarray (runs, tasks)
        Normalised scores [-].

    Returns
    -------
    float
        IQM [-].
    """
    return float(rl_metrics.aggregate_iqm(_matrix(scores)))


def iqm_intervals(
    scores: Mapping[str, np.ndarray], *, n_boot: int = N_BOOT, seed: int = 0, level: float = LEVEL
) -> dict[str, tuple[float, float, float]]:
    """IQM of each controller's scores with its stratified-bootstrap interval.

    Parameters
    ----------
    scores : mapping
        ``{controller: ndarray (runs, tasks)}`` of normalised scores (:func:`normalised_scores`).
    n_boot : int
        Bootstrap resamples.
    seed : int
        Seed of the resampling (controller k uses the k-th spawned stream).
    level : float
        Confidence level.

    Returns
    -------
    dict
        ``{controller: (iqm, low, high)}`` [-].
    """
    out = {}
    streams = np.random.SeedSequence(seed).spawn(len(scores))
    for ss, (name, s) in zip(streams, scores.items(), strict=True):
        s = _matrix(s, f"scores.{name}")
        rs = _resample(s, stratified_indices(np.random.default_rng(ss), *s.shape, n_boot))
        boot = scipy.stats.trim_mean(rs.reshape(n_boot, -1), 0.25, axis=1)
        lo, hi = _interval(boot, level)
        out[name] = (iqm(s), float(lo), float(hi))
    return out


def _poi(x: np.ndarray, y: np.ndarray) -> float:
    """P(X > Y) averaged over tasks, for ``x (runs_x, tasks)`` and ``y (runs_y, tasks)``.

    Equal to rliable's Mann-Whitney form, U / (n_x n_y) with ties counted one half (0.5 for identical columns),
    counted by sorting (n log n) rather than by comparing every pair, so a bootstrap of hundreds of runs is cheap.
    """
    total = 0.0
    for t in range(x.shape[1]):
        ys = np.sort(y[:, t])
        below = np.searchsorted(ys, x[:, t], side="left")  # runs of Y strictly below each run of X
        ties = np.searchsorted(ys, x[:, t], side="right") - below
        total += (below.sum() + 0.5 * ties.sum()) / (x.shape[0] * y.shape[0])
    return total / x.shape[1]


def probability_of_improvement(
    scores: Mapping[str, np.ndarray], *, n_boot: int = N_BOOT, seed: int = 0, level: float = LEVEL
) -> dict[tuple[str, str], tuple[float, float, float]]:
    """P(X > Y) for every ordered pair of controllers, with a stratified, independent bootstrap interval.

    Parameters
    ----------
    scores : mapping
        ``{controller: ndarray (runs, tasks)}`` of normalised scores (the same tasks; runs may differ).
    n_boot : int
        Bootstrap resamples (runs of X and of Y resampled independently within each task).
    seed : int
        Seed of the resampling.
    level : float
        Confidence level.

    Returns
    -------
    dict
        ``{(X, Y): (p, low, high)}`` for every X != Y; ``p`` is rliable's ``probability_of_improvement`` (higher
        score is better: p > 0.5 says a run of X tends to beat a run of Y on the same task).
    """
    names = list(scores)
    mats = {n: _matrix(scores[n], f"scores.{n}") for n in names}
    if len({m.shape[1] for m in mats.values()}) > 1:
        raise ConfigError("scores", {n: m.shape for n, m in mats.items()}, "every controller needs the same tasks")
    pairs = [(x, y) for x in names for y in names if x != y]
    out = {}
    streams = np.random.SeedSequence(seed).spawn(max(1, len(pairs)))
    for ss, (x, y) in zip(streams, pairs, strict=False):
        rng = np.random.default_rng(ss)
        sx, sy = mats[x], mats[y]
        bx = _resample(sx, stratified_indices(rng, *sx.shape, n_boot))
        by = _resample(sy, stratified_indices(rng, *sy.shape, n_boot))
        boot = np.array([_poi(bx[k], by[k]) for k in range(n_boot)])
        lo, hi = _interval(boot, level)
        out[(x, y)] = (float(rl_metrics.probability_of_improvement(sx, sy)), float(lo), float(hi))
    return out


@dataclass(frozen=True)
class PerformanceProfile:
    """Fraction of runs (all tasks) with a normalised score above each tau, with a bootstrap band.

    Attributes
    ----------
    taus : ndarray (k,)
        Score thresholds [-].
    fraction : ndarray (k,)
        Fraction of runs scoring > tau [-].
    low, high : ndarray (k,)
        Pointwise stratified-bootstrap interval of ``fraction`` [-].
    """

    taus: np.ndarray
    fraction: np.ndarray
    low: np.ndarray
    high: np.ndarray


def performance_profile(
    scores: np.ndarray,
    taus: Sequence[float] | np.ndarray = TAUS,
    *,
    n_boot: int = N_BOOT,
    seed: int = 0,
    level: float = LEVEL,
) -> PerformanceProfile:
    """The run-score distribution ``F(tau) = fraction of runs with score > tau`` (rliable's performance profile).

    Parameters
    ----------
    scores : ndarray (runs, tasks)
        Normalised scores of one controller [-].
    taus : sequence of float
        Thresholds [-].
    n_boot : int
        Bootstrap resamples of the band (stratified by task).
    seed : int
        Seed of the resampling.
    level : float
        Confidence level of the band.

    Returns
    -------
    PerformanceProfile
    """
    s = _matrix(scores)
    t = np.asarray(taus, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.isfinite(t).all():
        raise ConfigError("taus", taus, "must be a non-empty 1-D grid of finite thresholds")
    fraction = (s.reshape(-1, 1) > t).mean(axis=0)
    rng = np.random.default_rng(seed)
    boot = np.empty((n_boot, t.size))
    block = max(1, 2_000_000 // (s.size * t.size))
    for start in range(0, n_boot, block):
        m = min(n_boot, start + block) - start
        rs = _resample(s, stratified_indices(rng, *s.shape, m)).reshape(m, -1)
        boot[start : start + m] = (rs[:, :, None] > t).mean(axis=1)
    lo, hi = _interval(boot, level)
    return PerformanceProfile(taus=t, fraction=fraction, low=np.asarray(lo), high=np.asarray(hi))
