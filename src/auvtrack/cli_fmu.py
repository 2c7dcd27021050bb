"""``auvtrack export-fmu``: a scenario's controller (and its vehicle) as FMI 2.0 co-simulation FMUs.

Mounted on the main app by ``auvtrack.cli._mount_fmu`` (through ``_command``, which adds the compile notice)::

    auvtrack export-fmu SCENARIO --controller FAMILY --out DIR [--vehicle/--no-vehicle] [--prefix P]

A user's mistake raises :class:`auvtrack.errors.ConfigError` (the main entry point prints it and exits 2), before
anything is built.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def export_fmu(
    scenario: Annotated[str, typer.Argument(help="Scenario file or shipped name.")],
    controller: Annotated[str, typer.Option("--controller", "-c", help="Controller of the scenario to export.")],
    out: Annotated[Path, typer.Option("--out", help="Output directory for <prefix>.fmu (and <prefix>_vehicle.fmu).")],
    vehicle: Annotated[
        bool, typer.Option("--vehicle/--no-vehicle", help="Also build the vehicle FMU (paper's 5-DOF model).")
    ] = True,
    prefix: Annotated[
        str | None, typer.Option("--prefix", help="Model identifier (default <scenario>_<controller>).")
    ] = None,
    fuzzy_path: Annotated[
        str, typer.Option("--fuzzy-path", help="Fuzzy inference path: scenario (default), table or exact.")
    ] = "scenario",
) -> None:
    """Package a scenario's controller as an FMI 2.0 co-simulation FMU built from its C99 (no Python inside).

    With --vehicle (the default) the paper's 5-DOF vehicle with its actuators is a second FMU. Both step at the
    scenario's sample time; see docs/tutorials/fmu.md for closing the loop in fmpy or DNV's libcosim.

    \f
    Parameters
    ----------
    scenario : str
        Scenario file or shipped name.
    controller : str
        Controller family of the scenario (PID, FAPID, FLC, ...; DFFL cannot be exported).
    out : Path
        Output directory.
    vehicle : bool
        Also build the vehicle FMU.
    prefix : str, optional
        Model identifier of the controller FMU (a C identifier).
    fuzzy_path : {"scenario", "table", "exact"}
        Inference path of the fuzzy loops.
    """
    from auvtrack.fmi import export_fmu as build

    result = build(scenario, controller, out, vehicle=vehicle, prefix=prefix, fuzzy_path=fuzzy_path,
                   progress=lambda line: typer.echo(line, err=True))  # fmt: skip
    e = result.export
    typer.echo(f"controller FMU: {result.controller} ({e.family} of {e.scenario}, loops {', '.join(e.loops)}; "
               f"communication step {result.sample_time:g} s)")  # fmt: skip
    if result.vehicle is not None:
        typer.echo(f"vehicle FMU: {result.vehicle} (paper 5-DOF model with its actuators, still water)")
