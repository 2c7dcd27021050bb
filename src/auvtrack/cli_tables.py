"""The rich tables the ``auvtrack`` commands print: results beside the paper's, and the paired verdicts."""

from __future__ import annotations

from auvtrack.experiments import UNITS


def results_table(outcomes):
    """The results table, with only the columns that what was run can fill (``outcomes``: ExperimentOutcome list).

    The paper's columns (its normalised RMSE and time constants) appear only for scenarios that carry the paper's
    numbers; our nRMSE (the paper's sum-to-one normalisation, meaningful only beside the paper's) with them; tau
    only for the speed and depth experiments; the draws' interval only when there were draws.
    """
    from rich.table import Table

    def tau_key(sc) -> str:
        return "tau_effective" if sc.paper_tau_kind == "effective" else "tau63"

    paper = any(o.scenario.paper_nrmse or o.scenario.paper_tau for o in outcomes)
    with_tau = any(row.get(tau_key(o.scenario)) is not None for o in outcomes for row in o.table.values())
    with_draws = any(o.draws is not None for o in outcomes)
    with_note = any(row.get("diverged") for o in outcomes for row in o.table.values())

    def cells(o, name: str, row) -> dict[str, str]:
        sc = o.scenario
        unit = UNITS.get(sc.metric, "m")
        tau, paper_tau = row.get(tau_key(sc)), sc.paper_tau.get(name)
        tau_kind = "eff" if tau_key(sc) == "tau_effective" else "tau63"
        nrmse = row.get("nrmse")
        return {
            "RMSE": f"{row['rmse']:.4g} {unit}",
            "mean [95% CI] over draws": interval_text(o, name),
            "nRMSE": f"{nrmse:.3f}" if sc.paper_nrmse and nrmse is not None and nrmse == nrmse else "-",
            "paper nRMSE": f"{sc.paper_nrmse[name]:.3f}" if name in sc.paper_nrmse else "-",
            "tau [s]": f"{tau:.2f} ({tau_kind})" if tau is not None else "-",
            "paper tau [s]": f"{paper_tau:.2f}" if paper_tau is not None else "-",
            "note": "DIVERGED" if row.get("diverged") else "",
        }

    shown = {
        "RMSE": True, "mean [95% CI] over draws": with_draws, "nRMSE": paper, "paper nRMSE": paper,
        "tau [s]": with_tau, "paper tau [s]": paper and with_tau, "note": with_note,
    }  # fmt: skip
    title = (
        "ours beside the paper (normalized RMSE is sum-to-one over the controllers of an experiment)"
        if paper
        else "results (RMSE of each scenario's tracked error)"
    )
    pooled = sorted({f"{n} ({len(v)})" for o in outcomes if o.draws is not None
                     for n, v in o.draws.replicate_values.items() if len(v) > 1})  # fmt: skip
    caption = f"tuning replicates pooled on every draw: {', '.join(pooled)}" if pooled else None
    table = Table(title=title, caption=caption)
    table.add_column("experiment" if paper else "scenario")
    table.add_column("controller")
    for col, on in shown.items():
        if on:
            table.add_column(col, justify="left" if col == "note" else "right")
    for o in outcomes:
        sc = o.scenario
        for i, (name, row) in enumerate(o.table.items()):
            values = cells(o, name, row)
            label = (f"{sc.name} ({sc.paper_section})" if sc.paper_section else sc.name) if i == 0 else ""
            table.add_row(label, name, *(values[col] for col, on in shown.items() if on))
        table.add_section()
    return table


def interval_text(outcome, name: str) -> str:
    """``"mean [lo, hi]"`` of controller ``name`` over the outcome's draws, or ``"-"`` without draws.

    Parameters
    ----------
    outcome : auvtrack.experiments.ExperimentOutcome
        The experiment.
    name : str
        The controller.
    """
    if outcome.draws is None or name not in outcome.draws.intervals:
        return "-"
    m, lo, hi = outcome.draws.intervals[name]
    return f"{m:.4g} [{lo:.4g}, {hi:.4g}]"


def verdict_table(outcomes):
    """The paired verdicts over the seeded draws of each outcome (experiments without draws are skipped).

    Parameters
    ----------
    outcomes : list of auvtrack.experiments.ExperimentOutcome
        The experiments.
    """
    from rich.table import Table

    from auvtrack.verdicts import DEFAULT_MARGIN, MARGINS, margin_label

    others = [margin_label(m) for m in MARGINS if m != DEFAULT_MARGIN]
    table = Table(
        title="paired verdicts over the seeded draws and tuning replicates (95 % bootstrap interval of mean "
        f"RMSE_A - RMSE_B; verdict at the {margin_label(DEFAULT_MARGIN)} margin, and at the others)"
    )
    for col in ("experiment", "A", "B", "mean A - B", "95% CI", "verdict", *(f"at {m}" for m in others)):
        table.add_column(col, justify="right" if col in ("mean A - B", "95% CI") else "left")
    for o in outcomes:
        if o.draws is None:
            continue
        for i, p in enumerate(o.draws.pairs):
            at = [p.by_margin[m] if p.by_margin.get(m) != p.verdict else "same" for m in others]
            table.add_row(
                f"{o.scenario.name} (n={len(o.draws.values[p.a])})" if i == 0 else "", p.a, p.b,
                f"{p.mean_difference:+.4g}", f"[{p.ci95[0]:+.3g}, {p.ci95[1]:+.3g}]", p.verdict, *at,
            )  # fmt: skip
        table.add_section()
    return table


def print_sensitivity(console, report, draws: int) -> None:
    """The verdict of every pair under each open choice (:mod:`auvtrack.sensitivity`), its counts and its key.

    Parameters
    ----------
    console : rich.console.Console
        Where to print (widened to the table if the terminal is narrower, so cells wrap rather than truncate).
    report : auvtrack.sensitivity.SensitivityReport
        The report.
    draws : int
        Seeded draws per comparison (for the title).
    """
    from rich.table import Table

    short = {"survives": "ok", "flips": "[red]FLIP[/]", "weakens": "[yellow]weak[/]", "appears": "[cyan]new[/]"}
    short.update({"diverged": "[bold]DIV[/]", "unstable": "[magenta]UNST[/]", "invalid": "ERR", "n/a": "-"})
    cols = report.columns()
    table = Table(title=f"verdict under each open choice ({draws} draws; ok = same verdict as the baseline)")
    for col in ("experiment", "pair", "baseline verdict", *cols):
        table.add_column(col, justify="left" if col in ("experiment", "pair", "baseline verdict") else "center")
    refused = {e.experiment: set(e.refused) for e in report.experiments}
    previous = None
    for row in report.table():
        if previous is not None and row["experiment"] != previous:
            table.add_section()
        starred = refused[row["experiment"]] & set(row["pair"].split(" vs "))
        table.add_row(
            row["experiment"] if row["experiment"] != previous else "", row["pair"],
            row["baseline"] + (" *" if starred else ""), *(short.get(row[c], row[c]) for c in cols),
        )  # fmt: skip
        previous = row["experiment"]
    from rich.measure import Measurement

    # wide enough for every column (a narrower terminal wraps lines rather than truncating the cells)
    console.width = max(console.width, Measurement.get(console, console.options.update_width(1000), table).maximum)
    console.print(table)
    counts = ", ".join(f"{k} {v}" for k, v in report.summary_counts().items())
    console.print(f"outcomes: {counts}")
    console.print("ok survives, FLIP flips, weak weakens, new appears, DIV diverged, UNST unstable (gate), ERR invalid")
    if any(refused.values()):
        gated = "; ".join(f"{k}: {', '.join(sorted(v))}" for k, v in refused.items() if v)
        console.print(f"* a controller of the pair already fails the stability gate in the baseline ({gated})")
