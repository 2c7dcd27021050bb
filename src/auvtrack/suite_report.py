"""The suite-level view of the paper's experiments: IQM, probability of improvement and performance profiles.

:mod:`auvtrack.suite_stats` computes the statistics of Agarwal et al. (NeurIPS 2021) over a matrix of normalised
scores; this module builds that matrix from the experiments' draws (every tuning replicate on every draw is one
run of a task) and gives the JSON block ``summary["suite"]`` of ``auvtrack reproduce`` and its figure.

The controllers are those that ran on every experiment (DFFL has no depth law, so it is left out of the suite and
compared experiment by experiment); the reference is the tuned PID (score 1 = its mean RMSE on the task).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from auvtrack.suite_stats import iqm_intervals, normalised_scores, performance_profile, probability_of_improvement

__all__ = ["REFERENCE", "suite_markdown", "suite_scores", "suite_summary"]

REFERENCE = "PID"


def suite_scores(outcomes: Sequence[Any], reference: str = REFERENCE) -> dict[str, Any]:
    """Normalised scores ``{controller: (runs, tasks)}`` of the controllers that ran on every experiment.

    Parameters
    ----------
    outcomes : sequence of ExperimentOutcome
        Experiments run with draws.
    reference : str
        The baseline whose mean RMSE on each task is score 1.

    Returns
    -------
    dict
        :func:`auvtrack.suite_stats.normalised_scores` of the common controllers (runs: replicates x draws).
    """
    drawn = [o.draws for o in outcomes if o.draws is not None]
    common = [c for c in drawn[0].replicate_values if all(c in d.replicate_values for d in drawn)]
    rmse = {c: {d.scenario: d.replicate_values[c].ravel() for d in drawn} for c in common}
    return normalised_scores(rmse, reference)


def suite_summary(outcomes: Sequence[Any], *, seed: int = 0, reference: str = REFERENCE) -> dict[str, Any] | None:
    """The suite block of the JSON summary (None when fewer than two experiments have draws or no reference).

    Parameters
    ----------
    outcomes : sequence of ExperimentOutcome
        Experiments run with draws.
    seed : int
        Seed of the bootstraps.
    reference : str
        The baseline (score 1).

    Returns
    -------
    dict or None
        ``tasks``, ``reference``, ``controllers``, ``iqm`` (controller -> [iqm, low, high]),
        ``probability_of_improvement`` ("X vs Y" -> [P(X > Y), low, high]) and ``profiles`` (controller ->
        {"taus", "fraction", "low", "high"}), all scores [-].
    """
    drawn = [o for o in outcomes if o.draws is not None]
    if len(drawn) < 2 or any(reference not in o.draws.replicate_values for o in drawn):
        return None
    scores = suite_scores(drawn, reference)
    iqm = iqm_intervals(scores, seed=seed)
    poi = probability_of_improvement(scores, seed=seed)
    profiles = {c: performance_profile(s, seed=seed) for c, s in scores.items()}
    return {
        "tasks": [o.scenario.name for o in drawn],
        "reference": reference,
        "controllers": list(scores),
        "score": "mean RMSE of the reference on the task / RMSE of the run (higher is better; diverged: 0)",
        "iqm": {c: list(v) for c, v in iqm.items()},
        "probability_of_improvement": {f"{x} vs {y}": list(v) for (x, y), v in poi.items()},
        "profiles": {
            c: {k: getattr(p, k).tolist() for k in ("taus", "fraction", "low", "high")} for c, p in profiles.items()
        },
    }


def suite_markdown(suite: dict[str, Any]) -> str:
    """The suite's IQM and the probability that each family improves on the tuned PID, as a Markdown table.

    Parameters
    ----------
    suite : dict
        :func:`suite_summary`'s block.
    """
    ref = suite["reference"]
    lines = [f"| controller | IQM of normalised score [95% CI] | P(controller > {ref}) [95% CI] |", "|---|---|---|"]
    for c in suite["controllers"]:
        m, lo, hi = suite["iqm"][c]
        p = suite["probability_of_improvement"].get(f"{c} vs {ref}")
        cell = f"{p[0]:.3f} [{p[1]:.3f}, {p[2]:.3f}]" if p else "-"
        lines.append(f"| {c} | {m:.3f} [{lo:.3f}, {hi:.3f}] | {cell} |")
    return "\n".join(lines)
