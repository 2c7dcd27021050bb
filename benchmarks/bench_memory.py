"""Peak resident memory of the 100,000-scenario metrics-only batch, measured in a fresh process.

The child imports the package, packs the comprehensive FAPID run, replicates it 100,000 times (as in
``bench_comprehensive``) and runs it with ``record=False``; the parent reads the child's peak RSS
(``resource.getrusage(RUSAGE_CHILDREN).ru_maxrss``). A second child that stops before the batch gives the
baseline (interpreter + numpy + numba + the compiled kernel).
"""

from __future__ import annotations

import os
import subprocess
import sys

_CHILD = """
import sys
from benchmarks.bench_c_reference import comprehensive_fapid
from benchmarks.bench_comprehensive import replicate
from auvtrack.sim.runner import pack_runs, run_packed
n, dur, go = int(sys.argv[1]), float(sys.argv[2]), sys.argv[3] == "1"
sc, spec = comprehensive_fapid(dur)
small = pack_runs([spec])
run_packed(small, sc.simulation, record=False)
if go:
    arrays = replicate(small, n)
    _, _, _, acc, final = run_packed(arrays, sc.simulation, record=False)
    assert acc.shape[0] == n and (acc[:, 14] == sc.simulation.n_steps).all()
"""


def _peak_mb(n: int, duration: float, go: bool) -> float:
    # each measurement in its own grandchild so that RUSAGE_CHILDREN holds that process alone
    code = (
        "import resource, subprocess, sys\n"
        f"subprocess.run([sys.executable, '-c', {_CHILD!r}, '{n}', '{duration}', '{int(go)}'], check=True)\n"
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
    )
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")]))}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    kb = int(out.stdout.strip().splitlines()[-1])
    return kb / 1024.0  # Linux reports kB


def run(quick: bool = False, n: int = 100_000) -> dict:
    duration = 1.0 if quick else 5.0
    peak = _peak_mb(n, duration, True)
    base = _peak_mb(n, duration, False)
    return {"peak_rss_mb": peak, "baseline_rss_mb": base, "memory_batch": n, "memory_duration_s": duration}


if __name__ == "__main__":
    for k, v in run(quick="--quick" in sys.argv).items():
        print(f"{k:20s} {v}")
