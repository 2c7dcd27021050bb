"""``auvtrack export-c`` exports what the scenario evaluates, times ``step()`` in CPU time, and refuses bad input first.

* the default export runs each fuzzy loop on the inference path its spec names (``fuzzy_path``, per loop), so the
  compiled C in closed loop reproduces the run ``auvtrack.simulate`` makes of the scenario, bit for bit; the
  self-check (:func:`auvtrack.export.closed_loop.kernel_trajectory`) is that run;
* an explicit path (``fuzzy_path="table"`` / ``"exact"``) is recorded as an override, and is refused where it
  cannot take effect (no fuzzy loop among the exported ones);
* ``step_cpu_ns`` is the thread's CPU time, not wall-clock time: a ``step()`` that sleeps does not count its sleep;
* an oversized simulation and an over-long ``--prefix`` are refused before anything is built or allocated.
"""

from __future__ import annotations

import json
import re
from dataclasses import replace
from functools import cache
from importlib import resources

import numpy as np
import pytest

import auvtrack
from auvtrack.errors import ConfigError
from auvtrack.export import build_export
from auvtrack.export.closed_loop import closed_loop, compare, kernel_trajectory
from auvtrack.export.library import ExportLibrary, compile_export, find_compiler
from auvtrack.model.registry import vehicle_model
from auvtrack.scenarios import load_scenario

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine (set CC)")

DURATION = 60.0  # s: the dive, the first heading steps and the speed change of paper/comprehensive
DEPTH_EXACT = {"simulation.duration": DURATION, "controllers.FAPID.depth.fuzzy_path": "exact"}


@cache
def _sc(mixed: bool = False):
    return load_scenario("paper/comprehensive", DEPTH_EXACT if mixed else {"simulation.duration": DURATION})


def _user_run(mixed: bool = False):
    """The run the user makes: ``auvtrack.simulate`` of the scenario (no export involved)."""
    over = DEPTH_EXACT if mixed else {"simulation.duration": DURATION}
    return auvtrack.simulate("paper/comprehensive", "FAPID", overrides=over)


def test_the_default_export_takes_each_loops_path_from_its_spec():
    """The shipped FAPID runs the lookup table in every loop; a scenario may set one loop to the exact path."""
    export = build_export(_sc(), "FAPID", check_stability=False)
    assert export.fuzzy_paths == {"speed": "table", "depth": "table", "heading": "table"}  # pitch is a PID
    assert export.fuzzy_path == "table" and export.fuzzy_source == "scenario"
    mixed = build_export(_sc(True), "FAPID", check_stability=False)
    assert mixed.fuzzy_paths["depth"] == "exact" and mixed.fuzzy_paths["heading"] == "table"
    assert mixed.fuzzy_path == "mixed"
    # both kinds of data are in the C: the depth loop's exact systems and the other loops' tables
    assert "SYSTEMS_EXACT" in mixed.source and "SYSTEMS_TABLE" in mixed.source


@needs_cc
@pytest.mark.parametrize("mixed", [False, True], ids=["table", "depth_exact"])
def test_default_export_in_closed_loop_is_the_users_run_bit_for_bit(mixed, tmp_path):
    sc = _sc(mixed)
    export = build_export(sc, "FAPID", check_stability=False)
    lib = ExportLibrary(export, compile_export(export, tmp_path))
    ours = closed_loop(export, lib, sc)
    run = _user_run(mixed)
    n = len(ours.states)
    assert n == sc.simulation.n_steps and np.array_equal(run.time[:n], np.arange(n) * sc.simulation.sample_time)
    assert np.array_equal(ours.states, run.states[:n])  # the C controller is the one the scenario evaluates
    # and the self-check's reference is that same run
    ref = kernel_trajectory(export, sc)
    assert np.array_equal(ref.states, run.states[:n])
    assert compare(ours, ref, vehicle_model(sc.vehicle.model).state_names)["bit_identical"]


@needs_cc
def test_an_explicit_path_is_an_override_and_checked_against_its_own_run(tmp_path):
    sc = _sc()
    export = build_export(sc, "FAPID", fuzzy_path="exact", check_stability=False)
    assert export.fuzzy_path == "exact" and export.fuzzy_source == "override"
    lib = ExportLibrary(export, compile_export(export, tmp_path))
    ours, ref = closed_loop(export, lib, sc), kernel_trajectory(export, sc)
    assert compare(ours, ref, vehicle_model(sc.vehicle.model).state_names)["bit_identical"]
    # not the scenario's run: the override is visible in the numbers, so it must be visible in the report
    assert not np.array_equal(ours.states, _user_run().states[: len(ours.states)])


@pytest.mark.parametrize("bad", ["fast", "TABLE", ""])
def test_an_unknown_path_is_refused_naming_the_option(bad):
    with pytest.raises(ConfigError, match=r"--fuzzy-path") as info:
        build_export(_sc(), "FAPID", fuzzy_path=bad, check_stability=False)
    assert repr(bad) in str(info.value)


def test_a_path_that_cannot_take_effect_is_refused(tmp_path):
    """PID loops have no fuzzy inference: asking for a path is an error, not silently ignored."""
    from auvtrack.export.writer import export_to_dir

    with pytest.raises(ConfigError, match=r"--fuzzy-path.*no fuzzy loop") as info:
        build_export(_sc(), "PID", fuzzy_path="table", check_stability=False)
    assert "'table'" in str(info.value)
    with pytest.raises(ConfigError, match=r"--fuzzy-path.*no fuzzy loop"):  # the command's option, the same rule
        export_to_dir("paper/speed", "PID", tmp_path / "ctl", fuzzy_path="table")
    assert not (tmp_path / "ctl").exists()


@needs_cc
def test_step_time_is_cpu_time_not_wall_clock(tmp_path):
    """A step() that sleeps 2 ms per call: wall-clock time would count >= 2e6 ns per step, CPU time does not."""
    from auvtrack.export.footprint import BENCH_C, time_steps

    sc = load_scenario("paper/speed", {"simulation.duration": 5.0})
    export = build_export(sc, "PID", check_stability=False)
    head = "#define _POSIX_C_SOURCE 199309L\n#include <time.h>\n"
    start = f"void {export.prefix}_step({export.prefix}_state *state, const {export.prefix}_measurements *meas, "
    assert start in export.source
    sleepy = export.source.replace("#include <math.h>", head + "#include <math.h>", 1)
    sleepy = re.sub(re.escape(start) + r"([^{]*)\{", lambda m: m[0] + " { struct timespec nap = {0, 2000000L};"
                    " nanosleep(&nap, 0); }", sleepy, count=1)  # fmt: skip
    assert "nanosleep" in sleepy
    changed = replace(export, source=sleepy)
    bench = tmp_path / "bench.c"
    bench.write_text(BENCH_C.replace("PREFIX", export.prefix))
    lib = ExportLibrary(changed, compile_export(changed, tmp_path, (bench,)))
    trace = np.zeros((20, len(export.measurement_fields())))
    timing = time_steps(lib, trace, repeats=3)
    assert timing["steps_timed"] == 20 and timing["timing_repeats"] == 3
    # the sleeps (6 x 20 x 2 ms of wall-clock time) are not CPU time of the thread
    assert 0.0 < timing["step_cpu_ns"] < 1e6


# --- bad input, refused before any work --------------------------------------------------------------------------


def _huge_scenario(tmp_path):
    text = resources.files("auvtrack.scenarios").joinpath("paper", "speed.toml").read_text()
    text = re.sub(r"(?m)^duration\s*=.*$", "duration = 1e9", text, count=1)
    assert "duration = 1e9" in text
    path = tmp_path / "huge.toml"
    path.write_text(text)
    return path


def _refuse_builds(monkeypatch):
    import auvtrack.export.writer as writer

    def boom(*a, **k):
        raise AssertionError("the export was built before the input was checked")

    monkeypatch.setattr(writer, "build_export", boom)


def test_an_oversized_simulation_is_refused_before_anything_is_allocated(cli, tmp_path, monkeypatch):
    _refuse_builds(monkeypatch)
    code, _, err = cli("export-c", _huge_scenario(tmp_path), "-c", "PID", "--out", tmp_path / "ctl")
    assert code == 2, err
    assert err.startswith("error: simulation.duration") and len(err.strip().splitlines()) == 1
    assert "GiB" in err and "duration=1e+09 s" in err and "Traceback" not in err
    assert not (tmp_path / "ctl").exists()


def test_build_export_itself_checks_the_memory_first():
    sc = load_scenario("paper/speed", {"simulation.duration": 1e9})
    with pytest.raises(ConfigError, match=r"simulation\.duration.*GiB"):
        build_export(sc, "PID", check_stability=False)


def test_an_overlong_prefix_is_refused_before_the_build(cli, tmp_path, monkeypatch):
    _refuse_builds(monkeypatch)
    prefix = "p" * 300
    code, _, err = cli("export-c", "paper/speed", "-c", "PID", "--out", tmp_path / "ctl", "--prefix", prefix)
    assert code == 2, err
    assert err.startswith("error: --prefix") and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "file name" in err and "ppppp" in err
    assert not (tmp_path / "ctl").exists()


def test_a_prefix_at_the_name_limit_is_accepted_and_one_more_is_refused(tmp_path):
    import os

    from auvtrack.export.c99 import check_prefix

    limit = os.pathconf(tmp_path, "PC_NAME_MAX")
    longest = "p" * (limit - len("lib.so"))  # lib<prefix>.so is the longest name an export makes
    assert check_prefix(longest, (tmp_path,)) == longest
    with pytest.raises(ConfigError, match="--prefix"):
        check_prefix(longest + "p", (tmp_path,))


@needs_cc
def test_footprint_names_the_cpu_time(cli, tmp_path):
    out = tmp_path / "ctl"
    code, stdout, err = cli("export-c", "paper/speed", "-c", "PID", "--out", out)
    assert code == 0, err
    report = json.loads((out / "footprint.json").read_text())
    assert "ns_per_step" not in report and report["step_cpu_ns"] > 0
    assert "CLOCK_THREAD_CPUTIME_ID" in report["step_clock"]
    assert "CPU time" in stdout
    assert "CPU time" in (out / "README.md").read_text()
