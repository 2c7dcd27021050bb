"""Scenario-steps per second of the comprehensive FAPID closed loop, beside the C reference of the same step.

``paper/comprehensive`` with FAPID on speed, depth and heading (pitch PID), pursuit guidance, 100 Hz, 1 RK4 substep
per sample. Batches of 1, 1,000 and 100,000 scenarios, each one kernel call without recording (``record=False``:
metric accumulators only), after a warm-up call that excludes compilation. The batch is the run replicated N times
with its initial lateral offset perturbed (seeded), so that no two scenarios are identical. Durations: the single
run 1000 s (100,000 samples at 100 Hz; the JSON keys still say 20000 from the 20 Hz first version), the 1,000 and
100,000 batches 30 s (3,000 samples; the 100,000 batch 1 s in ``--quick``). The C reference (``bench_c_reference``)
runs the same scenarios single-threaded; the kernel uses every numba thread for batches (the 1,000 batch is also
timed on one thread: the parallel efficiency). Best of ``repeats`` runs.
"""

from __future__ import annotations

import sys

import numpy as np

from auvtrack.model.paper5dof import STATE
from benchmarks.timing import best_time

SINGLE_DURATION = 1000.0  # s: 100,000 samples at 100 Hz
SHARED = ("bank", "refs", "model")  # pack_runs entries shared by a whole batch (not one row per run)
BATCH_DURATIONS = {1_000: 30.0, 100_000: 30.0}  # the same run length, so the batches differ only in size


def replicate(arrays: dict, n: int, seed: int = 0) -> dict:
    """``pack_runs`` arrays of one run repeated ``n`` times, initial y perturbed by U(-1, 1) m (row 0 kept)."""
    out = {}
    for k, v in arrays.items():
        if k in SHARED:
            out[k] = v
        else:
            out[k] = np.ascontiguousarray(np.repeat(v, n, axis=0))
    rng = np.random.default_rng(seed)
    out["x0"][1:, STATE.y] += rng.uniform(-1.0, 1.0, n - 1)
    return out


def run(quick: bool = False) -> dict:
    import numba

    from auvtrack.sim.runner import pack_runs, run_packed
    from benchmarks.bench_c_reference import comprehensive_fapid, run_c, trajectory_difference

    repeats = 3
    res: dict = {
        "scenario": "paper/comprehensive, FAPID (speed, depth, heading; pitch PID), pursuit guidance",
        "unit": "scenario-steps per second (1 step = 1 controller sample = 2 RK4 steps)",
        "threads": int(numba.get_num_threads()),
    }
    res["c_max_trajectory_difference"] = trajectory_difference(60.0 if quick else None)

    rates, c_rates, durations = {}, {}, {}
    sc, spec = comprehensive_fapid(SINGLE_DURATION)
    one = pack_runs([spec])
    run_packed(one, sc.simulation, record=False)  # compile / load the cache
    dt = best_time(lambda: run_packed(one, sc.simulation, record=False), repeats)
    dt_c = best_time(lambda: run_c(one, sc.simulation), repeats)
    res["single_run_20000_steps_s"] = dt
    res["c_single_run_20000_steps_s"] = dt_c
    res["single_run_ratio_to_c"] = dt / dt_c
    rates["1"] = sc.simulation.n_steps / dt
    c_rates["1"] = sc.simulation.n_steps / dt_c
    durations["1"] = SINGLE_DURATION
    for n, dur in BATCH_DURATIONS.items():
        dur = 1.0 if (quick and n >= 100_000) else dur
        sc, spec = comprehensive_fapid(dur)
        arrays = replicate(pack_runs([spec]), n)
        run_packed(arrays, sc.simulation, record=False)
        dt = best_time(lambda arrays=arrays, sim=sc.simulation: run_packed(arrays, sim, record=False), repeats)
        rates[str(n)] = n * sc.simulation.n_steps / dt
        # C on one core: a 1,000 slice of the batch is enough for its (size-independent) rate
        m = min(n, 1_000)
        sub = {k: (v if k in SHARED else v[:m]) for k, v in arrays.items()}
        dt_c = best_time(lambda sub=sub, sim=sc.simulation: run_c(sub, sim), repeats)
        c_rates[str(n)] = m * sc.simulation.n_steps / dt_c
        durations[str(n)] = dur
        if n == 1_000:  # parallel efficiency: the same batch on one thread
            threads = numba.get_num_threads()
            numba.set_num_threads(1)
            try:
                dt1 = best_time(lambda arrays=arrays, sim=sc.simulation: run_packed(arrays, sim, record=False), repeats)
            finally:
                numba.set_num_threads(threads)
            res["batch_1000_one_thread_steps_per_s"] = n * sc.simulation.n_steps / dt1
            res["thread_scaling_1000"] = rates[str(n)] / res["batch_1000_one_thread_steps_per_s"]
    res["closed_loop_steps_per_s"] = rates
    res["c_steps_per_s_by_batch"] = c_rates
    res["c_reference_steps_per_s"] = max(c_rates.values())
    res["ratio_to_c"] = {k: v / res["c_reference_steps_per_s"] for k, v in rates.items()}
    res["durations_s"] = durations
    return res


def table(res: dict) -> str:
    c = res["c_reference_steps_per_s"]
    lines = [
        f"{res['scenario']}; numba threads = {res['threads']}; C agrees to {res['c_max_trajectory_difference']:.1e}",
        f"{'implementation':<34}{'steps/s':>12}{'kernel/C':>10}",
        f"{'C reference (1 core)':<34}{c:>12.3g}{1.0:>10.2f}",
    ]
    for n, rate in res["closed_loop_steps_per_s"].items():
        lines.append(f"{'kernel, batch of ' + n + ' (' + str(res['durations_s'][n]) + ' s)':<34}{rate:>12.3g}"
                     f"{res['ratio_to_c'][n]:>10.2f}")  # fmt: skip
    lines.append(
        f"single 1000 s run (100,000 samples): kernel {res['single_run_20000_steps_s'] * 1e3:.1f} ms, "
        f"C {res['c_single_run_20000_steps_s'] * 1e3:.1f} ms ({res['single_run_ratio_to_c']:.2f}x C's time)"
    )
    if "thread_scaling_1000" in res:
        scale, threads = res["thread_scaling_1000"], res["threads"]
        lines.append(
            f"batch of 1000 on one thread {res['batch_1000_one_thread_steps_per_s']:.3g} steps/s: {threads} "
            f"threads scale it {scale:.2f}x (efficiency {scale / threads:.0%})"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    print(table(run(quick="--quick" in sys.argv)))
