"""Summaries, paired bootstrap comparisons and figures of a finished (or partial) campaign.

Statistics of a metric are over the runs whose metrics exist (``failed`` rows, diverged or invalid, are counted
in the failure rate instead, since their metrics stop at the divergence or do not exist); the failure rate also
counts the runs of every other kind of :mod:`auvtrack.failures` (the ``failure`` column). The comparison of two
controllers A and B is paired: on every run index where neither failed, ``d_i = metric_A(i) - metric_B(i)`` (same
sampled vehicle and sea, common random numbers), and the 95 % confidence interval of the mean of ``d`` is the
percentile bootstrap over runs, with its own seed derived from the campaign seed, the pair and the metric (repeatable).
"""

from __future__ import annotations

import json
import math
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack.campaign.runner import (
    CHUNK_DIR,
    RESULTS,
    CampaignPlan,
    build_specs,
    chunk_path,
    finished_chunks,
    plan_from_directory,
    primary_metric,
)
from auvtrack.campaign.spec import NOISE_SEED
from auvtrack.errors import ConfigError
from auvtrack.failures import count_failures
from auvtrack.io import atomic_write_text, output_path
from auvtrack.report_html import REPORT_NAME, campaign_report, campaign_verdict, write_report
from auvtrack.stats import bootstrap_paired_difference

PERCENTILES = (5, 25, 50, 75, 95)


def _read_results(path: Path, plan: CampaignPlan) -> Any:
    """``results.parquet`` after checking it is readable, made by this campaign and complete."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    fix = "delete it: running the campaign again into this directory re-assembles it from the chunks"
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, ValueError, OSError) as exc:
        if isinstance(exc, PermissionError):
            raise
        raise ConfigError(str(path), None, f"not a readable Parquet file (damaged: {exc}); {fix}") from None
    made_by = (table.schema.metadata or {}).get(b"auvtrack.spec_hash", b"").decode(errors="replace")
    if made_by != plan.spec_hash:
        raise ConfigError(str(path), None, f"was not assembled from this campaign (spec hash {made_by[:12] or 'none'} "
                          f"!= {plan.spec_hash[:12]}); {fix}")  # fmt: skip
    df = table.to_pandas()
    c = plan.campaign
    if len(df) != c.runs * len(c.controllers) or df.duplicated(["run", "controller"]).any():
        raise ConfigError(str(path), None, f"holds {len(df)} rows, not one per run and controller "
                          f"({c.runs} x {len(c.controllers)}); {fix}")  # fmt: skip
    return df


def load_results(directory: str | Path, plan: CampaignPlan | None = None) -> Any:
    """The campaign table of ``directory``: ``results.parquet``, or the finished chunks of an unfinished campaign.

    ``df.attrs["complete"]`` tells which. Every file read is checked against the campaign of the directory's
    manifest (``plan``, read from it when not given): a damaged or foreign file is a :class:`ConfigError` naming it.

    Parameters
    ----------
    directory : str or Path
        The campaign directory.
    plan : CampaignPlan, optional
        The campaign the files must belong to; read from the directory's manifest if not given.

    Returns
    -------
    pandas.DataFrame
        One row per run and controller, ``attrs["complete"]`` set.
    """
    import pandas as pd

    from auvtrack.campaign.runner import read_chunk

    directory = Path(directory)
    plan = plan if plan is not None else plan_from_directory(directory)
    if (directory / RESULTS).is_file():
        df = _read_results(directory / RESULTS, plan)
        df.attrs["complete"] = True
        return df
    done = sorted(finished_chunks(directory))
    if not (directory / CHUNK_DIR).is_dir() or not done:
        raise ConfigError("directory", str(directory), "holds no campaign results (no results.parquet or chunks)")
    df = pd.concat([read_chunk(chunk_path(directory, k), plan, k) for k in done], ignore_index=True)
    df.attrs["complete"] = False
    return df


def _pair_seed(seed: int, a: str, b: str, metric: str) -> np.random.SeedSequence:
    return np.random.SeedSequence(seed, spawn_key=(zlib.crc32(f"{a}|{b}|{metric}".encode()),))


def summarize(
    df: Any, controllers: Sequence[str], metrics: Sequence[str], *, seed: int = 0, n_boot: int = 2000
) -> dict[str, Any]:
    """Per-controller statistics and paired differences of a campaign table.

    Parameters
    ----------
    df : pandas.DataFrame
        Campaign table (:func:`load_results`).
    controllers : sequence of str
        Controllers to summarise, in the order of the pairs.
    metrics : sequence of str
        Metric columns (each in its own unit: m, rad, ...).
    seed : int
        Seed of the paired bootstrap.
    n_boot : int
        Number of bootstrap resamples.

    Returns
    -------
    dict
        ``{"runs": int, "controllers": {name: {"runs", "failed", "diverged", "failure_rate", "failures",
        "metrics": {metric: {"mean", "std", "p5", "p25", "p50", "p75", "p95", "max"}}}}, "paired": [{"a", "b",
        "metric", "pairs", "mean_diff", "ci_low", "ci_high"}]}`` where ``mean_diff`` is the mean of ``a - b``
        (negative: ``a`` has the smaller metric, i.e. tracks better for an error metric). ``failed`` counts the
        runs that failed in any way of :mod:`auvtrack.failures` or were invalid, ``failure_rate`` is ``failed /
        runs``, and ``failures`` gives ``failed``, the runs of each kind and ``invalid``. Statistics use the runs
        whose metrics exist (neither diverged nor invalid, module doc): a run that lost its path or oscillated
        keeps its (large) metrics there.
    """
    out: dict[str, Any] = {"runs": int(df["run"].nunique()), "controllers": {}, "paired": []}
    wide: dict[str, Any] = {}
    for name in controllers:
        rows = df[df["controller"] == name].set_index("run").sort_index()
        ok = rows[~rows["failed"]]
        stats: dict[str, Any] = {}
        for m in metrics:
            v = ok[m].to_numpy(dtype=float)
            v = v[np.isfinite(v)]
            if v.size:
                pct = np.percentile(v, PERCENTILES)
                stats[m] = {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else 0.0,
                            **{f"p{p}": float(x) for p, x in zip(PERCENTILES, pct, strict=True)},
                            "max": float(v.max())}  # fmt: skip
            else:
                stats[m] = dict.fromkeys(["mean", "std", *(f"p{p}" for p in PERCENTILES), "max"], math.nan)
        n = len(rows)
        failures = _failure_counts(rows)
        out["controllers"][name] = {
            "runs": n,
            "failed": failures["failed"],
            "diverged": int(rows["diverged"].sum()),
            "failure_rate": failures["failed"] / n if n else math.nan,
            "failures": failures,
            "metrics": stats,
        }
        wide[name] = rows[metrics].where(~rows["failed"])  # failed runs drop out of the pairs
    for i, a in enumerate(controllers):
        for b in controllers[i + 1 :]:
            joined = wide[a].add_suffix("_a").join(wide[b].add_suffix("_b"), how="inner")
            for m in metrics:
                va, vb = joined[f"{m}_a"].to_numpy(float), joined[f"{m}_b"].to_numpy(float)
                pairs = int(np.sum(np.isfinite(va - vb)))
                mean, lo, hi = bootstrap_paired_difference(va, vb, n_boot=n_boot, seed=_pair_seed(seed, a, b, m))
                out["paired"].append(
                    {"a": a, "b": b, "metric": m, "pairs": pairs, "mean_diff": mean, "ci_low": lo, "ci_high": hi}
                )
    return out


def _failure_counts(rows: Any) -> dict[str, int]:
    """Runs that failed in any way (:mod:`auvtrack.failures`, or an invalid draw), and per kind and ``invalid``.

    A table written before the ``failure`` column existed counts its divergences only.
    """
    kinds = rows["failure"] if "failure" in rows else np.where(rows["diverged"], "divergence", "")
    counts = count_failures(kinds)
    invalid = rows["invalid"].to_numpy(bool)
    counts["failed"] += int(np.sum(invalid))  # an invalid draw has no failure kind (it was never simulated)
    counts["invalid"] = int(np.sum(invalid))
    return counts


def print_summary(summary: dict[str, Any], console: Any = None, title: str = "campaign") -> None:
    """Print a summary from :func:`summarize` as rich tables.

    Parameters
    ----------
    summary : dict
        The result of :func:`summarize`.
    console : rich.console.Console, optional
        Where to print; a new console if not given.
    title : str
        Title of the first table.
    """
    from rich.console import Console
    from rich.table import Table

    console = console or Console()
    ctrls = summary["controllers"]
    metrics = list(next(iter(ctrls.values()))["metrics"]) if ctrls else []
    t = Table(title=f"{title}: {summary['runs']} runs per controller (statistics over runs that did not fail)")
    for col in ("controller", "metric", "mean", "std", "p5", "p50", "p95", "max", "failure rate"):
        t.add_column(col, justify="left" if col in ("controller", "metric") else "right")
    for name, c in ctrls.items():
        for j, m in enumerate(metrics):
            s = c["metrics"][m]
            rate = f"{100 * c['failure_rate']:.2f}% ({c['failed']})" if j == 0 else ""
            t.add_row(name if j == 0 else "", m, *(f"{s[k]:.4g}" for k in ("mean", "std", "p5", "p50", "p95", "max")),
                      rate)  # fmt: skip
        t.add_section()
    console.print(t)
    p = Table(title="paired differences A - B on the same runs (bootstrap 95% CI of the mean; 1% margin)")
    for col in ("A", "B", "metric", "pairs", "mean A - B", "95% CI", "verdict"):
        p.add_column(col, justify="left" if col in ("A", "B", "metric", "verdict") else "right")
    for r in summary["paired"]:
        lo, hi = r["ci_low"], r["ci_high"]
        means = (summary["controllers"][r[k]]["metrics"][r["metric"]]["mean"] for k in ("a", "b"))
        verdict = campaign_verdict(lo, hi, *means, a=r["a"], b=r["b"])  # reproduce's margin and wording
        p.add_row(r["a"], r["b"], r["metric"], str(r["pairs"]), f"{r['mean_diff']:.4g}", f"[{lo:.4g}, {hi:.4g}]",
                  verdict)  # fmt: skip
    console.print(p)


# ------------------------------------------------------------------ figures
def plot_distributions(df: Any, controllers: Sequence[str], metrics: Sequence[str]):
    """Box plots of each metric by controller over the runs that did not fail (one panel per metric).

    Parameters
    ----------
    df : pandas.DataFrame
        Campaign table (:func:`load_results`).
    controllers : sequence of str
        Controllers, one box per controller.
    metrics : sequence of str
        Metric columns, one panel each.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    n = len(metrics)
    fig = Figure(figsize=(max(4.0, 1.3 * len(controllers)) * min(n, 3), 3.6 * math.ceil(n / 3)), layout="constrained")
    axes = fig.subplots(math.ceil(n / 3), min(n, 3), squeeze=False).ravel()
    for ax, m in zip(axes, metrics, strict=False):
        data = []
        for name in controllers:
            v = df.loc[(df["controller"] == name) & ~df["failed"], m].to_numpy(float)
            data.append(v[np.isfinite(v)])
        ax.boxplot(data, tick_labels=list(controllers), showfliers=True)
        ax.set_title(m)
        ax.grid(alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig


def worst_runs(df: Any, controller: str, metric: str, k: int = 1) -> Any:
    """The ``k`` worst rows of ``controller``: diverged runs first, then the largest ``metric`` (invalid skipped).

    Parameters
    ----------
    df : pandas.DataFrame
        Campaign table (:func:`load_results`).
    controller : str
        Controller whose rows are ranked.
    metric : str
        Metric column ranked (larger is worse).
    k : int
        Number of rows.

    Returns
    -------
    pandas.DataFrame
        At most ``k`` rows, worst first.
    """
    rows = df[(df["controller"] == controller) & ~df["invalid"]].copy()
    rows["_rank"] = np.where(rows["diverged"], np.inf, rows[metric].to_numpy(float))
    rows["_rank"] = rows["_rank"].fillna(np.inf)
    return rows.sort_values(["_rank", "run"], ascending=[False, True]).head(k).drop(columns="_rank")


def parameters_of(row: Any, df_columns: Sequence[str]) -> dict[str, float]:
    """The sampled parameters recorded in a results row (columns ``vehicle.*``, ``initial.*``, ...).

    Parameters
    ----------
    row : pandas.Series
        One row of the campaign table.
    df_columns : sequence of str
        The table's columns.

    Returns
    -------
    dict
        ``{column: value}``: vehicle entries are scale factors [-], the others in their columns' SI units.
    """
    prefixes = ("vehicle.", "initial.", "waves.", "current.", "scenario.")
    return {c: float(row[c]) for c in df_columns if c.startswith(prefixes) or c == NOISE_SEED}


def resimulate(plan: CampaignPlan, params: dict[str, float]) -> list[Any]:
    """Re-run one sampled parameter set for every controller with recording on: a list of Results.

    Parameters
    ----------
    plan : CampaignPlan
        The campaign.
    params : dict
        Sampled parameters of the run (:func:`parameters_of`).

    Returns
    -------
    list of Result
        One per controller of the campaign, in its order.
    """
    from auvtrack.sim.runner import run_batch_specs

    return run_batch_specs(build_specs(plan, params), plan.scenario.simulation, record=True)


def plot_run(results: Sequence[Any], title: str = ""):
    """Trajectories of one run under each controller: path in the x-y plane, depth, surge speed, heading error.

    Parameters
    ----------
    results : sequence of Result
        The run under each controller (:func:`resimulate`); the first supplies the reference.
    title : str
        Figure title (none if empty).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    from auvtrack.figures import columns_of, decimate_path, decimate_series

    fig = Figure(figsize=(11, 7), layout="constrained")
    (a1, a2), (a3, a4) = fig.subplots(2, 2)
    n = columns_of(fig)  # long records are decimated to the pixel columns, extrema kept (auvtrack.figures)
    ref = results[0]
    a1.plot(*decimate_path([ref["x_ref"], ref["y_ref"]], n), "k--", lw=1, label="reference")
    a2.plot(*decimate_series(ref.time, ref["z_ref"], n), "k--", lw=1, label="reference")
    a3.plot(*decimate_series(ref.time, ref["u_ref"], n), "k--", lw=1, label="reference")
    for r in results:
        tag = f"{r.label}{' (diverged)' if r.diverged else ''}"
        a1.plot(*decimate_path([r["x"], r["y"]], n), lw=1.2, label=tag)
        a2.plot(*decimate_series(r.time, r["z"], n), lw=1.2, label=tag)
        a3.plot(*decimate_series(r.time, r["u"], n), lw=1.2, label=tag)
        a4.plot(*decimate_series(r.time, np.degrees(r["e_heading"]), n), lw=1.2, label=tag)
    a1.set(xlabel="x [m]", ylabel="y [m]", title="path")
    a2.set(xlabel="t [s]", ylabel="z [m] (down)", title="depth")
    a2.invert_yaxis()
    a3.set(xlabel="t [s]", ylabel="u [m/s]", title="surge speed")
    a4.set(xlabel="t [s]", ylabel="heading error [deg]", title="heading error")
    for ax in (a1, a2, a3, a4):
        ax.grid(alpha=0.3)
    a1.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def report(
    directory: str | Path,
    *,
    console: Any = None,
    figures: bool = True,
    figure_workers: int | None = 0,
    command: str | None = None,
) -> dict[str, Any]:
    """Summarize a campaign directory, print it, and draw its figures (PNG) into the directory.

    Writes ``summary.json``, ``report.html`` (:func:`auvtrack.report_html.campaign_report`: the tables, the figures
    and the campaign's specification in one self-contained page), ``distributions.png`` (box plots of the
    campaign's metrics) and, per controller, its ``campaign.worst_cases`` worst runs re-simulated from their
    recorded parameters with recording on (``worst_<controller>_run<i>.png``, every controller on that run).
    Returns ``{"summary", "figures", "worst"}`` where ``worst`` lists, per re-simulated run, the recorded and the
    re-simulated metric.

    Parameters
    ----------
    directory : str or Path
        The campaign directory.
    console : rich.console.Console, optional
        Where to print; a new console if not given.
    figures : bool
        Draw and write the figures (and re-simulate the worst runs).
    figure_workers : int, optional
        Worker processes that write the figures while the next worst run is re-simulated
        (:class:`auvtrack.figures.FigureWriter`); 0 writes them here; None uses every CPU (``auvtrack campaign
        report`` does): a script that asks for workers must guard its entry point (``if __name__ ==
        "__main__":``), as for any multiprocessing, since workers import the script's main module.
    command : str, optional
        The command line, shown in ``report.html``.
    """
    from rich.console import Console

    console = console or Console()
    directory = Path(directory)
    plan = plan_from_directory(directory)
    c = plan.campaign
    # controller names become file names: check every output path stays inside the directory before writing any
    for name in c.controllers:
        output_path(directory, f"worst_{name}_run0.png", field=f"controllers ({name!r})")
    summary_file, box_file = output_path(directory, "summary.json"), output_path(directory, "distributions.png")
    html_file = output_path(directory, REPORT_NAME)
    df = load_results(directory, plan)
    metrics = list(c.metrics) or [primary_metric(plan)]
    summary = summarize(df, c.controllers, metrics, seed=c.seed, n_boot=c.bootstrap)
    summary["complete"] = bool(df.attrs.get("complete", False))
    summary["spec_hash"] = plan.spec_hash
    if not summary["complete"]:
        console.print(f"[yellow]campaign incomplete: {len(finished_chunks(directory))} of {c.n_chunks} chunks[/]")
    print_summary(summary, console, title=c.name)
    written: list[Path] = []
    worst: list[dict[str, Any]] = []
    if figures:
        from auvtrack.figures import FigureWriter

        with FigureWriter(figure_workers, expected=1 + len(c.controllers) * c.worst_cases) as writer:
            writer.submit(plot_distributions(df, c.controllers, metrics), box_file)
            m0 = metrics[0]
            for name in c.controllers:
                for _, row in worst_runs(df, name, m0, c.worst_cases).iterrows():
                    run = int(row["run"])
                    results = resimulate(plan, parameters_of(row, df.columns))
                    mine = results[c.controllers.index(name)]
                    again = float(mine.summary.get(m0, math.nan))
                    worst.append({"controller": name, "run": run, "metric": m0, "recorded": float(row[m0]),
                                  "resimulated": again, "diverged": bool(row["diverged"])})  # fmt: skip
                    fig = plot_run(results, title=f"{c.name}: worst run of {name} by {m0} (run {run})")
                    writer.submit(fig, output_path(directory, f"worst_{name}_run{run}.png"))
            written = writer.wait()
    summary["worst"] = worst
    atomic_write_text(summary_file, json.dumps(summary, indent=1, default=str))
    # the page shows the numbers as written to summary.json (read back: NaN and numpy types as the file has them)
    written_summary = json.loads(summary_file.read_text())
    write_report(html_file, campaign_report(written_summary, campaign=c.model_dump(mode="json"), figures=written,
                                            command=command))  # fmt: skip
    for p in [*written, html_file]:
        console.print(f"wrote {p}")
    return {"summary": summary, "figures": written, "worst": worst}
