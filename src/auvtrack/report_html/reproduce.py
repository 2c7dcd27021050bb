"""The report of ``auvtrack reproduce``: our numbers beside the paper's, intervals, verdicts, figures, choices."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from markupsafe import Markup

from auvtrack.report_html.cells import command_row, hash_span, json_text, number, text
from auvtrack.report_html.render import figures_section, page, render, table

__all__ = ["FIGURE_CAPTIONS", "PANELS", "reproduce_report"]


# what an experiment's figure shows, by the experiment's metric (after the scenario's description the caller gives)
PANELS = {
    "speed": "every controller's surge speed against the reference steps, the speed error and the thrust over time",
    "depth": "every controller's depth (down) against the reference steps, the pitch and the depth error over time",
    "cross_track": "every controller's path in the horizontal plane against the reference and the cross-track error",
    "position": "every controller's path in the horizontal plane against the reference and the tracking error",
    "heading": "every controller's track and heading against the reference over time",
}
_PANELS_3D = "every controller's 3-D trajectory (depth down), y against x, depth against time and the tracking error"

# captions of the reproduce figures that belong to no single experiment (file stem -> caption)
FIGURE_CAPTIONS = {
    "pareto": "Tracking error against actuator use, one panel per experiment with draws: each controller's mean RMSE "
    "over the seeded draws with its 95 % interval (vertical bar) against its mean actuator activity (full-scale "
    "swings per second). Lower left is better on both counts.",
    "membership_functions": "Membership functions of the fuzzy gain scheduler (the paper's Fig. 3): the terms of "
    "the error e, its rate ec and the gain correction, membership degree against each variable's universe.",
    "control_surfaces": "Control surfaces of the three Table 1 rule bases: the gain corrections dKp, dKi and dKd "
    "as functions of the error e and its rate ec (filled contours, exact inference).",
    "surge_time_constant": "Surge time constant tau_d = (m11 + Kd) / (d11 + Kp) of the paper's vehicle over the "
    "speed-loop gains Kp and Kd (the paper's Fig. 9), with labelled contours in seconds.",
    "performance_profiles": "Performance profiles over the experiments (Agarwal et al., NeurIPS 2021): the fraction "
    "of runs (tuning replicates x draws, all experiments) whose normalised score (the tuned PID's mean RMSE on the "
    "experiment over the run's RMSE) exceeds tau, with a 95 % stratified-bootstrap band. Further right is better.",
}


def reproduce_report(
    summary: Mapping[str, Any],
    *,
    figures: Sequence[str | Path] = (),
    scenarios: Mapping[str, Any] | None = None,
    command: str | None = None,
    captions: Mapping[str, str] | None = None,
) -> str:
    """The report of ``auvtrack reproduce``: results beside the paper, intervals, verdicts, figures, choices.

    Parameters
    ----------
    summary : mapping
        The JSON summary as written to ``summary.json`` (:func:`auvtrack.experiments.summary_json`).
    figures : sequence of path
        Figure files to embed, in order.
    scenarios : mapping, optional
        Experiment name -> resolved scenario (JSON-ready dict) that made its runs.
    command : str, optional
        The command line that made the runs.
    captions : mapping, optional
        Figure file stem -> caption.

    Returns
    -------
    str
        The HTML document.
    """
    s = summary
    exps = s["experiments"]
    config = s.get("config") or {}
    prov = [("auvtrack version", number(s, "version", fmt=""))]
    if config:
        prov.append(("configuration hash (SHA-256)", hash_span(number(s, "config", "hash", fmt=""))))
    prov += command_row(command)
    drawn = [e for e in exps if e.get("draws")]
    if drawn:
        d0 = drawn[0]["draws"]
        prov.append(
            (
                "seeded draws",
                Markup(
                    f"{number(s, 'experiments', exps.index(drawn[0]), 'draws', 'n_draws', fmt='d')}"
                    f" per experiment, seed {number(s, 'experiments', exps.index(drawn[0]), 'draws', 'seed', fmt='d')}"
                    + ("" if all(e["draws"]["n_draws"] == d0["n_draws"] for e in drawn) else " (first experiment)")
                ),
            )
        )

    head = [
        "experiment",
        "controller",
        "RMSE (nominal run)",
        "mean [95 % CI] over the draws",
        "nRMSE (ours)",
        "nRMSE (paper)",
        "tau (ours) [s]",
        "tau (paper) [s]",
    ]
    rows, classes = [], []
    for i, e in enumerate(exps):
        unit = e["unit"]  # the summary carries it (auvtrack.experiments.UNITS)
        tau_key = "tau_effective" if e.get("paper_tau_kind") == "effective" else "tau63"
        for j, (name, row) in enumerate(e["controllers"].items()):
            dr = (e.get("draws") or {}).get("controllers", {})
            interval = "-"
            if name in dr:
                interval = Markup(
                    f"{number(s, 'experiments', i, 'draws', 'controllers', name, 'mean')} "
                    f"[{number(s, 'experiments', i, 'draws', 'controllers', name, 'ci95', 0)}, "
                    f"{number(s, 'experiments', i, 'draws', 'controllers', name, 'ci95', 1)}]"
                )
            tau = "-"
            if row.get(tau_key) is not None:
                kind = "eff" if tau_key == "tau_effective" else "tau63"
                tau = number(s, "experiments", i, "controllers", name, tau_key, fmt=".2f")
                tau += Markup(f' <span class="muted">({kind})</span>')
            diverged = Markup(' <span class="bad">(diverged)</span>') if row.get("diverged") else ""
            rows.append(
                [
                    text(f"{e['name']} ({e['section']}), {unit}") if j == 0 else "",
                    text(name) + diverged,
                    number(s, "experiments", i, "controllers", name, "rmse"),
                    interval,
                    number(s, "experiments", i, "controllers", name, "nrmse", fmt=".3f"),
                    number(s, "experiments", i, "paper", name, fmt=".3f") if name in e.get("paper", {}) else "-",
                    tau,
                    number(s, "experiments", i, "paper_tau", name, fmt=".2f")
                    if name in e.get("paper_tau", {})
                    else "-",
                ]
            )
            classes.append("group" if j == 0 and i > 0 else "")
    results = table(
        head,
        rows,
        numeric={2, 3, 4, 5, 6, 7},
        row_classes=classes,
        table_id="results",
        caption="RMSE of the tracked error of the nominal run (the scenario as written) and its mean with "
        "a 95 % bootstrap interval over the seeded draws; nRMSE is the paper's sum-to-one normalisation "
        "over its three controllers (PIDpaper has none).",
    )

    vrows, vclasses = [], []
    for i, e in enumerate(exps):
        if not e.get("draws"):
            continue
        for k, p in enumerate(e["draws"]["pairs"]):
            base = ("experiments", i, "draws", "pairs", k)
            better = p["verdict"].endswith("better")
            vrows.append(
                [
                    text(f"{e['name']} (n={e['draws']['n_draws']})") if k == 0 else "",
                    text(p["a"]),
                    text(p["b"]),
                    number(s, *base, "mean_difference", fmt="+.4g"),
                    Markup(f"[{number(s, *base, 'ci95', 0, fmt='+.3g')}, {number(s, *base, 'ci95', 1, fmt='+.3g')}]"),
                    Markup(
                        f'<span class="{"verdict-better" if better else "verdict"}">'
                        f"{number(s, *base, 'verdict', fmt='')}</span>"
                    ),
                ]
            )
            vclasses.append("group" if k == 0 and vrows[:-1] else "")
    verdicts = (
        table(
            ["experiment", "A", "B", "mean A - B", "95 % CI", "verdict"],
            vrows,
            numeric={3, 4},
            row_classes=vclasses,
            table_id="verdicts",
            caption="Paired verdicts over the same draws: 95 % paired-bootstrap interval of the mean RMSE "
            "difference A - B, with a 1 % practical margin (a resolved difference below 1 % of the pair's "
            "mean RMSE is 'equivalent').",
        )
        if vrows
        else Markup('<p class="muted">No draws (--draws 0): no intervals and no verdicts.</p>')
    )

    suite = _suite_section(s)
    stress = _stress_section(s)
    choices = [
        Markup(
            "<p>Each experiment ran the shipped scenario below, unchanged; the draws vary only what the paper "
            "leaves to chance (wave phase, step times within +-2.5 s, initial offsets; "
            "<code>auvtrack.comparison</code>). The hash of each scenario is that of its resolved configuration "
            "(SHA-256 of its canonical JSON).</p>"
        )
    ]
    hashes = config.get("scenarios", {})
    for e in exps:
        label = f"paper/{e['name']}"
        h = ""
        if e["name"] in hashes:
            h = Markup(" — hash ") + hash_span(number(s, "config", "scenarios", e["name"], "hash", fmt=""))
        body = ""
        if scenarios and e["name"] in scenarios:
            body = render("details.html.j2", label="resolved scenario", body=json_text(scenarios[e["name"]]))
        choices.append(Markup(f"<h3>{text(label)}{h}</h3>{body}"))
    sections = [
        ("results", "Results beside the paper", results),
        ("verdicts", "Pairwise verdicts", verdicts),
        *([("suite", "Across the experiments", suite)] if suite else []),
        *([("stress", "Stress set (off design, reported apart)", stress)] if stress else []),
        (
            "figures-section",
            "Figures",
            figures_section(
                [Path(p) for p in figures],
                {**FIGURE_CAPTIONS, **_experiment_captions(exps, captions or {})},
                "Figures were not drawn (--no-figures).",
            ),
        ),
        ("choices", "Choices that made the runs", Markup("").join(choices)),
    ]
    intro = Markup(
        "<p>The paper's six experiments (Fan et al., Actuators 2025, 14, 470) reproduced by "
        "<code>auvtrack reproduce</code>: our numbers beside the paper's, with intervals and verdicts.</p>"
    )
    return page("auvtrack reproduce", prov, sections, intro)


def _suite_section(s: Mapping[str, Any]) -> Markup | None:
    """IQM and probability of improvement over the experiments (``summary["suite"]``), or None."""
    suite = s.get("suite")
    if not suite:
        return None
    ref = suite["reference"]
    rows = []
    for c in suite["controllers"]:
        poi = suite["probability_of_improvement"].get(f"{c} vs {ref}")
        rows.append([
            text(c),
            Markup(f"{number(s, 'suite', 'iqm', c, 0, fmt='.3f')} [{number(s, 'suite', 'iqm', c, 1, fmt='.3f')}, "
                   f"{number(s, 'suite', 'iqm', c, 2, fmt='.3f')}]"),
            Markup(f"{poi[0]:.3f} [{poi[1]:.3f}, {poi[2]:.3f}]") if poi else "-",
        ])  # fmt: skip
    return table(
        ["controller", "IQM of the normalised score [95 % CI]", f"P(controller beats {ref}) [95 % CI]"],
        rows,
        numeric={1, 2},
        table_id="suite",
        caption=f"Over the experiments {', '.join(suite['tasks'])}: score = {suite['score']}. IQM: interquartile "
        "mean over every run of every experiment; P: the probability that a run of the controller scores above a "
        "run of the reference on the same experiment, averaged over the experiments. Stratified bootstrap over "
        "the runs (tuning replicates x draws) of each experiment.",
    )


def _stress_section(s: Mapping[str, Any]) -> Markup | None:
    """Failure rate and RMSE ratio of every controller on the stress set (``summary["stress"]``), or None."""
    rows_in = s.get("stress")
    if not rows_in:
        return None
    rows, classes = [], []
    for i, r in enumerate(rows_in):
        first = i == 0 or rows_in[i - 1]["case"] != r["case"]
        bad = r["failure_rate"] > 0
        rows.append([
            text(r["case"]) if first else "",
            text(r["controller"]),
            number(s, "stress", i, "nominal", fmt=".4g"),
            number(s, "stress", i, "stressed", fmt=".4g"),
            number(s, "stress", i, "ratio", fmt=".3g"),
            Markup(f'<span class="{"bad" if bad else ""}">{100 * r["failure_rate"]:.1f} %</span> ({r["runs"]})'),
        ])  # fmt: skip
        classes.append("group" if first and i else "")
    return table(
        ["stress case", "controller", "nominal RMSE", "stressed RMSE", "ratio", "failure rate (runs)"],
        rows,
        numeric={2, 3, 4, 5},
        row_classes=classes,
        table_id="stress",
        caption="Each case is a test scenario with one thing changed (auvtrack.stress); no controller is retuned. "
        "RMSE: mean tracked error over the same seeded draws (every tuning replicate); ratio: stressed over "
        "nominal; failures: divergence, path lost, sustained oscillation or saturation (auvtrack.failures).",
    )


def _experiment_captions(experiments: Sequence[Mapping[str, Any]], given: Mapping[str, str]) -> dict[str, str]:
    """Captions of the experiments' figures: the caller's (the scenario's description) and what the panels show.

    ``given`` maps a file stem to the caller's caption; each experiment's is extended by :data:`PANELS` of its metric.
    """
    out = dict(given)
    for e in experiments:
        name = e["name"]
        panels = PANELS.get(e.get("metric", ""), _PANELS_3D)
        out[name] = f"{given[name].rstrip('. ')}: {panels}." if given.get(name) else f"{name}: {panels}."
    return out
