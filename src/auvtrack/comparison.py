"""Verdicts with uncertainty: each experiment over seeded draws of what the paper leaves to chance.

A single run of an experiment decides nothing: the ranking of two controllers can hinge on the phase at which each
meets a wave, or on exactly when a set-point steps. :func:`compare_over_draws` runs every compared controller on
``n_draws`` seeded variations of a scenario (the same variations for every controller: paired, common random
numbers) in ONE batch through the compiled kernel, and reports each controller's mean RMSE with its 95 % interval
and, for every pair, the paired-bootstrap interval of the difference and a verdict.

What is drawn (:func:`draw_overrides`), independently per draw:

* the wave phase (surge phase uniform in [0, 360) deg, the sway phase keeps its offset from it), with the phase
  referenced to the window entry, so each controller of a draw meets the same wave;
* every break time of a ``steps`` or ``ramp`` reference profile after t = 0, shifted by ``U(-step_jitter,
  step_jitter)`` seconds (default 2.5 s, the shift that flipped the first version's depth ranking);
* the initial lateral offset ``y`` (``U(-offset, +offset)`` m around the scenario's value, default 1 m) and the
  initial heading (``U(-2, 2)`` deg) when the scenario follows a path, and the initial depth (``U(0, 0.5)`` m
  below the scenario's value) when it controls depth;
* the seed of the sensors' noise when sensors are on, and of the current when it varies (Gauss-Markov);
* the levels of a speed ``steps`` profile after the first (which is the trimmed start), each shifted by
  ``U(-LEVEL_JITTER, LEVEL_JITTER)`` m/s: the paper gives no levels, and a speed loop starting in trim responds
  to a shifted step time with the same error shifted in time, so without them its draws would all give one RMSE.

Verdict of a pair (A, B), from the 95 % paired-bootstrap interval [lo, hi] of mean(RMSE_A - RMSE_B) and a
practical margin ``delta = RELEVANCE * (mean RMSE_A + mean RMSE_B) / 2`` (1 %: differences smaller than that are
of no interest to anyone choosing a controller, however many draws resolve them): "A better" if hi < -delta,
"B better" if lo > delta, "equivalent" if -delta < lo and hi < delta, "not distinguishable" otherwise. This is the
one definition of :mod:`auvtrack.verdicts` (``RELEVANCE`` here is its default margin); every pair also
carries its verdict at the margins 0.5, 1 and 2 % (:func:`margin_sensitivity` lists the pairs whose verdict
changes with the margin).
The draws of the reported comparison use ``TEST_SEED``; tuning uses other draws (``auvtrack.tuning``), so no
verdict is reported on the draws a controller was tuned on.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvtrack.failures import count_failures, failure_kinds
from auvtrack.scenarios.loader import apply_overrides, scenario_from_dict
from auvtrack.scenarios.schema import Scenario
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.limits import check_draws
from auvtrack.sim.result import TRACKED_ERROR_KEY
from auvtrack.sim.runner import run_batch_specs
from auvtrack.verdicts import DEFAULT_MARGIN, hierarchical_bootstrap, pair_verdict, verdicts_by_margin

TEST_SEED = 20251016  # draws of the reported comparison (tuning uses auvtrack.tuning.TUNE_SEED)
N_DRAWS = 24
STEP_JITTER = 2.5  # s
OFFSET = 1.0  # m
LEVEL_JITTER = 0.1  # m/s, half-width of the speed set-point levels' jitter
N_BOOT = 2000
RELEVANCE = DEFAULT_MARGIN  # practical margin of a verdict, relative to the pair's mean RMSE (auvtrack.verdicts)
REPLICATE_SUFFIX = "_r"  # replicate k >= 1 of a tuned family F is the library family F_r<k> (replicate 0 is F)


def replicate_name(family: str, replicate: int) -> str:
    """Library name of replicate ``replicate`` of ``family``'s tuning: ``family`` for 0, else ``family_r<k>``.

    Parameters
    ----------
    family : str
        A tuned family (``PID``, ``FLC``, ``FAPID``).
    replicate : int
        Replicate index (>= 0; :mod:`auvtrack.tuning_replicates`).

    Returns
    -------
    str
    """
    return family if replicate == 0 else f"{family}{REPLICATE_SUFFIX}{replicate}"


def replicate_names(scenario: Scenario, family: str) -> list[str]:
    """The library families that are tuning replicates of ``family`` in ``scenario``: ``[F, F_r1, F_r2, ...]``.

    Parameters
    ----------
    scenario : Scenario
        Its controller library is searched.
    family : str
        A family of the library.

    Returns
    -------
    list of str
        ``[family]`` alone for a family that was not replicated (the paper's gains, DFFL, a user's).
    """
    names = [family]
    while replicate_name(family, len(names)) in scenario.controllers:
        names.append(replicate_name(family, len(names)))
    return names


def _jitter_profile(profile: Mapping[str, Any], rng: np.random.Generator, jitter: float) -> dict[str, Any] | None:
    if profile.get("kind") not in ("steps", "ramp") or len(profile.get("times", [])) < 2:
        return None
    times = list(profile["times"])
    shifted = [times[0]] + [t + rng.uniform(-jitter, jitter) for t in times[1:]]
    # keep them increasing (a jitter never reorders steps that are further apart than 2 jitters)
    for i in range(1, len(shifted)):
        shifted[i] = max(shifted[i], shifted[i - 1] + 1e-3)
    return {**profile, "times": shifted}


def draw_overrides(
    scenario: Scenario, rng: np.random.Generator, *, step_jitter: float = STEP_JITTER, offset: float = OFFSET
) -> dict[str, Any]:
    """The overrides of one seeded draw of ``scenario`` (see module doc); deterministic given ``rng``'s state.

    Parameters
    ----------
    scenario : Scenario
        The nominal scenario.
    rng : numpy.random.Generator
        Source of the draw.
    step_jitter : float
        Half-width of the uniform jitter of the reference step times [s].
    offset : float
        Half-width of the uniform lateral start offset [m].

    Returns
    -------
    dict
        Dotted scenario overrides (angles in degrees, as the scenario fields take them).
    """
    data = scenario.model_dump(mode="json", exclude_none=True)
    out: dict[str, Any] = {}
    waves = scenario.disturbance.waves
    phase = rng.uniform(0.0, 360.0)
    if waves.enabled:
        out["disturbance.waves.phase_u_deg"] = phase
        out["disturbance.waves.phase_v_deg"] = phase + (waves.phase_v_deg - waves.phase_u_deg)
    for name in ("speed", "depth", "heading_deg", "pitch_deg"):
        prof = _jitter_profile(data["reference"][name], rng, step_jitter)
        if prof is not None:
            out[f"reference.{name}.times"] = prof["times"]
    dy, dpsi, dz = rng.uniform(-offset, offset), rng.uniform(-2.0, 2.0), rng.uniform(0.0, 0.5)
    if scenario.reference.path is not None:
        out["initial.y"] = scenario.initial.y + dy
        out["initial.psi_deg"] = scenario.initial.psi_deg + dpsi
    if "depth" in scenario.loops:
        out["initial.z"] = scenario.initial.z + dz
    # drawn last, and only when they matter, so the draws of the other scenarios stay as they were
    if scenario.sensors.enabled:
        out["sensors.seed"] = int(rng.integers(0, 2**53))
    if scenario.disturbance.current.time_constant > 0:
        out["disturbance.current.seed"] = int(rng.integers(0, 2**53))
    speed = data["reference"]["speed"]
    if speed.get("kind") == "steps" and len(speed.get("values", [])) > 1:
        levels = list(speed["values"])
        out["reference.speed.values"] = [levels[0], *(v + rng.uniform(-LEVEL_JITTER, LEVEL_JITTER) for v in levels[1:])]
    return out


def draw_scenarios(scenario: Scenario, n_draws: int, seed: int, **kwargs: Any) -> list[Scenario]:
    """``n_draws`` seeded variations of ``scenario``; draw i depends only on (seed, i).

    Parameters
    ----------
    scenario : Scenario
        The nominal scenario.
    n_draws : int
        Number of draws.
    seed : int
        Seed of the draws.
    **kwargs
        Passed on to :func:`draw_overrides` (``step_jitter`` [s], ``offset`` [m]).
    """
    base = scenario.model_dump(mode="json", exclude_none=True)
    return [
        scenario_from_dict(apply_overrides(base, draw_overrides(scenario, np.random.default_rng([seed, i]), **kwargs)))
        for i in range(n_draws)
    ]


@dataclass(frozen=True)
class PairVerdict:
    """Paired comparison of controllers ``a`` and ``b`` over the draws (RMSE_a - RMSE_b)."""

    a: str
    b: str
    mean_difference: float
    ci95: tuple[float, float]
    verdict: str  # "a better" etc. with the names filled in, at the default margin (1 %)
    by_margin: dict[str, str] = field(default_factory=dict)  # "0.5%" / "1%" / "2%" -> verdict at that margin

    @property
    def significant(self) -> bool:
        """One controller is better by more than the practical margin."""
        return self.verdict.endswith("better")


@dataclass
class DrawComparison:
    """RMSEs of every controller over the draws of one experiment, with intervals and pairwise verdicts."""

    scenario: str
    metric: str
    seed: int
    values: dict[str, np.ndarray]  # controller -> (n_draws,) RMSE (mean over its tuning replicates)
    effort: dict[str, np.ndarray] = field(default_factory=dict)  # controller -> (n_draws,) normalised effort
    activity: dict[str, np.ndarray] = field(default_factory=dict)  # controller -> (n_draws,) actuator activity
    # controller -> auvtrack.failures.count_failures over the draws (runs failed in any way, and per kind)
    failures: dict[str, dict[str, int]] = field(default_factory=dict)
    intervals: dict[str, tuple[float, float, float]] = field(default_factory=dict)  # mean, lo, hi
    pairs: list[PairVerdict] = field(default_factory=list)
    # controller -> (R, n_draws) RMSE of each tuning replicate (R = 1: not replicated)
    replicate_values: dict[str, np.ndarray] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (see README, "JSON summary")."""

        def f(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

        return {
            "n_draws": len(next(iter(self.values.values()))),
            "seed": self.seed,
            "controllers": {
                k: {
                    "mean": f(m),
                    "ci95": [f(lo), f(hi)],
                    "effort_mean": f(float(np.mean(self.effort[k]))),
                    "activity_mean": f(float(np.mean(self.activity[k]))),
                    **({"failures": dict(self.failures[k])} if k in self.failures else {}),
                    **(
                        {"replicates": len(r), "replicate_means": [f(x) for x in np.mean(r, axis=1)]}
                        if (r := self.replicate_values.get(k)) is not None
                        else {}
                    ),
                }
                for k, (m, lo, hi) in self.intervals.items()
            },
            "pairs": [
                {
                    "a": p.a,
                    "b": p.b,
                    "mean_difference": f(p.mean_difference),
                    "ci95": [f(p.ci95[0]), f(p.ci95[1])],
                    "verdict": p.verdict,
                    "verdict_by_margin": dict(p.by_margin),
                }
                for p in self.pairs
            ],
        }


def normalised_effort(summary: Mapping[str, float], scenario: Scenario) -> float:
    """Mean actuator use as a fraction of the limits, summed over the active actuators.

    ``(int |tau_u|/tau_u_max + int |tau_r|/tau_r_max + int |tau_q|/M_max) dt / duration``, over the active
    actuators; 0 = idle, 1 = one actuator saturated always.

    Parameters
    ----------
    summary : mapping
        Run summary (:func:`auvtrack.sim.result.summarize_accumulators`): ``effort_tau_u`` [N s],
        ``effort_tau_q``, ``effort_tau_r`` [N m s] and ``simulated_time`` [s].
    scenario : Scenario
        The run's scenario (actuator limits, active loops).

    Returns
    -------
    float
        Normalised effort [-].
    """
    return _per_limit(summary, scenario, "effort")


def normalised_activity(summary: Mapping[str, float], scenario: Scenario) -> float:
    """Actuator activity: total variation of each active actuator per second, as a fraction of its limit, summed.

    ``(TV(tau_u)/tau_u_max + TV(tau_r)/tau_r_max + TV(tau_q)/M_max) / duration`` [1/s]: full-scale swings per second,
    the effort term of the tuning cost. Unlike :func:`normalised_effort` it does not count the steady thrust that
    holds cruise speed, so it tells which controller works its actuators harder.

    Parameters
    ----------
    summary : mapping
        Run summary: ``total_variation_tau_u`` [N], ``total_variation_tau_q``, ``total_variation_tau_r`` [N m] and
        ``simulated_time`` [s].
    scenario : Scenario
        The run's scenario (actuator limits, active loops).

    Returns
    -------
    float
        Activity [1/s].
    """
    return _per_limit(summary, scenario, "total_variation")


def _per_limit(summary: Mapping[str, float], scenario: Scenario, kind: str) -> float:
    limits = scenario.actuators.limits(scenario.reference.speed.value or 1.0)
    active = {"tau_u": "speed", "tau_q": "pitch", "tau_r": "heading"}
    total = sum(summary[f"{kind}_{name}"] / limits[name] for name, loop in active.items() if loop in scenario.loops)
    return float(total / max(summary["simulated_time"], 1e-12))


def compare_over_draws(
    scenario: Scenario,
    controllers: Sequence[str] | None = None,
    *,
    n_draws: int = N_DRAWS,
    seed: int = TEST_SEED,
    n_boot: int = N_BOOT,
    replicates: bool = True,
    check_stability: bool = True,
    **draw_kwargs: Any,
) -> DrawComparison:
    """Run every controller on ``n_draws`` seeded draws of ``scenario`` in one batch; intervals and verdicts.

    A tuned family whose library holds its tuning replicates (:func:`replicate_names`) runs every replicate on
    every draw; its value on a draw is the mean over the replicates, and its interval and every pair it is in
    resample the replicates and the draws (:func:`auvtrack.verdicts.hierarchical_bootstrap`), so the spread of the
    tuning is inside the interval; two replicated families are resampled by protocol run (replicate k of both
    together). Failures are counted over every run (replicates x draws). A family named together with one of its
    own replicates (``PID`` and ``PID_r1``) is not expanded: each runs as named.

    Parameters
    ----------
    scenario : Scenario
    controllers : sequence of str, optional
        Default: the scenario's ``compare`` list.
    n_draws : int
        Number of draws (>= 2).
    seed : int
        Seed of the draws (draw i depends only on (seed, i)) and of the bootstrap.
    n_boot : int
        Bootstrap resamples.
    replicates : bool
        Run the tuning replicates of each family (default); False: only the families named.
    check_stability : bool
        Gate every run controller, each replicate included, on the nominal scenario before any draw (as
        :func:`auvtrack.sim.build.scenario_runs` gates a run; with the scenario's ``stability_gate = "require"``),
        so that a replicate the gate refuses is never counted. :mod:`auvtrack.sensitivity` turns it off: it
        reports a variant that the gate refuses as its own outcome.
    """
    if n_draws < 2:
        raise ValueError("n_draws must be >= 2 for an interval")
    names = list(controllers) if controllers is not None else list(scenario.compare)
    groups = {n: replicate_names(scenario, n) if replicates else [n] for n in names}
    groups = {n: g if not set(g[1:]) & set(names) else [n] for n, g in groups.items()}  # named replicates run alone
    flat = [m for n in names for m in groups[n]]
    check_draws(scenario, n_draws, len(flat), field="n_draws")  # bounded before any draw is made
    if check_stability:
        scenario_runs(scenario, flat, check_stability=True)  # every replicate passes the gate, or nothing runs
    draws = draw_scenarios(scenario, n_draws, seed, **draw_kwargs)
    specs = [spec for sc in draws for spec in scenario_runs(sc, flat, check_stability=False)]
    results = run_batch_specs(specs, scenario.simulation, record=False)
    key = TRACKED_ERROR_KEY[scenario.metric]
    per_run = {m: np.empty(n_draws) for m in flat}
    effort = {m: np.empty(n_draws) for m in flat}
    activity = {m: np.empty(n_draws) for m in flat}
    kinds: dict[str, list[tuple[str, ...]]] = {n: [] for n in names}
    family_of = {m: n for n in names for m in groups[n]}
    for k, res in enumerate(results):
        i, j = divmod(k, len(flat))
        m = flat[j]
        kinds[family_of[m]].append(failure_kinds(res.summary))  # counted, not dropped: the values stay as they were
        per_run[m][i] = math.nan if res.diverged else res.summary[key]
        effort[m][i] = normalised_effort(res.summary, draws[i])
        activity[m][i] = normalised_activity(res.summary, draws[i])
    rep = {n: np.stack([per_run[m] for m in groups[n]]) for n in names}
    out = DrawComparison(
        scenario=scenario.name, metric=scenario.metric, seed=seed,
        values={n: rep[n].mean(axis=0) for n in names},
        effort={n: np.mean([effort[m] for m in groups[n]], axis=0) for n in names},
        activity={n: np.mean([activity[m] for m in groups[n]], axis=0) for n in names},
        replicate_values=rep,
    )  # fmt: skip
    out.failures.update({n: count_failures(kinds[n]) for n in names})
    zeros = np.zeros((1, n_draws))
    for n in names:
        out.intervals[n] = hierarchical_bootstrap(rep[n], zeros, n_boot=n_boot, seed=seed)
    for ia, a in enumerate(names):
        for b in names[ia + 1 :]:
            joint = len(rep[a]) == len(rep[b]) > 1  # run k of the protocol tuned replicate k of both
            p = pair_verdict(rep[a], rep[b], names=(a, b), n_boot=n_boot, seed=seed, paired_replicates=joint)
            out.pairs.append(PairVerdict(a, b, p.mean_difference, p.ci95, p.verdict, p.by_margin))
    return out


def margin_sensitivity(comparisons: Mapping[str, DrawComparison]) -> dict[str, dict[str, dict[str, str]]]:
    """The verdict of every pair of every experiment at each margin of :data:`auvtrack.verdicts.MARGINS`.

    From the draws already run (no simulation): each pair's interval is kept, only the margin changes.

    Parameters
    ----------
    comparisons : mapping
        Experiment name -> its :class:`DrawComparison` (e.g. ``run_experiment(...).draws``).

    Returns
    -------
    dict
        ``{experiment: {"A vs B": {"0.5%": verdict, "1%": verdict, "2%": verdict}}}``; a pair whose verdicts
        differ between margins is one that hangs on the choice of margin.
    """
    out: dict[str, dict[str, dict[str, str]]] = {}
    for name, cmp in comparisons.items():
        out[name] = {}
        for p in cmp.pairs:
            ma, mb = cmp.intervals[p.a][0], cmp.intervals[p.b][0]
            out[name][f"{p.a} vs {p.b}"] = verdicts_by_margin(p.a, p.b, *p.ci95, ma, mb)
    return out
