"""The controller unit: an ``export-c`` controller as the variables and C glue of a co-simulation FMU.

Inputs are the export's measurement fields (references and measured signals), outputs its command fields, with
the units and descriptions the export declares. The outputs start at the trim commands the kernel starts from
(:func:`trim_commands`), so a master that reads them before the first step (a Jacobi master such as libcosim's)
starts the vehicle without a bump.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from auvtrack.control.laws import CP
from auvtrack.control.spec import LOOPS
from auvtrack.export.c99 import CExport
from auvtrack.fmi.glue import COMMON, CONTROLLER, render
from auvtrack.fmi.variables import Variable, fmi_unit, numbered
from auvtrack.model.actuators import ACT, plane_gain

__all__ = ["cname", "controller_glue", "controller_variables", "trim_commands"]


def cname(name: str) -> str:
    """The C macro suffix of a variable name (``applied.tau_u`` -> ``applied_tau_u``)."""
    return re.sub(r"[^0-9A-Za-z_]", "_", name)


def trim_commands(export: CExport, x0: np.ndarray) -> dict[str, float]:
    """The commands of the export at its bumpless start: each loop's trim output (``CP.u0``), saturated.

    Parameters
    ----------
    export : CExport
        The export.
    x0 : ndarray
        The initial state of the scenario (its surge speed sets the stern plane's authority).

    Returns
    -------
    dict
        Command field name -> value, in the field's unit.
    """
    a, rows = export.actuators, {lp: export.block[LOOPS.index(lp)] for lp in export.loops}
    out: dict[str, float] = {}
    if "speed" in rows:
        out["tau_u"] = float(np.clip(rows["speed"][CP.u0], -a[ACT.tauu_max], a[ACT.tauu_max]))
    if "depth" in rows:
        out["theta_ref"] = float(np.clip(rows["depth"][CP.u0], rows["depth"][CP.lo], rows["depth"][CP.hi]))
    if "pitch" in rows:
        cmd_q = float(np.clip(rows["pitch"][CP.u0], rows["pitch"][CP.lo], rows["pitch"][CP.hi]))
        g = float(plane_gain(a, float(x0[5])))
        dmax = float(a[ACT.delta_max])
        out["tau_q"] = cmd_q
        out["delta"] = float(np.clip(cmd_q / g, -dmax, dmax)) if abs(g) > 1e-9 else float(np.sign(cmd_q) * dmax)
    if "heading" in rows:
        out["tau_r"] = float(np.clip(rows["heading"][CP.u0], -a[ACT.taur_max], a[ACT.taur_max]))
    return out


def controller_variables(export: CExport, start_inputs: dict[str, float], x0: np.ndarray) -> tuple[Variable, ...]:
    """The controller FMU's variables: the measurements (inputs), then the commands (outputs).

    Parameters
    ----------
    export : CExport
        The export.
    start_inputs : dict
        Start value of each measurement field (the scenario's first sample).
    x0 : ndarray
        The scenario's initial state.

    Returns
    -------
    tuple of Variable
    """
    trim = trim_commands(export, x0)
    ins = [Variable(n, "input", "continuous", float(start_inputs.get(n, 0.0)), fmi_unit(u), d)
           for n, u, d in export.measurement_fields()]  # fmt: skip
    outs = [Variable(n, "output", "discrete", trim.get(n, 0.0), fmi_unit(u), d) for n, u, d in export.command_fields()]
    return numbered(ins + outs)


def controller_glue(export: CExport, variables: tuple[Variable, ...], guid: str) -> str:
    """The C glue (``fmu.c``) of the controller FMU.

    Parameters
    ----------
    export : CExport
        The export (its header is included; its source is compiled beside the glue).
    variables : tuple of Variable
        :func:`controller_variables`.
    guid : str
        The FMU's GUID.

    Returns
    -------
    str
        C99 source.
    """
    table = [{**v.__dict__, "cname": cname(v.name), "field": v.name} for v in variables]
    model = render(CONTROLLER, prefix=export.prefix, real=export.real,
                   inputs=[v for v in table if v["causality"] == "input"],
                   outputs=[v for v in table if v["causality"] == "output"])  # fmt: skip
    return _common(f"{export.family} controller of scenario {export.scenario} ({export.prefix})", table, guid,
                   export.sample_time, model)  # fmt: skip


def _common(title: str, table: list[dict[str, Any]], guid: str, ts: float, model: str) -> str:
    types, _, code = model.partition("} model_t;\n")
    return render(COMMON, title=title, guid=guid, ts=ts, variables=table, model_types=types + "} model_t;\n",
                  model_code=code)  # fmt: skip
