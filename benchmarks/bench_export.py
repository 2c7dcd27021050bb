"""CPU time per ``step()`` of the C99 export (``auvtrack export-c``) beside the kernel's time per closed-loop step.

For paper/comprehensive (all four loops) with PID, FAPID on the exact centroid path and FAPID on the lookup
table: the export's ``step()`` is timed by :func:`auvtrack.export.footprint.measure_footprint` (a C loop over the
measurements of its own closed-loop run, thread CPU time, median of several passes; the controllers only), the
kernel's step (wall-clock) by one single-scenario kernel call of the same controller without recording
(controllers, actuators, guidance and RK4 of the model: a whole closed-loop step), best of ``repeats``. Both in
the same run of this script.

Run ``python -m benchmarks.bench_export [--quick]``.
"""

from __future__ import annotations

import sys

from benchmarks.timing import best_time

CASES = (("PID", "scenario"), ("FAPID", "exact"), ("FAPID", "table"))


def run(quick: bool = False) -> dict:
    """The export's CPU ns per step() and the kernel's ns per closed-loop step, per case, with their ratio."""
    from auvtrack.export import build_export
    from auvtrack.export.closed_loop import export_run
    from auvtrack.export.footprint import measure_footprint
    from auvtrack.scenarios import load_scenario
    from auvtrack.sim.runner import pack_runs, run_packed

    sc = load_scenario("paper/comprehensive", {"simulation.duration": 60.0 if quick else 300.0})
    out: dict = {"export_scenario": "paper/comprehensive (speed, depth, pitch, heading)", "export_cases": {}}
    for family, path in CASES:
        export = build_export(sc, family, fuzzy_path=path, check_stability=False)
        report = measure_footprint(export, sc)
        if report.get("compiler") is None:
            return {"export_skipped": report["reason"]}
        arrays = pack_runs([export_run(export, sc)])
        run_packed(arrays, sc.simulation, record=False)  # compile / load the cache
        dt = best_time(lambda a=arrays: run_packed(a, sc.simulation, record=False), 3)
        kernel_ns = dt / sc.simulation.n_steps * 1e9
        out["export_cases"][f"{family} {export.fuzzy_path}" if family == "FAPID" else family] = {
            "export_cpu_ns_per_step": report["step_cpu_ns"],
            "kernel_ns_per_closed_loop_step": kernel_ns,
            "kernel_over_export": kernel_ns / report["step_cpu_ns"],
            "bit_identical": report["parity"]["bit_identical"],
            "code_bytes": report.get("code_bytes"),
            "const_bytes": report.get("const_bytes"),
            "stack_bytes": report["stack"]["step_bytes"],
        }
    return out


def table(res: dict) -> str:
    """The cases as text lines."""
    if "export_skipped" in res:
        return f"export: skipped ({res['export_skipped']})"
    lines = [f"{'case':<14}{'export step()':>16}{'kernel step':>14}{'kernel/export':>15}  parity"]
    for name, c in res["export_cases"].items():
        lines.append(
            f"{name:<14}{c['export_cpu_ns_per_step']:>13.0f} ns{c['kernel_ns_per_closed_loop_step']:>11.0f} ns"
            f"{c['kernel_over_export']:>14.2f}x  {'bit-identical' if c['bit_identical'] else 'DIFFERS'}"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    print(table(run(quick="--quick" in sys.argv)))
