"""Close the loop around a compiled export with the kernel's own vehicle, actuators and guidance.

:func:`closed_loop` steps the exported C controller (through :class:`~auvtrack.export.library.ExportLibrary`) once
per sample and everything else with the kernel's compiled functions, called from Python in the kernel's order
(:func:`auvtrack.sim.kernel.run_batch`): guidance (:func:`~auvtrack.sim.kernel.guidance_sample`),
actuators (:func:`~auvtrack.model.actuators.actuator_step`), ``n_sub`` RK4 steps of the model with the disturbance
(:func:`~auvtrack.sim.kernel.rk4_step`) and the divergence test. Loops of the autopilot that were not exported run
the kernel's laws (:func:`~auvtrack.control.laws.loop_command`, DFFL by
:func:`~auvtrack.control.dffl.dffl_input`). Nothing of the physics is written twice, so the trajectory equals the
kernel's exactly when the C controller computes what the kernel's laws compute (:func:`kernel_trajectory`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from auvtrack.export.c99 import CExport
from auvtrack.export.library import ExportLibrary

__all__ = ["LoopTrajectory", "closed_loop", "compare", "export_run", "kernel_trajectory"]


@dataclass(frozen=True)
class LoopTrajectory:
    """A closed-loop run, sample by sample (row k: the state at t_k = k Ts and what was applied over the sample).

    Attributes
    ----------
    states : ndarray, shape (n, n_states)
        Vehicle states (the model's own order and SI units).
    inputs : ndarray, shape (n, 3)
        Applied tau_u [N], tau_q [N m], tau_r [N m] (after the actuators).
    gains : ndarray, shape (n, 4, 3)
        Kp, Ki, Kd each loop used (kernel loop order; zeros for FLC and loops that are off).
    measurements : ndarray, shape (n, n_meas) or None
        What the export was given (its ``measurements`` struct, in field order); None for a kernel run.
    diverged : bool
        The run stopped because the state left the kernel's bounds.
    """

    states: np.ndarray
    inputs: np.ndarray
    gains: np.ndarray
    measurements: np.ndarray | None
    diverged: bool


def export_run(export: CExport, scenario: Any):
    """The :class:`~auvtrack.sim.runner.RunSpec` the kernel runs to reproduce ``export`` (its autopilot).

    Sensors are off in it, whatever the scenario says: the self-check compares the controller's code, on the true
    state, in both closed loops.

    Parameters
    ----------
    export : CExport
        The export.
    scenario : Scenario or str
        The scenario it was made from (or its file / shipped name).

    Returns
    -------
    RunSpec
    """
    from auvtrack.navigation.config import Sensors
    from auvtrack.scenarios import load_scenario
    from auvtrack.sim.build import scenario_runs

    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    # the parity check is of the controller's code: both closed loops see the true state (sensors off)
    return replace(scenario_runs(sc, [export.family], check_stability=False)[0], autopilot=export.autopilot,
                   sensors=Sensors())  # fmt: skip


def kernel_trajectory(export: CExport, scenario: Any) -> LoopTrajectory:
    """The kernel's run (:func:`auvtrack.sim.runner.run_packed`) of the controller ``export`` was made from.

    By default (``export.fuzzy_source == "scenario"``) that is the run the scenario makes of it (each loop on its
    spec's fuzzy path), on the true state: the self-check's reference is the controller the user simulates.

    Parameters
    ----------
    export : CExport
        The export.
    scenario : Scenario or str
        The scenario it was made from.

    Returns
    -------
    LoopTrajectory
    """
    from auvtrack.export.c99 import check_export_memory
    from auvtrack.scenarios import load_scenario
    from auvtrack.sim.kernel import ACC, SIG
    from auvtrack.sim.runner import pack_runs, run_packed

    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    check_export_memory(sc.simulation)  # before the references and the recorded run are allocated
    sim = sc.simulation.model_copy(update={"record_every": 1})
    _, rec_s, rec_g, acc, _ = run_packed(pack_runs([export_run(export, sc)]), sim, record=True)
    n = int(acc[0, ACC.steps])
    inputs = rec_g[0, :n, SIG.tau_u : SIG.tau_r + 1]
    gains = rec_g[0, :n, SIG.gains : SIG.gains + 12].reshape(n, 4, 3)
    return LoopTrajectory(rec_s[0, :n].copy(), inputs.copy(), gains.copy(), None, bool(acc[0, ACC.diverged]))


def closed_loop(export: CExport, lib: ExportLibrary, scenario: Any) -> LoopTrajectory:
    """Run the scenario with the compiled export as the controller of its loops (see module doc).

    Parameters
    ----------
    export : CExport
        The export.
    lib : ExportLibrary
        ``export`` compiled and loaded.
    scenario : Scenario or str
        The scenario it was made from.

    Returns
    -------
    LoopTrajectory
    """
    from auvtrack.control.laws import CS, N_CS
    from auvtrack.control.spec import LOOPS
    from auvtrack.disturbance.current import current_start
    from auvtrack.disturbance.waves import WAVE
    from auvtrack.export.c99 import check_export_memory
    from auvtrack.fuzzy.compiled import exact_work_size
    from auvtrack.guidance.laws import N_GSTATE, guidance_init
    from auvtrack.model.actuators import ACT
    from auvtrack.model.registry import vehicle_outputs
    from auvtrack.scenarios import load_scenario
    from auvtrack.sim.kernel import (
        INNER_LOOPS,
        REF,
        control_sample,
        diverged,
        guidance_sample,
        pitch_reference,
        plant_sample,
        water_speed,
    )  # fmt: skip
    from auvtrack.sim.runner import pack_runs

    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    check_export_memory(sc.simulation)  # before the references and the logs (n_steps rows each) are allocated
    arrays = pack_runs([export_run(export, sc)])
    sim = sc.simulation
    model = int(arrays["model"].code)
    s = arrays["x0"][0].copy()
    p, pc, a, ctl, d, cu, g = (arrays[k][0] for k in ("vp", "vc", "act", "ctl", "dist", "cur", "guid"))
    bank, ref = arrays["bank"], arrays["refs"][arrays["ref_idx"][0]]
    ts, n_sub, n_steps = float(sim.sample_time), int(sim.substeps), int(sim.n_steps)
    work = np.zeros((9, max(s.shape[0], 3)))  # the kernel's scratch rows (RK4, commands, relative state)
    fz = np.empty(exact_work_size(bank))
    act = np.array([a[ACT.init_u], a[ACT.init_d], a[ACT.init_r]])
    achievable, cmds = np.zeros(3), np.zeros(3)
    gs = np.zeros(N_GSTATE)
    y0 = vehicle_outputs(model, s)
    guidance_init(g, gs, y0[0], y0[1], y0[4])
    wave_t0 = -1.0 if d[WAVE.phase_ref] != 0.0 else 0.0
    cur_speed, cur_dir, rng = current_start(cu)
    cs = np.zeros((len(LOOPS), N_CS))  # the kernel-side loops' states
    exported = [lp in export.loops for lp in LOOPS]
    owned = tuple(exported[lp] for lp in INNER_LOOPS)  # the C export computes these loops' commands
    mi, ci = lib.meas_index, lib.cmd_index
    states = np.full((n_steps, s.shape[0]), np.nan)
    inputs = np.full((n_steps, 3), np.nan)
    gains = np.zeros((n_steps, len(LOOPS), 3))
    meas_log = np.full((n_steps, lib.meas.shape[0]), np.nan)
    rows = [LOOPS.index(lp) for lp in export.loops]
    depth = LOOPS.index("depth")
    cmd_names = ("tau_u", "tau_q", "tau_r")
    lib.init()
    diverged_run = False
    n_done = 0
    for k in range(n_steps):
        t = k * ts
        r = ref[k]
        _, _, z, theta, psi = vehicle_outputs(model, s)[:5]
        u = water_speed(model, s, cu, cur_speed, cur_dir)  # the speed loop measures the surge through the water
        psi_ref, z_ref, theta_input = guidance_sample(model, s, g, gs, ctl, r, ts)
        theta_ref = None if exported[depth] else pitch_reference(model, s, ctl, cs, bank, z_ref, theta_input, ts, fz)
        given = {"u_ref": r[REF.u], "u": u, "z_ref": z_ref, "z": z, "theta_ref": theta_ref, "theta": theta,
                 "psi_ref": psi_ref, "psi": psi}  # fmt: skip
        for name, i in mi.items():
            lib.meas[i] = given[name]
        lib.step()
        if exported[depth]:
            theta_ref = float(lib.cmd[ci["theta_ref"]])
        for jj, name in enumerate(cmd_names):
            if owned[jj]:
                cmds[jj] = float(lib.cmd[ci[name]])
        # the scenario's other loops, the actuators and anti-windup: the kernel's own sample
        tau = control_sample(model, s, s, pc, a, ctl, cs, bank, fz, cu, cur_speed, cur_dir, r[REF.u], theta_ref,
                             psi_ref, ts, act, achievable, cmds, owned, exported[depth])[:3]  # fmt: skip
        states[k], inputs[k], meas_log[k] = s, tau, lib.meas
        gains[k] = cs[:, CS.kp : CS.kd + 1]
        for i, lp in enumerate(rows):
            gains[k, lp] = lib.state[i, CS.kp : CS.kd + 1]
        n_done = k + 1
        wave_t0, cur_speed, cur_dir, rng = plant_sample(model, s, p, d, cu, t, ts, n_sub, *tau, wave_t0, cur_speed,
                                                        cur_dir, rng, work)  # fmt: skip
        if diverged(model, s):
            diverged_run = True
            break
    return LoopTrajectory(states[:n_done], inputs[:n_done], gains[:n_done], meas_log[:n_done], diverged_run)


def _wrap(a: float) -> float:
    from auvtrack.control.laws import wrap_angle

    return wrap_angle(a)


def compare(ours: LoopTrajectory, kernel: LoopTrajectory, state_names: tuple[str, ...]) -> dict[str, Any]:
    """How far the export's closed loop is from the kernel's: exact equality and the largest differences.

    Parameters
    ----------
    ours : LoopTrajectory
        :func:`closed_loop` of the export.
    kernel : LoopTrajectory
        :func:`kernel_trajectory` of the same controller.
    state_names : tuple of str
        Names of the state columns.

    Returns
    -------
    dict
        ``bit_identical`` (states, inputs and gains equal in every bit, same length), ``samples``,
        ``max_abs_state`` (largest |difference| per state, in its unit), ``max_abs_input`` (N, N m, N m),
        ``max_rel_gain`` (largest |dK| / max(|K|, 1e-12)).
    """
    n = min(len(ours.states), len(kernel.states))
    ds = np.abs(ours.states[:n] - kernel.states[:n])
    di = np.abs(ours.inputs[:n] - kernel.inputs[:n])
    dg = np.abs(ours.gains[:n] - kernel.gains[:n]) / np.maximum(np.abs(kernel.gains[:n]), 1e-12)
    same = (
        len(ours.states) == len(kernel.states)
        and np.array_equal(ours.states, kernel.states)
        and np.array_equal(ours.inputs, kernel.inputs)
        and np.array_equal(ours.gains, kernel.gains)
    )
    return {
        "bit_identical": bool(same),
        "samples": int(n),
        "samples_kernel": len(kernel.states),
        "max_abs_state": {name: float(ds[:, i].max()) for i, name in enumerate(state_names)},
        "max_abs_input": [float(v) for v in di.max(axis=0)],
        "max_rel_gain": float(dg.max()),
    }
