"""Where the kernel's cold compile goes: numba's compile events of one short run with an empty cache.

Run: ``python -m benchmarks.profile_compile [scenario]`` (default ``paper/speed``), or ``... reproduce`` for the
whole of ``auvtrack reproduce --no-figures``. A fresh ``NUMBA_CACHE_DIR``
(a temporary directory: the real caches are left alone) makes every compiled function compile; numba's
``numba:compile`` events give each function's compile time, inclusive of the functions it compiles on the way
(its callees) and exclusive of them (its own typing, inlining and lowering). The kernel's functions also report
the time spent in LLVM (``llvm_lock``). Prints the total to the first result and the functions by exclusive time.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time


def profile(scenario: str = "paper/speed", top: int = 20) -> dict:
    """Compile times of one 1 s run of ``scenario`` (or of ``reproduce``) in this fresh process (nothing cached)."""
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp()  # before numba compiles anything
    from numba.core import event

    records: list[tuple[str, str, float]] = []

    class _Listener(event.Listener):
        def on_start(self, ev):
            records.append(("start", ev.data["dispatcher"].py_func.__qualname__, time.perf_counter()))

        def on_end(self, ev):
            records.append(("end", ev.data["dispatcher"].py_func.__qualname__, time.perf_counter()))

    event.register("numba:compile", _Listener())
    t0 = time.perf_counter()
    from auvtrack.sim import kernel

    if scenario == "reproduce":
        from typer.testing import CliRunner

        from auvtrack.cli import app

        out = CliRunner().invoke(app, ["reproduce", "--no-figures", "--out", tempfile.mkdtemp()])
        if out.exit_code != 0:
            raise RuntimeError(out.output)
    else:
        from auvtrack.scenarios.loader import load_scenario, scenario_runs
        from auvtrack.sim.runner import run_batch_specs

        sc = load_scenario(scenario, ["simulation.duration=1"])
        run_batch_specs(scenario_runs(sc), sc.simulation)
    total = time.perf_counter() - t0
    stack: list[list] = []
    inclusive: dict[str, float] = {}
    exclusive: dict[str, float] = {}
    for kind, name, t in records:
        if kind == "start":
            stack.append([name, t, 0.0])
            continue
        _, start, children = stack.pop()
        inclusive[name] = inclusive.get(name, 0.0) + t - start
        exclusive[name] = exclusive.get(name, 0.0) + t - start - children
        if stack:
            stack[-1][2] += t - start
    per_model = {f"batch_loop[model {m}]": fn for m, fn in kernel._BATCH_LOOPS.items()}
    llvm = {
        name: sum(c.metadata.get("timers", {}).get("llvm_lock", 0.0) for c in fn.overloads.values())
        for name, fn in per_model.items()
        if fn.overloads  # the copies of the run's model
    }
    ranked = sorted(exclusive, key=exclusive.get, reverse=True)[:top]
    return {"total_s": total, "functions": [(n, exclusive[n], inclusive[n]) for n in ranked], "llvm_s": llvm}


if __name__ == "__main__":
    res = profile(sys.argv[1] if len(sys.argv) > 1 else "paper/speed")
    print(f"to the first result: {res['total_s']:.1f} s (imports and setup included)")
    print(f"{'own s':>8} {'with callees s':>15}  function")
    for name, own, incl in res["functions"]:
        print(f"{own:8.2f} {incl:15.2f}  {name}")
    print("time in LLVM (inclusive of the callees linked in):", {k: round(v, 1) for k, v in res["llvm_s"].items()})
