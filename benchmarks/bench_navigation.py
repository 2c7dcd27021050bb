"""Benchmark of one ``navigation_sample`` call: sensors off, measurements only, and the EKF, side by side.

Run ``python -m benchmarks.bench_navigation [--quick]`` (also a section of ``python -m benchmarks``). A compiled
loop calls :func:`auvtrack.navigation.navigation_sample` once per sample (as the kernel does) on a moving true view
and prints ns per call and the ratio to the sensors-off call. The machines are shared and noisy: compare the ratios
of one run, never assert times.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from numba import njit

from auvtrack.navigation import N_NAVSTATE, N_VIEW, Sensors, navigation_init, navigation_sample
from benchmarks.timing import best_time

TS = 0.1


# no cache=True: a cached caller is not recompiled when the navigation modules change (numba tracks only its file)
@njit
def _loop(nav, ns, n, ts):
    """``n`` samples of a vehicle turning at 0.1 rad/s at 1.5 m/s; returns a sum so nothing is optimised away."""
    truth, seen = np.zeros(N_VIEW), np.zeros(N_VIEW)
    truth[5], truth[9] = 1.5, 0.1
    navigation_init(nav, ns, truth)
    acc = 0.0
    for k in range(n):
        t = k * ts
        truth[0] = 1.5 * t
        truth[2] = 1.0 + 0.1 * math.sin(0.01 * t)
        truth[4] = 0.1 * t
        navigation_sample(nav, ns, truth, k, ts, seen)
        acc += seen[0] + seen[4]
    return acc


CASES = {
    "sensors off": Sensors(),
    "measurements only (none)": Sensors(
        enabled=True,
        depth={"noise": 0.05},
        pitch={"noise": 0.5},
        heading={"noise": 2.0},
        gyro={"noise": 0.3},
        dvl={"noise": 0.02},
        position={"noise": 1.5, "rate": 1.0},
    ),
    "EKF, every channel every sample": Sensors(
        enabled=True,
        estimator="ekf",
        depth={"noise": 0.05},
        pitch={"noise": 0.5},
        heading={"noise": 2.0},
        gyro={"noise": 0.3},
        dvl={"noise": 0.02},
        position={"noise": 1.5},
    ),
    "EKF, DVL 5 Hz, compass 5 Hz, fix 1 Hz": Sensors(
        enabled=True,
        estimator="ekf",
        depth={"noise": 0.05},
        pitch={"noise": 0.5},
        heading={"noise": 2.0, "rate": 5.0},
        gyro={"noise": 0.3},
        dvl={"noise": 0.02, "rate": 5.0},
        position={"noise": 1.5, "rate": 1.0},
    ),
    "EKF, predict only (no channel)": Sensors(
        enabled=True,
        estimator="ekf",
        **{c: {"enabled": False} for c in ("depth", "pitch", "heading", "gyro", "dvl", "position")},
    ),
}


def measure(quick: bool = False) -> dict[str, float]:
    """ns per call of each case (best of several runs of a compiled loop), by case name."""
    n = 200_000 if quick else 1_000_000
    ns_state = np.zeros(N_NAVSTATE)
    out: dict[str, float] = {}
    for name, sensors in CASES.items():
        nav = sensors.pack(TS)
        _loop(nav, ns_state, 10, TS)  # compile
        out[name] = best_time(lambda nav=nav: _loop(nav, ns_state, n, TS), 3 if quick else 5) / n * 1e9
    return out


def run(quick: bool = False) -> dict:
    """JSON-able figures for ``python -m benchmarks``: ns per call and the ratio to sensors off, by case."""
    out = measure(quick)
    res: dict = {"navigation_samples_per_run": 200_000 if quick else 1_000_000}
    for name, t in out.items():
        res[f"navigation_ns_per_call::{name}"] = t
        res[f"navigation_ratio_to_off::{name}"] = t / out["sensors off"]
    return res


def table(res: dict) -> str:
    """The figures of :func:`run` as a text table."""
    lines = [f"navigation_sample, {res['navigation_samples_per_run']:,} samples per run (best of several)"]
    for name in CASES:
        t, r = res[f"navigation_ns_per_call::{name}"], res[f"navigation_ratio_to_off::{name}"]
        lines.append(f"  {name:40s} {t:8.1f} ns/call   {r:7.1f}x sensors off")
    return "\n".join(lines)


def main(quick: bool = False) -> dict[str, float]:
    """Print ns per call of each case and its ratio to sensors off; return the ns per call by case."""
    res = run(quick)
    print(table(res))
    return {name: res[f"navigation_ns_per_call::{name}"] for name in CASES}


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
