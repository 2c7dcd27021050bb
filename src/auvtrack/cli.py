"""The ``auvtrack`` command.

Heavy imports (numba, matplotlib, the kernel) happen inside the commands, so ``auvtrack --help`` is fast.
A user's mistake (:class:`auvtrack.errors.ConfigError`) prints one line on stderr and exits with code 2.
About 600 lines: every command but ``campaign`` (:mod:`auvtrack.cli_campaign`) lives here because they share the
error handling, the output-directory and figure helpers; each command body only parses and delegates.
"""

from __future__ import annotations

import functools
import json
import re
import sys
from pathlib import Path
from typing import Annotated

import typer

from auvtrack.errors import ConfigError

# A command's docstring is its --help text up to a form feed (``\f``, cut by typer/click); the numpydoc
# Parameters section after it is for readers of the source and the docstring check, not for --help.
app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Trajectory-tracking control of underactuated AUVs (Fan et al. 2025 and beyond).",
    pretty_exceptions_enable=False,
)


def _summary(fn) -> str:
    """The first paragraph of a command's docstring: its line in ``auvtrack --help`` (typer would show it all)."""
    first = re.split(r"\n\s*\n|\f", (fn.__doc__ or "").strip())[0]
    return " ".join(first.split())


def _command(**kwargs):
    """``app.command`` with the short help taken from the docstring's first paragraph.

    Every command announces numba's first compilation on standard error (a cold first run compiles the kernel for
    a minute or more; :mod:`auvtrack.compile_notice`), unless ``-q``.
    """

    def register(fn):
        @functools.wraps(fn)  # typer reads the signature through __wrapped__
        def announcing(*args, **kwargs):
            from auvtrack.compile_notice import MESSAGE, announce_compilation
            from auvtrack.verbosity import quiet

            with announce_compilation(lambda: None if quiet() else typer.echo(MESSAGE, err=True)):
                return fn(*args, **kwargs)

        return app.command(short_help=_summary(fn), **kwargs)(announcing)

    return register


def _version(value: bool) -> None:
    if value:
        from auvtrack._version import __version__

        typer.echo(f"auvtrack {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
    verbose: Annotated[
        int,
        typer.Option(
            "--verbose", "-v", count=True, show_default=False, help="Say more: -v what runs and is written, -vv debug."
        ),
    ] = 0,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Errors and results only; no progress bars.")] = False,
) -> None:
    """Trajectory-tracking control of underactuated AUVs (Fan et al. 2025 and beyond)."""
    from auvtrack.verbosity import configure

    if verbose and quiet:
        _fail(f"--quiet: cannot be combined with --verbose (got -q and {'-' + 'v' * verbose})")
    configure(verbose, quiet)


def _progress(console, *columns):
    """A rich progress display on ``console`` (not drawn with ``-q``)."""
    from rich.progress import Progress

    from auvtrack.verbosity import quiet

    return Progress(*columns, console=console, transient=False, disable=quiet())


def _unknown_name(option: str, noun: str, name: str, known) -> None:
    """Refuse an unknown name through the package's one "did you mean" (:func:`auvtrack.errors.unknown_name`)."""
    from auvtrack.errors import unknown_name

    _fail(str(unknown_name(option, name, known, noun)))


def _fail(message: str, code: int = 2) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _console():
    import shutil

    from rich.console import Console

    width = shutil.get_terminal_size((120, 40)).columns
    return Console(stderr=False, width=max(width, 110))


def _check_out(out: Path) -> None:
    """``--out`` is a directory or can be created (nothing in its way, writable); checked before any work."""
    from auvtrack.io import check_output_dir

    check_output_dir(out, "--out")


def _check_outputs(out: Path, json_file: Path | None) -> None:
    """Validate every output location (``--out`` and ``--json``) before anything is simulated or written."""
    from auvtrack.io import check_output_file

    _check_out(out)
    if json_file is not None:
        check_output_file(json_file, "--json")


def _check_draw_budget(scenarios, draws: int, controllers=None) -> None:
    """``--draws`` within :data:`auvtrack.sim.limits.MAX_DRAWS` and the memory limit for every scenario, up front."""
    from auvtrack.sim.limits import check_draws

    for sc in scenarios if draws else ():
        check_draws(sc, draws, len(controllers or sc.compare), field="--draws")


def _save_figure(fig, path: Path) -> Path:
    from auvtrack.figures import save_figure

    return save_figure(fig, path)


def _run_targets(scenario_name: str, controllers, runs_dir: Path, fmt: str) -> list[Path]:
    """The time-series file of each controller's run, each checked to stay inside ``runs_dir``."""
    from auvtrack.io import output_path

    return [output_path(runs_dir, f"{scenario_name}_{name}.{fmt}", field=f"controller {name}") for name in controllers]


def _write_runs(outcome, runs_dir: Path, fmt: str) -> list[Path]:
    targets = _run_targets(outcome.scenario.name, outcome.results, runs_dir, fmt)  # all checked before any is written
    written = []
    for target, result in zip(targets, outcome.results.values(), strict=True):
        written.append(result.to_parquet(target) if fmt == "parquet" else result.to_csv(target))
    return written


@_command()
def reproduce(
    only: Annotated[list[str] | None, typer.Option("--only", help="Run only these experiments (repeatable).")] = None,
    out: Annotated[Path, typer.Option("--out", help="Output directory.")] = Path("out/reproduce"),
    json_file: Annotated[Path | None, typer.Option("--json", help="Also write the JSON summary here.")] = None,
    figures: Annotated[bool, typer.Option("--figures/--no-figures", help="Draw the figures.")] = True,
    fmt: Annotated[str, typer.Option("--format", help="Time-series format: parquet or csv.")] = "parquet",
    draws: Annotated[
        int, typer.Option("--draws", help="Seeded draws per experiment for the intervals and verdicts (0: none).")
    ] = 24,
    stress: Annotated[
        bool | None,
        typer.Option("--stress/--no-stress", help="Also run the stress set (default: with draws; auvtrack.stress)."),
    ] = None,
) -> None:
    """Run the paper's six experiments with all their controllers and compare with the paper.
    \f
    Parameters
    ----------
    only : list of str, optional
        Experiments to run (default all six).
    out : Path
        Output directory.
    json_file : Path, optional
        Also write the JSON summary here.
    figures : bool
        Draw the figures.
    fmt : {"parquet", "csv"}
        Time-series format.
    draws : int
        Seeded draws per experiment for the intervals and verdicts (0: none, else >= 2).
    stress : bool, optional
        Also run the stress set (:mod:`auvtrack.stress`; default: whenever there are draws). ``--stress`` with
        ``--draws 0`` is refused: the stress set is a comparison over draws.
    """
    _check_outputs(out, json_file)
    if draws == 1 or draws < 0:
        _fail(f"--draws: must be 0 or >= 2 (got {draws})")
    if stress and draws == 0:
        _fail("--stress: the stress set runs over seeded draws; not with --draws 0")
    stress = draws > 0 if stress is None else stress
    from auvtrack.scenarios.loader import PAPER_EXPERIMENTS, load_scenario

    names = list(only) if only else list(PAPER_EXPERIMENTS)
    for n in names:
        if n not in PAPER_EXPERIMENTS:
            _unknown_name("--only", "experiment", n, PAPER_EXPERIMENTS)
    if fmt not in ("parquet", "csv"):
        _fail(f"--format: must be parquet or csv (got {fmt!r})")
    scenarios = [load_scenario(f"paper/{n}") for n in names]  # validate everything before running anything
    _check_draw_budget(scenarios, draws)

    from rich.progress import BarColumn, TextColumn, TimeElapsedColumn

    from auvtrack.experiments import run_experiment, summary_json

    console = _console()
    outcomes = []
    fig_dir = out / "figures"
    with _progress(
        console, TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(),
    ) as progress, _figure_writer(figures, len(scenarios) + 4) as writer:  # fmt: skip
        task = progress.add_task("compiling / simulating", total=len(scenarios) + int(stress))
        if writer is not None:  # figures are written by worker processes while the experiments run
            _submit_static_figures(writer, fig_dir)
        for sc in scenarios:
            progress.update(task, description=f"simulating {sc.name}")
            outcomes.append(run_experiment(sc, n_draws=draws))
            if writer is not None:
                _submit_experiment_figure(writer, outcomes[-1], fig_dir)
            progress.advance(task)
        summary = summary_json(outcomes)
        if writer is not None and any(o.draws is not None for o in outcomes):
            from auvtrack.plots.experiments import plot_pareto

            writer.submit(plot_pareto(outcomes), fig_dir / "pareto.png")
            if "suite" in summary:
                from auvtrack.plots.suite import plot_suite_profiles

                writer.submit(plot_suite_profiles(summary["suite"]), fig_dir / "performance_profiles.png")
        if stress:
            from auvtrack.stress import STRESS_SET, run_stress

            cases = [c for c in STRESS_SET if c.base in {f"paper/{n}" for n in names}]  # --only limits it too
            rows = run_stress(cases, progress=lambda k, n, label: progress.update(task, description=label))
            summary["stress"] = [r.to_dict() for r in rows]
            progress.advance(task)
        progress.update(task, description="writing results")
        for o in outcomes:
            _write_runs(o, out / "runs", fmt)
        from auvtrack.io import atomic_write_text

        atomic_write_text(out / "summary.json", json.dumps(summary, indent=2))
        if json_file is not None:
            atomic_write_text(json_file, json.dumps(summary, indent=2))
        drawn = []
        if writer is not None:
            progress.update(task, description="drawing figures")
            drawn = writer.wait()
        _write_reproduce_report(out, summary, outcomes, drawn)
        progress.update(task, description="done")
    from auvtrack.cli_tables import results_table, verdict_table

    console.print(results_table(outcomes))
    if draws:
        console.print(verdict_table(outcomes))
    if "suite" in summary:
        from auvtrack.suite_report import suite_markdown

        console.print("Across the experiments (normalised score: the tuned PID's mean RMSE / the run's):")
        console.print(suite_markdown(summary["suite"]), markup=False)
    if "stress" in summary:
        from auvtrack.stress import StressRow, stress_markdown

        console.print("Stress set (off design, reported apart from the verdicts):")
        console.print(stress_markdown([StressRow.from_dict(r) for r in summary["stress"]]), markup=False)
    console.print(f"results in {out}/ (summary.json, report.html, runs/, figures/)")


def _command_line() -> str:
    """The command as typed (for the reports' provenance)."""
    import shlex

    return shlex.join(["auvtrack", *sys.argv[1:]])


def _write_reproduce_report(out: Path, summary: dict, outcomes, drawn: list[Path]) -> None:
    """``out/report.html`` (:mod:`auvtrack.report_html`): experiment figures first, then pareto, then the others."""
    from auvtrack import report_html

    first = [p for name in [o.scenario.name for o in outcomes] + ["pareto"] for p in drawn if p.stem == name]
    figures = first + [p for p in drawn if p not in first]
    captions = {o.scenario.name: o.scenario.description for o in outcomes}
    html = report_html.reproduce_report(
        summary, figures=figures, scenarios={o.scenario.name: o.scenario.model_dump(mode="json") for o in outcomes},
        command=_command_line(), captions=captions,
    )  # fmt: skip
    report_html.write_report(out / report_html.REPORT_NAME, html)


def _figure_writer(figures: bool, expected: int):
    """A :class:`auvtrack.figures.FigureWriter` for ``expected`` figures, or a null context without figures."""
    from contextlib import nullcontext

    if not figures:
        return nullcontext()
    from auvtrack.figures import FigureWriter

    return FigureWriter(expected=expected)


def _submit_static_figures(writer, fig_dir: Path) -> None:
    """The figures that depend on no run, built and written by the workers while the experiments run."""
    from auvtrack.plots.paper import STATIC_FIGURES, static_figure

    for name in STATIC_FIGURES:
        writer.submit_build(fig_dir / f"{name}.png", static_figure, name)


def _submit_experiment_figure(writer, outcome, fig_dir: Path) -> None:
    from auvtrack.plots.experiments import plot_experiment

    writer.submit(plot_experiment(outcome), fig_dir / f"{outcome.scenario.name}.png")


@_command()
def run(
    scenario: Annotated[str, typer.Argument(help="Scenario file (TOML) or shipped name such as paper/speed.")],
    controller: Annotated[
        list[str] | None, typer.Option("--controller", "-c", help="Controller(s) to run; default: compare list.")
    ] = None,
    out: Annotated[Path, typer.Option("--out", help="Output directory.")] = Path("out/run"),
    sets: Annotated[list[str] | None, typer.Option("--set", help="Override, e.g. simulation.duration=50.")] = None,
    fmt: Annotated[str, typer.Option("--format", help="parquet or csv.")] = "parquet",
    figure: Annotated[bool, typer.Option("--figure/--no-figure")] = True,
    draws: Annotated[
        int, typer.Option("--draws", help="Seeded draws for intervals and verdicts (0: the nominal run only).")
    ] = 12,
) -> None:
    """Run any scenario file and write its time series, metrics and figure.
    \f
    Parameters
    ----------
    scenario : str
        Scenario file (TOML) or shipped name.
    controller : list of str, optional
        Controllers to run (default the scenario's compare list).
    out : Path
        Output directory.
    sets : list of str, optional
        Dotted overrides ``key=value`` (values in the fields' units).
    fmt : {"parquet", "csv"}
        Time-series format.
    figure : bool
        Draw the figure.
    draws : int
        Seeded draws for intervals and verdicts (0: the nominal run only, else >= 2).
    """
    from auvtrack.scenarios.loader import load_scenario

    if draws == 1 or draws < 0:
        _fail(f"--draws: must be 0 or >= 2 (got {draws})")

    if fmt not in ("parquet", "csv"):
        _fail(f"--format: must be parquet or csv (got {fmt!r})")
    _check_out(out)
    sc = load_scenario(scenario, sets)
    for c in controller or []:
        if c not in sc.controllers:
            _unknown_name("--controller", "controller", c, sc.controllers)
    from auvtrack.sim.limits import check_memory

    check_memory(sc.simulation, len(controller or sc.compare), what="auvtrack run")  # before sampling anything
    _check_draw_budget([sc], draws, controller)
    from auvtrack.experiments import experiment_summary, run_experiment
    from auvtrack.io import atomic_write_text, output_path

    # every output path is checked to stay inside --out before anything is simulated or written
    _run_targets(sc.name, controller or sc.compare, out, fmt)
    summary_file, figure_file = output_path(out, f"{sc.name}_summary.json"), output_path(out, f"{sc.name}.png")
    if sc.stability_gate == "report":  # the scenario exists to show an instability: run it, but say so
        typer.echo(f"note: {sc.name} runs with stability_gate = 'report' (see `auvtrack certify`)", err=True)
    outcome = run_experiment(sc, list(controller) if controller else None, n_draws=draws)
    written = _write_runs(outcome, out, fmt)
    summary = experiment_summary(outcome)
    atomic_write_text(summary_file, json.dumps(summary, indent=2))
    if figure:
        from auvtrack.plots.experiments import plot_experiment

        written.append(_save_figure(plot_experiment(outcome), figure_file))
    console = _console()
    from auvtrack.cli_tables import results_table, verdict_table

    console.print(results_table([outcome]))
    if outcome.draws is not None and outcome.draws.pairs:
        console.print(verdict_table([outcome]))
    for p in written:
        console.print(f"wrote {p}")


@_command()
def certify(
    scenario: Annotated[str, typer.Argument(help="Scenario whose controllers to certify.")] = "paper/comprehensive",
    controller: Annotated[
        list[str] | None, typer.Option("--controller", "-c", help="Controller families (default: all compared).")
    ] = None,
    json_out: Annotated[bool, typer.Option("--json", help="Print JSON instead of the text.")] = False,
    ms_max: Annotated[float, typer.Option("--ms-max", help="Robustness target: largest sensitivity peak.")] = 2.0,
    speed: Annotated[float | None, typer.Option("--speed", help="Cruise speed U0 [m/s] (default: scenario).")] = None,
    continuous: Annotated[
        bool, typer.Option("--continuous", help="Also the continuous-time certificates (Routh, vertices, LMI).")
    ] = False,
    heave: Annotated[
        bool | None, typer.Option("--heave/--no-heave", help="--continuous: depth cascade with heave (default off).")
    ] = None,
    tf: Annotated[
        float | None, typer.Option("--tf", help="--continuous: derivative filter of the model [s] (default 0).")
    ] = None,
) -> None:
    """Certify every controller on the simulated plant: discrete-time stability and margins of each loop.

    The gate (auvtrack.control.gate) is the same for every family: the sampled closed loop with heave, derivative
    filters, zero-order hold and actuator lags; FAPID at every vertex of its gain box, FLC by its local
    linearisation (and its slope box as evidence), DFFL by its linearisation. Exit code 0 if every controller is
    stable, 1 if one is not, 2 for bad input.

    \f
    Parameters
    ----------
    scenario : str
        Scenario file or shipped name whose controllers are certified.
    controller : list of str, optional
        Controllers (default the compared ones).
    json_out : bool
        Print JSON instead of the text.
    ms_max : float
        Robustness target: largest sensitivity peak Ms [-].
    speed : float, optional
        Cruise speed U0 [m/s] (default the largest reference speed of the scenario).
    continuous : bool
        Also the continuous-time certificates (Routh, vertices, LMI).
    heave : bool, optional
        With ``continuous``: the depth cascade with heave (default False).
    tf : float, optional
        With ``continuous``: derivative filter time constant of the model [s] (default 0).
    """
    import math

    # every option must take effect: refuse values that are invalid or would be silently replaced or ignored
    if speed is not None and not (math.isfinite(speed) and speed > 0):
        _fail(f"--speed: must be a cruise speed > 0 m/s (got {speed!r})")
    if not (math.isfinite(ms_max) and ms_max > 1):  # |S| = 1 at high frequency: Ms >= 1 for every loop
        _fail(f"--ms-max: must be a finite sensitivity peak > 1 (got {ms_max!r})")
    for name, value in (("--tf", tf), ("--heave/--no-heave", heave)):
        if value is not None and not continuous:
            _fail(f"{name}: applies only to the continuous-time certificates; add --continuous (got {value!r})")
    if tf is not None and not (math.isfinite(tf) and tf >= 0):
        _fail(f"--tf: must be a time constant >= 0 s (got {tf!r})")

    from auvtrack.control.gate import gate
    from auvtrack.scenarios.loader import load_scenario
    from auvtrack.sim.build import cruise_speed, sample_references
    from auvtrack.sim.limits import check_memory

    sc = load_scenario(scenario)
    if heave is not None and "depth" not in sc.loops:  # --heave shapes only the depth cascade's certificate
        _fail(f"--heave/--no-heave: {sc.name} runs no depth loop, so it cannot take effect (got {heave!r})")
    heave, tf = bool(heave), tf or 0.0
    check_memory(sc.simulation, 1, record=False, what="auvtrack certify")  # before sampling the references
    names = list(controller) if controller else list(sc.compare)
    for name in names:
        if name not in sc.controllers:
            _unknown_name("--controller", "controller", name, sc.controllers)
    cruise = speed if speed is not None else cruise_speed(sample_references(sc.reference, sc.simulation))
    reports, extra = {}, {}
    for name in names:
        reports[name] = gate(
            sc.autopilot(name), sc.vehicle.nominal(), sc.actuators, sample_time=sc.simulation.sample_time,
            speed=cruise, ms_max=ms_max,
        )  # fmt: skip
        if continuous:
            from auvtrack.control.certification import certify_autopilot

            try:
                extra[name] = certify_autopilot(
                    sc.autopilot(name), sc.vehicle.nominal(), speed=cruise, heave=heave, tf=tf
                )
            except ConfigError as exc:  # no PID-type loop (DFFL, FLC): say so, the gate above still applies
                extra[name] = str(exc)
    if json_out:
        out = {"scenario": sc.name, "speed": cruise, "controllers": {}}
        for name, rep in reports.items():
            entry = rep.to_dict()
            if name in extra:
                entry["continuous"] = extra[name] if isinstance(extra[name], str) else extra[name].to_dict()
            out["controllers"][name] = entry
        typer.echo(json.dumps(out, indent=2))
    else:
        for name, rep in reports.items():
            verdict = "PASSED" if rep.passed else ("stable, margin target missed" if rep.stable else "UNSTABLE")
            typer.echo(f"{name} in {sc.name} ({verdict}):")
            typer.echo("  " + rep.summary())
            if name in extra:
                typer.echo(extra[name] if isinstance(extra[name], str) else extra[name].format_text())
    if not all(rep.stable for rep in reports.values()):
        raise typer.Exit(1)


@_command()
def tune(
    write: Annotated[bool, typer.Option("--write", help="Rewrite the tuned section of the shipped library.")] = False,
    family: Annotated[
        list[str] | None, typer.Option("--family", help="PID, FLC and/or FAPID (default all three).")
    ] = None,
    vehicle: Annotated[str, typer.Option("--vehicle", help="paper (default) or remus100.")] = "paper",
    replicates: Annotated[
        int | None,
        typer.Option(
            "--replicates",
            help="Tune every stage R times with independent seeds (default 5 with any "
            "of these options; replicate 0 is the shipped seed) and print the spread of their costs.",
        ),
    ] = None,
    budget: Annotated[
        int | None, typer.Option("--budget", help="Admissible candidates per stage (default the protocol's 96).")
    ] = None,
    out: Annotated[
        Path | None, typer.Option("--out", help="Stage directory, resumed if it exists (default tune/<vehicle>).")
    ] = None,
    dask_local: Annotated[
        int | None, typer.Option("--dask-local", help="Run the stages on a loopback Dask cluster of N workers.")
    ] = None,
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="Run the stages on the Dask scheduler at tcp://HOST:PORT.")
    ] = None,
) -> None:
    """Re-run the fair tuning protocol of the PID, FLC and FAPID families (see auvtrack.tuning).

    Every stage is tuned R times (default 5) at the suite's budget into a resumable stage directory (see
    auvtrack.tuning_replicates); the spread of the replicates' costs and the parameters at a range edge are printed.
    \f
    Parameters
    ----------
    write : bool
        Rewrite the tuned section of the shipped controller library.
    family : list of str, optional
        Families to tune: PID, FLC and/or FAPID (default all three).
    vehicle : str
        Whose controllers to tune: ``paper`` or ``remus100``.
    replicates : int, optional
        Replicates per stage (>= 1).
    budget : int, optional
        Admissible candidates per stage (>= 1).
    out : Path, optional
        Stage directory of the replicated tuning.
    dask_local : int, optional
        Worker processes of a loopback Dask cluster.
    scheduler : str, optional
        Address of a Dask scheduler.
    """
    from auvtrack import tuning

    if vehicle not in tuning.SUITES:
        _fail(f"--vehicle: must be one of {', '.join(tuning.SUITES)} (got {vehicle!r})")
    suite = tuning.SUITES[vehicle]
    families = list(family) if family else list(tuning.FAMILIES)
    for f in families:
        if f not in tuning.FAMILIES:
            _fail(f"--family: must be one of {', '.join(tuning.FAMILIES)} (got {f!r})")
    if write and sorted(families) != sorted(tuning.FAMILIES):
        _fail(f"--write: rewrites the whole tuned section (PID, FLC and FAPID): drop --family (got {families})")
    from auvtrack import tuning_replicates as tr

    checks = (("--replicates", replicates, 1), ("--budget", budget, 1), ("--dask-local", dask_local, 1))
    for name, value, least in checks:
        if value is not None and value < least:
            _fail(f"{name}: must be >= {least} (got {value})")
    if scheduler is not None and dask_local is not None:
        _fail("--scheduler: give either --scheduler or --dask-local, not both")
    out = out if out is not None else Path("tune") / vehicle
    _check_out(out)
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    n_rep = tr.REPLICATES if replicates is None else replicates
    with _progress(
        _console(), TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
        TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
    ) as progress:  # fmt: skip
        bars: dict[str, int] = {}  # rich task ids
        each = suite.budget if budget is None else budget

        def on_stage(stage, n_done: int, n_total: int) -> None:
            if stage is None:  # the plan: reused stages count as done, without skewing the ETA
                bars["stages"] = progress.add_task("stages", total=n_total, completed=n_done)
                if dask_local is None and scheduler is None:  # candidates are counted in this process only
                    bars["cand"] = progress.add_task("admissible candidates", total=(n_total - n_done) * each)
            else:
                progress.advance(bars["stages"])

        result = tr.tune_replicates(
            out, replicates=n_rep, budget=each, families=families, vehicle=vehicle, scheduler=scheduler,
            dask_local=dask_local, on_stage=on_stage,
            on_candidates=lambda n: progress.advance(bars["cand"], n) if "cand" in bars else None,
        )  # fmt: skip
    typer.echo(tr.format_spread(result.spread(), tr.range_edges(result.records.values(), vehicle)))
    typer.echo(f"{len(result.computed)} stages tuned, {len(result.reused)} reused, in {out}/")
    if write:
        path = _library_path(suite)
        tuning.write_tuned(tr.tune_results(result.records.values()), path, suite.baseline, budget=each,
                           replicates=n_rep)  # fmt: skip
        tr.write_record(result.records.values(), tr.record_path(vehicle))
        typer.echo(f"wrote {path} (replicate k >= 1 of a family as <family>_r<k>) and {tr.record_path(vehicle)}")


def _library_path(suite) -> Path:
    """The shipped controller library file a tuning suite's ``--write`` rewrites."""
    from importlib import resources

    return Path(str(resources.files("auvtrack.scenarios").joinpath(*suite.library)))


@_command(name="export-c")
def export_c(
    scenario: Annotated[str, typer.Argument(help="Scenario file or shipped name.")],
    controller: Annotated[str, typer.Option("--controller", "-c", help="Controller of the scenario to export.")],
    out: Annotated[Path, typer.Option("--out", help="Output directory (written atomically).")],
    loops: Annotated[str | None, typer.Option("--loops", help="Comma-separated loops (default: all active).")] = None,
    float32: Annotated[bool, typer.Option("--float32", help="float arithmetic instead of double.")] = False,
    fuzzy_path: Annotated[
        str,
        typer.Option(
            "--fuzzy-path",
            help="Fuzzy inference path: scenario (each loop's spec, as `auvtrack run` evaluates it; default), "
            "table or exact (every exported fuzzy loop).",
        ),
    ] = "scenario",
    prefix: Annotated[str | None, typer.Option("--prefix", help="C prefix (default <scenario>_<controller>).")] = None,
) -> None:
    """Write a scenario's controllers as self-contained C99, with a README and a measured footprint.
    \f
    Parameters
    ----------
    scenario : str
        Scenario file or shipped name.
    controller : str
        Controller family of the scenario (PID, FAPID, FLC, ...).
    out : Path
        Output directory.
    loops : str, optional
        Comma-separated loops to export (speed, depth, pitch, heading).
    float32 : bool
        Generate float arithmetic.
    fuzzy_path : {"scenario", "table", "exact"}
        Inference path of the exported fuzzy loops: each loop's spec (``scenario``), or one for all of them.
    prefix : str, optional
        C prefix of the public names and files.
    """
    from auvtrack.export.writer import export_to_dir, format_footprint

    names = [n.strip() for n in loops.split(",")] if loops is not None else None
    report = export_to_dir(scenario, controller, out, names, float32=float32, fuzzy_path=fuzzy_path, prefix=prefix)
    for line in format_footprint(report):
        typer.echo(line)
    typer.echo(f"wrote {out}/ ({', '.join(report['files'])})")


def _mount_campaign() -> None:
    from auvtrack.cli_campaign import campaign_command

    _command(name="campaign")(campaign_command)


_mount_campaign()


def _mount_fmu() -> None:
    from auvtrack.cli_fmu import export_fmu

    _command(name="export-fmu")(export_fmu)


_mount_fmu()


@_command(name="list")
def list_scenarios() -> None:
    """List the scenarios and campaigns shipped with the package."""
    import shutil
    import textwrap

    from auvtrack.campaign.spec import load_campaign, shipped_campaigns
    from auvtrack.scenarios.loader import load_scenario, shipped_scenarios

    sections = {
        "scenarios (auvtrack run NAME)": [(n, load_scenario(n).description) for n in shipped_scenarios()],
        "campaigns (auvtrack campaign NAME)": [(n, load_campaign(n).description) for n in shipped_campaigns()],
    }
    width = shutil.get_terminal_size((100, 24)).columns
    name_width = max(len(n) for rows in sections.values() for n, _ in rows) + 4  # indent, name, gap
    for title, rows in sections.items():
        typer.echo(title)
        for name, text in rows:
            if width - name_width >= 30:  # the description wraps in its own column, between words
                lines = textwrap.wrap(text, width - name_width - 1) or [""]
                typer.echo(f"  {name:{name_width - 2}s}{lines[0]}")
                for line in lines[1:]:
                    typer.echo(" " * name_width + line)
            else:  # too narrow for two columns: the name, then its description indented below
                typer.echo(f"  {name}")
                for line in textwrap.wrap(text, max(width - 4, 20)):
                    typer.echo(f"    {line}")
        typer.echo("")


@_command()
def sensitivity(
    only: Annotated[list[str] | None, typer.Option("--only", help="Only these experiments (repeatable).")] = None,
    draws: Annotated[int, typer.Option("--draws", help="Seeded draws per comparison (>= 2).")] = 12,
    out: Annotated[Path, typer.Option("--out", help="Output directory.")] = Path("out/sensitivity"),
    json_file: Annotated[Path | None, typer.Option("--json", help="Also write the JSON report here.")] = None,
    gate: Annotated[bool, typer.Option("--gate/--no-gate", help="Re-run the stability gate on variants.")] = True,
) -> None:
    """How robust is each verdict to the choices the paper leaves open (see auvtrack.sensitivity)?
    \f
    Parameters
    ----------
    only : list of str, optional
        Experiments (default all six).
    draws : int
        Seeded draws per comparison (>= 2).
    out : Path
        Output directory.
    json_file : Path, optional
        Also write the JSON report here.
    gate : bool
        Re-run the stability gate on the variants.
    """
    from auvtrack.scenarios.loader import PAPER_EXPERIMENTS

    names = list(only) if only else list(PAPER_EXPERIMENTS)
    for n in names:
        if n not in PAPER_EXPERIMENTS:
            _unknown_name("--only", "experiment", n, PAPER_EXPERIMENTS)
    if draws < 2:
        _fail(f"--draws: must be >= 2 (got {draws})")
    _check_outputs(out, json_file)
    from auvtrack.scenarios.loader import load_scenario

    _check_draw_budget([load_scenario(f"paper/{n}") for n in names], draws)
    from rich.progress import BarColumn, TextColumn, TimeElapsedColumn

    from auvtrack import sensitivity as sens
    from auvtrack.io import atomic_write_text

    console = _console()
    with _progress(
        console, TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(),
    ) as progress:  # fmt: skip
        task = progress.add_task("compiling / simulating", total=None)

        def step(done: int, total: int, label: str) -> None:
            progress.update(task, completed=done, total=total, description=label)

        report = sens.sensitivity(names, n_draws=draws, gate=gate, progress=step)
        progress.update(task, description="writing results")
        text = json.dumps(report.to_dict(), indent=2)
        atomic_write_text(out / "sensitivity.json", text)
        if json_file is not None:
            atomic_write_text(json_file, text)
        figure = _save_figure(sens.plot_sensitivity(report), out / "sensitivity.png")
        from auvtrack import report_html

        html = report_html.sensitivity_report(json.loads(text), figures=[figure], colours=sens.COLOURS,
                                              command=_command_line())  # fmt: skip
        report_html.write_report(out / report_html.REPORT_NAME, html)
        progress.update(task, description="done")
    from auvtrack.cli_tables import print_sensitivity

    print_sensitivity(console, report, draws)
    console.print(f"{report.elapsed:.1f} s; results in {out}/ (sensitivity.json, sensitivity.png, report.html)")


def main() -> None:
    """Console-script entry point: run the app, turning a user's mistake into one line and exit code 2."""
    from auvtrack.cli_usage import click_exceptions, flags_shown_as_flags, usage_error_line

    exceptions = click_exceptions()
    argv = sys.argv[1:]
    try:
        command = typer.main.get_command(app)
        flags_shown_as_flags(command)
        code = command.main(args=argv, prog_name="auvtrack", standalone_mode=False)
        sys.exit(code if isinstance(code, int) else 0)
    except exceptions.NoArgsIsHelpError as exc:  # `auvtrack` alone: the help text, as click prints it
        exc.show()
        sys.exit(exc.exit_code)
    except exceptions.UsageError as exc:
        typer.echo(f"error: {usage_error_line(exc, argv)}", err=True)
        sys.exit(2)
    except typer.Abort:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except ConfigError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(2)
    except KeyboardInterrupt:
        typer.echo("interrupted (finished files are complete; nothing is half-written)", err=True)
        sys.exit(130)
    except OSError as exc:  # e.g. --out names a file, or the disk is full
        typer.echo(f"error: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), err=True)
        sys.exit(1)


if __name__ == "__main__":
    main()
