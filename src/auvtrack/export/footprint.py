"""What an export costs on this machine: code and table bytes, stack use, CPU time per ``step()``, and its parity.

* bytes: ``size -A`` of the object compiled with :data:`~auvtrack.export.library.CFLAGS` (``.text`` is code,
  ``.rodata*`` the parameters and fuzzy tables; ``.data`` and ``.bss`` must be empty: no mutable global state);
* stack: gcc's ``-fstack-usage`` frames, summed along the deepest call chain from ``step()``
  (``-fcallgraph-info=su``; without it, the sum of every frame, an upper bound);
* external symbols: ``nm -u`` of the object (math functions, and the ``memset``/``memcpy`` gcc may emit for a
  loop, which it requires of every environment, freestanding ones included);
* CPU time per ``step()`` (``step_cpu_ns``): a C timing loop (a separate translation unit, so ``step`` is a real
  call) over the measurements of the export's own closed-loop run, timed with the calling thread's CPU-time clock
  (``clock_gettime(CLOCK_THREAD_CPUTIME_ID)``), the median of :data:`BENCH_REPEATS` passes. CPU time, not
  wall-clock time: on a shared, loaded machine a wall-clock loop counts the time the thread waits for a core
  (44,658 ns per step were recorded so against 5.5-8.3 us of CPU time); what a controller costs the vehicle's
  computer is the CPU time;
* parity: the export in closed loop with the kernel's vehicle (:func:`auvtrack.export.closed_loop.closed_loop`)
  against the kernel's run of the same controller (the scenario's run, unless a fuzzy path was asked for).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack.export.c99 import CExport
from auvtrack.export.library import CFLAGS, ExportLibrary, compile_export, find_compiler, write_sources

__all__ = ["BENCH_C", "BENCH_REPEATS", "STEP_CLOCK", "measure_footprint", "time_steps"]

BENCH_REPEATS = 7  # passes; the median is reported (the spread beside it)
STEP_CLOCK = "CLOCK_THREAD_CPUTIME_ID"  # CPU time of the calling thread: not the time it waits for a core

#: The timing harness, with ``PREFIX`` for the export's prefix.
BENCH_C = r"""
#define _POSIX_C_SOURCE 199309L
#include <time.h>
#include "PREFIX.h"

/* CPU time of the calling thread [ns] */
static double PREFIX_cpu_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

/* per_step[r]: CPU time per step() [ns] of pass r through the n measurements of `trace`, r < repeats.
 * Returns 0, or -1 if this system has no thread CPU-time clock (nothing is timed then). */
int PREFIX_bench(const PREFIX_measurements *trace, long n, long repeats, double *per_step, PREFIX_commands *last) {
    PREFIX_state state;
    PREFIX_commands cmd;
    struct timespec probe;
    long r, k;
    if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &probe) != 0) return -1;
    for (r = 0; r < repeats; r++) {
        PREFIX_init(&state);
        double t0 = PREFIX_cpu_ns();
        for (k = 0; k < n; k++) PREFIX_step(&state, &trace[k], &cmd);
        per_step[r] = (PREFIX_cpu_ns() - t0) / (double)n;
    }
    *last = cmd;
    return 0;
}
"""


def _tool(name: str) -> str | None:
    return shutil.which(name)


def _sections(obj: Path) -> dict[str, int] | None:
    size = _tool("size")
    if size is None:
        return None
    out = subprocess.run([size, "-A", str(obj)], capture_output=True, text=True, check=True).stdout
    sections = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            sections[parts[0]] = int(parts[1])
    return sections


def _undefined(obj: Path) -> list[str] | None:
    nm = _tool("nm")
    if nm is None:
        return None
    out = subprocess.run([nm, "-u", str(obj)], capture_output=True, text=True, check=True).stdout
    return sorted({line.split()[-1] for line in out.splitlines() if line.strip()})


def _stack(directory: Path, stem: str, step_name: str) -> dict[str, Any]:
    frames: dict[str, int] = {}
    su = directory / f"{stem}.su"
    for line in su.read_text().splitlines():
        where, nbytes, _kind = line.split("\t")
        frames[where.rsplit(":", 1)[-1]] = int(nbytes)
    ci = directory / f"{stem}.ci"
    if not ci.exists():
        return {"frames": frames, "step_bytes": sum(frames.values()), "method": "sum of all frames (upper bound)"}
    text = ci.read_text()
    edges: dict[str, set[str]] = {}
    for src, dst in re.findall(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
        edges.setdefault(src.rsplit(":", 1)[-1], set()).add(dst.rsplit(":", 1)[-1])

    def deepest(fn: str, seen: frozenset[str]) -> int:
        below = [deepest(g, seen | {fn}) for g in edges.get(fn, ()) if g in frames and g not in seen]
        return frames.get(fn, 0) + max(below, default=0)

    return {"frames": frames, "step_bytes": deepest(step_name, frozenset()), "method": "deepest call chain"}


def measure_footprint(export: CExport, scenario: Any) -> dict[str, Any]:
    """Measure the footprint of ``export`` and its closed-loop parity with the kernel.

    Parameters
    ----------
    export : CExport
        The export.
    scenario : Scenario or str
        The scenario it was made from (the closed loop and the timing trace run it).

    Returns
    -------
    dict
        ``compiler``, ``cflags``, ``code_bytes`` (.text), ``const_bytes`` (.rodata*), ``mutable_static_bytes``
        (.data + .bss, 0 by design), ``table_bytes`` (by kind, from the generator), ``stack`` (``step_bytes`` and
        the frames), ``external_symbols``, the CPU time of ``step()`` (:func:`time_steps`: ``step_cpu_ns``,
        ``step_cpu_ns_range``, ``steps_timed``, ``timing_repeats``, ``step_clock``), ``parity`` (see
        :func:`auvtrack.export.closed_loop.compare`; ``reference`` says which run it compares with); or
        ``{"compiler": None, "reason": ...}`` without a compiler.
    """
    from auvtrack.export.closed_loop import closed_loop, compare, kernel_trajectory
    from auvtrack.model.registry import vehicle_model
    from auvtrack.scenarios import load_scenario

    cc = find_compiler()
    if cc is None:
        return {"compiler": None, "reason": "no C compiler found (set CC): footprint not measured"}
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    report: dict[str, Any] = {"compiler": cc, "cflags": " ".join(CFLAGS), "table_bytes": dict(export.table_bytes)}
    with tempfile.TemporaryDirectory(prefix="auvtrack_export_") as tmp:
        work = Path(tmp)
        _, c = write_sources(export, work)
        obj = work / f"{export.prefix}.o"
        subprocess.run([cc, *CFLAGS, "-fstack-usage", "-fcallgraph-info=su", "-c", str(c), "-o", str(obj)],
                       capture_output=True, text=True, check=True, cwd=work)  # fmt: skip
        sections = _sections(obj)
        if sections is not None:
            report["code_bytes"] = sum(v for k, v in sections.items() if k.startswith(".text"))
            report["const_bytes"] = sum(v for k, v in sections.items() if k.startswith(".rodata"))
            report["mutable_static_bytes"] = sum(v for k, v in sections.items() if k.startswith((".data", ".bss")))
        report["stack"] = _stack(work, export.prefix, f"{export.prefix}_step")
        report["external_symbols"] = _undefined(obj)
        bench = work / "bench.c"
        bench.write_text(BENCH_C.replace("PREFIX", export.prefix))
        lib = ExportLibrary(export, compile_export(export, work, (bench,)))
        ours = closed_loop(export, lib, sc)  # its measurements are the timing trace
        report["parity"] = compare(ours, kernel_trajectory(export, sc), vehicle_model(sc.vehicle.model).state_names)
        report["parity"]["reference"] = (
            "the scenario's run of the controller (each loop's own fuzzy path), sensors off"
            if export.fuzzy_source == "scenario"
            else "the kernel's run with the fuzzy path asked for (not the scenario's), sensors off"
        )
        report.update(time_steps(lib, ours.measurements))
    return report


def time_steps(lib: ExportLibrary, trace: np.ndarray, repeats: int = BENCH_REPEATS) -> dict[str, Any]:
    """CPU time per ``step()`` of a library compiled with :data:`BENCH_C`, over the measurements ``trace``.

    Parameters
    ----------
    lib : ExportLibrary
        The export compiled together with :data:`BENCH_C` (prefix substituted).
    trace : ndarray, shape (n, n_meas)
        Measurements, one row per call (the export's ``measurements`` struct, field order).
    repeats : int
        Passes through ``trace``, each from the C ``init()``.

    Returns
    -------
    dict
        ``step_cpu_ns`` (median over the passes of the thread CPU time per call [ns]; None without a thread
        CPU-time clock), ``step_cpu_ns_range`` ([fastest, slowest] pass [ns]), ``steps_timed`` (n),
        ``timing_repeats``, ``step_clock`` (what was measured).
    """
    import ctypes

    data = np.ascontiguousarray(trace, dtype=lib.meas.dtype)
    fn = getattr(lib.cdll, f"{lib.export.prefix}_bench")
    fn.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p]
    fn.restype = ctypes.c_int
    last = np.zeros_like(lib.cmd)
    per_step = np.zeros(repeats)
    out: dict[str, Any] = {"steps_timed": int(data.shape[0]), "timing_repeats": int(repeats)}
    if fn(data.ctypes.data, data.shape[0], repeats, per_step.ctypes.data, last.ctypes.data) != 0:
        return {**out, "step_cpu_ns": None, "step_cpu_ns_range": None,
                "step_clock": f"no {STEP_CLOCK} on this system: not timed"}  # fmt: skip
    return {
        **out,
        "step_cpu_ns": float(np.median(per_step)),
        "step_cpu_ns_range": [float(per_step.min()), float(per_step.max())],
        "step_clock": f"{STEP_CLOCK}: CPU time of the timing thread per call, median of {repeats} passes",
    }
