"""The report of ``auvtrack campaign report``: statistics, paired differences, worst runs, figures, the spec."""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from markupsafe import Markup

from auvtrack._version import __version__
from auvtrack.report_html.cells import command_row, hash_span, json_text, number, text
from auvtrack.report_html.render import figures_section, page, render, table
from auvtrack.verdicts import DEFAULT_MARGIN, margin_delta, verdict

__all__ = ["campaign_captions", "campaign_report", "campaign_verdict"]

_WORST = re.compile(r"worst_(?P<controller>.+)_run(?P<run>\d+)")


def campaign_captions(figures: Sequence[str | Path], metrics: Sequence[str] = ()) -> dict[str, str]:
    """What each figure of a campaign directory shows (file stem -> caption), from its file name's pattern.

    Parameters
    ----------
    figures : sequence of path
        ``distributions.png`` and ``worst_<controller>_run<i>.png`` (others get no caption here).
    metrics : sequence of str
        The campaign's metrics (named in the distributions caption).

    Returns
    -------
    dict
        Stem -> caption.
    """
    out = {}
    for p in figures:
        stem = Path(p).stem
        m = _WORST.fullmatch(stem)
        if stem == "distributions":
            named = f" ({', '.join(metrics)})" if metrics else ""
            out[stem] = (
                f"Distribution of each metric{named} over the runs that did not fail, one box per controller "
                "(median and quartiles; whiskers to 1.5 times the interquartile range, points beyond them)."
            )
        elif m:
            first = f" by {metrics[0]}" if metrics else ""
            out[stem] = (
                f"Run {m['run']}, a worst run of {m['controller']}{first}, re-simulated from its recorded "
                "parameters with every controller on that run's draw: the tracked signals and actuators over time."
            )
    return out


def campaign_verdict(
    ci_low: float | None,
    ci_high: float | None,
    mean_a: float | None,
    mean_b: float | None,
    *,
    a: str = "A",
    b: str = "B",
    margin: float = DEFAULT_MARGIN,
) -> str:
    """The verdict of a campaign's paired difference A - B: the one definition of :mod:`auvtrack.verdicts`.

    The same margin and wording as ``reproduce``: ``"equivalent"`` when the 95 % interval lies within ``margin``
    (1 %) of the pair's mean, ``"<a> better"`` / ``"<b> better"`` when it lies beyond the margin on one side,
    ``"not distinguishable"`` otherwise.

    Parameters
    ----------
    ci_low, ci_high : float
        The 95 % bootstrap interval of the mean of metric_A - metric_B (metric's unit; None or NaN: not finite).
    mean_a, mean_b : float
        Each controller's mean of the metric over its runs that did not fail (metric's unit): the margin is relative
        to their mean, as in ``reproduce``.
    a, b : str
        Names of A and B in the verdict.
    margin : float
        Relative practical margin [-].

    Returns
    -------
    str
        ``"<a> better"``, ``"<b> better"``, ``"equivalent"``, ``"not distinguishable"``, or ``"not
        distinguishable (no finite pairs)"`` when the interval is not finite.
    """

    def finite(x: float | None) -> float:
        return math.nan if x is None else float(x)

    lo, hi = finite(ci_low), finite(ci_high)
    return verdict(a, b, lo, hi, margin_delta(finite(mean_a), finite(mean_b), margin))


def _pair_means(summary: Mapping[str, Any], row: Mapping[str, Any]) -> tuple[float | None, float | None]:
    """Each controller's mean of the pair's metric (None if the summary does not have it)."""
    ctrls = summary.get("controllers", {})
    return tuple(ctrls.get(row[k], {}).get("metrics", {}).get(row["metric"], {}).get("mean") for k in ("a", "b"))


def campaign_report(
    summary: Mapping[str, Any],
    *,
    campaign: Mapping[str, Any],
    figures: Sequence[str | Path] = (),
    command: str | None = None,
) -> str:
    """The report of ``auvtrack campaign report``: statistics, paired differences, worst runs, figures, the spec.

    Parameters
    ----------
    summary : mapping
        The campaign summary as written to ``summary.json`` (:func:`auvtrack.campaign.report.summarize` plus
        ``complete``, ``spec_hash`` and ``worst``).
    campaign : mapping
        The campaign specification (JSON-ready: name, scenario, controllers, runs, seed, overrides, vary).
    figures : sequence of path
        Figure files to embed.
    command : str, optional
        The command line.

    Returns
    -------
    str
        The HTML document.
    """
    s = summary
    name = campaign.get("name", "campaign")
    prov = [
        ("auvtrack version", text(__version__)),
        ("campaign spec hash (SHA-256)", hash_span(number(s, "spec_hash", fmt=""))),
        ("campaign", text(f"{name}: {campaign.get('scenario')}, seed {campaign.get('seed')}")),
        ("runs per controller", number(s, "runs", fmt="d")),
        ("complete", number(s, "complete", fmt="") if "complete" in s else "-"),
    ]
    prov += command_row(command)
    rows, classes = [], []
    stat_keys = ("mean", "std", "p5", "p25", "p50", "p75", "p95", "max")
    for ci, (ctrl, c) in enumerate(s["controllers"].items()):
        for j, m in enumerate(c["metrics"]):
            rate = (
                Markup(
                    f"{number(s, 'controllers', ctrl, 'failure_rate', fmt='.2%')} "
                    f"({number(s, 'controllers', ctrl, 'failed', fmt='d')})"
                )
                if j == 0
                else ""
            )
            rows.append(
                [
                    text(ctrl) if j == 0 else "",
                    text(m),
                    *(number(s, "controllers", ctrl, "metrics", m, k) for k in stat_keys),
                    rate,
                ]
            )
            classes.append("group" if j == 0 and ci > 0 else "")
    stats = table(
        ["controller", "metric", *stat_keys, "failure rate (failed)"],
        rows,
        numeric=set(range(2, 11)),
        row_classes=classes,
        table_id="statistics",
        caption="Statistics over the runs that did not fail (failed runs count in the failure rate).",
    )
    prow = []
    for k, r in enumerate(s["paired"]):
        prow.append(
            [
                text(r["a"]),
                text(r["b"]),
                text(r["metric"]),
                number(s, "paired", k, "pairs", fmt="d"),
                number(s, "paired", k, "mean_diff", fmt="+.4g"),
                Markup(
                    f"[{number(s, 'paired', k, 'ci_low', fmt='+.4g')}, {number(s, 'paired', k, 'ci_high', fmt='+.4g')}]"
                ),
                text(campaign_verdict(r["ci_low"], r["ci_high"], *_pair_means(s, r), a=r["a"], b=r["b"])),
            ]
        )
    paired = table(
        ["A", "B", "metric", "pairs", "mean A - B", "95 % CI", "verdict"],
        prow,
        numeric={3, 4, 5},
        table_id="paired",
        caption="Paired differences A - B on the same runs (common random numbers; "
        "percentile bootstrap 95 % interval of the mean). Verdict as in reproduce: equivalent within 1 % of the "
        "pair's mean, better when the interval lies beyond it.",
    )
    wrow = [
        [
            text(w["controller"]),
            number(s, "worst", k, "run", fmt="d"),
            text(w["metric"]),
            number(s, "worst", k, "recorded"),
            number(s, "worst", k, "resimulated"),
            Markup('<span class="bad">yes</span>') if w.get("diverged") else "no",
        ]
        for k, w in enumerate(s.get("worst", []))
    ]
    worst = (
        table(
            ["controller", "run", "metric", "recorded", "re-simulated", "diverged"],
            wrow,
            numeric={1, 3, 4},
            table_id="worst",
            caption="Worst runs of each controller, re-simulated from their recorded parameters with recording on.",
        )
        if wrow
        else Markup('<p class="muted">No worst runs were re-simulated (figures off).</p>')
    )
    spec = [
        Markup(
            "<p>Fixed overrides of the base scenario and the distributions every run is drawn from "
            "(run i of every controller sees the same draw).</p>"
        )
    ]
    overrides = campaign.get("overrides") or {}
    if overrides:
        spec.append(
            table(
                ["field", "value"],
                [[Markup(f"<code>{text(k)}</code>"), text(json.dumps(v, default=str))] for k, v in overrides.items()],
                caption="overrides",
            )
        )
    vrows = []
    for group, fields in (campaign.get("vary") or {}).items():
        for k, v in (fields or {}).items():
            vrows.append([text(group), Markup(f"<code>{text(k)}</code>"), text(json.dumps(v, default=str))])
    if vrows:
        spec.append(table(["group", "field", "distribution"], vrows, caption="varied"))
    spec.append(render("details.html.j2", label="full campaign specification", body=json_text(campaign)))
    sections = [
        ("statistics", "Statistics by controller", stats),
        ("paired", "Paired differences", paired),
        ("worst-runs", "Worst runs", worst),
        (
            "figures-section",
            "Figures",
            figures_section(
                [Path(p) for p in figures],
                campaign_captions(figures, list(campaign.get("metrics") or [])),
                "Figures were not drawn.",
            ),
        ),
        ("choices", "Campaign specification", Markup("").join(spec)),
    ]
    return page(f"auvtrack campaign: {name}", prov, sections)
