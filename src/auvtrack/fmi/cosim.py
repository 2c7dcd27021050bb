"""Closed loops of the controller FMU and the vehicle FMU: in fmpy (a master of our own) and in DNV's libcosim.

The scenario's references and guidance are the master's (the kernel's compiled
:func:`~auvtrack.sim.kernel.guidance_sample`, called on the vehicle FMU's outputs): they are not part of either
unit, as the heading reference is not part of an ``export-c`` controller. Two orderings of one communication step
``[t_k, t_k + Ts]``:

* ``"kernel"`` (Gauss-Seidel, controller first): the controller reads the vehicle's state at t_k and steps, then
  the vehicle takes the command it just computed and steps. This is the kernel's order within a sample, so the
  closed loop equals the kernel's run (:func:`auvtrack.export.closed_loop.kernel_trajectory`) bit for bit.
* ``"jacobi"``: both units step from the values of t_k at once, so the vehicle applies over [t_k, t_k+1] the
  command the controller computed at t_(k-1) (at t_0 the controller's start value, the trim command). This is
  what libcosim's fixed-step algorithm does (it transfers every connection after all units stepped, then steps
  all of them in parallel); the price is one sample time of extra delay in the loop.

:func:`libcosim_closed_loop` runs the two FMUs in ``libcosimpy`` (connections vehicle -> controller for the
measurements and controller -> vehicle for the commands, the references set by an override manipulator before
each step); it equals :func:`fmpy_closed_loop` with ``ordering="jacobi"`` bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["ORDERINGS", "CoSimRun", "compare_runs", "fmpy_closed_loop", "libcosim_closed_loop"]

ORDERINGS = ("kernel", "jacobi")
_CMDS = ("tau_u", "tau_q", "tau_r")
_APPLIED = ("applied.tau_u", "applied.tau_q", "applied.tau_r")


@dataclass(frozen=True)
class CoSimRun:
    """A co-simulated closed loop, sample by sample (row k: the state at t_k and what was applied after it).

    Attributes
    ----------
    states : ndarray, shape (n, 10)
        Vehicle FMU's state outputs (model order, SI units).
    inputs : ndarray, shape (n, 3)
        Applied tau_u [N], tau_q [N m], tau_r [N m] over each sample.
    master : str
        ``"fmpy/kernel"``, ``"fmpy/jacobi"`` or ``"libcosim"``.
    diverged : bool
        The vehicle FMU refused a step (its state left the kernel's bounds).
    """

    states: np.ndarray
    inputs: np.ndarray
    master: str
    diverged: bool


class _Loop:
    """What a master needs of the scenario: the sample time, the references and guidance, the wiring."""

    def __init__(self, fmus: Any, scenario: Any, n_steps: int | None):
        from auvtrack.export.closed_loop import export_run
        from auvtrack.fmi.export import measurement_sources
        from auvtrack.guidance.laws import N_GSTATE, guidance_init
        from auvtrack.model.registry import vehicle_outputs
        from auvtrack.scenarios import load_scenario
        from auvtrack.sim.runner import pack_runs

        sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
        export = fmus.export
        active = [lp for lp, spec in export.autopilot.loops().items() if spec.type != "off"]
        if sorted(active) != sorted(export.loops):
            raise ValueError(f"the controller FMU must hold every active loop ({active}), it has {export.loops}")
        arrays = pack_runs([export_run(export, sc)])
        self.model = int(arrays["model"].code)
        self.g, self.ctl = arrays["guid"][0], arrays["ctl"][0]
        self.ref = arrays["refs"][arrays["ref_idx"][0]]
        self.ts = float(sc.simulation.sample_time)
        self.n = int(sc.simulation.n_steps) if n_steps is None else int(n_steps)
        self.x0 = arrays["x0"][0].copy()
        self.gs = np.zeros(N_GSTATE)
        y0 = vehicle_outputs(self.model, self.x0)
        guidance_init(self.g, self.gs, y0[0], y0[1], y0[4])
        self.sources = measurement_sources(export)
        self.commands = [n for n, _, _ in export.command_fields() if n in _CMDS]
        self.controller_path, self.vehicle_path = Path(fmus.controller), Path(fmus.vehicle)
        self.cvr = {v.name: v.vr for v in fmus.controller_variables}
        self.vvr = {v.name: v.vr for v in fmus.vehicle_variables}
        self.state_names = [v.name for v in fmus.vehicle_variables if v.causality == "output"][:10]

    def measurements(self, k: int, s: np.ndarray) -> list[float]:
        """The controller's inputs at sample k with the vehicle in state ``s`` (advances the guidance state)."""
        from auvtrack.sim.kernel import REF, guidance_sample

        r = self.ref[k]
        psi_ref, z_ref, theta_input = guidance_sample(self.model, s, self.g, self.gs, self.ctl, r, self.ts)
        refs = {"u_ref": r[REF.u], "z_ref": z_ref, "theta_ref": theta_input, "psi_ref": psi_ref}
        meas = dict(zip(self.state_names, s, strict=True))  # still water: the speed through the water is u
        return [
            float(refs[src[10:]] if src.startswith("reference:") else meas[src[8:]]) for src in self.sources.values()
        ]


def _open(path: Path, name: str):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=name)  # fmt: skip
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu


def fmpy_closed_loop(fmus: Any, scenario: Any, ordering: str = "kernel", n_steps: int | None = None) -> CoSimRun:
    """The two FMUs in closed loop under a fixed-step master written on fmpy's ``FMU2Slave`` (see module doc).

    Parameters
    ----------
    fmus : FMUExport
        :func:`auvtrack.fmi.export_fmu`'s result (with the vehicle).
    scenario : Scenario or str
        The scenario they were exported from (references and guidance).
    ordering : {"kernel", "jacobi"}
        Order of the two units within a communication step.
    n_steps : int, optional
        Communication steps (default: the scenario's duration).

    Returns
    -------
    CoSimRun
    """
    from fmpy.fmi1 import FMICallException

    if ordering not in ORDERINGS:
        raise ValueError(f"ordering must be one of {ORDERINGS}, not {ordering!r}")
    loop = _Loop(fmus, scenario, n_steps)
    ctl, veh = _open(loop.controller_path, "controller"), _open(loop.vehicle_path, "vehicle")
    in_vr = [loop.cvr[n] for n in loop.sources]
    out_vr = [loop.cvr[n] for n in loop.commands]
    cmd_vr = [loop.vvr[n] for n in loop.commands]
    off_vr = [loop.vvr[n] for n in _CMDS if n not in loop.commands]
    state_vr = [loop.vvr[n] for n in loop.state_names]
    applied_vr = [loop.vvr[n] for n in _APPLIED]
    veh.setReal(off_vr, [0.0] * len(off_vr))  # a loop that is off commands nothing (the kernel's 0.0)
    states, inputs = np.full((loop.n, 10), np.nan), np.full((loop.n, 3), np.nan)
    done, diverged = 0, False
    try:
        for k in range(loop.n):
            t = k * loop.ts
            s = np.array(veh.getReal(state_vr))
            states[k] = s
            ctl.setReal(in_vr, loop.measurements(k, s))
            if ordering == "kernel":
                ctl.doStep(t, loop.ts)
                veh.setReal(cmd_vr, ctl.getReal(out_vr))
            else:
                veh.setReal(cmd_vr, ctl.getReal(out_vr))
                ctl.doStep(t, loop.ts)
            done = k + 1
            try:
                veh.doStep(t, loop.ts)
            except FMICallException:
                diverged = True
            inputs[k] = veh.getReal(applied_vr)
            if diverged:
                break
    finally:
        for fmu in (ctl, veh):
            fmu.terminate()
            fmu.freeInstance()
    return CoSimRun(states[:done], inputs[:done], f"fmpy/{ordering}", diverged)


def libcosim_closed_loop(fmus: Any, scenario: Any, n_steps: int | None = None) -> CoSimRun:
    """The two FMUs in closed loop in DNV's libcosim (``libcosimpy``), fixed step = the sample time.

    Parameters
    ----------
    fmus : FMUExport
        :func:`auvtrack.fmi.export_fmu`'s result (with the vehicle).
    scenario : Scenario or str
        The scenario they were exported from.
    n_steps : int, optional
        Communication steps (default: the scenario's duration).

    Returns
    -------
    CoSimRun
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    loop = _Loop(fmus, scenario, n_steps)
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=round(loop.ts * 1e9))  # nanoseconds
    c = ex.add_local_slave(CosimLocalSlave(fmu_path=str(loop.controller_path), instance_name="controller"))
    v = ex.add_local_slave(CosimLocalSlave(fmu_path=str(loop.vehicle_path), instance_name="vehicle"))
    refs = [(n, loop.cvr[n]) for n, src in loop.sources.items() if src.startswith("reference:")]
    for n, src in loop.sources.items():
        if src.startswith("vehicle:"):
            ex.connect_real_variables(v, loop.vvr[src[8:]], c, loop.cvr[n])
    for n in _CMDS:
        if n in loop.commands:
            ex.connect_real_variables(c, loop.cvr[n], v, loop.vvr[n])
        else:
            ex.real_initial_value(v, loop.vvr[n], 0.0)  # a loop that is off commands nothing (the kernel's 0.0)
    manipulator = CosimManipulator.create_override()
    observer = CosimObserver.create_last_value()
    ex.add_manipulator(manipulator)
    ex.add_observer(observer)
    state_vr = [loop.vvr[n] for n in loop.state_names]
    applied_vr = [loop.vvr[n] for n in _APPLIED]
    names = [n for n, _ in loop.sources.items()]
    states, inputs = np.full((loop.n, 10), np.nan), np.full((loop.n, 3), np.nan)
    s = loop.x0.copy()
    done, diverged = 0, False
    for k in range(loop.n):
        states[k] = s
        values = dict(zip(names, loop.measurements(k, s), strict=True))
        if refs:
            manipulator.slave_real_values(c, [vr for _, vr in refs], [values[n] for n, _ in refs])
        if not ex.step():
            diverged = True
            break
        done = k + 1
        s = np.array(observer.last_real_values(v, state_vr))
        inputs[k] = observer.last_real_values(v, applied_vr)
    ex.stop()
    return CoSimRun(states[:done], inputs[:done], "libcosim", diverged)


def compare_runs(ours: Any, reference: Any, state_names: tuple[str, ...]) -> dict[str, Any]:
    """How far a co-simulated run is from a reference run (kernel or another master).

    Parameters
    ----------
    ours, reference : CoSimRun or LoopTrajectory
        Anything with ``states`` (n, 10) and ``inputs`` (n, 3).
    state_names : tuple of str
        Names of the state columns.

    Returns
    -------
    dict
        ``bit_identical`` (same length, states and inputs equal), ``samples``, ``max_abs_state`` per state (its
        unit), ``max_abs_input`` (N, N m, N m).
    """
    n = min(len(ours.states), len(reference.states))
    ds = np.abs(ours.states[:n] - reference.states[:n])
    di = np.abs(ours.inputs[:n] - reference.inputs[:n])
    same = (len(ours.states) == len(reference.states) and np.array_equal(ours.states, reference.states)
            and np.array_equal(ours.inputs, reference.inputs))  # fmt: skip
    return {
        "bit_identical": bool(same),
        "samples": int(n),
        "max_abs_state": {name: float(ds[:, i].max()) for i, name in enumerate(state_names)},
        "max_abs_input": [float(x) for x in di.max(axis=0)],
    }
