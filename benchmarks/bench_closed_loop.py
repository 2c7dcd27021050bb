"""Scenario-steps per second of the compiled PID closed loop, beside a pure-Python loop of the same equations.

Run: ``python -m benchmarks.bench_closed_loop`` (``--quick`` for a short run, ``--json`` to print the dict).

The ``paper/speed`` scenario (speed PID, 20 Hz, 2 RK4 substeps per sample) is replicated into batches of
1, 100 and 10,000 runs and simulated by one kernel call each, without recording (``record=False``), after
one warm-up call that excludes compilation. The pure-Python loop (``benchmarks/pure_python.py``: floats,
``math``, one function call per step) runs the same scenario in the same process; its trajectory is first
checked against the kernel's (to 1e-9), so the ratio compares like with like. A "scenario-step" is one
controller sample (2 RK4 steps) of one scenario. Timings on shared machines are noisy: each figure is the
best of ``repeats`` runs.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from auvtrack.scenarios import load_scenario, scenario_runs
from auvtrack.sim.runner import pack_runs, run_packed
from benchmarks.pure_python import coefficients, simulate_speed_pid
from benchmarks.timing import best_time

BATCHES = (1, 100, 10_000)


def _scenario(duration: float):
    sc = load_scenario("paper/speed", {"simulation.duration": duration})
    return sc, scenario_runs(sc, ["PID"])[0]


def pure_python_states(spec, sim) -> np.ndarray:
    """The pure-Python trajectory of a speed-PID RunSpec (states at the sample instants)."""
    from auvtrack.sim.runner import start_state

    sp = spec.autopilot.speed
    a = spec.actuators
    trim = start_state(spec)[0].get("speed", 0.0)
    out = simulate_speed_pid(
        coefficients(spec.plant), spec.x0, spec.reference[: sim.n_steps, 0], sim.sample_time, sim.substeps,
        sp.kp, sp.ki, sp.kd, sp.derivative_filter, a.tau_u_max, a.tau_u_lag, a.tau_u_rate, trim,
    )  # fmt: skip
    return np.array(out)


def check_same_trajectory(duration: float = 200.0, tol: float = 1e-9) -> float:
    """Max |pure Python - kernel| over the states of the speed PID run; raises if above ``tol``."""
    sc, spec = _scenario(duration)
    _, rec_s, _, _, _ = run_packed(pack_runs([spec]), sc.simulation, record=True)
    err = float(np.max(np.abs(pure_python_states(spec, sc.simulation) - rec_s[0])))
    if not err <= tol:
        raise AssertionError(f"pure-Python loop differs from the kernel by {err:g} > {tol:g}")
    return err


def run(quick: bool = False) -> dict:
    """Measure and return a JSON-able dict of steps per second and ratios."""
    duration = 10.0 if quick else 50.0  # 200 / 1000 samples per scenario
    big_duration = 2.0 if quick else duration  # quick: the 10,000 batch runs 40 samples each
    repeats = 2 if quick else 3
    err = check_same_trajectory(duration=20.0 if quick else 200.0)

    rates: dict[str, float] = {}
    for n in BATCHES:
        sc, spec = _scenario(big_duration if n >= 10_000 else duration)
        arrays = pack_runs([spec] * n)
        run_packed(arrays, sc.simulation, record=False)  # warm up (compilation, threads)
        dt = best_time(lambda arrays=arrays, sim=sc.simulation: run_packed(arrays, sim, record=False), repeats)
        rates[str(n)] = n * sc.simulation.n_steps / dt

    sc, spec = _scenario(duration)
    dt = best_time(lambda: pure_python_states(spec, sc.simulation), repeats)
    py_rate = sc.simulation.n_steps / dt
    import numba

    return {
        "scenario": "paper/speed (PID)",
        "unit": "scenario-steps per second (1 step = 1 controller sample = 2 RK4 steps)",
        "threads": int(numba.get_num_threads()),
        "closed_loop_steps_per_s": rates,
        "pure_python_steps_per_s": py_rate,
        "ratio_vs_pure_python": {k: v / py_rate for k, v in rates.items()},
        "max_trajectory_difference": err,
    }


def _table(res: dict) -> str:
    lines = [
        f"{res['scenario']}, numba threads = {res['threads']}; "
        f"trajectories agree to {res['max_trajectory_difference']:.1e}",
        f"{'implementation':<28}{'steps/s':>14}{'ratio':>12}",
        f"{'pure Python (1 scenario)':<28}{res['pure_python_steps_per_s']:>14.3g}{1.0:>12.1f}",
    ]
    for n, rate in res["closed_loop_steps_per_s"].items():
        lines.append(f"{'kernel, batch of ' + n:<28}{rate:>14.3g}{res['ratio_vs_pure_python'][n]:>12.1f}")
    return "\n".join(lines)


if __name__ == "__main__":
    result = run(quick="--quick" in sys.argv)
    print(_table(result))
    if "--json" in sys.argv:
        print(json.dumps(result, indent=2))
