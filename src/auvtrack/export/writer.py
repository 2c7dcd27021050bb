"""Write an export to a directory: header, source, README and footprint report, all or nothing.

Everything is measured first (:func:`auvtrack.export.footprint.measure_footprint`), then written into a
temporary directory beside ``out`` and renamed into place, so ``out`` is never half-written. An existing ``out``
is replaced only if it is empty or a previous export (it holds a ``footprint.json`` written by ``export-c``).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from auvtrack.errors import ConfigError
from auvtrack.export.c99 import CExport, build_export, check_export_memory, check_prefix, default_prefix
from auvtrack.export.library import CFLAGS, write_sources
from auvtrack.io import check_output_dir, file_mode

__all__ = ["MARKER", "export_to_dir", "format_footprint", "readme_text", "write_export"]

MARKER = "auvtrack export-c"  # ``generator`` of footprint.json: what makes a directory a previous export


def _check_out(out: Path) -> None:
    check_output_dir(out, "--out")  # a directory or one that can be made; then: not someone else's directory
    if out.is_dir() and any(out.iterdir()):
        try:
            previous = json.loads((out / "footprint.json").read_text()).get("generator") == MARKER
        except (OSError, ValueError, AttributeError):
            previous = False
        if not previous:
            raise ConfigError("--out", str(out), "exists and is not an export-c directory: choose a new or empty one")


def write_export(export: CExport, scenario: Any, out: str | Path) -> dict[str, Any]:
    """Measure ``export`` and write it to directory ``out`` atomically (see module doc).

    Parameters
    ----------
    export : CExport
        The export.
    scenario : Scenario or str
        The scenario it was made from (for the closed-loop check and the timing trace).
    out : str or Path
        Output directory (created; replaced if it is empty or a previous export).

    Returns
    -------
    dict
        The footprint report, as written to ``out/footprint.json``.
    """
    from auvtrack.export.footprint import measure_footprint

    out = Path(out)
    _check_out(out)
    report = {
        "generator": MARKER,
        "scenario": export.scenario,
        "controller": export.family,
        "loops": list(export.loops),
        "precision": "float32" if export.float32 else "float64",
        "fuzzy_path": export.fuzzy_path,
        "fuzzy_paths": dict(export.fuzzy_paths),
        "fuzzy_source": export.fuzzy_source,
        "prefix": export.prefix,
        "sample_time_s": export.sample_time,
        "files": [export.header_name, export.source_name, "README.md", "footprint.json"],
        **measure_footprint(export, scenario),
    }
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    os.chmod(tmp, file_mode(directory=True))
    try:
        write_sources(export, tmp)
        (tmp / "README.md").write_text(readme_text(export, report))
        (tmp / "footprint.json").write_text(json.dumps(report, indent=2) + "\n")
        if out.exists():
            old = out.with_name(f".{out.name}.old{os.getpid()}")
            os.rename(out, old)
            os.rename(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return report


def export_to_dir(
    scenario: str,
    family: str,
    out: str | Path,
    loops: Sequence[str] | None = None,
    *,
    float32: bool = False,
    fuzzy_path: str = "scenario",
    prefix: str | None = None,
) -> dict[str, Any]:
    """What ``auvtrack export-c`` does: check the input, build the export, measure it and write it.

    Everything a user gives is checked before any work: ``out``, the prefix (a C identifier whose file names fit
    the file system, :func:`~auvtrack.export.c99.check_prefix`), the fuzzy path, and the memory the self-check
    needs (:func:`~auvtrack.export.c99.check_export_memory`, the estimate and limit of ``auvtrack run``).

    Parameters
    ----------
    scenario : str
        Scenario file or shipped name.
    family : str
        Controller of the scenario.
    out : str or Path
        Output directory.
    loops : sequence of str, optional
        Loops to export (default every active loop).
    float32 : bool
        ``float`` arithmetic.
    fuzzy_path : {"scenario", "table", "exact"}, optional
        Inference path of the fuzzy loops (``--fuzzy-path``): ``"scenario"`` (default) each loop's own
        (:func:`~auvtrack.export.c99.build_export`), or every exported fuzzy loop on one path.
    prefix : str, optional
        C prefix (default ``<scenario>_<family>``).

    Returns
    -------
    dict
        The footprint report.
    """
    from auvtrack.scenarios import load_scenario

    _check_out(Path(out))  # before any work
    if prefix is not None:
        check_prefix(prefix, (out,))  # a given prefix: before the scenario is even read
    sc = load_scenario(scenario)
    check_prefix(prefix if prefix is not None else default_prefix(sc.name, family), (out,))
    check_export_memory(sc.simulation)  # before anything of the simulation's size is allocated
    export = build_export(sc, family, loops, float32=float32, fuzzy_path=fuzzy_path, prefix=prefix,
                          fuzzy_option="--fuzzy-path")  # fmt: skip
    return write_export(export, sc, out)


def format_footprint(report: dict[str, Any]) -> list[str]:
    """The footprint report as lines for the terminal.

    Parameters
    ----------
    report : dict
        :func:`write_export`'s report.

    Returns
    -------
    list of str
    """
    lines = [
        f"export of {report['controller']} in {report['scenario']}: loops {', '.join(report['loops'])}; "
        f"{report['precision']}, fuzzy path {_paths_text(report)}",
    ]
    if report.get("compiler") is None:
        return [*lines, f"footprint: not measured ({report.get('reason')})"]
    tb = report["table_bytes"]
    lines += [
        f"  code (.text)            {report.get('code_bytes', 'n/a')} bytes",
        f"  constants (.rodata)     {report.get('const_bytes', 'n/a')} bytes "
        f"(params {tb.get('params', 0)}, fuzzy {tb.get('fuzzy_exact', 0) + tb.get('fuzzy_ranges', 0)}, "
        f"tables {tb.get('fuzzy_table', 0)})",
        f"  mutable static data     {report.get('mutable_static_bytes', 'n/a')} bytes",
        f"  stack of step()         {report['stack']['step_bytes']} bytes ({report['stack']['method']})",
        f"  external symbols        {', '.join(report.get('external_symbols') or [])}",
        _step_line(report),
    ]
    par = report["parity"]
    against = "the scenario's run" if report.get("fuzzy_source", "scenario") == "scenario" else "its own kernel run"
    if par["bit_identical"]:
        lines.append(f"  closed loop vs kernel   bit-identical over {par['samples']} samples ({against})")
    else:
        worst = max(par["max_abs_state"].items(), key=lambda kv: kv[1])
        lines.append(
            f"  closed loop vs kernel   max |difference| {worst[1]:.3g} ({worst[0]}) over {par['samples']} samples"
        )
    return lines


def _paths_text(report: dict[str, Any]) -> str:
    """The fuzzy path(s) and where they came from, e.g. ``table (the scenario's)``."""
    path, paths = report["fuzzy_path"], report.get("fuzzy_paths") or {}
    if path == "none":
        return "none (no fuzzy loop)"
    text = path if path != "mixed" else ", ".join(f"{lp} {q}" for lp, q in paths.items())
    if report.get("fuzzy_source", "scenario") == "scenario":
        return f"{text} (the scenario's)"
    return f"{text} (asked for: the scenario's loops run another path, so this is not the controller it evaluates)"


def _step_line(report: dict[str, Any]) -> str:
    """The CPU time of ``step()`` as one terminal line."""
    if report.get("step_cpu_ns") is None:
        return f"  step() CPU time         not measured ({report.get('step_clock')})"
    lo, hi = report["step_cpu_ns_range"]
    return (
        f"  step() CPU time         {report['step_cpu_ns']:.0f} ns (median of {report['timing_repeats']} passes over "
        f"{report['steps_timed']} steps, {lo:.0f}-{hi:.0f} ns; thread CPU time, not wall-clock)"
    )


def readme_text(export: CExport, report: dict[str, Any]) -> str:
    """The README of an export directory: what it is, how to call it at its sample rate, what it costs.

    Parameters
    ----------
    export : CExport
        The export.
    report : dict
        Its footprint report.

    Returns
    -------
    str
        Markdown.
    """
    p, real = export.prefix, export.real
    hz = 1.0 / export.sample_time
    meas = "\n".join(f"| `{n}` | {u} | {d} |" for n, u, d in export.measurement_fields())
    cmds = "\n".join(f"| `{n}` | {u} | {d} |" for n, u, d in export.command_fields())
    assign = "\n".join(f"        meas.{n} = read_{n}();  /* [{u}] */" for n, u, _ in export.measurement_fields())
    apply = "\n".join(f"        apply_{n}(cmd.{n});  /* [{u}] */" for n, u, _ in export.command_fields())
    foot = "\n".join(f"    {line}" for line in format_footprint(report))
    against = (
        "the run `auvtrack run` makes of the scenario"
        if export.fuzzy_source == "scenario"
        else "the kernel's run of this controller (the fuzzy path asked for, not the scenario's)"
    )
    clock = report.get("step_clock", "CLOCK_THREAD_CPUTIME_ID")
    repeats = report.get("timing_repeats", "several")
    return f"""# {p}: {export.family} controllers of scenario `{export.scenario}`, in C99

Generated by `auvtrack export-c` (do not edit: re-export). Loops: {", ".join(export.loops)};
arithmetic in `{real}`; fuzzy inference: {_paths_text(report)}. Files: `{export.header_name}`, `{export.source_name}`
(self-contained: no `malloc`, no global or static mutable data, only `math.h`), this README and `footprint.json`.

## Call it at {hz:g} Hz

The laws were discretised for a sample time of {export.sample_time:g} s (`{p.upper()}_SAMPLE_TIME`): call
`{p}_step()` exactly once per period, from one task, with that period. The state belongs to the caller (one
`{p}_state` per controller instance: the code is reentrant).

```c
#include "{export.header_name}"

void control_task(void) {{               /* runs every {export.sample_time:g} s */
    static {p}_state state;             /* or owned by your task */
    static int started = 0;
    {p}_measurements meas;
    {p}_commands cmd;
    if (!started) {{ {p}_init(&state); started = 1; }}
    for (;;) {{
        wait_for_next_period();         /* your RTOS / timer, {hz:g} Hz */
{assign}
        {p}_step(&state, &meas, &cmd);
{apply}
    }}
}}
```

Compile with the flags that reproduce the kernel (no `-ffast-math`; no fused multiply-adds):

```sh
cc {" ".join(CFLAGS)} -c {export.source_name}
```

`{p}_init()` zeroes the state; the first `{p}_step()` starts bumplessly from the trim the scenario starts in
(the integrators hold the trim command), so start the controller when the vehicle is in that condition, or
re-export from a scenario whose initial state is your start.

### Inputs (`{p}_measurements`; SI units, angles in radians, NED with z down)

| field | unit | meaning |
|---|---|---|
{meas}

### Outputs (`{p}_commands`)

| field | unit | meaning |
|---|---|---|
{cmds}

The outputs are saturated as the kernel saturates them before anti-windup (thrust, stern-plane angle, rudder
moment limits); the actuators' own dynamics (lag, rate limit) are the vehicle's. The heading reference comes from
your guidance law (the scenario's guidance is not part of the export).

## Footprint and parity (measured when exported, on the exporting machine)

{foot}

The closed-loop check ran this code, compiled with the flags above, against the vehicle model of the scenario
(auvtrack's kernel functions: actuators, RK4 of the model, guidance) and compared the trajectory with the
kernel's own run of the same controller: {against}, with the same fuzzy inference path in every loop, on the true
state (sensor models off in both). Stack use is gcc's `-fstack-usage` along the deepest call chain of
`{p}_step()`. The `step()` time is CPU time of the timing thread (`{clock}`), not wall-clock
time, so time the thread spent descheduled on a loaded machine is not counted: the median per-step time of
{repeats} passes through the measurements of the closed-loop run, on the exporting machine.
"""
