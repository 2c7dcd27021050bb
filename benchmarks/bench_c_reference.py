"""The C reference of the closed-loop step: compile it at run time and call it on the kernel's packed arrays.

``benchmarks/c_reference/closed_loop.c`` is the kernel's step (pursuit guidance, PID / FAPID / FLC loops on the
table-driven fuzzy path, actuators, 2-substep RK4 of the 5-DOF model, metric accumulators) in plain C, in the
kernel's order of operations. :func:`compile_reference` builds it with the system C compiler
(``cc -O3 -march=native -ffp-contract=off``; no fused multiply-adds, like numba without fastmath) into a
temporary directory and loads it with ctypes; :func:`run_c` takes the same ``pack_runs`` arrays as
:func:`auvtrack.sim.runner.run_packed` and runs every scenario on ONE core, one after the other.

Run ``python -m benchmarks.bench_c_reference [--quick]``: checks the trajectory against the kernel and prints
the C steps per second.
"""

from __future__ import annotations

import atexit
import ctypes
import math
import os
import shutil
import subprocess
import sys
import tempfile
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.timing import best_time

SOURCE = Path(__file__).with_name("c_reference") / "closed_loop.c"
CFLAGS = ("-O3", "-march=native", "-ffp-contract=off", "-fPIC", "-shared", "-std=c99")


def find_compiler() -> str | None:
    """The system C compiler (``$CC``, then cc, gcc, clang), or None."""
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


@lru_cache(maxsize=1)
def compile_reference() -> ctypes.CDLL:
    """Compile ``closed_loop.c`` into a temporary shared library and load it (once per process)."""
    cc = find_compiler()
    if cc is None:
        raise RuntimeError("no C compiler found (set CC)")
    tmp = tempfile.mkdtemp(prefix="auvtrack_cref_")
    atexit.register(shutil.rmtree, tmp, True)
    lib_path = Path(tmp) / "closed_loop.so"
    cmd = [cc, *CFLAGS, "-o", str(lib_path), str(SOURCE), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr}")
    lib = ctypes.CDLL(str(lib_path))
    dp = ctypes.POINTER(ctypes.c_double)
    ip = ctypes.POINTER(ctypes.c_int64)
    i64, f64 = ctypes.c_int64, ctypes.c_double
    lib.cl_layout.argtypes = [ip]
    lib.cl_layout.restype = None
    lib.cl_run_batch.argtypes = [i64, dp, dp, dp, dp, dp, i64, dp, dp, i64, ip, dp, dp, f64, i64, i64, i64, i64,
                                 dp, dp, dp]  # fmt: skip
    lib.cl_run_batch.restype = ctypes.c_int
    _check_layout(lib)
    lib._auvtrack_cmd = " ".join(cmd)  # for the report
    return lib


def _check_layout(lib: ctypes.CDLL) -> None:
    """The C file's packed-array sizes must be the package's."""
    from auvtrack.control.laws import N_CP, N_CS
    from auvtrack.disturbance.waves import N_DIST
    from auvtrack.guidance.config import N_GUID
    from auvtrack.model.actuators import N_ACT
    from auvtrack.model.params import N_PARAMS
    from auvtrack.sim.kernel import N_ACC, N_REF

    out = np.zeros(8, dtype=np.int64)
    lib.cl_layout(out.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)))
    want = [N_PARAMS, N_ACT, N_DIST, N_CP, N_CS, N_REF, N_GUID, N_ACC]
    if list(out) != want:
        raise RuntimeError(f"closed_loop.c layout {list(out)} != package layout {want}")


def _ptr(a: np.ndarray, ctype=ctypes.c_double):
    return a.ctypes.data_as(ctypes.POINTER(ctype))


def run_c(arrays: dict[str, Any], sim, record: bool = False):
    """The C reference on ``pack_runs`` arrays: returns (rec_states (N, n_rec, 10), acc (N, N_ACC), final (N, 10)).

    Single-threaded. Raises if a loop is of a type the reference does not implement (DFFL, exact fuzzy path).
    """
    from auvtrack.sim.kernel import N_ACC

    lib = compile_reference()
    c = {k: np.ascontiguousarray(v, dtype=np.int64 if k == "ref_idx" else float)
         for k, v in arrays.items() if k != "bank"}  # fmt: skip
    bank = arrays["bank"]
    tables = np.ascontiguousarray(bank.tables, dtype=float)
    in_range = np.ascontiguousarray(bank.in_range, dtype=float)
    n = c["x0"].shape[0]
    n_steps = int(sim.n_steps)
    if c["refs"].shape[1] < n_steps:
        raise ValueError(f"references have {c['refs'].shape[1]} samples, need {n_steps}")
    n_rec = math.ceil(n_steps / sim.record_every) if record else 0
    rec_s = np.zeros((n, n_rec, 10))
    acc = np.zeros((n, N_ACC))
    final = np.zeros((n, 10))
    rc = lib.cl_run_batch(
        n, _ptr(c["x0"]), _ptr(c["vp"]), _ptr(c["act"]), _ptr(c["ctl"]), _ptr(tables), tables.shape[1],
        _ptr(in_range), _ptr(c["refs"]), c["refs"].shape[1], _ptr(c["ref_idx"], ctypes.c_int64), _ptr(c["dist"]),
        _ptr(c["guid"]), float(sim.sample_time), int(sim.substeps), n_steps, int(sim.record_every), n_rec,
        _ptr(rec_s), _ptr(acc), _ptr(final),
    )  # fmt: skip
    if rc != 0:
        raise ValueError({-1: "the C reference has no DFFL", -2: "the C reference has only the table fuzzy path"}[rc])
    return rec_s, acc, final


def comprehensive_fapid(duration: float | None = None):
    """(scenario, RunSpec) of paper/comprehensive with FAPID on speed, depth and heading (pitch PID)."""
    from auvtrack.scenarios import load_scenario, scenario_runs

    over = {} if duration is None else {"simulation.duration": duration}
    sc = load_scenario("paper/comprehensive", over)
    return sc, scenario_runs(sc, ["FAPID"])[0]


def trajectory_difference(duration: float | None = None) -> float:
    """Max |C - kernel| over the recorded states (and the metric accumulators) of the comprehensive FAPID run."""
    from auvtrack.sim.runner import pack_runs, run_packed

    sc, spec = comprehensive_fapid(duration)
    arrays = pack_runs([spec])
    _, rec_k, _, acc_k, _ = run_packed(arrays, sc.simulation, record=True)
    rec_c, acc_c, _ = run_c(arrays, sc.simulation, record=True)
    return float(max(np.max(np.abs(rec_k - rec_c)), np.max(np.abs(acc_k - acc_c) / (1.0 + np.abs(acc_k)))))


def run(quick: bool = False) -> dict:
    """C steps per second on the comprehensive FAPID scenario (single core), best of ``repeats``."""
    from auvtrack.sim.runner import pack_runs

    repeats = 3
    err = trajectory_difference(60.0 if quick else None)
    sc, spec = comprehensive_fapid(1000.0)  # 20,000 samples
    arrays = pack_runs([spec])
    run_c(arrays, sc.simulation)
    dt = best_time(lambda: run_c(arrays, sc.simulation), repeats)
    n_batch = 100 if quick else 1000
    sc_b, spec_b = comprehensive_fapid(30.0)
    arrays_b = pack_runs([spec_b] * n_batch)
    dt_b = best_time(lambda: run_c(arrays_b, sc_b.simulation), repeats)
    return {
        "c_compiler": compile_reference()._auvtrack_cmd,
        "c_max_trajectory_difference": err,
        "c_single_run_20000_steps_s": dt,
        "c_reference_steps_per_s": sc.simulation.n_steps / dt,
        "c_batch_steps_per_s": {str(n_batch): n_batch * sc_b.simulation.n_steps / dt_b},
    }


if __name__ == "__main__":
    res = run(quick="--quick" in sys.argv)
    for k, v in res.items():
        print(f"{k:32s} {v}")
