"""``auvtrack campaign``: run a Monte Carlo campaign, or report on a campaign directory.

Mounted on the main app by ``app.command(name="campaign")(campaign_command)``::

    auvtrack campaign FILE [--out DIR] [--scheduler tcp://HOST:PORT | --dask-local N] [--chunk-size N]
    auvtrack campaign report DIR

A user's mistake raises :class:`auvtrack.errors.ConfigError` (the main entry point prints it and exits 2).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from auvtrack.errors import ConfigError
from auvtrack.verbosity import quiet


def _console(stderr: bool = False):
    import shutil

    from rich.console import Console

    width = shutil.get_terminal_size((120, 40)).columns
    return Console(stderr=stderr, width=max(width, 110))


def campaign_command(
    target: Annotated[
        str,
        typer.Argument(
            help="Campaign file (a path, or a shipped name: campaigns/hydrodynamic, campaigns/navigation, "
            "campaigns/sea_state), "
            "or 'report' followed by a campaign directory.",
            show_default=False,
        ),
    ],
    directory: Annotated[
        str | None, typer.Argument(help="With 'report': the campaign directory.", show_default=False)
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            "-o",
            help="Campaign directory (default: campaigns/<name>); rerun into it to continue.",
            show_default=False,
        ),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option("--scheduler", help="Run the chunks on an existing Dask cluster at tcp://HOST:PORT."),
    ] = None,
    dask_local: Annotated[
        int | None,
        typer.Option("--dask-local", help="Start a loopback Dask LocalCluster with N worker processes."),
    ] = None,
    chunk_size: Annotated[
        int | None, typer.Option("--chunk-size", help="Runs per kernel batch / Dask task (default: the file's).")
    ] = None,
) -> None:
    """Run a Monte Carlo robustness campaign (chunked, resumable), or `campaign report DIR` on its results.

    The campaign's runs go through the batch kernel in chunks on every core, or to a Dask cluster. Each finished
    chunk is saved at once; rerunning the same command continues an interrupted campaign. The results are
    DIR/results.parquet (one row per run and controller); `campaign report DIR` prints the summary (mean, std,
    percentiles, failure rate, bootstrap 95% CI of paired differences) and draws box plots and the worst runs.

    \f
    Parameters
    ----------
    target : str
        Campaign file (a path or a shipped name), or ``"report"``.
    directory : str or None
        With ``"report"``: the campaign directory.
    out : Path or None
        Campaign directory to write (default ``campaigns/<name>``).
    scheduler : str or None
        Address ``tcp://HOST:PORT`` of an existing Dask scheduler.
    dask_local : int or None
        Number of worker processes of a loopback Dask cluster.
    chunk_size : int or None
        Runs per kernel batch / Dask task (default: the campaign file's).
    """
    from auvtrack.campaign.report import report

    if target == "report":
        if directory is None:
            raise ConfigError("directory", None, "give the campaign directory: auvtrack campaign report DIR")
        if any(v is not None for v in (out, scheduler, dask_local, chunk_size)):
            raise ConfigError("report", None, "takes only the campaign directory (no --out/--scheduler/...)")
        import shlex
        import sys

        command = shlex.join(["auvtrack", *sys.argv[1:]])
        report(Path(directory), console=_console(), figure_workers=None, command=command)  # figures from a pool
        return
    if directory is not None:
        raise ConfigError("campaign", directory, "unexpected extra argument (did you mean: campaign report DIR?)")
    if chunk_size is not None and chunk_size < 1:
        raise ConfigError("--chunk-size", chunk_size, "must be >= 1")
    if dask_local is not None and dask_local < 1:
        raise ConfigError("--dask-local", dask_local, "must be >= 1")

    from auvtrack.campaign.runner import finished_chunks, run_campaign
    from auvtrack.campaign.spec import load_campaign

    campaign = load_campaign(target)
    target_dir = out if out is not None else Path("campaigns") / campaign.name
    try:
        outcome = run_campaign(
            campaign, target_dir, scheduler=scheduler, dask_local=dask_local, chunk_size=chunk_size,
            progress=not quiet(), console=_console(stderr=True),
        )  # fmt: skip
    except KeyboardInterrupt:
        done = len(finished_chunks(target_dir))
        typer.echo(f"interrupted: {done} chunk(s) saved in {target_dir}; rerun the same command to continue", err=True)
        raise typer.Exit(130) from None
    if outcome.reused:
        typer.echo(f"continued: {len(outcome.reused)} chunk(s) already done, {len(outcome.computed)} computed")
    report(target_dir, console=_console(), figures=False)
    typer.echo(f"results: {target_dir / 'results.parquet'}; figures: auvtrack campaign report {target_dir}")
