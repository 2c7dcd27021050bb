"""Generate self-contained C99 code for the controllers of a scenario's autopilot (``auvtrack export-c``).

What is exported is what the kernel runs: the loops of ``Scenario.autopilot(family)``, each packed by
:meth:`auvtrack.control.spec.Autopilot.pack` with the trim of the scenario's initial state (the bumpless start),
and the compiled laws of :mod:`auvtrack.control.laws` (PID, FAPID with gain projection, FLC; derivative filter,
anti-windup, output limits) written once more in C in the kernel's order of operations, so that the double
version reproduces the kernel bit for bit (``-O2 -ffp-contract=off``, no ``-ffast-math``). The actuator
saturations the kernel applies before anti-windup (thrust, stern-plane angle through the plane map, rudder
moment) are part of the export; the actuators' dynamics (lag, rate limit) belong to the vehicle.

The C declarations are generated from the package's own declarations, so indices and names cannot drift: the
loop parameter struct from the layout ``CP``, the loop state struct from ``CS``, the codes (``CT_*``, ``AW_*``,
``MF_*``, ``DEFUZZ_*``) from their modules, the fuzzy systems from the compiled bank
(:class:`auvtrack.fuzzy.compiled.FuzzyBank`). Only the systems the exported loops use are written, renumbered
from 0 (the parameter rows' ``fz*`` fields hold the new numbers).

The generated code has no ``malloc``, no mutable global or static data (the parameters and tables are
``static const``; :func:`auvtrack.export.footprint.measure_footprint` checks that ``.data`` and ``.bss`` are
empty), and calls only ``math.h`` (``ceil``, ``exp``, ``fabs`` or their ``f`` versions).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from auvtrack.control import laws
from auvtrack.control.laws import CP, CS, CT_FAPID, CT_FLC
from auvtrack.control.spec import LOOPS, Autopilot, FAPIDSpec, FLCSpec
from auvtrack.errors import ConfigError, unknown_name
from auvtrack.fuzzy import compiled as fz
from auvtrack.io import name_limit
from auvtrack.layout import fields
from auvtrack.model import actuators as act_mod
from auvtrack.model.actuators import ACT, PLANE_DIRECT

__all__ = [
    "FAMILIES_EXPORTED",
    "FUZZY_PATHS",
    "CExport",
    "build_export",
    "c_identifier",
    "check_export_memory",
    "check_prefix",
    "default_prefix",
]

#: Loop types the export writes (DFFL needs the vehicle model and the reference's derivatives: it stays in the kernel).
FAMILIES_EXPORTED = ("PID", "FAPID", "FLC")

#: Choices of ``fuzzy_path``: each loop's own spec (``"scenario"``, the default), or every exported fuzzy loop on
#: one path.
FUZZY_PATHS = ("scenario", "table", "exact")


# What each loop reads and writes, in the kernel's terms (auvtrack.sim.kernel): measurement fields (name, unit,
# description) and command fields.
_LOOP_IO = {
    "speed": {
        "in": [("u_ref", "m/s", "surge speed reference"), ("u", "m/s", "measured surge speed")],
        "out": [("tau_u", "N", "thrust command, saturated to the thruster limit")],
    },
    "depth": {
        "in": [("z_ref", "m", "depth reference (z positive down)"), ("z", "m", "measured depth")],
        "out": [("theta_ref", "rad", "pitch reference of the depth loop (the pitch loop's set-point)")],
    },
    "pitch": {
        "in": [("theta", "rad", "measured pitch angle")],
        "out": [
            ("tau_q", "N m", "pitch moment the pitch loop demands (within its output limit)"),
            ("delta", "rad", "stern-plane angle command: tau_q through the plane map, saturated to the plane limit"),
        ],
    },
    "heading": {
        "in": [
            ("psi_ref", "rad", "heading reference (from your guidance law)"),
            ("psi", "rad", "measured heading"),
        ],
        "out": [("tau_r", "N m", "yaw moment command, saturated to the rudder limit")],
    },
}


# The same commands in a finned vehicle's units (the REMUS 100's FinActuatorConfig: the "direct" plane map)
_FIN_OUT = {
    "speed": [("tau_u", "rpm", "propeller speed command, saturated to the propeller limit")],
    "pitch": [
        ("tau_q", "rad", "stern-plane angle the pitch loop demands (positive: nose down)"),
        ("delta", "rad", "stern-plane angle command, saturated to the plane limit"),
    ],
    "heading": [("tau_r", "rad", "rudder angle command (positive: turn to starboard), saturated to its limit")],
}


def _command_fields(loops: Sequence[str], a: np.ndarray) -> list[tuple[str, str, str]]:
    """The command fields of the exported loops, in the units of the actuators ``a`` (packed) command."""
    fins = a[ACT.plane_map] == PLANE_DIRECT
    return [f for lp in loops for f in (_FIN_OUT.get(lp) if fins and lp in _FIN_OUT else _LOOP_IO[lp]["out"])]


def check_prefix(prefix: str, directories: Sequence[Any] = ()) -> str:
    """Refuse (:class:`~auvtrack.errors.ConfigError` naming ``--prefix``) a prefix that cannot name the export.

    It must be a C identifier in lower case (:func:`c_identifier` leaves it unchanged), and the longest file name
    an export makes of it, ``lib<prefix>.so`` (the shared library of the self-check; the written files are
    ``<prefix>.h`` and ``<prefix>.c``), must fit the file-name limit of every directory in ``directories``
    (:func:`auvtrack.io.name_limit`) and of the temporary directory the
    self-check builds in.

    Parameters
    ----------
    prefix : str
        The prefix.
    directories : sequence of path-like
        Directories the files will be written to (need not exist yet: their nearest existing parent is asked).

    Returns
    -------
    str
        ``prefix``.
    """
    import tempfile

    if not isinstance(prefix, str) or c_identifier(prefix) != prefix:
        hint = f" (e.g. {c_identifier(prefix)!r})" if isinstance(prefix, str) else ""
        raise ConfigError("--prefix", prefix, f"must be a C identifier in lower case{hint}")
    longest = len(f"lib{prefix}.so".encode())
    for d in (*directories, tempfile.gettempdir()):
        limit = name_limit(d)
        if longest > limit:
            raise ConfigError(
                "--prefix", prefix,
                f"is too long: the file name lib<prefix>.so it makes would have {longest} characters, more than the "
                f"{limit} the file system of {str(d)!r} allows (use at most {limit - len('lib.so')} characters)",
            )  # fmt: skip
    return prefix


def default_prefix(scenario_name: str, family: str) -> str:
    """The default C prefix, ``<scenario>_<family>`` made an identifier (``"comprehensive_fapid"``).

    Parameters
    ----------
    scenario_name : str
        Name of the scenario.
    family : str
        Controller family.

    Returns
    -------
    str
    """
    return c_identifier(f"{scenario_name}_{family}")


def check_export_memory(sim: Any) -> int:
    """Refuse (:class:`~auvtrack.errors.ConfigError`) an export whose self-check would not fit in memory.

    The self-check holds two runs of every sample at once (the kernel's, recorded with ``record_every = 1``, and
    the export's closed loop, which records less per sample) and up to two sampled references, so the estimate is
    :func:`auvtrack.sim.limits.check_memory` of two recorded runs: the same estimate and limit as ``auvtrack run``.
    Called before anything of the size of the simulation is allocated.

    Parameters
    ----------
    sim : Simulation
        The scenario's time settings.

    Returns
    -------
    int
        The estimate [bytes].
    """
    from auvtrack.sim.limits import check_memory

    every = sim.model_copy(update={"record_every": 1})
    what = "the export's closed loop (two recorded runs of the scenario)"
    return check_memory(every, 2, record=True, n_references=2, what=what)


def c_identifier(text: str) -> str:
    """A C identifier made of ``text``: lower case, non-alphanumerics as ``_``, never starting with a digit.

    Parameters
    ----------
    text : str
        Any name (``"paper/comprehensive FAPID"``).

    Returns
    -------
    str
        E.g. ``"comprehensive_fapid"`` for ``"comprehensive_FAPID"``.
    """
    ident = re.sub(r"[^0-9a-zA-Z]+", "_", text).strip("_").lower()
    if not ident or ident[0].isdigit():
        ident = "c_" + ident
    return ident


@dataclass(frozen=True)
class CExport:
    """A generated export: the C text and what it was made from.

    Attributes
    ----------
    scenario : str
        Scenario name.
    family : str
        Controller family of the scenario (``"FAPID"``, ...).
    prefix : str
        C prefix of every public name (``<prefix>_step``) and of the file names.
    float32 : bool
        Arithmetic in ``float`` instead of ``double``.
    fuzzy_path : str
        ``"exact"`` (centroid inference) or ``"table"`` (bilinear lookup table) when every exported fuzzy loop
        uses that path, ``"mixed"`` when they differ, ``"none"`` without a fuzzy loop.
    loops : tuple of str
        Exported loops, in kernel order.
    autopilot : Autopilot
        The autopilot the kernel runs to reproduce the export: the scenario's (``fuzzy_source == "scenario"``), or
        the scenario's with the exported fuzzy loops on the path asked for.
    block : ndarray, shape (4, N_CP)
        The kernel's packing of ``autopilot`` (trim included), rows in kernel loop order.
    actuators : ndarray, shape (N_ACT,)
        Packed actuators (their limits are the export's saturations).
    sample_time : float
        The sample time the laws were packed for [s].
    systems : tuple of int
        Bank indices of the exported fuzzy systems (export system k is bank system ``systems[k]``).
    header, source : str
        The C99 header and source text.
    table_bytes : dict
        Bytes of constant data by kind: ``params`` (the loop rows), ``fuzzy_exact`` (membership functions, rules,
        output grid), ``fuzzy_table`` (lookup tables).
    fuzzy_paths : dict
        Inference path of each exported fuzzy loop (``{"depth": "table", ...}``; PID loops are absent).
    fuzzy_source : str
        ``"scenario"``: the paths are those the scenario's specs evaluate (what ``auvtrack run`` simulates);
        ``"override"``: a path was asked for that differs from a loop's spec.
    system_paths : tuple of str
        Inference path of each exported fuzzy system (export system k runs ``system_paths[k]``).
    """

    scenario: str
    family: str
    prefix: str
    float32: bool
    fuzzy_path: str
    loops: tuple[str, ...]
    autopilot: Autopilot
    block: np.ndarray
    actuators: np.ndarray
    sample_time: float
    systems: tuple[int, ...]
    header: str
    source: str
    table_bytes: dict[str, int] = field(default_factory=dict)
    fuzzy_paths: dict[str, str] = field(default_factory=dict)
    fuzzy_source: str = "scenario"
    system_paths: tuple[str, ...] = ()

    @property
    def header_name(self) -> str:
        """File name of the header (``<prefix>.h``)."""
        return f"{self.prefix}.h"

    @property
    def source_name(self) -> str:
        """File name of the source (``<prefix>.c``)."""
        return f"{self.prefix}.c"

    @property
    def real(self) -> str:
        """The C type of every real number of the export (``double`` or ``float``)."""
        return "float" if self.float32 else "double"

    def measurement_fields(self) -> list[tuple[str, str, str]]:
        """The fields of ``<prefix>_measurements``: (name, unit, description), in struct order."""
        return _measurement_fields(self.loops, self.actuators)

    def command_fields(self) -> list[tuple[str, str, str]]:
        """The fields of ``<prefix>_commands``: (name, unit, description), in struct order."""
        return _command_fields(self.loops, self.actuators)


def _measurement_fields(loops: Sequence[str], a: np.ndarray) -> list[tuple[str, str, str]]:
    out: list[tuple[str, str, str]] = []
    for lp in LOOPS:
        if lp not in loops:
            continue
        out += _LOOP_IO[lp]["in"]
        if lp == "pitch" and "depth" not in loops:
            out.insert(len(out) - 1, ("theta_ref", "rad", "pitch reference (your depth loop's output)"))
    if "pitch" in loops and "speed" not in loops and a[ACT.plane_map] == act_mod.PLANE_SPEED_SQUARED:
        out.append(("u", "m/s", "measured surge speed (the stern plane's moment grows with u|u|)"))
    return out


def _select_loops(autopilot: Autopilot, family: str, loops: Sequence[str] | None) -> tuple[str, ...]:
    specs = autopilot.loops()
    active = [lp for lp in LOOPS if specs[lp].type != "off"]
    if loops is None:
        chosen = active
    else:
        chosen = []
        for lp in loops:
            if lp not in LOOPS:
                raise ConfigError("--loops", lp, f"unknown loop; choose from {', '.join(LOOPS)}")
            if specs[lp].type == "off":
                raise ConfigError(
                    "--loops", lp, f"the loop is off in controller {family!r}; its active loops: {', '.join(active)}"
                )
            if lp not in chosen:
                chosen.append(lp)
    for lp in chosen:
        if specs[lp].type not in FAMILIES_EXPORTED:
            others = [o for o in active if specs[o].type in FAMILIES_EXPORTED]
            hint = f"; export the others with --loops {','.join(others)}" if others else ""
            why = {"DFFL": "DFFL needs the vehicle model and the reference's derivatives, so it cannot be exported"}
            raise ConfigError(
                f"controllers.{family}.{lp}.type", specs[lp].type,
                f"{why.get(specs[lp].type, 'not a controller that can be exported')} "
                f"(export-c writes {', '.join(FAMILIES_EXPORTED)} loops){hint}",
            )  # fmt: skip
    if not chosen:
        raise ConfigError("--loops", list(loops or []), f"controller {family!r} has no active loop to export")
    return tuple(lp for lp in LOOPS if lp in chosen)


def _check_fuzzy_path(fuzzy_path: Any, option: str) -> str:
    if not isinstance(fuzzy_path, str) or fuzzy_path not in FUZZY_PATHS:
        raise ConfigError(option, fuzzy_path, f"unknown fuzzy inference path; choose {', '.join(FUZZY_PATHS)}")
    return fuzzy_path


def _fuzzy_paths(
    autopilot: Autopilot, family: str, chosen: Sequence[str], fuzzy_path: str, option: str
) -> tuple[Autopilot, dict[str, str], str]:
    """The autopilot the export reproduces, the path of each exported fuzzy loop, and where the paths came from.

    ``"scenario"`` keeps every loop's spec (the run ``auvtrack run`` makes). ``"table"`` / ``"exact"`` puts the
    exported fuzzy loops on that path (the loops that are not exported keep theirs: they are the scenario's in the
    self-check); asking for a path where no exported loop is fuzzy is an error, not silently ignored.
    """
    specs = autopilot.loops()
    fuzzy = [lp for lp in chosen if isinstance(specs[lp], FAPIDSpec | FLCSpec)]
    if fuzzy_path == "scenario":
        return autopilot, {lp: specs[lp].fuzzy_path for lp in fuzzy}, "scenario"
    if not fuzzy:
        raise ConfigError(
            option, fuzzy_path,
            f"cannot take effect: no fuzzy loop (FAPID, FLC) among the exported loops ({', '.join(chosen)}) of "
            f"controller {family!r}",
        )  # fmt: skip
    changed = [lp for lp in fuzzy if specs[lp].fuzzy_path != fuzzy_path]
    update = {lp: specs[lp].model_copy(update={"fuzzy_path": fuzzy_path}) for lp in changed}
    source = "override" if changed else "scenario"
    return autopilot.model_copy(update=update), dict.fromkeys(fuzzy, fuzzy_path), source


def build_export(
    scenario: Any,
    family: str,
    loops: Sequence[str] | None = None,
    *,
    float32: bool = False,
    fuzzy_path: str = "scenario",
    prefix: str | None = None,
    check_stability: bool = True,
    fuzzy_option: str = "--fuzzy-path",
) -> CExport:
    """The C99 export of controller ``family`` of ``scenario``.

    Parameters
    ----------
    scenario : Scenario or str
        A validated scenario, or a scenario file / shipped name (``"paper/comprehensive"``).
    family : str
        Controller of the scenario (``"PID"``, ``"FAPID"``, ``"FLC"``, ``"PIDpaper"``, ...).
    loops : sequence of str, optional
        Loops to export (default: every active loop), any of ``speed``, ``depth``, ``pitch``, ``heading``.
    float32 : bool
        Generate ``float`` arithmetic instead of ``double``.
    fuzzy_path : {"scenario", "table", "exact"}
        ``"scenario"`` (default): each fuzzy loop on the inference path its spec evaluates (``fuzzy_path`` of its
        FAPID or FLC spec, per loop), so the export is the controller the scenario's runs simulate; ``"table"``
        (bilinear lookup table) or ``"exact"`` (centroid inference): every exported fuzzy loop on that path (an
        override, recorded in :attr:`CExport.fuzzy_source`; an error if no exported loop is fuzzy).
    prefix : str, optional
        C prefix of the public names and file names (default ``<scenario>_<family>``, made an identifier).
    check_stability : bool
        Run the scenario's stability gate on the controller first (as ``auvtrack run`` does).
    fuzzy_option : str
        Name of the option ``fuzzy_path`` came from, for the error messages.

    Returns
    -------
    CExport

    Raises
    ------
    ConfigError
        Unknown controller or loop, a bad prefix (:func:`check_prefix`) or path, or a simulation whose self-check
        would not fit in memory (:func:`check_export_memory`), all before anything is packed.
    """
    from auvtrack.scenarios import load_scenario
    from auvtrack.sim.build import scenario_runs
    from auvtrack.sim.runner import pack_runs

    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    if family not in sc.controllers:
        raise unknown_name("--controller", family, sc.controllers, "controller")
    fuzzy_path = _check_fuzzy_path(fuzzy_path, fuzzy_option)
    prefix = check_prefix(prefix if prefix is not None else default_prefix(sc.name, family))
    check_export_memory(sc.simulation)  # before the references (n_steps rows) are sampled
    chosen = _select_loops(sc.autopilot(family), family, loops)
    autopilot, paths, source = _fuzzy_paths(sc.autopilot(family), family, chosen, fuzzy_path, fuzzy_option)
    spec = replace(scenario_runs(sc, [family], check_stability=check_stability)[0], autopilot=autopilot)
    arrays = pack_runs([spec])  # exactly what the kernel is given: rows with the trim, actuators, fuzzy bank
    block, a, bank = arrays["ctl"][0], arrays["act"][0], arrays["bank"]
    rows = {lp: block[LOOPS.index(lp)].copy() for lp in chosen}
    # one export system per (bank system, path) a loop uses, the exact ones first; a single path keeps the order
    # in which the loops use them
    used_pairs: list[tuple[int, str]] = []
    for row in rows.values():
        typ = row[CP.type]
        path = "table" if row[CP.table] != 0.0 else "exact"  # the packed row's path is the one the kernel runs
        for slot in [CP.fz0] if typ == CT_FLC else ([CP.fz0, CP.fz1, CP.fz2] if typ == CT_FAPID else []):
            if (int(row[slot]), path) not in used_pairs:
                used_pairs.append((int(row[slot]), path))
    order = [q for q in used_pairs if q[1] == "exact"] + [q for q in used_pairs if q[1] == "table"]
    for row in rows.values():
        typ = row[CP.type]
        path = "table" if row[CP.table] != 0.0 else "exact"
        for slot in [CP.fz0] if typ == CT_FLC else ([CP.fz0, CP.fz1, CP.fz2] if typ == CT_FAPID else []):
            row[slot] = order.index((int(row[slot]), path))  # the export's own numbering
    systems = [s for s, _ in order]
    system_paths = [q for _, q in order]
    gen = _Generator(prefix, float32, chosen, rows, a, bank, systems, sc.simulation.sample_time, system_paths)
    header, source_text = gen.header(sc.name, family), gen.source(sc.name, family)
    kinds = set(paths.values())
    summary = "none" if not kinds else (kinds.pop() if len(kinds) == 1 else "mixed")
    return CExport(
        scenario=sc.name, family=family, prefix=prefix, float32=float32, fuzzy_path=summary, loops=chosen,
        autopilot=autopilot, block=block, actuators=a, sample_time=sc.simulation.sample_time,
        systems=tuple(systems), header=header, source=source_text, table_bytes=gen.table_bytes, fuzzy_paths=paths,
        fuzzy_source=source, system_paths=tuple(system_paths),
    )  # fmt: skip


# --- code generation ------------------------------------------------------------------------------------------


def _codes() -> dict[str, int]:
    """The integer codes the laws compare against, by their Python names (one declaration)."""
    out = {}
    for module, prefixes in ((laws, ("CT_", "AW_")), (fz, ("MF_", "DEFUZZ_")), (act_mod, ("PLANE_",))):
        for name, value in vars(module).items():
            if name.startswith(prefixes) and isinstance(value, int):
                out[name] = value
    return out


class _Generator:
    """Writes the header and source of one export (see :func:`build_export`)."""

    def __init__(self, prefix, float32, loops, rows, a, bank, systems, ts, paths):
        self.p = prefix
        self.P = prefix.upper()
        self.f32 = float32
        self.real = f"{prefix}_real"
        self.loops = loops
        self.rows = rows
        self.a = a
        self.bank = bank
        self.systems = systems
        self.ts = ts
        self.paths = paths  # inference path of each export system
        self.table_bytes: dict[str, int] = {}
        self.size = 4 if float32 else 8

    # literals ----------------------------------------------------------------------------------------------------
    def lit(self, x: float) -> str:
        """A C literal of x in the export's type (exactly the value the kernel holds, or its float32 rounding)."""
        x = float(x)
        if math.isinf(x):
            return "INFINITY" if x > 0 else "(-INFINITY)"
        if math.isnan(x):
            raise ValueError("NaN in a controller parameter")
        if self.f32:
            text = repr(float(np.float32(x)))
            return (text if ("." in text or "e" in text) else text + ".0") + "f"
        text = repr(x)
        return text if ("." in text or "e" in text or "inf" in text) else text + ".0"

    def lits(self, values, per_line: int = 8, indent: str = "    ") -> str:
        vals = [self.lit(v) for v in np.ravel(values)]
        lines = [", ".join(vals[i : i + per_line]) for i in range(0, len(vals), per_line)]
        return (",\n" + indent).join(lines)

    # header ------------------------------------------------------------------------------------------------------
    def header(self, scenario: str, family: str) -> str:
        from auvtrack._version import __version__

        p, P, real = self.p, self.P, self.real
        meas = _measurement_fields(self.loops, self.a)
        cmds = _command_fields(self.loops, self.a)
        width = max(len(n) for n, _, _ in [*meas, *cmds, *((f.name, "", "") for f in fields(CS))])

        def member(name, unit, doc):
            return f"    {real} {name};{' ' * (width - len(name))} /* [{unit}] {doc} */"

        lines = [
            f"/* {p}.h: controllers of scenario '{scenario}', family '{family}' ({', '.join(self.loops)}).",
            f" * Generated by auvtrack {__version__} (auvtrack export-c); do not edit: re-export instead.",
            f" * Call {p}_init() once, then {p}_step() every {P}_SAMPLE_TIME seconds (see README.md). */",
            f"#ifndef {P}_H",
            f"#define {P}_H",
            "",
            f"typedef {'float' if self.f32 else 'double'} {real};",
            "",
            f"#define {P}_SAMPLE_TIME {self.lit(self.ts)} /* [s] the laws were discretised for this period */",
            "",
            "/* State of one loop (auvtrack.control.laws.CS); zeroed by init, owned by the caller. */",
            "typedef struct {",
            *(member(f.name, f.unit, f.doc) for f in fields(CS)),
            f"}} {p}_loop_state;",
            "",
            "typedef struct {",
            *(f"    {p}_loop_state {lp};" for lp in self.loops),
            f"}} {p}_state;",
            "",
            "/* Inputs of one sample: references and measurements, SI units, angles in radians. */",
            "typedef struct {",
            *(member(*m) for m in meas),
            f"}} {p}_measurements;",
            "",
            "/* Outputs of one sample. */",
            "typedef struct {",
            *(member(*c) for c in cmds),
            f"}} {p}_commands;",
            "",
            "/* Reset the controller state (the first step then starts bumplessly from the trim). */",
            f"void {p}_init({p}_state *state);",
            "/* One sample: read meas, write cmd, advance state. No allocation, no global state: reentrant. */",
            f"void {p}_step({p}_state *state, const {p}_measurements *meas, {p}_commands *cmd);",
            "",
            f"#endif /* {P}_H */",
            "",
        ]
        return "\n".join(lines)

    # source ------------------------------------------------------------------------------------------------------
    def source(self, scenario: str, family: str) -> str:
        p, real = self.p, self.real
        used_types = {int(r[CP.type]) for r in self.rows.values()}
        fuzzy = bool(used_types & {CT_FAPID, CT_FLC})
        parts = [
            f"/* {p}.c: generated by auvtrack export-c from scenario '{scenario}', family '{family}'; do not edit.",
            " * The laws are auvtrack.control.laws written in C in the kernel's order of operations: compile without",
            " * -ffast-math and with -ffp-contract=off to reproduce the kernel (bit for bit in double). */",
            "#include <math.h>",
            f'#include "{p}.h"',
            "",
            "typedef " + real + " real;",
            f"#define K(x) {'x##f' if self.f32 else 'x'} /* a literal in the export's type */",
            f"#define CEIL {'ceilf' if self.f32 else 'ceil'}",
            f"#define EXP {'expf' if self.f32 else 'exp'}",
            f"#define FABS {'fabsf' if self.f32 else 'fabs'}",
            f"#define TS {self.lit(self.ts)}",
            "#define PI_ K(3.141592653589793)",
            "",
            "/* codes of auvtrack.control.laws, auvtrack.fuzzy.compiled and auvtrack.model.actuators */",
            *(f"#define {n} {v}" for n, v in sorted(_codes().items())),
            "",
            "/* Parameters of one loop: the kernel's packed row (auvtrack.control.laws.CP), field by field. */",
            "typedef struct {",
            *(f"    real {f.name}; /* [{f.unit}] {f.doc} */" for f in fields(CP)),
            "} params_t;",
            "",
            self._params(),
            self._actuators(),
            _C_HELPERS,
        ]
        # without a fuzzy loop the fuzzy branches of the laws are dead: a stub keeps the laws' text the kernel's
        parts.append(self._fuzzy() if fuzzy else _C_NO_FUZZY)
        parts += [_C_LAWS.replace("LOOP_STATE", f"{p}_loop_state"), self._init(), self._step()]
        return "\n".join(parts)

    def _params(self) -> str:
        self.table_bytes["params"] = len(self.rows) * len(fields(CP)) * self.size
        out = []
        for lp, row in self.rows.items():
            vals = ", ".join(f".{f.name} = {self.lit(row[getattr(CP, f.name)])}" for f in fields(CP))
            out.append(f"/* {lp} loop */\nstatic const params_t P_{lp.upper()} = {{{vals}}};")
        return "\n".join(out) + "\n"

    def _actuators(self) -> str:
        a = self.a
        lines = [
            "/* actuator saturations (auvtrack.model.actuators.ACT), applied before anti-windup as in the kernel */"
        ]
        for name in ("tauu_max", "taur_max", "delta_max", "plane_map", "plane_k"):
            lines.append(f"#define ACT_{name.upper()} {self.lit(a[getattr(ACT, name)])}")
        self.table_bytes["actuators"] = 0  # compile-time constants
        return "\n".join(lines) + "\n"

    def _fuzzy(self) -> str:
        b, sel = self.bank, self.systems
        nti = int(max(b.n_terms[s].max() for s in sel))
        rules = b.rules[sel]
        nto = int(max(rules[i][rules[i] >= 0].max() for i in range(len(sel)))) + 1
        g = b.out_grid.shape[1]
        gt = b.tables.shape[1]
        groups = [(q, [s for s, r in zip(sel, self.paths, strict=True) if r == q]) for q in ("exact", "table")]
        groups = [(q, members) for q, members in groups if members]
        mixed = len(groups) > 1
        described = ", ".join(f"{s} ({q})" for s, q in zip(sel, self.paths, strict=True))
        lines = [
            f"/* fuzzy systems: export system k is bank system [{described}] of auvtrack.control.bank.default_bank()",
            " * (in parentheses: its inference path, the one the kernel runs for the loop that uses it) */",
            f"#define N_SYS {len(sel)}",
            f"#define NTI {nti} /* most terms of an input */",
            f"#define NTO {nto} /* most terms of an output */",
            f"#define MAX_TERMS {fz.MAX_TERMS}",
            f"#define NG {g} /* output grid points (centroid) */",
            f"#define NGT {gt} /* lookup-table nodes per input */",
            f"#define FIRING_EPS K({fz.FIRING_EPS!r})",
        ]
        for path, members in groups:
            lines += self._fuzzy_group(path, members, f"_{path}" if mixed else "", nti, nto, g, gt)
        if mixed:  # exact systems are numbered first (see build_export)
            lines.append(_C_FUZZY_DISPATCH.replace("N_EXACT", str(len(groups[0][1]))))
        return "\n".join(lines) + "\n"

    def _fuzzy_group(self, path: str, sel: list[int], suffix: str, nti: int, nto: int, g: int, gt: int) -> list[str]:
        """Struct, data and evaluation of the export systems ``sel`` on inference path ``path``.

        With one path in the export the names are ``fuzzy_system``, ``SYSTEMS`` and ``fuzzy_eval``; with both,
        each group's names carry ``suffix`` (``_exact``, ``_table``) and :data:`_C_FUZZY_DISPATCH` is ``fuzzy_eval``.
        """
        b = self.bank
        exact, table = path == "exact", path == "table"
        struct, array, count = f"fuzzy_system{suffix}", f"SYSTEMS{suffix.upper()}", "N_SYS" if not suffix else len(sel)
        lines = [
            "typedef struct {",
            "    real in_range[2][2];    /* input universes [[e_lo, e_hi], [ec_lo, ec_hi]]: inputs are clamped */",
        ]
        nbytes = len(sel) * 4 * self.size
        if exact:
            lines += [
                "    real in_mf[2][NTI][5];  /* per input and term: [type code, p1, p2, p3, p4] */",
                "    int n_terms[2];",
                "    signed char rules[NTI][NTI]; /* output term of rule (e term i, ec term j); -1: none */",
                "    real out_grid[NG];",
                "    real out_mu[NTO][NG];   /* output membership degrees on the grid */",
                "    short out_support[NTO][2]; /* [j0, j1): where an output term is non-zero */",
                "    real out_centre[NTO];",
                "    int defuzz;",
            ]
            nbytes += len(sel) * ((2 * nti * 5 + g + nto * g + nto) * self.size + 8 + nti * nti + nto * 4 + 4)
        if table:
            lines.append("    real table[NGT][NGT];  /* exact output on the uniform grid over the input universes */")
            self.table_bytes["fuzzy_table"] = self.table_bytes.get("fuzzy_table", 0) + len(sel) * gt * gt * self.size
        lines.append(f"}} {struct};")
        kind = "fuzzy_exact" if exact else "fuzzy_ranges"
        self.table_bytes[kind] = self.table_bytes.get(kind, 0) + nbytes
        body = []
        for s in sel:
            ent = [f"{{{{{self.lits(b.in_range[s, 0])}}}, {{{self.lits(b.in_range[s, 1])}}}}}"]
            if exact:
                mf = ", ".join("{" + ", ".join("{" + self.lits(b.in_mf[s, v, k]) + "}" for k in range(nti)) + "}"
                               for v in range(2))  # fmt: skip
                ent += [
                    "{" + mf + "}",
                    "{" + ", ".join(str(int(x)) for x in b.n_terms[s]) + "}",
                    "{"
                    + ", ".join("{" + ", ".join(str(int(x)) for x in b.rules[s, i, :nti]) + "}" for i in range(nti))
                    + "}",
                    "{" + self.lits(b.out_grid[s], indent="     ") + "}",
                    "{"
                    + ",\n     ".join("{" + self.lits(b.out_mu[s, k], indent="      ") + "}" for k in range(nto))
                    + "}",
                    "{" + ", ".join("{{{}, {}}}".format(*b.out_support[s, k]) for k in range(nto)) + "}",
                    "{" + self.lits(b.out_centre[s, :nto]) + "}",
                    str(int(b.defuzz[s])),
                ]
            if table:
                ent.append("{" + ",\n     ".join("{" + self.lits(b.tables[s, i], indent="      ") + "}"
                                                 for i in range(gt)) + "}")  # fmt: skip
            body.append("  {" + ",\n   ".join(ent) + "}")
        lines.append(f"static const {struct} {array}[{count}] = {{\n" + ",\n".join(body) + "\n};")
        code = _C_FUZZY_EXACT if exact else _C_FUZZY_TABLE
        if suffix:
            code = (code.replace("const fuzzy_system *sy = &SYSTEMS[s];", f"const {struct} *sy = &{array}[s];")
                    .replace("static real fuzzy_eval(", f"static real fuzzy_eval{suffix}("))  # fmt: skip
        lines.append(code)
        return lines

    def _init(self) -> str:
        p = self.p
        zero = "\n".join(f"    s->{f.name} = K(0.0);" for f in fields(CS))
        calls = "\n".join(f"    init_loop(&state->{lp});" for lp in self.loops)
        return (
            f"static void init_loop({p}_loop_state *s) {{\n{zero}\n}}\n\n"
            f"void {p}_init({p}_state *state) {{\n{calls}\n}}\n"
        )

    def _step(self) -> str:
        p, L = self.p, self.loops
        a = self.a
        out = [f"void {p}_step({p}_state *state, const {p}_measurements *meas, {p}_commands *cmd) {{"]
        if "depth" in L:  # the depth outer loop gives the pitch reference
            out += [
                "    real e_depth = meas->z_ref - meas->z;",
                "    real theta_ref = loop_command(&P_DEPTH, &state->depth, e_depth, meas->z);",
            ]
        elif "pitch" in L:
            out.append("    real theta_ref = meas->theta_ref;")
        if "speed" in L:
            out += [
                "    real cmd_u = loop_command(&P_SPEED, &state->speed, meas->u_ref - meas->u, meas->u);",
                "    real tu = clamp_(cmd_u, -ACT_TAUU_MAX, ACT_TAUU_MAX);",
            ]
        if "pitch" in L:
            out.append("    real cmd_q = loop_command(&P_PITCH, &state->pitch, theta_ref - meas->theta, meas->theta);")
        if "heading" in L:
            out += [
                "    real e_head = wrap_angle(meas->psi_ref - meas->psi);",
                "    real cmd_r = loop_command(&P_HEADING, &state->heading, e_head, meas->psi);",
                "    real tr = clamp_(cmd_r, -ACT_TAUR_MAX, ACT_TAUR_MAX);",
            ]
        if "pitch" in L:  # the plane map and its saturation (auvtrack.model.actuators.actuator_step)
            squared = a[ACT.plane_map] == act_mod.PLANE_SPEED_SQUARED
            gain = "ACT_PLANE_K * meas->u * FABS(meas->u)" if squared else "ACT_PLANE_K"
            out += [
                f"    real g = {gain};",
                "    real d_target;",
                "    if (FABS(g) > K(1e-9))",
                "        d_target = clamp_(cmd_q / g, -ACT_DELTA_MAX, ACT_DELTA_MAX);",
                "    else /* no authority at rest: hold the plane at its limit toward the command */",
                "        d_target = cmd_q > K(0.0) ? ACT_DELTA_MAX : (cmd_q < K(0.0) ? -ACT_DELTA_MAX : K(0.0));",
            ]
        # anti-windup with what the actuators can apply, in the kernel's order
        if "speed" in L:
            out.append("    loop_update(&P_SPEED, &state->speed, tu);")
        if "pitch" in L:
            out.append("    loop_update(&P_PITCH, &state->pitch, g * d_target);")
        if "heading" in L:
            out.append("    loop_update(&P_HEADING, &state->heading, tr);")
        if "depth" in L:
            out.append("    loop_update(&P_DEPTH, &state->depth, theta_ref);")
        for lp in L:
            for name, _, _ in _LOOP_IO[lp]["out"]:
                value = {"tau_u": "tu", "theta_ref": "theta_ref", "tau_q": "cmd_q", "delta": "d_target",
                         "tau_r": "tr"}[name]  # fmt: skip
                out.append(f"    cmd->{name} = {value};")
        out.append("}")
        return "\n".join(out) + "\n"


_C_HELPERS = r"""
/* min/max as numba's builtins: the first argument unless the second is strictly smaller/larger */
static inline real min_(real a, real b) { return b < a ? b : a; }
static inline real max_(real a, real b) { return b > a ? b : a; }
static inline real clamp_(real x, real lo, real hi) { return min_(max_(x, lo), hi); }
/* wrap an angle to (-pi, pi] [rad] (auvtrack.control.laws.wrap_angle) */
static inline real wrap_angle(real a) { return a - K(2.0) * PI_ * CEIL((a - PI_) / (K(2.0) * PI_)); }
"""

_C_NO_FUZZY = r"""
/* no fuzzy loop in this export: the laws' fuzzy branches are never taken */
static real fuzzy_eval(int s, real e, real ec) {
    (void)s;
    (void)e;
    (void)ec;
    return K(0.0);
}
"""

_C_FUZZY_DISPATCH = r"""
/* both inference paths in this export: systems 0 .. N_EXACT - 1 are exact, the others lookup tables */
static real fuzzy_eval(int s, real e, real ec) {
    return s < N_EXACT ? fuzzy_eval_exact(s, e, ec) : fuzzy_eval_table(s - N_EXACT, e, ec);
}
"""

_C_FUZZY_TABLE = r"""
/* bilinear interpolation in system s's lookup table (auvtrack.fuzzy.compiled.eval_table) */
static real fuzzy_eval(int s, real e, real ec) {
    const fuzzy_system *sy = &SYSTEMS[s];
    const int n = NGT;
    real e0 = sy->in_range[0][0], e1 = sy->in_range[0][1];
    real c0 = sy->in_range[1][0], c1 = sy->in_range[1][1];
    real fe = (clamp_(e, e0, e1) - e0) / (e1 - e0) * (real)(n - 1);
    real fc = (clamp_(ec, c0, c1) - c0) / (c1 - c0) * (real)(n - 1);
    int i = (int)fe, j = (int)fc;
    if (n - 2 < i) i = n - 2;
    if (n - 2 < j) j = n - 2;
    real te = fe - (real)i, tc = fc - (real)j;
    return (K(1.0) - te) * ((K(1.0) - tc) * sy->table[i][j] + tc * sy->table[i][j + 1]) +
           te * ((K(1.0) - tc) * sy->table[i + 1][j] + tc * sy->table[i + 1][j + 1]);
}
"""

_C_FUZZY_EXACT = r"""
/* membership degree of x for the packed function p = [code, p1, p2, p3, p4] (auvtrack.fuzzy.compiled.mf_value) */
static real mf_value(const real *p, real x) {
    int code = (int)p[0];
    if (code == MF_TRIANGLE) {
        real a = p[1], b = p[2], c = p[3];
        if (x <= a || x >= c) return x == b ? K(1.0) : K(0.0);
        if (x <= b) return (x - a) / (b - a);
        return (c - x) / (c - b);
    }
    if (code == MF_GAUSSIAN) {
        real z = (x - p[1]) / p[2];
        return EXP(K(-0.5) * z * z);
    }
    if (code == MF_TRAPEZOID) {
        real a = p[1], b = p[2], c = p[3], d = p[4];
        if (x < a || x > d) return K(0.0);
        if (x < b) return (x - a) / (b - a);
        if (x <= c) return K(1.0);
        return (d - x) / (d - c);
    }
    if (code == MF_LEFT_SHOULDER) {
        real a = p[1], b = p[2];
        if (x <= a) return K(1.0);
        if (x >= b) return K(0.0);
        return (b - x) / (b - a);
    }
    {
        real a = p[1], b = p[2]; /* right shoulder */
        if (x <= a) return K(0.0);
        if (x >= b) return K(1.0);
        return (x - a) / (b - a);
    }
}

/* exact Mamdani output of system s: min AND, min implication, max aggregation, centroid by the trapezoidal rule
 * on the output grid, or height defuzzification (auvtrack.fuzzy.compiled._eval_exact_core) */
static real fuzzy_eval(int s, real e, real ec) {
    const fuzzy_system *sy = &SYSTEMS[s];
    real mu_e[NTI], mu_c[NTI], strength[NTO], agg[NG];
    int i, j, k, jj;
    e = clamp_(e, sy->in_range[0][0], sy->in_range[0][1]);
    ec = clamp_(ec, sy->in_range[1][0], sy->in_range[1][1]);
    int ne = sy->n_terms[0], nc = sy->n_terms[1];
    for (i = 0; i < ne; i++) mu_e[i] = mf_value(sy->in_mf[0][i], e);
    for (j = 0; j < nc; j++) mu_c[j] = mf_value(sy->in_mf[1][j], ec);
    if (sy->defuzz == DEFUZZ_HEIGHT) {
        real num = K(0.0), den = K(0.0);
        for (i = 0; i < ne; i++) {
            if (mu_e[i] <= FIRING_EPS) continue;
            for (j = 0; j < nc; j++) {
                k = sy->rules[i][j];
                if (k >= 0) {
                    real w = min_(mu_e[i], mu_c[j]);
                    if (w > FIRING_EPS) {
                        num += w * sy->out_centre[k];
                        den += w;
                    }
                }
            }
        }
        return den > K(0.0) ? num / den : K(0.5) * (sy->out_grid[0] + sy->out_grid[NG - 1]);
    }
    for (k = 0; k < NTO; k++) strength[k] = K(0.0);
    for (i = 0; i < ne; i++) {
        if (mu_e[i] <= FIRING_EPS) continue;
        for (j = 0; j < nc; j++) {
            k = sy->rules[i][j];
            if (k >= 0) {
                real w = min_(mu_e[i], mu_c[j]);
                if (w > strength[k]) strength[k] = w;
            }
        }
    }
    int j0 = NG, j1 = 0;
    for (k = 0; k < NTO; k++) {
        if (strength[k] > FIRING_EPS) {
            if (sy->out_support[k][0] < j0) j0 = sy->out_support[k][0];
            if (sy->out_support[k][1] > j1) j1 = sy->out_support[k][1];
        }
    }
    for (jj = j0; jj < j1; jj++) agg[jj] = K(0.0);
    for (k = 0; k < NTO; k++) {
        real w = strength[k];
        if (w <= FIRING_EPS) continue;
        const real *mu = sy->out_mu[k];
        for (jj = sy->out_support[k][0]; jj < sy->out_support[k][1]; jj++) {
            real v = mu[jj] < w ? mu[jj] : w;
            agg[jj] = v > agg[jj] ? v : agg[jj];
        }
    }
    /* trapezoidal rule on a uniform grid: the spacing cancels between numerator and denominator */
    const real *grid = sy->out_grid;
    real num = K(0.0), den = K(0.0);
    for (jj = j0; jj < j1; jj++) {
        num += grid[jj] * agg[jj];
        den += agg[jj];
    }
    if (j0 == 0 && j1 > 0) {
        num -= K(0.5) * grid[0] * agg[0];
        den -= K(0.5) * agg[0];
    }
    if (j1 == NG && j0 < NG) {
        num -= K(0.5) * grid[NG - 1] * agg[NG - 1];
        den -= K(0.5) * agg[NG - 1];
    }
    return den > K(0.0) ? num / den : K(0.5) * (grid[0] + grid[NG - 1]);
}
"""

# auvtrack.control.laws: front_end, scheduled_gains_into, loop_command_into, loop_update (same order of operations)
_C_LAWS = r"""
/* the rate filter s / (Tf s + 1), backward Euler */
static inline real filtered_rate(real rate, real delta, real tf) {
    real a = tf / (tf + TS);
    real b = K(1.0) / (tf + TS);
    return a * rate + b * delta;
}

/* filtered error and measurement rates; the first sample starts bumplessly from the trim (CP.u0) */
static real front_end(const params_t *cp, LOOP_STATE *cs, real e, real y) {
    if (cs->init == K(0.0)) {
        cs->eprev = e;
        cs->yprev = y;
        cs->ec = K(0.0);
        cs->dy = K(0.0);
        cs->i = cp->sign * cp->u0;
        cs->uprev = cp->sign * cp->u0;
        cs->init = K(1.0);
    }
    real de = e - cs->eprev;
    real dy = y - cs->yprev;
    if (cp->angle != K(0.0)) {
        de = wrap_angle(de);
        dy = wrap_angle(dy);
    }
    cs->ec = filtered_rate(cs->ec, de, cp->tf);
    cs->dy = filtered_rate(cs->dy, dy, cp->tf);
    cs->eprev = e;
    cs->yprev = y;
    cs->e = e;
    return cs->ec;
}

/* the command sign * v of a PID, FAPID (gains K0 + dK f(ke e, kec ec), projected into the certified box) or FLC
 * loop, clamped to [lo, hi] */
static real loop_command(const params_t *cp, LOOP_STATE *cs, real e, real y) {
    real ec = front_end(cp, cs, e, y);
    real v;
    if (cp->type == CT_FLC) {
        real f = fuzzy_eval((int)cp->fz0, cp->ke * e, cp->kec * ec);
        v = cp->ku * f;
        if (cp->flc_inc != K(0.0)) v = cs->uprev + TS * v;
        cs->kp = K(0.0);
        cs->ki = K(0.0);
        cs->kd = K(0.0);
    } else {
        real kp = cp->kp, ki = cp->ki, kd = cp->kd;
        if (cp->type == CT_FAPID) {
            real en = cp->ke * e;
            real ecn = cp->kec * ec;
            kp = clamp_(kp + cp->dkp * fuzzy_eval((int)cp->fz0, en, ecn), cp->kp_lo, cp->kp_hi);
            ki = clamp_(ki + cp->dki * fuzzy_eval((int)cp->fz1, en, ecn), cp->ki_lo, cp->ki_hi);
            kd = clamp_(kd + cp->dkd * fuzzy_eval((int)cp->fz2, en, ecn), cp->kd_lo, cp->kd_hi);
        }
        cs->kp = kp;
        cs->ki = ki;
        cs->kd = kd;
        real rate = cp->dmeas != K(0.0) ? -cs->dy : ec;
        v = kp * e + cs->i + kd * rate;
    }
    cs->v = v;
    return clamp_(cp->sign * v, cp->lo, cp->hi);
}

/* advance the integrator once the actuator said what it could apply (anti-windup) */
static void loop_update(const params_t *cp, LOOP_STATE *cs, real u_sat) {
    real u_pid = cp->sign * u_sat;
    cs->uprev = u_pid;
    if (cp->type == CT_FLC) return;
    real v = cs->v;
    real inc = cs->ki * cs->e;
    real aw = cp->aw;
    if (aw == AW_CONDITIONAL) {
        if ((v > u_pid && inc > K(0.0)) || (v < u_pid && inc < K(0.0))) inc = K(0.0);
        cs->i += TS * inc;
    } else if (aw == AW_BACK_CALCULATION) {
        real kt = cp->kt;
        if (kt <= K(0.0)) kt = cs->kp > K(0.0) ? cs->ki / cs->kp : K(0.0);
        cs->i += TS * (inc + kt * (u_pid - v));
    } else {
        cs->i += TS * inc;
    }
}
"""
