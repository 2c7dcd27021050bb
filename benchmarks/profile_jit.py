"""Instruction-level profile of the compiled closed-loop kernel beside its C reference, with ``perf``.

Run ``python -m benchmarks.profile_jit [options]`` from the repository root (``PYTHONPATH`` with ``src`` and the
root). The workload is one 1000 s comprehensive FAPID run (100,000 samples, :func:`benchmarks.bench_c_reference.
comprehensive_fapid`) on one thread, the same arrays for the kernel (``run_packed(..., record=False)``) and for
``benchmarks/c_reference/closed_loop.c``.

The script

1. compiles the kernel, times it and the C reference (best of ``--repeats``; the C library is built twice, with
   the benchmark's flags and with ``-g`` added, to show that the debug build runs at the same speed);
2. attaches ``perf record -e cpu-clock:u -F <freq> -p <own pid>`` around ``--runs`` kernel runs, then around as
   many C runs (two ``perf.data`` files in ``--out``);
3. attributes the samples. numba's JIT code is anonymous memory to perf, so the object code of every module the
   LLVM execution engine loads is captured (numba's object-cache hooks are wrapped before the first compile),
   written to ``--out`` and located in memory from the addresses of its unique global symbols; a
   ``/tmp/perf-<pid>.map`` is written as well, so that ``perf report -i <out>/kernel.perf.data`` names the JIT
   functions. By default numba compiles with debug info but otherwise as usual (``NUMBA_DEBUGINFO=1`` itself
   would add bounds checks and forbid inlining: the script turns debug info on and takes those off) into
   ``$NUMBA_CACHE_DIR/profile_jit_debuginfo`` (numba's cache key does not include the debug flag; the first run
   compiles for about two minutes); ``--no-debuginfo`` profiles the ordinary build, by symbol and instruction
   only. Numba checks a cached kernel against the kernel's own file only: after editing another module (a
   model, the fuzzy code) use a fresh ``NUMBA_CACHE_DIR``.
   Sample addresses are mapped to the instructions of ``objdump -d -l`` of the objects (kernel) and of the
   ``-g`` shared library (C);
4. prints, for kernel and C: where the samples are (JIT / C library / libm / Python), the shares by source
   function and by source line (``--top``), the hottest instruction windows with their disassembly
   (``--windows``), and a side-by-side table by what the code does (fuzzy inference, PID law, RK4 / model rhs
   with its sin/cos calls, guidance with atan2, metrics, actuators with exp, divergence check, loop overhead),
   in ms per run (each share times the best unprofiled run time: sampling at 20 kHz slows the runs down).

Options
-------
--runs N           runs profiled per target (default 60)
--freq HZ          perf sampling frequency (default 20000)
--repeats N        best-of-N for the timings (default 7)
--top N            source lines listed (default 30)
--windows N        hot instruction windows listed per target (default 8)
--out DIR          objects, disassembly and perf data (default /tmp/profile_jit)
--no-debuginfo     profile the ordinary numba build (no source lines for the kernel)
--timing-only      time kernel and C (both C builds) and stop
--compare-debuginfo  also time the other numba build in a subprocess (debug info must not change the run time)

Notes
-----
``perf_event_paranoid`` 2 allows profiling one's own user-space code, which is all that is asked for
(``cpu-clock:u``; no hardware counters are needed). A cpu-clock sample lands on the instruction after the one
that was executing (skid): read the windows, not single instructions. With one numba thread set, ``run_batch``
runs the compiled loop in the calling thread; ``-p`` follows every thread of this process anyway.
"""

from __future__ import annotations

import argparse
import ast
import bisect
import collections
import ctypes
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
C_SOURCE = ROOT / "benchmarks" / "c_reference" / "closed_loop.c"

GROUPS = (
    "fuzzy inference",
    "PID law",
    "RK4 / model rhs (+sin/cos)",
    "guidance (+atan2)",
    "metrics / accumulators",
    "actuators (+exp)",
    "divergence check",
    "loop overhead / other",
    "outside (Python, numba runtime)",
)

# ------------------------------------------------------------------------------------------------------------------
# capture of numba's object code (before anything compiles)


_OBJECTS: list[tuple[str, bytes]] = []  # (library or module name, ELF object) of every module the engine loads


def _install_object_hooks() -> None:
    """Wrap numba's object-cache hooks so that every compiled or cache-loaded object is kept (call before compiling)."""
    from numba.core import codegen

    cls = codegen.CPUCodeLibrary
    compiled, getbuffer = cls._object_compiled_hook.__func__, cls._object_getbuffer_hook.__func__

    def _name(ll_module) -> str:
        lib = getattr(ll_module, "_CPUCodeLibrary__library", None)
        try:
            return lib.name if lib is not None else ll_module.name
        except ReferenceError:
            return ll_module.name

    def on_compiled(klass, ll_module, buf):
        _OBJECTS.append((_name(ll_module), bytes(buf)))
        return compiled(klass, ll_module, buf)

    def on_getbuffer(klass, ll_module):
        buf = getbuffer(klass, ll_module)
        if buf:
            _OBJECTS.append((_name(ll_module), bytes(buf)))
        return buf

    cls._object_compiled_hook = classmethod(on_compiled)
    cls._object_getbuffer_hook = classmethod(on_getbuffer)


def _line_tables_only() -> None:
    """Compile every function with debug info but the code of the ordinary build.

    ``NUMBA_DEBUGINFO=1`` also turns on bounds checks, extends variable lifetimes and marks every function
    ``noinline``; numba's line-tables-only mode (``dbg_directives_only``) trips an LLVM assertion. So: debug info
    on, bounds checks and lifetimes as configured, the ``noinline`` numba adds for debugging taken off again, and
    each line record in the file of its statement.
    """
    from numba.core import config, cpu, debuginfo, lowering

    finalize = cpu.CPUTargetOptions.finalize

    def patched(self, flags, options):
        flags.debuginfo = True
        if not flags.is_set("dbg_extend_lifetimes"):
            flags.dbg_extend_lifetimes = bool(config.EXTEND_VARIABLE_LIFETIMES)
        if not flags.is_set("boundscheck"):
            flags.boundscheck = bool(config.BOUNDSCHECK)
        finalize(self, flags, options)

    pre_lower = lowering.BaseLower.pre_lower

    def pre_lower_inlinable(self):
        pre_lower(self)
        if not self.flags.dbg_optnone:
            self.builder.function.attributes.discard("noinline")

    # numba's line records carry the line of each statement but the file of the function being lowered: the
    # statements numba inlined itself (``inline="always"``) come from other files. Scope each location in a
    # DILexicalBlockFile of the statement's own file.
    lower_inst = lowering.Lower.lower_inst

    def lower_inst_with_file(self, inst):
        self.debuginfo._profile_file = getattr(self.loc, "filename", None)
        return lower_inst(self, inst)

    di_location = debuginfo.DIBuilder._di_location

    def di_location_in_file(self, line):
        file = getattr(self, "_profile_file", None)
        if not file or file == self.filepath or not self.subprograms:
            return di_location(self, line)
        blocks = self.__dict__.setdefault("_profile_blocks", {})
        key = (id(self.subprograms[-1]), file)
        if key not in blocks:
            difile = self.module.add_debug_info(
                "DIFile", {"directory": os.path.dirname(file), "filename": os.path.basename(file)}
            )
            blocks[key] = self.module.add_debug_info(
                "DILexicalBlockFile", {"scope": self.subprograms[-1], "file": difile, "discriminator": 0}
            )
        return self.module.add_debug_info("DILocation", {"line": line, "column": 1, "scope": blocks[key]})

    cpu.CPUTargetOptions.finalize = patched
    lowering.BaseLower.pre_lower = pre_lower_inlinable
    lowering.Lower.lower_inst = lower_inst_with_file
    debuginfo.DIBuilder._di_location = di_location_in_file


# ------------------------------------------------------------------------------------------------------------------
# disassembly and symbols


class Insn:
    """One instruction of a disassembly: address, text, source location(s) and the symbol it is in."""

    __slots__ = ("addr", "asm", "chain", "count", "loc", "sym")

    def __init__(self, addr, asm, loc, chain, sym):
        self.addr, self.asm, self.loc, self.chain, self.sym, self.count = addr, asm, loc, chain, sym, 0


_LOC = re.compile(r"^(/[^:]+):(\d+)(?: \(discriminator \d+\))?(?: \(inlined by\))?\s*$")
_INLINED = re.compile(r"^\s*inlined by (/[^:]+):(\d+)")
_INSN = re.compile(r"^\s*([0-9a-f]+):\t(.*)$")
_SYM = re.compile(r"^([0-9a-f]+) <(.+)>:$")
_RELOC = re.compile(r"^\s+[0-9a-f]+: (R_X86_64_\w+)\s+(\S+)")


def disassemble(path: Path, out: Path, sections: bool) -> dict[str, list[Insn]]:
    """``objdump -d -r -l --inlines`` of ``path``: instructions by section (``sections``) or all in one list ('').

    A relocation (the target of a call or of a RIP-relative load in an object file) is appended to its
    instruction's text.
    """
    cmd = ["objdump", "-d", "-r", "-l", "--inlines", "-M", "intel", "--no-show-raw-insn", "-C", str(path)]
    text = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    out.write_text(text)
    result: dict[str, list[Insn]] = collections.defaultdict(list)
    sec, sym, loc, chain = "", "", None, []
    fresh_loc = False
    for line in text.splitlines():
        if line.startswith("Disassembly of section "):
            sec = line[len("Disassembly of section ") : -1] if sections else ""
            continue
        m = _INSN.match(line)
        if m:
            fresh_loc = False
            result[sec].append(Insn(int(m.group(1), 16), m.group(2).strip(), loc, tuple(chain), sym))
            continue
        m = _RELOC.match(line)
        if m and result[sec]:
            target = re.sub(r"[+-]0x[0-9a-f]+$", "", m.group(2))
            result[sec][-1].asm += f"  ; {target[:40]}"
            continue
        m = _SYM.match(line)
        if m:
            sym, loc, chain = m.group(2), None, []
            continue
        m = _LOC.match(line)
        if m:
            if not fresh_loc:
                chain = []
            fresh_loc = True
            here = (m.group(1), int(m.group(2)))
            if not chain:
                loc = here
            chain.append(here)
            continue
        m = _INLINED.match(line)
        if m:
            chain.append((m.group(1), int(m.group(2))))
    return result


def elf_symbols(path: Path) -> list[tuple[str, int, int, str, str]]:
    """Defined function symbols of an ELF file: (name, value, size, section, binding 'g'/'l'/'w')."""
    text = subprocess.run(["objdump", "-t", str(path)], capture_output=True, text=True, check=True).stdout
    syms = []
    for line in text.splitlines():
        parts = line.split()
        if len(parts) < 6 or not re.fullmatch(r"[0-9a-f]{16}", parts[0]) or "F" not in parts[1:-3]:
            continue
        flags = line[17:24]
        bind = "w" if "w" in flags else ("g" if "g" in flags else "l")
        # value flags... section size name
        sec, size, name = parts[-3], int(parts[-2], 16), parts[-1]
        syms.append((name, int(parts[0], 16), size, sec, bind))
    return syms


# ------------------------------------------------------------------------------------------------------------------
# source: functions containing a line, groups


class Sources:
    """Source text and enclosing functions of Python and C files (for line and function attribution)."""

    def __init__(self):
        self._lines: dict[str, list[str]] = {}
        self._funcs: dict[str, list[tuple[int, int, str]]] = {}

    def text(self, file: str, line: int) -> str:
        if file not in self._lines:
            try:
                self._lines[file] = Path(file).read_text().splitlines()
            except OSError:
                self._lines[file] = []
        lines = self._lines[file]
        return lines[line - 1].strip() if 0 < line <= len(lines) else ""

    def function(self, file: str, line: int) -> str:
        """Innermost function (Python) or C function whose body holds ``file:line``, or '?'."""
        if file not in self._funcs:
            self._funcs[file] = self._python_functions(file) if file.endswith(".py") else self._c_functions(file)
        best = "?"
        for start, end, name in self._funcs[file]:
            if start <= line <= end:
                best = name  # sorted by start: the last match is the innermost
        return best

    def _python_functions(self, file):
        try:
            tree = ast.parse(Path(file).read_text())
        except (OSError, SyntaxError):
            return []
        spans = []
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                start = min([node.lineno, *(d.lineno for d in node.decorator_list)])
                spans.append((start, node.end_lineno, node.name))
        return sorted(spans)

    def _c_functions(self, file):
        try:
            lines = Path(file).read_text().splitlines()
        except OSError:
            return []
        spans, name, start, depth = [], None, 0, 0
        head = re.compile(r"^(?:static\s+|inline\s+|const\s+)*[A-Za-z_][\w\s\*]*?\b([A-Za-z_]\w*)\s*\(")
        for i, line in enumerate(lines, 1):
            if depth == 0 and name is None:
                m = head.match(line)
                if m and not line.rstrip().endswith(";"):
                    name, start = m.group(1), i
            if name is not None:
                depth += line.count("{") - line.count("}")
                if "{" in line and depth == 0:
                    spans.append((start, i, name))
                    name = None
                elif depth == 0 and "}" in line:
                    spans.append((start, i, name))
                    name = None
        return spans


# helpers shared by several parts: their lines are attributed to the first caller in the inline chain that is not one
_HELPERS = {"fmin_", "fmax_", "clamp", "_clamp", "vehicle_outputs"}

_BY_FUNCTION = {
    # numba
    "eval_table": GROUPS[0], "fuzzy_eval_into": GROUPS[0], "fuzzy_eval": GROUPS[0], "_eval_exact_core": GROUPS[0],
    "mf_value": GROUPS[0],
    "front_end": GROUPS[1], "_filtered_rate": GROUPS[1], "loop_command_into": GROUPS[1],
    "scheduled_gains_into": GROUPS[1], "loop_update": GROUPS[1], "wrap_angle": GROUPS[1],
    "pitch_reference": GROUPS[1],
    "rk4_step": GROUPS[2], "_rhs": GROUPS[2], "plant_sample": GROUPS[2], "vehicle_rhs": GROUPS[2],
    "paper5_rhs": GROUPS[2], "wave_acceleration": GROUPS[2], "wave_phase_reference": GROUPS[2],
    "current_step": GROUPS[2], "current_ned": GROUPS[2], "body_current": GROUPS[2],
    "guidance_sample": GROUPS[3], "heading_reference": GROUPS[3], "pursuit": GROUPS[3],
    "abs_interval_integral": GROUPS[4], "cross_track": GROUPS[4], "path_offset": GROUPS[4], "has_path": GROUPS[4],
    "actuator_step": GROUPS[5], "_move": GROUPS[5], "plane_gain": GROUPS[5], "water_speed": GROUPS[5],
    "current_surge": GROUPS[5],
    "diverged": GROUPS[6],
    # C
    "model_rhs": GROUPS[2], "rhs": GROUPS[2],
    "loop_command": GROUPS[1], "move": GROUPS[5],
}  # fmt: skip

# lines of the loop bodies (kernel batch_loop, control_sample, C simulate_one) by what the statement calls or touches
_BY_TEXT = (
    ("guidance_sample", GROUPS[3]), ("atan2", GROUPS[3]), ("psi_ref = r[", GROUPS[3]), ("G_MODE", GROUPS[3]),
    ("G_MIN_DIST", GROUPS[3]),
    ("pitch_reference", GROUPS[1]), ("control_sample", GROUPS[1]), ("loop_command", GROUPS[1]),
    ("loop_update", GROUPS[1]), ("INNER_LOOPS", GROUPS[1]), ("owned", GROUPS[1]), ("typ", GROUPS[1]),
    ("cmds[j]", GROUPS[1]), ("cmd = ", GROUPS[1]), ("errors, measured", GROUPS[1]), ("row = ctl", GROUPS[1]),
    ("theta_ref = ", GROUPS[1]), ("C_TYPE", GROUPS[1]),
    ("actuator_step", GROUPS[5]), ("water_speed", GROUPS[5]), ("current_surge", GROUPS[5]), ("move(", GROUPS[5]),
    ("ach[", GROUPS[5]),
    ("A_TAUU_MAX], a[", GROUPS[5]), ("A_TAUR_MAX], a[", GROUPS[5]), ("plane_gain(a, s[5]);", GROUPS[5]),
    ("d_target", GROUPS[5]), ("tau_u = act", GROUPS[5]), ("dmax", GROUPS[5]),
    ("plant_sample", GROUPS[2]), ("rk4_step", GROUPS[2]), ("wave_t0", GROUPS[2]),
    ("diverged", GROUPS[6]),
    ("acc[", GROUPS[4]), ("e_speed", GROUPS[4]), ("e_depth", GROUPS[4]), ("e_pitch", GROUPS[4]),
    ("e_head", GROUPS[4]), ("prev_", GROUPS[4]), ("rec_", GROUPS[4]), ("pos2", GROUPS[4]), ("dx = ", GROUPS[4]),
    ("dy = ", GROUPS[4]), ("px = ", GROUPS[4]), ("k > 0", GROUPS[4]), ("cmd_q", GROUPS[4]), ("has_path", GROUPS[4]),
    ("path_offset", GROUPS[4]), ("xt", GROUPS[4]),
)  # fmt: skip

_BY_FILE = {
    "fuzzy/compiled.py": GROUPS[0], "control/laws.py": GROUPS[1], "model/paper5dof.py": GROUPS[2],
    "disturbance/waves.py": GROUPS[2], "disturbance/current.py": GROUPS[2], "model/actuators.py": GROUPS[5],
    "auvtrack/integrals.py": GROUPS[4],
}  # fmt: skip

_LIBM = (("sincos", GROUPS[2]), ("sin", GROUPS[2]), ("cos", GROUPS[2]), ("atan", GROUPS[3]), ("exp", GROUPS[5]))


def _ours(file: str) -> bool:
    return file.startswith(str(ROOT))


def classify(src: Sources, chain: tuple[tuple[str, int], ...]) -> tuple[str, str, str, str]:
    """(group, function, 'file:line', numba-internal 'file:function' or '') of an inline chain (innermost first).

    The function and line are those of the innermost frame in the project (numba's own implementations, of
    ``min``, ``int()``, array indexing..., count at the project line that uses them); the group is decided by the
    first frame that is neither numba's nor a shared helper (``_clamp``, ``fmin_``...).
    """
    if not chain:
        return GROUPS[7], "(no line)", "(no line)", ""
    internal = ""
    if not _ours(chain[0][0]):
        internal = f"{Path(chain[0][0]).name}:{src.function(*chain[0])}"
    ours = [(f, ln) for f, ln in chain if _ours(f)]
    if not ours:
        return GROUPS[7], "(numba internal)", internal, internal
    file, line = ours[0]
    func, where = src.function(file, line), f"{Path(file).name}:{line}"
    for f, ln in ours:  # the first non-helper of the chain decides the group
        fn = src.function(f, ln)
        if fn in _HELPERS:
            continue
        if fn in _BY_FUNCTION:
            return _BY_FUNCTION[fn], func, where, internal
        if f.endswith(".py") and "/fuzzy/" in f:
            return GROUPS[0], func, where, internal
        if f.endswith(".py") and "/guidance/" in f:
            return GROUPS[3], func, where, internal
        text = src.text(f, ln)
        for needle, group in _BY_TEXT:
            if needle in text:
                return group, func, where, internal
        return _BY_FILE.get(Path(f).parent.name + "/" + Path(f).name, GROUPS[7]), func, where, internal
    f = ours[-1][0]  # only helpers: their file decides
    return _BY_FILE.get(Path(f).parent.name + "/" + Path(f).name, GROUPS[7]), func, where, internal


# ------------------------------------------------------------------------------------------------------------------
# perf


def perf_record(path: Path, freq: int, work) -> None:
    """Run ``work()`` under ``perf record`` attached to this process."""
    path.unlink(missing_ok=True)
    cmd = ["perf", "record", "-q", "-e", "cpu-clock:u", "-F", str(freq), "-p", str(os.getpid()), "-o", str(path)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 10.0
    while (not path.exists() or path.stat().st_size == 0) and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)
    if proc.poll() is not None:
        raise RuntimeError(f"perf record failed: {proc.stderr.read()}")
    try:
        work()
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    if proc.returncode not in (0, -signal.SIGINT, 130):
        raise RuntimeError(f"perf record exited {proc.returncode}: {err}")


def perf_samples(path: Path) -> list[tuple[int, str, str]]:
    """(ip, symbol, dso) of every sample of a perf.data file."""
    cmd = ["perf", "script", "-i", str(path), "-F", "ip,sym,dso"]
    text = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    out = []
    pat = re.compile(r"^\s*([0-9a-f]+)\s+(.*?)\s*\(([^()]*)\)\s*$")
    for line in text.splitlines():
        m = pat.match(line)
        if m:
            out.append((int(m.group(1), 16), m.group(2), m.group(3)))
    return out


# ------------------------------------------------------------------------------------------------------------------
# code maps: JIT objects and the C library


class CodeMap:
    """Address ranges of loaded code with their instructions (sorted), for mapping sample addresses."""

    def __init__(self):
        self.ranges: list[tuple[int, int, str, list[Insn], list[int]]] = []  # start, end, name, insns, insn addrs

    def add(self, start: int, size: int, name: str, insns: list[Insn], bias: int):
        insns = sorted(insns, key=lambda i: i.addr)
        self.ranges.append((start, start + size, name, insns, [i.addr + bias for i in insns]))
        self.ranges.sort()

    def find(self, ip: int) -> tuple[str, Insn] | None:
        k = bisect.bisect_right([r[0] for r in self.ranges], ip) - 1
        if k < 0 or ip >= self.ranges[k][1]:
            return None
        _, _, name, insns, addrs = self.ranges[k]
        j = bisect.bisect_right(addrs, ip) - 1
        return (name, insns[j]) if j >= 0 else None


def jit_code_map(out: Path) -> tuple[CodeMap, list[tuple[int, int, str]]]:
    """Write the captured objects, locate their code sections in memory; returns the map and perf-map entries."""
    from numba.core.registry import cpu_target

    engine = cpu_target.target_context.codegen()._engine
    objs = []
    for n, (name, buf) in enumerate(_OBJECTS):
        path = out / f"jit_{n:03d}.o"
        path.write_bytes(buf)
        objs.append((name, path, elf_symbols(path)))
    globals_count = collections.Counter(s[0] for _, _, syms in objs for s in syms if s[4] == "g")
    cmap, perf_map = CodeMap(), []
    sizes_cache: dict[Path, dict[str, int]] = {}
    for name, path, syms in objs:
        bases = {}
        for sym, value, _, sec, bind in syms:
            if bind == "g" and globals_count[sym] == 1 and sec not in bases and engine.is_symbol_defined(sym):
                addr = engine.get_function_address(sym)
                if addr:
                    bases[sec] = addr - value
        if not bases:
            continue
        if path not in sizes_cache:
            sizes_cache[path] = section_sizes(path)
        dis = None
        for sec, base in bases.items():
            if dis is None:
                dis = disassemble(path, path.with_suffix(".dis"), sections=True)
            cmap.add(base, sizes_cache[path].get(sec, 0), f"{name} [{path.name}]", dis.get(sec, []), base)
        for sym, value, size, sec, _ in syms:
            if sec in bases and size:
                perf_map.append((bases[sec] + value, size, sym))
    return cmap, perf_map


def section_sizes(path: Path) -> dict[str, int]:
    text = subprocess.run(["objdump", "-h", str(path)], capture_output=True, text=True, check=True).stdout
    sizes = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[0].isdigit():
            sizes[parts[1]] = int(parts[2], 16)
    return sizes


def c_code_map(lib, lib_path: Path, out: Path) -> CodeMap:
    """The -g C library's instructions at their load addresses."""
    syms = {s[0]: s for s in elf_symbols(lib_path)}
    addr = ctypes.cast(lib.cl_run_batch, ctypes.c_void_p).value
    bias = addr - syms["cl_run_batch"][1]
    dis = disassemble(lib_path, out / "c_reference.dis", sections=False)[""]
    cmap = CodeMap()
    lo, hi = min(i.addr for i in dis), max(i.addr for i in dis) + 16
    cmap.add(lo + bias, hi - lo, "closed_loop.so", dis, bias)
    return cmap


# ------------------------------------------------------------------------------------------------------------------
# reports


def attribute(samples, cmap: CodeMap, code_label: str, src: Sources, best_s: float) -> dict:
    """Count the samples by region, group, function, line and instruction (ms: shares of the best run time)."""
    region, group, func, line, numba_internal = (collections.Counter() for _ in range(5))
    group_lines: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
    insns: dict[int, tuple[list[Insn], int]] = {}
    for ip, sym, dso in samples:
        hit = cmap.find(ip)
        if hit is not None:
            name, insn = hit
            insn.count += 1
            insns[id(insn)] = insn
            g, fn, where, internal = classify(src, insn.chain)
            group_lines[g][where] += 1
            if internal:
                numba_internal[internal] += 1
            region[f"{code_label}: {name}"] += 1
            group[g] += 1
            func[fn] += 1
            line[where] += 1
            continue
        base = Path(dso).name
        if base.startswith("libm"):
            region["libm"] += 1
            g = next((grp for key, grp in _LIBM if key in sym), GROUPS[7])
            group[g] += 1
            func[f"libm:{sym}"] += 1
            group_lines[g][f"libm:{sym}"] += 1
        else:
            region[base or "?"] += 1
            group[GROUPS[8]] += 1
            func[f"{base}:{sym}"] += 1
    return {"n": len(samples), "region": region, "group": group, "func": func, "line": line, "insns": insns,
            "internal": numba_internal, "group_lines": group_lines,
            "ms_per_sample": 1e3 * best_s / max(len(samples), 1)}  # fmt: skip


def print_counter(title: str, counter: collections.Counter, total: int, ms: float, top: int, src=None, lines=None):
    print(f"\n  {title}")
    for key, n in counter.most_common(top):
        extra = ""
        if lines is not None:
            extra = "  " + lines.get(key, "")[:70]
        print(f"    {100.0 * n / total:5.1f} %  {n * ms:6.2f} ms  {key[:60]:60s}{extra}")


def print_windows(res: dict, cmap: CodeMap, src: Sources, n_windows: int, width: int = 6) -> None:
    """The hottest instruction windows: ±width instructions around hot ones, merged, by samples."""
    total = res["n"]
    spans = []
    for _, _, name, insns, _ in cmap.ranges:
        hot = [k for k, i in enumerate(insns) if i.count > 0]
        if not hot:
            continue
        start, end = hot[0] - width, hot[0] + width
        for k in hot[1:]:
            if k - width <= end:
                end = k + width
            else:
                spans.append((name, insns, max(start, 0), min(end, len(insns) - 1)))
                start, end = k - width, k + width
        spans.append((name, insns, max(start, 0), min(end, len(insns) - 1)))
    # split long spans into windows of at most 40 instructions around their peaks
    windows = []
    for name, insns, a, b in spans:
        while a <= b:
            c = min(b, a + 39)
            windows.append((sum(i.count for i in insns[a : c + 1]), name, insns, a, c))
            a = c + 1
    windows.sort(key=lambda w: -w[0])
    for score, _, insns, a, b in windows[:n_windows]:
        sym = insns[a].sym
        print(f"\n  window {100.0 * score / total:5.1f} % of samples  <{sym[:90]}>")
        last = None
        for i in insns[a : b + 1]:
            where = f"{Path(i.loc[0]).name}:{i.loc[1]}" if i.loc else ""
            note = ""
            if i.loc and i.loc != last:
                note = src.text(*i.loc)[:60]
                last = i.loc
            count = f"{100.0 * i.count / total:5.2f}" if i.count else "     "
            print(f"    {count} {i.addr:8x}  {i.asm[:58]:58s} {where:22s} {note}")


def side_by_side(res_k: dict, res_c: dict) -> None:
    print("\n== by what the code does (ms of the best run; share of the target's samples) ==")
    print(f"  {'group':34s} {'kernel ms':>10s} {'%':>6s} {'C ms':>8s} {'%':>6s} {'kernel-C ms':>12s}")
    tk = tc = 0.0
    for g in GROUPS:
        nk, nc = res_k["group"][g], res_c["group"][g]
        mk, mc = nk * res_k["ms_per_sample"], nc * res_c["ms_per_sample"]
        tk, tc = tk + mk, tc + mc
        pk, pc = 100.0 * nk / max(res_k["n"], 1), 100.0 * nc / max(res_c["n"], 1)
        print(f"  {g:34s} {mk:10.2f} {pk:6.1f} {mc:8.2f} {pc:6.1f} {mk - mc:12.2f}")
    print(f"  {'total':34s} {tk:10.2f} {100.0:6.1f} {tc:8.2f} {100.0:6.1f} {tk - tc:12.2f}")


def report(label: str, res: dict, cmap: CodeMap, src: Sources, top: int, windows: int) -> None:
    total, ms = max(res["n"], 1), res["ms_per_sample"]
    print(f"\n== {label}: {res['n']} samples; ms = share x best unprofiled run ({ms * res['n']:.2f} ms) ==")
    print_counter("where", res["region"], total, ms, 10)
    print_counter("by source function", res["func"], total, ms, 25)
    texts = {}
    for insn in res["insns"].values():
        if insn.loc:
            texts[f"{Path(insn.loc[0]).name}:{insn.loc[1]}"] = src.text(*insn.loc)
    print_counter(f"by source line (top {top})", res["line"], total, ms, top, lines=texts)
    if res["internal"]:
        print_counter("numba's own code inlined (innermost frame outside the project)", res["internal"], total, ms, 12)
    print("\n  by group, its top lines")
    for g in GROUPS:
        if res["group"][g]:
            top_lines = ", ".join(f"{w} {100.0 * n / total:.1f}" for w, n in res["group_lines"][g].most_common(6))
            print(f"    {g:32s} {100.0 * res['group'][g] / total:5.1f} %: {top_lines}")
    print_windows(res, cmap, src, windows)


# ------------------------------------------------------------------------------------------------------------------


def build_c(debug: bool):
    """The C reference built with the benchmark's flags (plus ``-g``): (ctypes library, path)."""
    from benchmarks import bench_c_reference as bcr

    flags = bcr.CFLAGS
    if debug:
        bcr.CFLAGS = (*flags, "-g")
    try:
        lib = bcr.compile_reference.__wrapped__()
    finally:
        bcr.CFLAGS = flags
    return lib, Path(lib._name)


def run_c_with(lib, arrays, sim):
    from benchmarks import bench_c_reference as bcr

    saved = bcr.compile_reference
    bcr.compile_reference = lambda: lib
    try:
        return bcr.run_c(arrays, sim)
    finally:
        bcr.compile_reference = saved


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.profile_jit", description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=60)
    ap.add_argument("--freq", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--top", type=int, default=30)
    ap.add_argument("--windows", type=int, default=8)
    ap.add_argument("--out", type=Path, default=Path(tempfile.gettempdir()) / "profile_jit")
    ap.add_argument("--no-debuginfo", action="store_true")
    ap.add_argument("--timing-only", action="store_true")
    ap.add_argument("--compare-debuginfo", action="store_true")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    if not args.no_debuginfo:  # a cache of its own: numba's cache key ignores the debug flag
        base = os.environ.get("NUMBA_CACHE_DIR") or str(Path(tempfile.gettempdir()) / "profile_jit_nbcache")
        os.environ["NUMBA_CACHE_DIR"] = str(Path(base) / "profile_jit_debuginfo")
    _install_object_hooks()
    if not args.no_debuginfo:
        _line_tables_only()

    import numba

    import auvtrack
    from auvtrack.sim.runner import pack_runs, run_packed
    from benchmarks.bench_c_reference import comprehensive_fapid
    from benchmarks.timing import best_time

    debug = "off" if args.no_debuginfo else "on"
    print(f"auvtrack from {Path(auvtrack.__file__).parent}; numba {numba.__version__}; "
          f"NUMBA_CACHE_DIR={os.environ.get('NUMBA_CACHE_DIR')}; debuginfo {debug}")  # fmt: skip
    t0 = time.perf_counter()
    sc, spec = comprehensive_fapid(1000.0)
    arrays = pack_runs([spec])
    sim = sc.simulation
    run_packed(arrays, sim, record=False)
    print(f"first run (compile or cache load) {time.perf_counter() - t0:.1f} s")
    numba.set_num_threads(1)
    lib_o, _ = build_c(debug=False)
    lib_g, lib_g_path = build_c(debug=True)

    def kernel():
        run_packed(arrays, sim, record=False)

    def c_plain():
        run_c_with(lib_o, arrays, sim)

    def c_debug():
        run_c_with(lib_g, arrays, sim)

    times = {"kernel": [], "C": [], "C -g": []}
    for _ in range(3):  # interleaved: the best of each is the least disturbed
        for key, fn in (("kernel", kernel), ("C", c_plain), ("C -g", c_debug)):
            times[key].append(best_time(fn, args.repeats))
    best = {k: min(v) for k, v in times.items()}
    print(f"kernel {best['kernel'] * 1e3:.2f} ms   C {best['C'] * 1e3:.2f} ms   C -g {best['C -g'] * 1e3:.2f} ms   "
          f"kernel / C {best['kernel'] / best['C']:.3f}   (best of {args.repeats}, x3 interleaved)")  # fmt: skip
    if args.compare_debuginfo:
        other = [sys.executable, "-m", "benchmarks.profile_jit", "--timing-only", "--repeats", str(args.repeats)]
        if not args.no_debuginfo:
            other.append("--no-debuginfo")
        env = dict(os.environ)
        if not args.no_debuginfo:  # back to the caller's cache for the ordinary build
            env["NUMBA_CACHE_DIR"] = str(Path(env["NUMBA_CACHE_DIR"]).parent)
        print("other numba build:", subprocess.run(other, env=env, capture_output=True, text=True).stdout.strip())
    if args.timing_only:
        return

    def loop(fn):
        return lambda: [fn() for _ in range(args.runs)]

    perf_k, perf_c = args.out / "kernel.perf.data", args.out / "c.perf.data"
    perf_record(perf_k, args.freq, loop(kernel))
    perf_record(perf_c, args.freq, loop(c_debug))

    src = Sources()
    jmap, perf_map = jit_code_map(args.out)
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as fh:
        for start, size, name in sorted(perf_map):
            fh.write(f"{start:x} {size:x} {name}\n")
    cmap = c_code_map(lib_g, lib_g_path, args.out)
    res_k = attribute(perf_samples(perf_k), jmap, "JIT", src, best["kernel"])
    res_c = attribute(perf_samples(perf_c), cmap, "C", src, best["C -g"])
    report("kernel (numba)", res_k, jmap, src, args.top, args.windows)
    report("C reference (-g)", res_c, cmap, src, args.top, args.windows)
    side_by_side(res_k, res_c)
    print(f"\nobjects, disassembly (*.dis) and perf data in {args.out}; JIT symbols in /tmp/perf-{os.getpid()}.map")


if __name__ == "__main__":
    main()
