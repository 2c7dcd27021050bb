"""The one definition of a verdict: interval, practical margin and wording, for every comparison of two controllers.

``reproduce`` and ``run --draws`` (:mod:`auvtrack.comparison`), campaigns and their reports all decide a pair
(A, B) the same way, from the 95 % bootstrap interval [lo, hi] of the mean difference ``metric_A - metric_B`` (an
error metric: lower is better) and a practical margin ``delta = margin * |mean_A + mean_B| / 2``, relative to the
pair's mean (default 1 %: a difference smaller than that is of no interest to anyone choosing a controller,
however many draws resolve it):

* ``"<A> better"`` if ``hi < -delta``, ``"<B> better"`` if ``lo > delta``;
* ``"equivalent"`` if ``-delta < lo`` and ``hi < delta``;
* ``"not distinguishable"`` otherwise (``"not distinguishable (no finite pairs)"`` when the interval is not finite).

The verdict is also given at every margin of :data:`MARGINS` (0.5, 1 and 2 %) so that a reader sees whether it
hangs on the choice of margin.

When each family's tuning was replicated (R seeds), :func:`hierarchical_bootstrap` resamples the replicates of each
family and the shared draws, so an optimiser's luck is inside the interval (the model is the stratified bootstrap
of Agarwal et al., NeurIPS 2021, as in rliable). This module depends on numpy and :mod:`auvtrack.errors` only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from auvtrack.errors import ConfigError

__all__ = [
    "DEFAULT_MARGIN",
    "LEVEL",
    "MARGINS",
    "N_BOOT",
    "PairResult",
    "finite_mean",
    "hierarchical_bootstrap",
    "margin_delta",
    "margin_label",
    "pair_verdict",
    "verdict",
    "verdicts_by_margin",
]

MARGINS = (0.005, 0.01, 0.02)  # practical margins reported, relative to the pair's mean
DEFAULT_MARGIN = 0.01  # the margin of the headline verdict (README, reproduce)
LEVEL = 0.95  # confidence level of every interval
N_BOOT = 2000  # bootstrap resamples
_INDEX_BUDGET = 2_000_000  # entries of one block of resampled indices (~16 MB), as in auvtrack.stats


def margin_label(margin: float) -> str:
    """The label of a relative margin in reports and JSON: 0.005 -> ``"0.5%"``, 0.01 -> ``"1%"``.

    Parameters
    ----------
    margin : float
        Relative margin [-].

    Returns
    -------
    str
        The margin in percent, without trailing zeros.
    """
    return f"{100 * margin:g}%"


def margin_delta(mean_a: float, mean_b: float, margin: float = DEFAULT_MARGIN) -> float:
    """The practical margin of a pair in the metric's unit: ``margin * |mean_a + mean_b| / 2``.

    Parameters
    ----------
    mean_a, mean_b : float
        Mean metric of each controller (m or rad, for an RMSE).
    margin : float
        Relative margin [-], >= 0.

    Returns
    -------
    float
        The margin [metric's unit]; NaN if a mean is not finite (the verdict is then "not distinguishable").
    """
    if not (margin >= 0 and math.isfinite(margin)):
        raise ConfigError("margin", margin, "must be a finite relative margin >= 0")
    return margin * abs(0.5 * (mean_a + mean_b))


def verdict(a: str, b: str, lo: float, hi: float, delta: float = 0.0) -> str:
    """The verdict text for a 95 % interval [lo, hi] of mean(metric_a - metric_b) with practical margin ``delta``.

    Parameters
    ----------
    a, b : str
        Names of the two controllers.
    lo, hi : float
        The 95 % interval of the mean paired difference, in the metric's unit (m or rad).
    delta : float
        Practical-equivalence margin, same unit (>= 0; see :func:`margin_delta`).

    Returns
    -------
    str
        ``"<a> better"``, ``"<b> better"``, ``"equivalent"`` or ``"not distinguishable"`` (with a reason if no finite
        pairs).
    """
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return "not distinguishable (no finite pairs)"
    if hi < -delta:
        return f"{a} better"
    if lo > delta:
        return f"{b} better"
    if -delta < lo and hi < delta:
        return "equivalent"
    return "not distinguishable"


def verdicts_by_margin(
    a: str, b: str, lo: float, hi: float, mean_a: float, mean_b: float, margins: tuple[float, ...] = MARGINS
) -> dict[str, str]:
    """The verdict of a pair at every relative margin, keyed by :func:`margin_label` (``"0.5%"``, ``"1%"``, ...).

    Parameters
    ----------
    a, b : str
        Names of the two controllers.
    lo, hi : float
        The 95 % interval of mean(metric_a - metric_b) [metric's unit].
    mean_a, mean_b : float
        Each controller's mean metric [metric's unit]: the margins are relative to their mean.
    margins : tuple of float
        Relative margins [-].

    Returns
    -------
    dict
        Label -> verdict text.
    """
    return {margin_label(m): verdict(a, b, lo, hi, margin_delta(mean_a, mean_b, m)) for m in margins}


def _as_replicates(x: np.ndarray, name: str) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[0] < 1 or x.shape[1] < 1:
        raise ConfigError(name, x.shape, "must be an array (replicates, draws) or (draws,) with at least one entry")
    return x


def hierarchical_bootstrap(
    a: np.ndarray,
    b: np.ndarray,
    *,
    n_boot: int = N_BOOT,
    seed: int | np.random.SeedSequence = 0,
    level: float = LEVEL,
    paired_replicates: bool = False,
) -> tuple[float, float, float]:
    """Mean difference A - B over tuning replicates and paired draws, with a two-level bootstrap interval.

    Each bootstrap sample draws, with replacement, R_a replicate indices of A and R_b of B, and n draw indices
    shared by both (draw i is the same scenario for every controller: the draws are paired); its statistic is the
    mean over the resampled cells of A minus that of B. The replicate indices are drawn independently for the two
    families, or, with ``paired_replicates`` (and R_a = R_b), once for both: replicate k of every tuned family
    comes from the same run k of the tuning protocol (FLC_k and FAPID_k are tuned beside PID_k, FAPID_k on
    K0 = PID_k), so that run is the unit that is resampled. The interval is the percentile interval of these
    statistics, so the spread between tuning replicates is inside it. With R_a = R_b = 1 it is exactly
    :func:`auvtrack.stats.bootstrap_paired_difference` (same seed, same resamples, same interval).

    Parameters
    ----------
    a : ndarray (R_a, n) or (n,)
        Metric of A (an RMSE in m or rad) on replicate r of its tuning and draw i.
    b : ndarray (R_b, n) or (n,)
        Metric of B on the same n draws.
    n_boot : int
        Bootstrap resamples.
    seed : int or SeedSequence
        Seed of the resampling (same seed, same interval).
    level : float
        Confidence level, in (0, 1).
    paired_replicates : bool
        Resample the replicates of A and B jointly (replicate k of both is run k of one protocol; needs
        R_a = R_b).

    Returns
    -------
    (mean, low, high) : floats
        Mean difference and its interval [metric's unit]; NaN if no draw is left. A draw with a non-finite value in
        any replicate of A or B is dropped (as a pair with a non-finite member is in the paired bootstrap).
    """
    a, b = _as_replicates(a, "a"), _as_replicates(b, "b")
    if a.shape[1] != b.shape[1]:
        raise ConfigError("b", b.shape, f"must have the draws of a ({a.shape[1]}) on its second axis")
    if not 0.0 < level < 1.0:
        raise ConfigError("level", level, "must be in (0, 1)")
    if int(n_boot) < 1:
        raise ConfigError("n_boot", n_boot, "must be >= 1")
    keep = np.isfinite(a).all(axis=0) & np.isfinite(b).all(axis=0)
    a, b = a[:, keep], b[:, keep]
    (ra, n), rb = a.shape, b.shape[0]
    if paired_replicates and ra != rb:
        raise ConfigError("b", b.shape, f"paired replicates need as many as a's ({ra})")
    if n == 0:
        return math.nan, math.nan, math.nan
    rng = np.random.default_rng(seed)
    means = np.empty(n_boot)
    block = max(1, _INDEX_BUDGET // (n * max(ra, rb)))
    if ra == rb == 1:
        d = a[0] - b[0]  # one replicate each: the paired bootstrap, resample for resample
        for start in range(0, n_boot, block):
            stop = min(n_boot, start + block)
            means[start:stop] = d[rng.integers(0, n, size=(stop - start, n))].mean(axis=1)
        mean = float(d.mean())
    else:
        for start in range(0, n_boot, block):
            m = min(n_boot, start + block) - start
            # a family with one replicate has nothing to resample (and draws nothing, so the stream stays aligned)
            if paired_replicates and ra > 1:  # run k of the protocol: one index for both families
                k = rng.integers(0, ra, size=(m, ra))
                abar, bbar = a[k].mean(axis=1), b[k].mean(axis=1)
            else:
                abar = a[rng.integers(0, ra, size=(m, ra))].mean(axis=1) if ra > 1 else np.broadcast_to(a, (m, n))
                bbar = b[rng.integers(0, rb, size=(m, rb))].mean(axis=1) if rb > 1 else np.broadcast_to(b, (m, n))
            j = rng.integers(0, n, size=(m, n))
            means[start : start + m] = np.take_along_axis(abar - bbar, j, axis=1).mean(axis=1)
        mean = float(a.mean() - b.mean())
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(means, [alpha, 1.0 - alpha])
    return mean, float(lo), float(hi)


@dataclass(frozen=True)
class PairResult:
    """The comparison of controllers ``a`` and ``b`` (metric_a - metric_b): interval and verdicts.

    Attributes
    ----------
    a, b : str
        Names of the controllers.
    mean_difference : float
        Mean of metric_a - metric_b [metric's unit].
    ci95 : (float, float)
        Bootstrap interval of the mean difference at :data:`LEVEL` [metric's unit].
    mean_a, mean_b : float
        Each controller's mean metric over its finite values [metric's unit] (the margin is relative to them).
    verdict : str
        The verdict at ``margin`` (:func:`verdict`).
    margin : float
        The relative margin of ``verdict`` [-].
    by_margin : dict
        The verdict at every margin of :data:`MARGINS`, keyed ``"0.5%"``, ``"1%"``, ``"2%"``.
    """

    a: str
    b: str
    mean_difference: float
    ci95: tuple[float, float]
    mean_a: float
    mean_b: float
    verdict: str
    margin: float = DEFAULT_MARGIN
    by_margin: dict[str, str] = field(default_factory=dict)


def finite_mean(x: np.ndarray) -> float:
    """Mean of the finite entries of ``x``: a controller's mean over its runs that did not diverge.

    Parameters
    ----------
    x : array_like
        Metric values (any unit; NaN or inf for a diverged run).

    Returns
    -------
    float
        Their mean in the same unit, NaN if none is finite.
    """
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(x.mean()) if x.size else math.nan


def pair_verdict(
    a: np.ndarray,
    b: np.ndarray,
    *,
    names: tuple[str, str] = ("A", "B"),
    n_boot: int = N_BOOT,
    seed: int | np.random.SeedSequence = 0,
    margin: float = DEFAULT_MARGIN,
    margins: tuple[float, ...] = MARGINS,
    paired_replicates: bool = False,
) -> PairResult:
    """Interval (:func:`hierarchical_bootstrap`) and verdicts of a pair, at ``margin`` and at every one of ``margins``.

    Parameters
    ----------
    a : ndarray (R_a, n) or (n,)
        Metric of A (lower is better, e.g. an RMSE in m) per tuning replicate and draw.
    b : ndarray (R_b, n) or (n,)
        Metric of B on the same draws.
    names : (str, str)
        Names of A and B in the verdict text.
    n_boot : int
        Bootstrap resamples.
    seed : int or SeedSequence
        Seed of the bootstrap.
    margin : float
        Relative margin of the headline verdict [-].
    margins : tuple of float
        Relative margins of ``by_margin`` [-].
    paired_replicates : bool
        Resample the two families' replicates jointly (:func:`hierarchical_bootstrap`).

    Returns
    -------
    PairResult
    """
    mean, lo, hi = hierarchical_bootstrap(a, b, n_boot=n_boot, seed=seed, paired_replicates=paired_replicates)
    ma, mb = finite_mean(a), finite_mean(b)
    na, nb = names
    return PairResult(
        a=na,
        b=nb,
        mean_difference=mean,
        ci95=(lo, hi),
        mean_a=ma,
        mean_b=mb,
        verdict=verdict(na, nb, lo, hi, margin_delta(ma, mb, margin)),
        margin=margin,
        by_margin=verdicts_by_margin(na, nb, lo, hi, ma, mb, margins),
    )
