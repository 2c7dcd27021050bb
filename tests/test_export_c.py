"""``auvtrack export-c``: the exported C controllers reproduce the kernel in closed loop, and bad input is refused.

Each export is compiled with the system compiler (``-O2 -fno-fast-math -ffp-contract=off``, warnings as errors),
loaded with ctypes and closed around the kernel's own vehicle model, actuators and guidance
(:func:`auvtrack.export.closed_loop.closed_loop`); its trajectory is compared with the kernel's run of the same
controller (:func:`auvtrack.export.closed_loop.kernel_trajectory`).

float32 bound (stated before measuring, from what the vehicle can see): the float32 export must stay within a
tenth of the resolution of the navigation sensors its loops read, over the whole run: 1 mm in position and depth
(a tenth of a 1 cm depth sensor), 1e-4 m/s in the linear velocities (a tenth of a DVL's 1 mm/s) and 1.7e-4 rad
in pitch and heading (a tenth of an AHRS's 0.1 deg). Within it the float32 controller is indistinguishable from
the kernel on the vehicle. The angular rates q, r are not read by any exported loop and are reported, not bound.
"""

from __future__ import annotations

import json
import re
import tempfile
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from auvtrack.control.laws import CP
from auvtrack.control.spec import LOOPS
from auvtrack.export import build_export
from auvtrack.export.closed_loop import closed_loop, compare, kernel_trajectory
from auvtrack.export.library import ExportLibrary, compile_export, find_compiler
from auvtrack.model.registry import vehicle_model
from auvtrack.scenarios import load_scenario

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine (set CC)")

# long enough for the transients that exercise every branch (steps, saturation, the dive, the path's corners)
DURATIONS = {"paper/comprehensive": 120.0, "paper/depth": 150.0, "paper/horizontal": 100.0, "paper/speed": 110.0,
             "paper/waves": 60.0, "remus100/depth_heading": 260.0}  # fmt: skip
FLOAT32_BOUND = {"x": 1e-3, "y": 1e-3, "z": 1e-3, "u": 1e-4, "v": 1e-4, "w": 1e-4, "theta": 1.7e-4, "psi": 1.7e-4}


@cache
def _scenario(name: str):
    return load_scenario(name, {"simulation.duration": DURATIONS[name]})


_BUILD_DIR: list[Path] = []


@cache
def _compiled(name: str, family: str, table: bool = False, float32: bool = False, loops: tuple | None = None):
    path = "table" if table else "exact"  # every case names its path (the default, the scenario's, is tested in
    # test_export_defaults.py)
    fuzzy = any(_scenario(name).autopilot(family).loops()[lp].type in ("FAPID", "FLC") for lp in loops or LOOPS)
    export = build_export(_scenario(name), family, loops, fuzzy_path=path if fuzzy else "scenario", float32=float32,
                          check_stability=False)  # fmt: skip
    work = Path(tempfile.mkdtemp(prefix=export.prefix, dir=_BUILD_DIR[0]))
    return export, ExportLibrary(export, compile_export(export, work))


@pytest.fixture(scope="module", autouse=True)
def _build_dir(tmp_path_factory):
    _BUILD_DIR[:] = [tmp_path_factory.mktemp("exports")]
    yield
    _compiled.cache_clear()


def _parity(name, family, **kw):
    export, lib = _compiled(name, family, **kw)
    sc = _scenario(name)
    ours, kernel = closed_loop(export, lib, sc), kernel_trajectory(export, sc)
    return export, ours, kernel, compare(ours, kernel, vehicle_model(sc.vehicle.model).state_names)


CASES = [
    ("paper/comprehensive", "PID", False),
    ("paper/comprehensive", "FAPID", False),
    ("paper/comprehensive", "FAPID", True),
    ("paper/comprehensive", "FLC", False),
    ("paper/depth", "FAPID", True),
    ("paper/depth", "FLC", False),
    ("paper/horizontal", "FAPID", False),
    ("paper/speed", "FLC", True),
]


def test_a_remus_export_commands_its_fins_and_reproduces_the_kernel():
    """The REMUS 100 (6-DOF, fin actuators, in a current): commands in rpm and rad, closed loop bit for bit."""
    export, _ours, kernel, diff = _parity("remus100/depth_heading", "FAPID", table=False)
    assert diff["bit_identical"], diff
    assert len(kernel.states[0]) == 12  # the 6-DOF state
    units = {name: unit for name, unit, _ in export.command_fields()}
    assert units["tau_u"] == "rpm" and units["tau_r"] == "rad" and units["tau_q"] == "rad"
    assert "[rpm] propeller speed command" in export.header


@pytest.mark.parametrize(("name", "family", "table"), CASES)
def test_double_export_reproduces_the_kernel_bit_for_bit(name, family, table):
    export, _ours, kernel, diff = _parity(name, family, table=table)
    assert not kernel.diverged and len(kernel.states) == _scenario(name).simulation.n_steps
    assert diff["bit_identical"], diff
    assert export.fuzzy_path == ("none" if family == "PID" else "table" if table else "exact")
    # the run exercises the law: the vehicle moves, and a FAPID loop really schedules its gains
    assert np.ptp(kernel.states[:, 0]) > 50.0
    if family == "FAPID":
        rows = [i for i, lp in enumerate(("speed", "depth", "pitch", "heading")) if lp in export.loops]
        kp = kernel.gains[:, rows, 0]
        assert np.max(np.ptp(kp, axis=0) / np.abs(kp).max(axis=0)) > 1e-9  # the fuzzy layer moves Kp (not rounding)


def test_the_inference_path_is_the_one_exported():
    """The exact and table exports differ (so bit-identity with the kernel pins the path), each equals its kernel."""
    _, exact, _k_exact, d_exact = _parity("paper/comprehensive", "FAPID", table=False)
    _, table, _k_table, d_table = _parity("paper/comprehensive", "FAPID", table=True)
    assert d_exact["bit_identical"] and d_table["bit_identical"]
    assert np.max(np.abs(exact.states - table.states)) > 1e-6


def test_parity_check_detects_a_one_ulp_change(tmp_path):
    """The comparison is sharp: one parameter one ulp off breaks bit-identity."""
    export, _ = _compiled("paper/depth", "FLC")
    sc = _scenario("paper/depth")
    ke = float(export.block[1, CP.ke])  # the depth row's input scaling
    old = f".ke = {ke!r}"
    assert old in export.source
    bumped = repr(float(np.nextafter(ke, np.inf)))
    from dataclasses import replace

    changed = replace(export, source=export.source.replace(old, f".ke = {bumped}"))
    lib = ExportLibrary(changed, compile_export(changed, tmp_path))
    diff = compare(closed_loop(changed, lib, sc), kernel_trajectory(export, sc), ("x", "y", "z") + ("-",) * 7)
    assert not diff["bit_identical"]
    assert diff["max_abs_state"]["z"] > 0.0


@pytest.mark.parametrize(("name", "family", "table"), [("paper/comprehensive", "FAPID", False),
                                                      ("paper/depth", "FLC", True)])  # fmt: skip
def test_float32_export_stays_within_the_stated_bound(name, family, table):
    export, ours, kernel, diff = _parity(name, family, table=table, float32=True)
    code = re.sub(r"/\*.*?\*/", "", export.header + export.source, flags=re.S)  # without the comments
    assert "double" not in code and "typedef float" in code  # float arithmetic throughout
    assert not diff["bit_identical"]  # float32 rounding is visible: the export really runs in float
    dev = diff["max_abs_state"]
    print(f"\nfloat32 {family} in {name}: max |state - kernel| " + ", ".join(f"{k} {v:.2e}" for k, v in dev.items()))
    assert len(ours.states) == len(kernel.states)
    for state, bound in FLOAT32_BOUND.items():
        assert dev[state] <= bound, (state, dev[state], bound)


def test_a_subset_of_loops_runs_beside_the_kernels_laws():
    """--loops heading: the other loops stay the kernel's (in the harness), and the whole loop is still exact."""
    export, _ours, _kernel, diff = _parity("paper/comprehensive", "FAPID", loops=("heading",))
    assert export.loops == ("heading",)
    assert [n for n, _, _ in export.measurement_fields()] == ["psi_ref", "psi"]
    assert diff["bit_identical"], diff


def test_the_depth_loop_of_a_dffl_autopilot_can_be_exported():
    """Beside DFFL loops (which stay in the kernel) the PID depth loop exports and reproduces the kernel."""
    export, _, _, diff = _parity("paper/waves", "DFFL", loops=("depth",))
    assert export.loops == ("depth",) and export.command_fields()[0][0] == "theta_ref"
    assert diff["bit_identical"], diff


# --- the command ------------------------------------------------------------------------------------------------


def test_export_c_writes_code_readme_and_footprint(cli, tmp_path):
    out = tmp_path / "ctl"
    code, stdout, err = cli("export-c", "paper/speed", "-c", "FAPID", "--out", out, "--fuzzy-path", "table")
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["README.md", "footprint.json", "speed_fapid.c", "speed_fapid.h"]
    report = json.loads((out / "footprint.json").read_text())
    assert report["loops"] == ["speed"] and report["fuzzy_path"] == "table"
    assert report["parity"]["bit_identical"]
    assert report["mutable_static_bytes"] == 0  # no global mutable state
    allowed = {"exp", "expf", "ceil", "ceilf", "fabs", "fabsf", "memset", "memcpy", "memmove", "memcmp"}
    assert set(report["external_symbols"]) <= allowed
    assert report["code_bytes"] > 0 and report["step_cpu_ns"] > 0 and report["stack"]["step_bytes"] > 0
    # the lookup tables of the three Table-1 systems are the constant data: 3 x 121 x 121 doubles
    assert report["table_bytes"]["fuzzy_table"] == 3 * 121 * 121 * 8 <= report["const_bytes"]
    assert "bit-identical" in stdout and "ns" in stdout and "CPU time" in stdout
    readme = (out / "README.md").read_text()
    assert "100 Hz" in readme and "speed_fapid_step(&state, &meas, &cmd)" in readme
    source = (out / "speed_fapid.c").read_text()
    assert "malloc" not in source and "#include <math.h>" in source
    assert [ln for ln in source.splitlines() if ln.startswith("#include")] == ["#include <math.h>",
                                                                              '#include "speed_fapid.h"']  # fmt: skip
    # a second export replaces the first
    code, _, err = cli("export-c", "paper/speed", "-c", "PID", "--out", out, "--prefix", "speed_ctl")
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["README.md", "footprint.json", "speed_ctl.c", "speed_ctl.h"]


def _no_leftovers(parent: Path, name: str) -> bool:
    return not (parent / name).exists() and not [p for p in parent.iterdir() if p.name.startswith(f".{name}.")]


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["-c", "NOPE"], ["--controller", "NOPE"]),
        (["-c", "FAPID", "--loops", "speed,yaw"], ["--loops", "yaw"]),
        (["-c", "FAPID", "--loops", "pitch"], ["--loops", "pitch", "off"]),  # paper/speed has no pitch loop
        (["-c", "FAPID", "--prefix", "9 bad"], ["--prefix", "9 bad"]),
    ],
)
def test_bad_input_is_one_message_exit_2_and_nothing_written(cli, tmp_path, args, names):
    code, _, err = cli("export-c", "paper/speed", *args, "--out", tmp_path / "ctl")
    assert code == 2
    assert err.startswith("error: ") and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    for n in names:
        assert n in err
    assert _no_leftovers(tmp_path, "ctl")


def test_dffl_is_refused_naming_the_loop(cli, tmp_path):
    code, _, err = cli("export-c", "paper/waves", "-c", "DFFL", "--out", tmp_path / "ctl")
    assert code == 2 and "Traceback" not in err
    assert "controllers.DFFL.speed.type" in err and "'DFFL'" in err and "vehicle model" in err
    assert "--loops depth" in err  # says what can be exported
    assert _no_leftovers(tmp_path, "ctl")


def test_unwritable_or_occupied_out_is_refused(cli, tmp_path, monkeypatch):
    import os

    locked = tmp_path / "locked"
    locked.mkdir()
    real_access = os.access
    # a directory this process cannot write (root may write anywhere, so the permission answer is the OS's word)
    monkeypatch.setattr(os, "access", lambda p, mode: False if Path(p) == locked else real_access(p, mode))
    code, _, err = cli("export-c", "paper/speed", "-c", "PID", "--out", locked / "ctl")
    assert code == 2 and "--out" in err and "not writable" in err and "Traceback" not in err
    assert list(locked.iterdir()) == []
    monkeypatch.setattr(os, "access", real_access)
    a_file = tmp_path / "file"
    a_file.write_text("x")
    code, _, err = cli("export-c", "paper/speed", "-c", "PID", "--out", a_file)
    assert code == 2 and "--out" in err and "not a directory" in err
    code, _, err = cli("export-c", "paper/speed", "-c", "PID", "--out", a_file / "ctl")
    assert code == 2 and "--out" in err
    occupied = tmp_path / "occupied"
    occupied.mkdir()
    (occupied / "notes.txt").write_text("mine")
    code, _, err = cli("export-c", "paper/speed", "-c", "PID", "--out", occupied)
    assert code == 2 and "not an export-c directory" in err
    assert [p.name for p in occupied.iterdir()] == ["notes.txt"]
