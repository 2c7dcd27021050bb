"""The vehicle unit: the paper's 5-DOF model with its actuators as the variables and C glue of an FMU.

The model and the actuators are those of the C reference of the closed loop (``benchmarks/c_reference``),
written in the kernel's order of operations (:data:`auvtrack.fmi.glue.VEHICLE`): inputs are the commands the
controller unit outputs (thrust, pitch moment, yaw moment), outputs the state and what the actuators applied;
the vehicle and actuator parameters and the initial state are fixed parameters (set before initialization).

Only the paper's model in still water: the REMUS 100 (6-DOF, propeller and fin maps) has no C implementation to
build it from, and the disturbances (waves, current) are not in the unit.
"""

from __future__ import annotations

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.fmi.controller_unit import _common, cname
from auvtrack.fmi.glue import VEHICLE, render
from auvtrack.fmi.variables import Variable, fmi_unit, numbered
from auvtrack.layout import fields
from auvtrack.model import actuators as act_mod
from auvtrack.model.actuators import ACT, plane_gain
from auvtrack.model.paper5dof import STATE
from auvtrack.model.params import VP

__all__ = ["check_vehicle_scenario", "vehicle_glue", "vehicle_variables"]

_PLANE_NAMES = {
    getattr(act_mod, n): n for n in dir(act_mod) if n.startswith("PLANE_") and isinstance(getattr(act_mod, n), int)
}


def check_vehicle_scenario(sc) -> None:
    """Refuse a scenario the vehicle unit cannot represent (another vehicle model, waves or a current).

    Parameters
    ----------
    sc : Scenario
        The scenario.

    Raises
    ------
    ConfigError
    """
    from auvtrack.disturbance import Disturbance

    if sc.vehicle.model != "paper5dof":
        raise ConfigError("vehicle.model", sc.vehicle.model, "--vehicle builds the paper's 5-DOF model only "
                          "(paper5dof); export the controller alone (--no-vehicle)")  # fmt: skip
    if sc.disturbance != Disturbance():
        raise ConfigError("disturbance", "set", "the vehicle FMU models still water (no waves or current): "
                          "export the controller alone (--no-vehicle)")  # fmt: skip


def vehicle_variables(vp: np.ndarray, a: np.ndarray, x0: np.ndarray) -> tuple[Variable, ...]:
    """The vehicle FMU's variables: commands (inputs), state and applied forces (outputs), parameters.

    Parameters
    ----------
    vp, a : ndarray
        Packed vehicle parameters (``VP``) and actuators (``ACT``) of the scenario.
    x0 : ndarray, shape (10,)
        Initial state.

    Returns
    -------
    tuple of Variable
    """
    u0 = float(x0[STATE.u])
    tq0 = float(plane_gain(a, u0) * a[ACT.init_d])
    ins = [
        Variable("tau_u", "input", "continuous", float(a[ACT.init_u]), "N", "thrust command (saturated here)"),
        Variable("tau_q", "input", "continuous", tq0, "N.m",
                 "pitch moment command: the plane angle is tau_q over the plane's gain at the present speed, "
                 "saturated"),
        Variable("tau_r", "input", "continuous", float(a[ACT.init_r]), "N.m", "yaw moment command (saturated here)"),
    ]  # fmt: skip
    outs = [Variable(f.name, "output", "continuous", float(x0[i]), fmi_unit(f.unit), f.doc)
            for i, f in enumerate(fields(STATE))]  # fmt: skip
    over = "applied over the last sample"
    outs += [
        Variable("applied.tau_u", "output", "discrete", float(a[ACT.init_u]), "N", f"thrust {over}"),
        Variable("applied.tau_q", "output", "discrete", tq0, "N.m", f"pitch moment {over}"),
        Variable("applied.tau_r", "output", "discrete", float(a[ACT.init_r]), "N.m", f"yaw moment {over}"),
        Variable("applied.delta", "output", "discrete", float(a[ACT.init_d]), "rad", "stern-plane angle (actuator)"),
    ]
    params = [Variable(f"vehicle.{f.name}", "parameter", "fixed", float(vp[i]), fmi_unit(f.unit), f.doc)
              for i, f in enumerate(fields(VP))]  # fmt: skip
    # plane_k's unit depends on the plane map; the map itself is compiled in
    params += [Variable(f"actuators.{f.name}", "parameter", "fixed", float(a[i]),
                        None if f.name == "plane_k" else fmi_unit(f.unit), f.doc)
               for i, f in enumerate(fields(ACT)) if f.name != "plane_map"]  # fmt: skip
    params += [Variable(f"initial.{f.name}", "parameter", "fixed", float(x0[i]), fmi_unit(f.unit), f"initial {f.doc}")
               for i, f in enumerate(fields(STATE))]  # fmt: skip
    return numbered(ins + outs + params)


def vehicle_glue(variables: tuple[Variable, ...], a: np.ndarray, ts: float, n_sub: int, guid: str, title: str) -> str:
    """The C glue (``fmu.c``) of the vehicle FMU.

    Parameters
    ----------
    variables : tuple of Variable
        :func:`vehicle_variables`.
    a : ndarray
        Packed actuators (the plane map is compiled in).
    ts : float
        Sample time [s] (the actuators' discretisation and the unit's communication step).
    n_sub : int
        RK4 steps per sample.
    guid : str
        The FMU's GUID.
    title : str
        First comment line.

    Returns
    -------
    str
        C99 source.
    """
    from auvtrack.sim.kernel import MAX_PITCH, MAX_RATE, MAX_SPEED

    vr = {v.name: v.vr for v in variables}
    table = [{**v.__dict__, "cname": cname(v.name)} for v in variables]
    code = int(a[ACT.plane_map])
    model = render(
        VEHICLE, n_sub=int(n_sub), max_speed=MAX_SPEED, max_pitch=MAX_PITCH, max_rate=MAX_RATE, plane_map=code,
        plane_map_name=_PLANE_NAMES.get(code, "?"), plane_speed_squared=act_mod.PLANE_SPEED_SQUARED,
        vr_params=vr[f"vehicle.{fields(VP)[0].name}"], vr_initial=vr[f"initial.{fields(STATE)[0].name}"],
        vr_state=vr[fields(STATE)[0].name], vp=[(f.name, i) for i, f in enumerate(fields(VP))],
        act=[(f.name, i) for i, f in enumerate(fields(ACT))],
    )  # fmt: skip
    return _common(title, table, guid, ts, model)
