"""Wall time of ``auvtrack reproduce`` in fresh processes (numba cache cold, then warm, with and without figures)
and of ``auvtrack --help``.

Each is a new ``python -m auvtrack.cli ...`` process. The cold run gets an empty ``NUMBA_CACHE_DIR`` (a
temporary directory, so the real on-disk cache is left alone): every compiled function is compiled. The warm
runs reuse that directory: everything loads from the cache. Warm runs with figures and with ``--no-figures``
alternate (the machine's load then weighs on both alike) and each is the best of several. Two ratios of the same
run: warm with figures / warm without (what the figures cost the main job) and cold / warm (what compiling
costs a user's first run).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time


def _timed(args: list[str], env: dict) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "auvtrack.cli", *args], env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"auvtrack {' '.join(args)} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    return dt


def run(quick: bool = False) -> dict:
    with tempfile.TemporaryDirectory(prefix="auvtrack_bench_") as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": os.path.join(tmp, "numba_cache")}
        cold = _timed(["reproduce", "--out", os.path.join(tmp, "cold")], env)
        warm = no_figures = math.inf
        for k in range(1 if quick else 3):
            warm = min(warm, _timed(["reproduce", "--out", os.path.join(tmp, f"warm{k}")], env))
            args = ["reproduce", "--no-figures", "--out", os.path.join(tmp, f"nofig{k}")]
            no_figures = min(no_figures, _timed(args, env))
        help_s = min(_timed(["--help"], env) for _ in range(3))
    return {
        "reproduce_cold_s": cold,
        "reproduce_warm_s": warm,
        "reproduce_warm_no_figures_s": no_figures,
        "reproduce_figures_ratio": warm / no_figures,
        "reproduce_cold_ratio": cold / warm,
        "help_s": help_s,
    }


if __name__ == "__main__":
    for k, v in run(quick="--quick" in sys.argv).items():
        print(f"{k:28s} {v:8.2f}")
