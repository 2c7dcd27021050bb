"""Batch throughput of the REMUS 100 with path guidance, sensors and the EKF, beside the heading-profile anchor.

Run: ``python -m benchmarks.bench_guidance`` (``--quick`` for shorter runs).

Every case is the REMUS 100 with its four PID loops (``PIDfossen``: speed, depth, pitch, heading; the helix has
no depth loop, its pitch reference is the 3-D law's) at 50 Hz, one RK4 step per sample, through
:func:`auvtrack.sim.runner.run_packed` with ``record=False`` on a batch of 1,000 copies of one run (numba-parallel
over every core):

(a) anchor: ``remus100/depth_heading``, a heading profile, no path guidance, no sensors;
(b) ``remus100/lawnmower``: ILOS on the lawnmower (a Newton projection onto the path every sample);
(c) ``remus100/alos_waypoints``: ALOS on waypoints (segment switching);
(d) ``remus100/helix``: 3-D ALOS (heading and pitch references);
(e) ``remus100/lawnmower_noisy``: (b) with sensors and the EKF in the loop;
(f) (e) with ``sensors.estimator = "none"``: the same measurements, no filter.

The cases are timed in rounds, each case once per round, and each keeps its best round: a change of the shared
machine's load then hits every case alike. Derived per-step costs are differences of per-step times (wall ns per
closed-loop step of the whole batch; times the thread count for core-ns, comparable with
``benchmarks.bench_navigation``'s ns per call): guidance = (b, c, d) - (a), sensors = (f) - (b), EKF = (e) - (f).
The anchor differs from the guided cases in more than the guidance (its current, its fin limits), so read the
guidance figures as "what a guided scenario costs over the anchor", not as the guidance law alone. The short
durations keep the lawnmower on its first leg and the waypoints on their first segment: the projection and the
law run every sample all the same, the segment switching is not exercised.
"""

from __future__ import annotations

import os
import platform
import sys

import numpy as np

from benchmarks.timing import best_time

ANCHOR = "a"
CASES = {  # key: (label, scenario, overrides)
    "a": ("(a) depth_heading (anchor)", "remus100/depth_heading", {}),
    "b": ("(b) lawnmower, ILOS", "remus100/lawnmower", {}),
    "c": ("(c) alos_waypoints, ALOS", "remus100/alos_waypoints", {}),
    "d": ("(d) helix, 3-D ALOS", "remus100/helix", {}),
    "e": ("(e) lawnmower_noisy, EKF", "remus100/lawnmower_noisy", {}),
    "f": ("(f) lawnmower, sensors, none", "remus100/lawnmower_noisy", {"sensors.estimator": "none"}),
}
COSTS = {  # label: (case, minus case)
    "guidance: ILOS lawnmower (b - a)": ("b", "a"),
    "guidance: ALOS waypoints (c - a)": ("c", "a"),
    "guidance: 3-D ALOS helix (d - a)": ("d", "a"),
    "sensors, no estimator (f - b)": ("f", "b"),
    "EKF (e - f)": ("e", "f"),
    "sensors + EKF (e - b)": ("e", "b"),
}
BATCH = 1000
CONTROLLER = "PIDfossen"


def _arrays(name: str, overrides: dict, duration: float):
    from auvtrack.scenarios import load_scenario, scenario_runs
    from auvtrack.sim.runner import pack_runs

    sc = load_scenario(name, {**overrides, "simulation.duration": duration, "simulation.sample_time": 0.02,
                              "simulation.substeps": 1})  # fmt: skip
    (spec,) = scenario_runs(sc, [CONTROLLER], check_stability=False)
    return sc.simulation, pack_runs([spec])


def _replicate(arrays: dict, n: int) -> dict:
    """``n`` copies of a one-run batch (packing 1,000 specs would trim the vehicle 1,000 times)."""
    shared = ("bank", "refs", "model")
    out = {k: (v if k in shared else np.ascontiguousarray(np.repeat(v, n, axis=0))) for k, v in arrays.items()}
    out["sensors"] = tuple(arrays["sensors"]) * n  # configs, packed by run_packed
    return out


def machine() -> dict:
    """Platform, cores and numba threads of this run."""
    import numba

    return {"guidance_platform": platform.platform(), "guidance_processor": platform.processor() or platform.machine(),
            "guidance_cpu_count": os.cpu_count(), "guidance_numba_threads": numba.get_num_threads()}  # fmt: skip


def run(quick: bool = False) -> dict:
    """Measure and return a JSON-able dict: steps/s per case, ratios to the anchor, per-step costs [ns]."""
    from auvtrack.sim.runner import run_packed

    duration = 20.0 if quick else 100.0
    rounds = 3
    res: dict = {"guidance_unit": "closed-loop steps per second of a batch of 1,000 (1 step = 1 sample at 50 Hz)",
                 "guidance_duration_s": duration, "guidance_batch": BATCH, **machine()}  # fmt: skip
    batches = {}
    for key, (_, name, overrides) in CASES.items():
        sim, arrays = _arrays(name, overrides, duration)
        batch = _replicate(arrays, BATCH)
        run_packed(batch, sim, record=False)  # warm-up (compilation, first touch)
        batches[key] = (sim, batch)
    best = dict.fromkeys(CASES, np.inf)
    for _ in range(rounds):  # interleaved: each case once per round, best round kept
        for key, (sim, batch) in batches.items():
            best[key] = min(best[key], best_time(lambda b=batch, s=sim: run_packed(b, s, record=False), repeats=1))
    ns = {}
    for key, (sim, _) in batches.items():
        steps = BATCH * sim.n_steps
        res[f"guidance_bench::{key}::steps_per_s"] = steps / best[key]
        ns[key] = best[key] / steps * 1e9
        res[f"guidance_bench::{key}::ns_per_step"] = ns[key]
    for key in CASES:
        res[f"guidance_ratio_to_anchor::{key}"] = (
            res[f"guidance_bench::{key}::steps_per_s"] / res[f"guidance_bench::{ANCHOR}::steps_per_s"]
        )
    for label, (a, b) in COSTS.items():
        res[f"guidance_cost_ns::{label}"] = ns[a] - ns[b]
    return res


def table(res: dict) -> str:
    """The figures of :func:`run` as a text table."""
    threads = res["guidance_numba_threads"]
    lines = [
        f"machine: {res['guidance_platform']} ({res['guidance_processor']}), {res['guidance_cpu_count']} cores, "
        f"{threads} numba threads; batch {res['guidance_batch']:,} x {res['guidance_duration_s']:g} s at 50 Hz, "
        f"{CONTROLLER}, record=False, best of interleaved rounds",
        f"{'case':<32}{'steps/s':>12}{'ns/step':>10}{'/ anchor':>10}",
    ]
    for key, (label, _, _) in CASES.items():
        lines.append(f"{label:<32}{res[f'guidance_bench::{key}::steps_per_s']:>12.3g}"
                     f"{res[f'guidance_bench::{key}::ns_per_step']:>10.0f}"
                     f"{res[f'guidance_ratio_to_anchor::{key}']:>9.2f}x")  # fmt: skip
    lines.append(f"{'added per step':<32}{'wall ns':>12}{'core-ns':>10}")
    for label in COSTS:
        cost = res[f"guidance_cost_ns::{label}"]
        lines.append(f"{label:<32}{cost:>12.0f}{cost * threads:>10.0f}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(table(run(quick="--quick" in sys.argv)))
