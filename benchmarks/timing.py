"""The one timing helper of the benchmarks: best wall time of repeated calls."""

from __future__ import annotations

import math
import time
from collections.abc import Callable


def best_time(fn: Callable[[], object], repeats: int) -> float:
    """Smallest wall time [s] of ``repeats`` calls of ``fn`` (the least disturbed by a noisy machine)."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best
