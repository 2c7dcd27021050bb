"""The paper's experiments end to end: run every compared controller, measure, and compare with the paper.

:func:`run_experiment` simulates all controllers of one scenario in a single batch and returns an
:class:`ExperimentOutcome`: the results, the tracked error of each run (the quantity whose RMSE the paper
normalises, chosen by the scenario's ``metric``), and a metrics table. :func:`summary_json` builds the JSON
summary of ``auvtrack reproduce``.

Tracked error by ``metric`` (all in SI units):

``speed``        u_ref - u [m/s]
``depth``        z_ref - z [m]
``heading``      wrap(psi_ref - psi) [rad]
``cross_track``  y - f(x) on the paper's graph paths y = f(x) (its lateral deviation); on the other paths the
                 distance to the nearest point, positive to starboard (the recorded ``cross_track`` signal) [m]
``position``     distance to the moving reference point [m]
``tracking_3d``  sqrt(cross_track^2 + (z - z_ref)^2): deviation from the 3-D path (z_ref the path's depth when
                 the guidance follows it) [m]
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvtrack import metrics
from auvtrack._version import __version__
from auvtrack.comparison import N_DRAWS, TEST_SEED, DrawComparison, compare_over_draws
from auvtrack.scenarios.loader import load_scenario, scenario_runs
from auvtrack.scenarios.schema import Scenario
from auvtrack.sim.result import Result
from auvtrack.sim.runner import run_batch_specs

log = logging.getLogger(__name__)

# the reference whose steps define the time constants, per metric
STEP_CHANNEL = {"speed": ("u", "u_ref"), "depth": ("z", "z_ref")}
UNITS = {"speed": "m/s", "heading": "rad"}  # of a tracked error (every other one is in metres): the one definition


def run_step_metrics(result: Result, metric: str, sample_time: float) -> dict[str, Any] | None:
    """:func:`auvtrack.metrics.step_metrics` of a run's set-point steps (speed or depth); None without a step.

    The run starts with a step from the initial state to the first set-point: that state is prepended at
    ``t = -sample_time`` so the first step counts too, at its true time t = 0.

    Parameters
    ----------
    result : Result
        A recorded run.
    metric : {"speed", "depth"}
        Which channel (the speed through the water, or z) and its reference.
    sample_time : float
        Spacing of the recorded samples [s].

    Returns
    -------
    dict or None
        The step metrics (per step and means), or None if the reference never steps during the run.
    """
    y_name, ref_name = STEP_CHANNEL[metric]
    t, y, ref = result.time, result[y_name], result[ref_name]
    if metric == "speed":  # the speed through the water, which the loop regulates (u over ground plus u_c)
        y = ref - result["e_speed"]
    ref_ext = np.concatenate([[y[0]], ref])
    if not np.any(np.abs(np.diff(ref_ext)) > 1e-9):  # e.g. a run shorter than its first step
        return None
    return metrics.step_metrics(np.concatenate([[t[0] - sample_time], t]), np.concatenate([[y[0]], y]), ref_ext)


def tracked_error(result: Result, scenario: Scenario) -> np.ndarray:
    """The error signal whose RMSE the experiment reports (see module doc).

    Parameters
    ----------
    result : Result
        The run.
    scenario : Scenario
        Its scenario (``scenario.metric`` picks the signal).

    Returns
    -------
    ndarray, shape (n_rec,)
        The error at the recorded samples, in m/s (speed), m (depth, path metrics) or rad (heading).
    """
    kind = scenario.metric
    if kind == "speed":
        return result["e_speed"]
    if kind == "depth":
        return result["e_depth"]
    if kind == "heading":
        return result["e_heading"]
    lateral = result["cross_track"]  # the kernel's: y - f(x) on the paper's graph paths, else to the nearest point
    if kind == "cross_track":
        return lateral
    if kind == "position":
        return np.hypot(result["x_ref"] - result["x"], result["y_ref"] - result["y"])
    return np.hypot(lateral, result["z_ref"] - result["z"])


@dataclass
class ExperimentOutcome:
    """Everything one experiment produced."""

    scenario: Scenario
    results: dict[str, Result]
    errors: dict[str, np.ndarray]
    table: dict[str, dict[str, Any]] = field(default_factory=dict)
    draws: DrawComparison | None = None

    def nrmse(self) -> dict[str, float]:
        """Sum-to-one normalised RMSE (paper-notes section 4) over the controllers the paper compares.

        Those are the keys of the scenario's ``paper_nrmse`` (all compared controllers if it has none), and only
        when all of them ran: a share over another set of controllers would stand beside the paper's as if it were
        the same quantity. ``PIDpaper`` (the paper's printed gains) is reported beside them but is not one of the
        three: the fair comparison uses the retuned PID.
        """
        names = list(self.scenario.paper_nrmse) or list(self.table)
        if not set(names) <= set(self.table):
            return {}
        rmses = {k: self.table[k]["rmse"] for k in names}
        if not any(v > 0 for v in rmses.values()):  # e.g. a run that ends before its first step: no shares
            return dict.fromkeys(names, float("nan"))
        return metrics.normalized_rmse(rmses)


def _run_metrics(result: Result, error: np.ndarray, scenario: Scenario) -> dict[str, Any]:
    t = result.time
    out: dict[str, Any] = {"diverged": result.diverged}
    finite = np.isfinite(error)
    out["rmse"] = float(metrics.rmse(error)) if finite.all() else float("nan")
    out["iae"] = float(metrics.iae(error, t)) if finite.all() else float("nan")
    steps = None
    if scenario.metric in STEP_CHANNEL and finite.all():
        steps = run_step_metrics(
            result, scenario.metric, scenario.simulation.sample_time * scenario.simulation.record_every
        )
    if steps is not None:
        out["tau63"] = steps["tau63_mean"]
        out["tau63_steps"] = steps["tau63"]
        out["tau_effective"] = steps["effective_time_constant_mean"]
        out["overshoot"] = steps["overshoot_max"]
        out["settling_time"] = steps["settling_time_mean"]
    # actuator use: the kernel's accumulators (one definition; campaigns report the same numbers): the integral of
    # |tau| as applied (zero-order hold, equal to metrics.control_effort of the recorded input), the fraction of
    # samples whose command was saturated, and the total variation of the applied input
    for name in ("tau_u", "tau_q", "tau_r"):
        for kind in ("effort", "saturated", "total_variation"):
            out[f"{kind}_{name}"] = result.summary[f"{kind}_{name}"]
    return out


def run_experiment(
    scenario: Scenario | str,
    controllers: list[str] | None = None,
    *,
    n_draws: int = N_DRAWS,
    seed: int = TEST_SEED,
) -> ExperimentOutcome:
    """Simulate every compared controller of ``scenario`` in one batch and measure them.

    The nominal run (the scenario as written) gives the trajectories, figures and the paper-format table; with
    ``n_draws >= 2`` the controllers are also compared over seeded draws (:mod:`auvtrack.comparison`).

    Parameters
    ----------
    scenario : Scenario or str
        The experiment, or the path / shipped name of its file.
    controllers : list of str, optional
        Compared controllers; default the scenario's.
    n_draws : int
        Number of seeded draws for the comparison (< 2: nominal run only).
    seed : int
        Seed of the draws.
    """
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    specs = scenario_runs(sc, controllers)
    log.info("%s: nominal run of %s", sc.name, ", ".join(s.label for s in specs))
    results = run_batch_specs(specs, sc.simulation)
    by_name = {r.label: r for r in results}
    errors = {name: tracked_error(r, sc) for name, r in by_name.items()}
    table = {name: _run_metrics(r, errors[name], sc) for name, r in by_name.items()}
    outcome = ExperimentOutcome(scenario=sc, results=by_name, errors=errors, table=table)
    for name, value in outcome.nrmse().items():
        table[name]["nrmse"] = value
    if n_draws >= 2:
        log.info("%s: %d seeded draws x %d controllers (seed %d)", sc.name, n_draws, len(by_name), seed)
        outcome.draws = compare_over_draws(sc, list(by_name), n_draws=n_draws, seed=seed)
    return outcome


def _clean(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple | np.ndarray):
        return [_clean(v) for v in x]
    if isinstance(x, np.floating | float):
        return None if not np.isfinite(x) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def experiment_summary(outcome: ExperimentOutcome) -> dict[str, Any]:
    """One experiment's entry of the JSON summary (see README, "JSON summary")."""
    sc = outcome.scenario
    controllers = {}
    for name, row in outcome.table.items():
        entry = {"rmse": row["rmse"], "nrmse": row.get("nrmse"), "tau63": row.get("tau63")}
        entry.update({k: v for k, v in row.items() if k not in entry})
        controllers[name] = entry
    return _clean(
        {
            "name": sc.name,
            "section": sc.paper_section,
            "metric": sc.metric,
            "unit": UNITS.get(sc.metric, "m"),
            "controllers": controllers,
            "paper": dict(sc.paper_nrmse),
            "paper_tau": dict(sc.paper_tau),
            "paper_tau_kind": sc.paper_tau_kind if sc.paper_tau else None,
            "draws": outcome.draws.to_dict() if outcome.draws is not None else None,
        }
    )


def scenario_hash(scenario: Scenario) -> str:
    """SHA-256 of a fully resolved scenario: the hex digest of its canonical JSON (sorted keys, no spaces).

    Parameters
    ----------
    scenario : Scenario
        The scenario (with its controller library, as it ran).

    Returns
    -------
    str
        Hex digest (64 characters); equal scenarios give equal hashes, any changed field another.
    """
    text = json.dumps(scenario.model_dump(mode="json"), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def config_summary(scenarios: list[Scenario], n_draws: int, seed: int) -> dict[str, Any]:
    """What determines the numbers of a set of experiments: each scenario's hash and one hash of them all.

    Parameters
    ----------
    scenarios : list of Scenario
        The experiments, in the order they ran.
    n_draws : int
        Seeded draws per experiment (0: none).
    seed : int
        Seed of the draws.

    Returns
    -------
    dict
        ``{"hash": str, "n_draws": int, "seed": int, "scenarios": {name: {"hash": str}}}``; ``hash`` covers the
        scenario hashes in order, ``n_draws``, ``seed`` and the package version.
    """
    per = {sc.name: {"hash": scenario_hash(sc)} for sc in scenarios}
    keyed = {"scenarios": [[k, v["hash"]] for k, v in per.items()], "n_draws": n_draws, "seed": seed,
             "version": __version__}  # fmt: skip
    digest = hashlib.sha256(json.dumps(keyed, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
    return {"hash": digest, "n_draws": n_draws, "seed": seed, "scenarios": per}


def summary_json(outcomes: list[ExperimentOutcome]) -> dict[str, Any]:
    """The whole JSON summary: ``{"version": ..., "config": ..., "experiments": [...]}``.

    ``config`` is :func:`config_summary` of the experiments (the hashes of what made the numbers).
    """
    drawn = [o.draws for o in outcomes if o.draws is not None]
    n_draws = len(next(iter(drawn[0].values.values()))) if drawn else 0
    seed = drawn[0].seed if drawn else TEST_SEED
    from auvtrack.suite_report import suite_summary

    out = {
        "version": __version__,
        "config": config_summary([o.scenario for o in outcomes], n_draws, seed),
        "experiments": [experiment_summary(o) for o in outcomes],
    }
    suite = suite_summary(outcomes, seed=seed)
    if suite is not None:
        out["suite"] = suite
    return out


def results_markdown(outcomes: list[ExperimentOutcome]) -> str:
    """The results of the paper's experiments beside the paper's as the README's markdown table.

    One row per experiment and controller: the nominal run's RMSE (the library's family, replicate 0 of a tuned
    one), the mean with its 95 % interval over the tuning replicates and the seeded draws, the sum-to-one nRMSE
    beside the paper's, and the time constant beside the paper's (speed: effective; depth: mean tau_63).

    Parameters
    ----------
    outcomes : list of ExperimentOutcome
        Experiments run with draws.

    Returns
    -------
    str
        The table, without a trailing newline.
    """
    lines = [
        "| experiment | controller | RMSE (nominal run) | mean [95 % CI] over replicates x draws | nRMSE (ours) | "
        "nRMSE (paper) | tau (ours) [s] | tau (paper) [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for o in outcomes:
        sc = o.scenario
        scale = sc.vehicle.added_mass_scale
        label = sc.name.replace("_", " ") + (f" x{scale:g}" if scale != 1.0 else "")
        tau_key = "tau_effective" if sc.paper_tau_kind == "effective" else "tau63"
        for i, (name, row) in enumerate(o.table.items()):
            m, lo, hi = o.draws.intervals[name] if o.draws is not None else (math.nan,) * 3
            nrmse, tau, paper_tau = row.get("nrmse"), row.get(tau_key), sc.paper_tau.get(name)
            cells = [
                f"{label} ({sc.paper_section}), {UNITS.get(sc.metric, 'm')}" if i == 0 else "",
                name,
                f"{row['rmse']:.4g}",
                f"{m:.4g} [{lo:.4g}, {hi:.4g}]",
                f"{nrmse:.3f}" if nrmse is not None else "-",
                f"{sc.paper_nrmse[name]:.3f}" if name in sc.paper_nrmse else "-",
                f"{tau:.2f}" if tau is not None and sc.metric in STEP_CHANNEL else "",
                f"{paper_tau:.2f}" if paper_tau is not None else "",
            ]
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


VERDICT_PAIRS = (("PID", "FAPID"), ("PID", "FLC"), ("FLC", "FAPID"), ("PID", "DFFL"), ("PIDpaper", "PID"))


def verdict_markdown(outcomes: list[ExperimentOutcome]) -> str:
    """The pairwise verdicts of the paper's experiments as the README's markdown table.

    One row per experiment, one column per pair of :data:`VERDICT_PAIRS` ("-" where the experiment does not run
    one of the two). Each cell is the verdict over the seeded draws and the tuning replicates with the mean paired
    difference (A - B), its size relative to the pair's mean RMSE, and the verdict at any other margin of
    :data:`auvtrack.verdicts.MARGINS` where it differs.

    Parameters
    ----------
    outcomes : list of ExperimentOutcome
        Experiments run with draws (:func:`run_experiment` with ``n_draws >= 2``).

    Returns
    -------
    str
        The table, without a trailing newline.
    """
    lines = [
        "| experiment | " + " | ".join(f"{a} vs {b}" for a, b in VERDICT_PAIRS) + " |",
        "|---" * (len(VERDICT_PAIRS) + 1) + "|",
    ]
    for o in outcomes:
        if o.draws is None:
            raise ValueError(f"{o.scenario.name} was run without draws: no verdicts")
        unit = UNITS.get(o.scenario.metric, "m")
        by_pair = {frozenset((p.a, p.b)): p for p in o.draws.pairs}
        cells = []
        for a, b in VERDICT_PAIRS:
            p = by_pair.get(frozenset((a, b)))
            if p is None:
                cells.append("-")
                continue
            diff = p.mean_difference if p.a == a else -p.mean_difference
            mean = 0.5 * (o.draws.intervals[a][0] + o.draws.intervals[b][0])
            moved = "".join(f"; at {m}: {v}" for m, v in p.by_margin.items() if v != p.verdict)
            cells.append(f"{p.verdict} ({diff:+.2g} {unit}, {100 * abs(diff) / mean:.1f} %{moved})")
        lines.append(f"| {o.scenario.name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
