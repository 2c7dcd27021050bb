"""``auvtrack export-fmu``: the FMUs are valid FMI 2.0, and in closed loop they are the kernel's run.

Claims, stated before measuring:

* fmpy's model-description validation finds no problem in either FMU;
* the controller FMU computes what the compiled export computes (``fmpy.simulate_fmu`` with inputs, against the
  export's own library through ctypes): bit for bit, since it is the same C compiled with the same flags;
* a communication step that is not a multiple of the sample time is refused (fmi2Error) and logged;
* closed loop, controller FMU + vehicle FMU under a fmpy master that steps the controller first (the kernel's order
  within a sample) equals the kernel's run bit for bit (paper/speed and paper/depth, PID and FAPID);
* in libcosim, whose fixed-step algorithm is Jacobi (every unit steps from the values of the last communication
  point, so the vehicle applies the command of the previous sample), the run equals our fmpy Jacobi master bit for
  bit, and differs from the kernel by that one sample of loop delay only. The tolerance against the kernel is on
  what the scenario scores: the RMSE of its tracked error within 2 % of the kernel's (measured: 1.1 % on the speed
  steps, 0.15 % on the depth steps; the 10 ms delay is 0.2-0.3 % of the loops' time constants, and the speed loop's
  thrust rate limit makes it cost more there). The bit-identity of the two fmpy masters and libcosim's equality
  with the Jacobi one are what show that the ordering is the only difference.
"""

from __future__ import annotations

import subprocess
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from auvtrack.export.library import find_compiler

fmpy = pytest.importorskip("fmpy")
pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine (set CC)")

# long enough for the first set-point steps (speed: t = 50 s; depth: t = 0 and 100 s) and their settling
DURATIONS = {"paper/speed": 60.0, "paper/depth": 130.0}
METRIC = {"paper/speed": (5, "u"), "paper/depth": (2, "z")}  # state column, reference field

_DIRS: list[Path] = []


@pytest.fixture(scope="module", autouse=True)
def _build_dir(tmp_path_factory):
    _DIRS.append(tmp_path_factory.mktemp("fmu"))
    yield
    _DIRS.pop()


@cache
def _scenario(name):
    from auvtrack.scenarios import load_scenario

    return load_scenario(name, {"simulation.duration": DURATIONS[name]})


@cache
def _fmus(name, family):
    from auvtrack.fmi import export_fmu

    return export_fmu(_scenario(name), family, _DIRS[0] / f"{name.replace('/', '_')}_{family}", check_stability=False)


@cache
def _kernel(name, family):
    from auvtrack.export.closed_loop import kernel_trajectory

    return kernel_trajectory(_fmus(name, family).export, _scenario(name))


def _state_names():
    from auvtrack.layout import fields
    from auvtrack.model.paper5dof import STATE

    return tuple(f.name for f in fields(STATE))


def test_both_fmus_pass_fmpy_validation():
    from fmpy.validation import validate_fmu

    r = _fmus("paper/depth", "FAPID")
    assert validate_fmu(str(r.controller)) == []
    assert validate_fmu(str(r.vehicle)) == []
    md = fmpy.read_model_description(str(r.controller))
    assert md.coSimulation is not None and md.modelExchange is None
    assert float(md.defaultExperiment.stepSize) == 0.01
    names = {v.name: v for v in md.modelVariables}
    assert names["z"].causality == "input" and names["z"].unit == "m"
    assert names["theta_ref"].causality == "output" and names["tau_q"].unit == "N.m"


def test_controller_fmu_under_simulate_fmu_is_the_compiled_export():
    from auvtrack.export.library import ExportLibrary, compile_export

    r = _fmus("paper/speed", "PID")
    n = 300
    t = np.arange(n) * 0.01
    u = 1.0 + 0.3 * np.sin(0.5 * t)  # a surge speed that wanders, against a step of the reference
    signals = np.zeros(n, dtype=[("time", float), ("u_ref", float), ("u", float)])
    signals["time"], signals["u_ref"], signals["u"] = t, np.where(t < 1.0, 1.0, 2.0), u
    res = fmpy.simulate_fmu(str(r.controller), stop_time=(n - 1) * 0.01, step_size=0.01, input=signals,
                            output=["tau_u"])  # fmt: skip
    lib = ExportLibrary(r.export, compile_export(r.export, _DIRS[0]))
    lib.init()
    expected = []
    for k in range(n - 1):
        lib.meas[lib.meas_index["u_ref"]], lib.meas[lib.meas_index["u"]] = signals["u_ref"][k], signals["u"][k]
        lib.step()
        expected.append(float(lib.cmd[0]))
    assert res["tau_u"][0] == r.controller_variables[-1].start  # the trim command before the first step
    np.testing.assert_array_equal(res["tau_u"][1:], expected)
    assert max(expected) == 700.0 and min(expected) < 400.0  # the step saturates the thruster, then it recovers


def test_a_step_that_is_not_a_multiple_of_the_sample_time_is_refused_and_logged():
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    r = _fmus("paper/speed", "PID")
    md = fmpy.read_model_description(str(r.controller))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(r.controller)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")  # fmt: skip
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.02)  # two samples: accepted
    with pytest.raises(FMICallException):
        fmu.doStep(0.02, 0.015)
    fmu.freeInstance()
    proc = subprocess.run(
        [sys.executable, "-c", _LOG_PROBE, str(r.controller)], capture_output=True, text=True, timeout=120
    )
    assert "not a positive multiple of the sample time 0.01" in proc.stdout, proc.stdout + proc.stderr


# fmpy's default logger prints each FMU message: run it in a child process to read what the FMU logged
_LOG_PROBE = """
import sys, fmpy
from fmpy.fmi2 import FMU2Slave
path = sys.argv[1]
md = fmpy.read_model_description(path)
fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName="c")
fmu.instantiate()
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
fmu.exitInitializationMode()
try:
    fmu.doStep(0.0, 0.015)
except Exception as e:
    print("raised", e)
sys.stdout.flush()
"""

CASES = [("paper/speed", "PID"), ("paper/speed", "FAPID"), ("paper/depth", "PID"), ("paper/depth", "FAPID")]


@pytest.mark.parametrize(("name", "family"), CASES)
def test_fmpy_master_in_the_kernels_order_is_the_kernels_run_bit_for_bit(name, family):
    from auvtrack.fmi.cosim import compare_runs, fmpy_closed_loop

    run = fmpy_closed_loop(_fmus(name, family), _scenario(name), "kernel")
    kernel = _kernel(name, family)
    assert not run.diverged and len(kernel.states) == _scenario(name).simulation.n_steps
    report = compare_runs(run, kernel, _state_names())
    assert report["bit_identical"], report
    col = METRIC[name][0]
    assert np.ptp(run.states[:, col]) > 0.4  # the run goes somewhere: the set-point steps moved the vehicle


@pytest.mark.parametrize(("name", "family"), [("paper/speed", "FAPID"), ("paper/depth", "PID")])
def test_libcosim_is_the_jacobi_master_and_one_sample_of_delay_from_the_kernel(name, family):
    from auvtrack.export.closed_loop import export_run
    from auvtrack.fmi.cosim import compare_runs, fmpy_closed_loop, libcosim_closed_loop
    from auvtrack.sim.kernel import REF
    from auvtrack.sim.runner import pack_runs

    pytest.importorskip("libcosimpy")
    fmus, sc = _fmus(name, family), _scenario(name)
    osp = libcosim_closed_loop(fmus, sc)
    jacobi = fmpy_closed_loop(fmus, sc, "jacobi")
    kernel = _kernel(name, family)
    assert compare_runs(osp, jacobi, _state_names())["bit_identical"]
    assert not compare_runs(osp, kernel, _state_names())["bit_identical"]  # the delay is real, not hidden
    col, field = METRIC[name]
    arrays = pack_runs([export_run(fmus.export, sc)])
    ref = arrays["refs"][arrays["ref_idx"][0]][: len(kernel.states), getattr(REF, field)]
    rmse_osp = np.sqrt(np.mean((ref - osp.states[:, col]) ** 2))
    rmse_kernel = np.sqrt(np.mean((ref - kernel.states[:, col]) ** 2))
    assert abs(rmse_osp - rmse_kernel) <= 0.02 * rmse_kernel


def test_cli_refuses_bad_input_before_writing_anything(tmp_path):
    from auvtrack.errors import ConfigError
    from auvtrack.fmi import export_fmu

    out = tmp_path / "none"
    with pytest.raises(ConfigError, match="DFFL"):
        export_fmu("paper/speed", "DFFL", out)
    with pytest.raises(ConfigError, match="unknown controller"):
        export_fmu("paper/speed", "NOPE", out)
    with pytest.raises(ConfigError, match="paper5dof"):
        export_fmu("remus100/depth_heading", "PID", out)
    with pytest.raises(ConfigError, match="still water"):
        export_fmu("paper/waves", "PID", out)
    with pytest.raises(ConfigError, match="--prefix"):
        export_fmu("paper/speed", "PID", out, prefix="9bad")
    (tmp_path / "file").write_text("x")
    with pytest.raises(ConfigError, match="--out"):
        export_fmu("paper/speed", "PID", tmp_path / "file")
    assert not out.exists()
