"""``python -m benchmarks [--json FILE] [--quick]``: the whole benchmark suite, side by side, in one command.

1. the comprehensive FAPID closed loop (batches of 1, 1,000, 100,000) beside the C reference of the same step;
2. fuzzy inference (exact, table) beside scikit-fuzzy and simpful;
3. the pure-Python closed loop (the way Fossen's simulator runs) beside the kernel;
4. ``auvtrack reproduce`` cold / warm (with and without figures) and ``auvtrack --help`` wall times (fresh
   processes), with the ratios figures / no figures and cold / warm;
5. peak RSS of the 100,000-scenario metrics-only batch (fresh process);
6. ns per ``step()`` of the C99 export (``auvtrack export-c``) beside the kernel's closed-loop step;
7. env-steps/s of the Gymnasium vector env (``auvtrack.gym``, N = 1, 64, 4096) beside a plain-Python env;
8. REMUS 100 steps/s beside the paper's 5-DOF model (``bench_remus``), and with path guidance, sensors and the
   EKF beside its heading-profile scenario (``bench_guidance``); ns per ``navigation_sample`` call
   (``bench_navigation``).

Prints a table and, with ``--json FILE``, writes every figure (written to a temporary name, then renamed).
``--quick`` runs shorter versions (about a minute). Machines are shared and noisy: each figure is a best of
several runs; compare ratios, not absolute times.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

TARGETS = [  # (label, key, comparison, threshold)
    ("large batch >= single-core C", "ratio_to_c_100000", ">=", 1.0),
    ("single 1000 s run within 10x C", "single_run_ratio_to_c", "<=", 10.0),
    (">= 300x pure Python (single run)", "ratio_vs_pure_python_1", ">=", 300.0),
    ("exact fuzzy batched <= 1 us/pair", "fuzzy_exact_us_per_pair", "<=", 1.0),
    (">= 10,000x scikit-fuzzy per call", "ratio_skfuzzy_over_exact", ">=", 10_000.0),
    ("reproduce cold < 30 s", "reproduce_cold_s", "<", 30.0),
    ("reproduce warm < 10 s", "reproduce_warm_s", "<", 10.0),
    ("one thread <= 1.15x C per step (1000 s)", "single_run_ratio_to_c", "<=", 1.15),
    ("batch 1,000, all cores >= 1.8x one C core", "ratio_to_c_1000", ">=", 1.8),
    ("batch 100,000, all cores >= 1.8x one C core", "ratio_to_c_100000", ">=", 1.8),
    ("reproduce warm, figures <= 1.5x none", "reproduce_figures_ratio", "<=", 1.5),
    ("reproduce cold <= 2x warm", "reproduce_cold_ratio", "<=", 2.0),
    ("auvtrack --help < 1 s", "help_s", "<", 1.0),
    ("100k batch peak RSS < 1 GB", "peak_rss_mb", "<", 1024.0),
    ("gym N=4096 >= 1e6 env-steps/s", "gym_vector_4096_steps_per_s", ">=", 1e6),
    ("gym N=4096 >= 100x plain-Python env", "gym_ratio_vs_python_4096", ">=", 100.0),
]


def _step(name: str, fn, quick: bool) -> dict:
    print(f"[benchmarks] {name} ...", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    out = fn(quick)
    print(f"[benchmarks] {name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    return out


def run_all(quick: bool = False) -> dict:
    import numba

    from benchmarks import bench_closed_loop, bench_comprehensive, bench_fuzzy, bench_memory, bench_reproduce
    from benchmarks.bench_c_reference import compile_reference

    res: dict = {
        "quick": quick,
        "python": platform.python_version(),
        "numba": numba.__version__,
        "cpu_count": os.cpu_count(),
        "numba_threads": numba.get_num_threads(),
    }
    comp = _step("comprehensive closed loop vs C", bench_comprehensive.run, quick)
    res["c_compiler"] = compile_reference()._auvtrack_cmd.split(" -o ")[0]
    res.update(comp)
    fz = _step("fuzzy inference", bench_fuzzy.run, quick)
    res.update({k: v for k, v in fz.items() if k.endswith(("_us_per_pair", "_us_per_call")) or k.startswith("ratio_")})
    cl = _step("pure Python vs kernel (paper/speed PID)", bench_closed_loop.run, quick)
    res["pure_python_scenario"] = cl["scenario"]
    res["pure_python_steps_per_s"] = cl["pure_python_steps_per_s"]
    res["pure_python_kernel_steps_per_s"] = cl["closed_loop_steps_per_s"]
    res["ratio_vs_pure_python"] = cl["ratio_vs_pure_python"]
    res["pure_python_max_trajectory_difference"] = cl["max_trajectory_difference"]
    res.update(_step("auvtrack reproduce / --help", bench_reproduce.run, quick))
    res.update(_step("peak memory of the 100k batch", bench_memory.run, quick))
    from benchmarks import bench_export

    res.update(_step("C99 export vs kernel", bench_export.run, quick))
    from benchmarks import bench_remus

    res.update(_step("REMUS 100 vs the paper's model", bench_remus.run, quick))
    from benchmarks import bench_guidance

    res.update(_step("REMUS 100 with path guidance, sensors and the EKF", bench_guidance.run, quick))
    from benchmarks import bench_navigation

    res.update(_step("one navigation_sample call (sensors, EKF)", bench_navigation.run, quick))
    from benchmarks import bench_gym

    res.update(_step("Gymnasium vector env vs plain Python", bench_gym.run, quick))
    return res


def _flat(res: dict, key: str) -> float:
    if key.startswith("ratio_to_c_"):
        return res["ratio_to_c"][key.removeprefix("ratio_to_c_")]
    if key == "ratio_vs_pure_python_1":
        return res["ratio_vs_pure_python"]["1"]
    return res[key]


def report(res: dict) -> str:
    from benchmarks.bench_comprehensive import table

    ok = {">=": lambda a, b: a >= b, "<=": lambda a, b: a <= b, "<": lambda a, b: a < b}
    lines = ["== closed loop (comprehensive FAPID) ==", table(res), "", "== fuzzy inference (Table-1 dKp) =="]
    for k in ("fuzzy_exact_us_per_pair", "fuzzy_exact_loop_us_per_pair", "fuzzy_table_us_per_pair",
              "fuzzy_table_loop_us_per_pair", "skfuzzy_us_per_call", "simpful_us_per_call"):  # fmt: skip
        if k in res:
            lines.append(f"{k:<34}{res[k]:>14.4g} us")
    lines.append(f"{'scikit-fuzzy / exact':<34}{res['ratio_skfuzzy_over_exact']:>14.0f} x")
    lines += ["", f"== pure Python ({res['pure_python_scenario']}) =="]
    lines.append(f"{'pure Python':<34}{res['pure_python_steps_per_s']:>14.3g} steps/s")
    for n, r in res["ratio_vs_pure_python"].items():
        lines.append(f"{'kernel batch ' + n + ' / pure Python':<34}{r:>14.0f} x")
    lines += ["", "== command line, memory =="]
    for k in ("reproduce_cold_s", "reproduce_warm_s", "reproduce_warm_no_figures_s", "help_s"):
        lines.append(f"{k:<34}{res[k]:>14.2f} s")
    for k in ("reproduce_figures_ratio", "reproduce_cold_ratio"):
        lines.append(f"{k:<34}{res[k]:>14.2f} x")
    lines.append(f"{'peak_rss_mb (100k batch)':<34}{res['peak_rss_mb']:>14.0f} MB  "
                 f"(baseline process {res['baseline_rss_mb']:.0f} MB)")  # fmt: skip
    if "export_cases" in res or "export_skipped" in res:
        from benchmarks.bench_export import table as export_table

        lines += ["", "== C99 export (auvtrack export-c), paper/comprehensive ==", export_table(res)]
    if "guidance_batch" in res:
        from benchmarks.bench_guidance import table as guidance_table

        lines += ["", "== REMUS 100: path guidance, sensors, EKF (batch 1,000) ==", guidance_table(res)]
    if "navigation_samples_per_run" in res:
        from benchmarks.bench_navigation import table as navigation_table

        lines += ["", "== navigation_sample (one call) ==", navigation_table(res)]
    if "gym_vector_steps_per_s" in res:
        from benchmarks.bench_gym import table as gym_table

        lines += ["", "== Gymnasium env (auvtrack.gym) ==", gym_table(res)]
    lines += ["", "== targets (issues 5, 13 and 14) =="]
    for label, key, op, thr in TARGETS:
        v = _flat(res, key)
        lines.append(f"{'met ' if ok[op](v, thr) else 'MISS'}  {label:<40} {v:.4g} {op} {thr:g}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.splitlines()[0])
    ap.add_argument("--json", metavar="FILE", help="write every figure to FILE as JSON")
    ap.add_argument("--quick", action="store_true", help="shorter runs (about a minute)")
    args = ap.parse_args(argv)
    res = run_all(quick=args.quick)
    print(report(res))
    if args.json:
        tmp = f"{args.json}.tmp{os.getpid()}"
        with open(tmp, "w") as f:
            json.dump(res, f, indent=2, default=float)
        os.replace(tmp, args.json)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
