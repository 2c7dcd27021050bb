"""Small statistics shared by the comparison of experiments and the campaigns: the paired bootstrap."""

from __future__ import annotations

import math

import numpy as np


def bootstrap_paired_difference(
    a: np.ndarray, b: np.ndarray, *, n_boot: int = 2000, seed: int | np.random.SeedSequence = 0, level: float = 0.95
) -> tuple[float, float, float]:
    """Mean of ``a - b`` over paired samples and its percentile-bootstrap confidence interval.

    Parameters
    ----------
    a, b : ndarray (n,)
        Paired values (same run index); pairs with a non-finite member are dropped.
    n_boot : int
        Bootstrap resamples.
    seed : int or SeedSequence
        Seed of the resampling (same seed, same interval).
    level : float
        Confidence level.

    Returns
    -------
    (mean, low, high) : floats (NaN if no pair is left)
    """
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    d = d[np.isfinite(d)]
    n = d.size
    if n == 0:
        return math.nan, math.nan, math.nan
    rng = np.random.default_rng(seed)
    means = np.empty(n_boot)
    block = max(1, 2_000_000 // n)  # bound the index matrix to ~16 MB
    for start in range(0, n_boot, block):
        stop = min(n_boot, start + block)
        means[start:stop] = d[rng.integers(0, n, size=(stop - start, n))].mean(axis=1)
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(means, [alpha, 1.0 - alpha])
    return float(d.mean()), float(lo), float(hi)
