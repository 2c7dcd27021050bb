"""How robust is each verdict to the choices the paper leaves open?

The paper fixes the controllers but leaves many modelling and protocol choices open: the sample time, the
derivative filter, how the stern-plane moment scales with speed, the size and timing of the depth steps, the cruise
speed, how the run starts, where the wave phase is referenced, how ideal the actuators are. This repository had to
pick one value for each (the scenario files say which and why). :func:`sensitivity` re-runs every paper experiment
with each open choice set to other plausible values and asks, pair by pair, whether the verdict of
:func:`auvtrack.comparison.compare_over_draws` (same seeded draws, same controllers) still holds.

Outcome of a pair under one alternative, against its baseline verdict (the scenario as shipped):

``survives``  the same verdict ("A better", "B better", "equivalent" or "not distinguishable");
``flips``     one controller was better and now the other one is;
``weakens``   a significant verdict became "equivalent" or "not distinguishable", or "equivalent" became
              "not distinguishable" (a resolved claim is lost);
``appears``   the reverse: "equivalent" or "not distinguishable" became significant, or "not distinguishable"
              became "equivalent";
``diverged``  a run of either controller diverged (non-finite RMSE) on at least one draw, in the variant or in the
              baseline;
``unstable``  the variant makes either controller fail the discrete-time stability gate
              (:func:`auvtrack.control.certification.require_stable`, as ``auvtrack run`` applies it) that it passed
              in the baseline: its runs may stay bounded (saturation, limit cycle) and even give a verdict, which is
              then not to be trusted (the verdict is still recorded);
``invalid``   the variant is not a valid scenario (its :class:`~auvtrack.errors.ConfigError` is recorded).

The open choices (:data:`CHOICES`; a choice is skipped for an experiment it does not apply to):

* ``sample_time``: controller/simulation sample time, 0.01 s (shipped) -> 0.02 s and 0.05 s (the first version's
  20 Hz; the per-degree inner pitch loop is unstable there, so expect ``unstable``/``diverged`` where it is active).
* ``derivative_filter``: time constant of the error-rate filter of every compared outer loop (speed, depth,
  heading) of every compared family and the baseline PID, 0.1 s (default) -> 0.05 s and 0.2 s. The pitch inner
  loop keeps its 0.01 s: that value is a design requirement of the per-degree loop (8 deg of phase margin at 0.1 s),
  not an open choice.
* ``plane_map``: the stern-plane moment constant (shipped) -> proportional to speed squared (experiments with the
  pitch loop).
* ``depth_steps``: depth experiment only: step sizes x2 (set-points 6, 12, 2, 8 m) and every step 2.5 s later (a
  common shift, unlike the draws' independent jitter).
* ``cruise_speed``: the constant survey speed 1.5 m/s -> 1.2 and 1.8 m/s (experiments with a constant speed
  reference); the initial speed follows (the run starts in trim at cruise) and so does the path point's speed
  (``path.speed = 1.45 / 1.5 * speed``).
* ``start``: trimmed (bumpless) start -> cold start (integrators and actuators at zero).
* ``wave_phase``: waves experiment only: wave phase referenced to the window entry -> to t = 0 (each controller then
  meets the wave at a different phase).
* ``mf_width``: the width of every fuzzy input membership function (``fuzzy_mf_width``, the same for FLC and
  FAPID; :func:`auvtrack.fuzzy.table1.scaled_widths`), 1 -> 0.75 and 1.5. The tuned scalings are kept.
* ``actuators``: the realistic thruster and rudder (lag, rate limit) -> ideal actuators (as the paper assumes).
* ``tuning_seed``: every tuning replicate of every tuned family, pooled (shipped) -> one replicate alone, as a
  comparison that tunes once would report it (``seed r0`` is the protocol's shipped seed, ``seed r1`` ... the
  others; :mod:`auvtrack.tuning_replicates`). A pair that survives every seed does not hang on the optimiser's luck.

Not covered: the placement of the membership-function centres (evenly spaced; also left open by the paper).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvtrack._version import __version__
from auvtrack.comparison import (
    TEST_SEED,
    DrawComparison,
    PairVerdict,
    compare_over_draws,
    replicate_name,
    replicate_names,
)
from auvtrack.control.spec import LOOPS
from auvtrack.errors import ConfigError
from auvtrack.experiments import config_summary
from auvtrack.scenarios.loader import PAPER_EXPERIMENTS, load_scenario
from auvtrack.scenarios.schema import Scenario
from auvtrack.sim.build import scenario_runs
from auvtrack.tuning_replicates import REPLICATES

N_DRAWS = 12
SEED = TEST_SEED  # the draws of the reported comparison

OUTCOMES = ("survives", "flips", "weakens", "appears", "diverged", "unstable", "invalid")
NOT_APPLICABLE = "n/a"
NEUTRAL = ("equivalent", "not distinguishable")

Overrides = Mapping[str, Any] | Callable[[Scenario], dict[str, Any]]


@dataclass(frozen=True)
class Alternative:
    """One alternative value of an open choice: a label and its overrides.

    The overrides are a dict of dotted scenario overrides, or a function of the scenario giving the dict when the
    keys or values depend on it.
    """

    label: str
    overrides: Overrides

    def overrides_for(self, scenario: Scenario) -> dict[str, Any]:
        """The dotted overrides of this alternative for ``scenario``."""
        return dict(self.overrides(scenario) if callable(self.overrides) else self.overrides)


def _always(scenario: Scenario) -> bool:
    return True


@dataclass(frozen=True)
class Choice:
    """An open choice: a name, a one-line description, its alternatives and the experiments it applies to.

    ``gate``: whether the alternative can change closed-loop stability (then the discrete-time gate is re-run);
    ``replicates``: whether the variant pools the tuning replicates of each family (False: the families as named).
    """

    name: str
    description: str
    alternatives: tuple[Alternative, ...]
    applies: Callable[[Scenario], bool] = _always
    gate: bool = True
    replicates: bool = True


def _filter_overrides(tf: float) -> Callable[[Scenario], dict[str, Any]]:
    def build(sc: Scenario) -> dict[str, Any]:
        out = {}
        for family in sorted({*sc.compare, "PID"}):
            fam = sc.controllers[family]
            for loop in sc.compared_loops:
                if loop != "pitch" and getattr(fam, loop, None) is not None:
                    out[f"controllers.{family}.{loop}.derivative_filter"] = tf
        return out

    return build


def _speed_overrides(speed: float) -> Callable[[Scenario], dict[str, Any]]:
    def build(sc: Scenario) -> dict[str, Any]:
        base = sc.reference.speed.value
        out: dict[str, Any] = {"reference.speed.value": speed}
        if math.isclose(sc.initial.u, base):  # starts in trim at cruise: keep doing so
            out["initial.u"] = speed
        if sc.reference.path is not None:
            out["reference.path.speed"] = sc.reference.path.speed * speed / base
        return out

    return build


def _depth_scaled(factor: float) -> Callable[[Scenario], dict[str, Any]]:
    def build(sc: Scenario) -> dict[str, Any]:
        z0 = sc.initial.z
        return {"reference.depth.values": [z0 + factor * (v - z0) for v in sc.reference.depth.values]}

    return build


def _depth_shifted(shift: float) -> Callable[[Scenario], dict[str, Any]]:
    def build(sc: Scenario) -> dict[str, Any]:
        times = list(sc.reference.depth.times)
        return {"reference.depth.times": [times[0]] + [t + shift for t in times[1:]]}

    return build


def _replicate_overrides(k: int) -> Callable[[Scenario], dict[str, Any]]:
    """Every compared family F with a replicate ``k`` takes that replicate's loops (``k = 0``: F itself)."""

    def build(sc: Scenario) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for family in sc.compare:
            name = replicate_name(family, k)
            if k == 0 or len(replicate_names(sc, family)) == 1:  # r0, or a family that was not tuned
                continue
            if name not in sc.controllers:
                raise ConfigError(f"controllers.{name}", None, f"the library has no replicate {k} of {family}")
            for loop in LOOPS:
                spec = getattr(sc.controllers[name], loop)
                if spec is not None:
                    out[f"controllers.{family}.{loop}"] = spec.model_dump(mode="json")
        return out

    return build


def _replicated(sc: Scenario) -> bool:
    return any(len(replicate_names(sc, f)) > 1 for f in sc.compare)


def _constant_speed(sc: Scenario) -> bool:
    return sc.reference.speed.kind == "constant" and bool(sc.reference.speed.value)


CHOICES: tuple[Choice, ...] = (
    Choice(
        "sample_time",
        "controller and simulation sample time (0.01 s shipped; 0.05 s: the first version's 20 Hz)",
        (
            Alternative("Ts 0.02", {"simulation.sample_time": 0.02}),
            Alternative("Ts 0.05", {"simulation.sample_time": 0.05}),
        ),
    ),
    Choice(
        "derivative_filter",
        "error-rate filter of every compared outer loop (0.1 s default; pitch keeps 0.01 s)",
        (Alternative("Tf 0.05", _filter_overrides(0.05)), Alternative("Tf 0.2", _filter_overrides(0.2))),
    ),
    Choice(
        "plane_map",
        "stern-plane moment constant (shipped) or proportional to speed squared",
        (Alternative("plane u^2", {"actuators.plane_map": "speed_squared"}),),
        applies=lambda sc: "pitch" in sc.loops,
    ),
    Choice(
        "depth_steps",
        "size and timing of the depth set-point steps (depth experiment)",
        (Alternative("steps x2", _depth_scaled(2.0)), Alternative("steps +2.5s", _depth_shifted(2.5))),
        applies=lambda sc: sc.metric == "depth" and sc.reference.depth.kind == "steps",
        gate=False,
    ),
    Choice(
        "cruise_speed",
        "constant survey speed (1.5 m/s shipped); initial speed and path speed follow",
        (Alternative("U 1.2", _speed_overrides(1.2)), Alternative("U 1.8", _speed_overrides(1.8))),
        applies=_constant_speed,
    ),
    Choice(
        "start",
        "trimmed (bumpless) start or cold start (integrators and actuators at zero)",
        (Alternative("cold start", {"initial.start": "cold"}),),
        gate=False,
    ),
    Choice(
        "wave_phase",
        "wave phase referenced to the window entry (shipped) or to t = 0",
        (Alternative("phase@t0", {"disturbance.waves.phase_reference": "time"}),),
        applies=lambda sc: sc.disturbance.waves.enabled,
        gate=False,
    ),
    Choice(
        "mf_width",
        "width of the fuzzy input membership functions (1: neighbours cross at 0.5), for FLC and FAPID alike",
        (Alternative("MF x0.75", {"fuzzy_mf_width": 0.75}), Alternative("MF x1.5", {"fuzzy_mf_width": 1.5})),
        applies=lambda sc: any(f in sc.compare for f in ("FLC", "FAPID")),
    ),
    Choice(
        "actuators",
        "realistic thruster and rudder (lag, rate limit) or ideal actuators",
        (
            Alternative(
                "ideal act.", {"actuators.tau_u_lag": 0.0, "actuators.tau_u_rate": math.inf, "actuators.tau_r_lag": 0.0}
            ),
        ),
    ),
    Choice(
        "tuning_seed",
        "every tuning replicate pooled (shipped) or one tuning seed alone, as a single tuning would report",
        tuple(Alternative(f"seed r{k}", _replicate_overrides(k)) for k in range(REPLICATES)),
        applies=_replicated,
        replicates=False,
    ),
)


def classify(baseline: str, variant: str) -> str:
    """Outcome of a pair whose verdict goes from ``baseline`` to ``variant``: survives, flips, weakens or appears.

    See the module doc for the four outcomes.

    Parameters
    ----------
    baseline : str
        Verdict text of :func:`auvtrack.verdicts.verdict` under the shipped choices.
    variant : str
        Verdict text under the alternative.

    Returns
    -------
    str
        ``"survives"``, ``"flips"``, ``"weakens"`` or ``"appears"``.
    """
    base_sig, var_sig = baseline.endswith("better"), variant.endswith("better")
    if baseline == variant:
        return "survives"
    if base_sig and var_sig:
        return "flips"
    if base_sig:
        return "weakens"
    if var_sig:
        return "appears"
    return "weakens" if baseline.startswith("equivalent") else "appears"


def pair_outcome(baseline: PairVerdict, variant: PairVerdict, *, diverged: bool = False, unstable: bool = False) -> str:
    """Outcome of one pair: ``diverged`` and ``unstable`` first, else :func:`classify` of the verdicts.

    Parameters
    ----------
    baseline : PairVerdict
        The pair's verdict under the shipped choices.
    variant : PairVerdict
        Its verdict under the alternative.
    diverged : bool
        A run of either controller diverged under the alternative.
    unstable : bool
        The alternative makes either controller fail the stability gate.

    Returns
    -------
    str
        ``"diverged"``, ``"unstable"`` or an outcome of :func:`classify`.
    """
    if diverged:
        return "diverged"
    if unstable:
        return "unstable"
    return classify(baseline.verdict, variant.verdict)


def refused_by_gate(scenario: Scenario) -> tuple[str, ...]:
    """The compared controllers of ``scenario`` that the discrete-time stability gate refuses."""
    refused = []
    for name in scenario.compare:
        try:
            scenario_runs(scenario, [name])
        except ConfigError:
            refused.append(name)
    return tuple(refused)


def _pair_key(p: PairVerdict) -> str:
    return f"{p.a} vs {p.b}"


def _nonfinite(comparison: DrawComparison) -> set[str]:
    return {k for k, v in comparison.values.items() if not np.all(np.isfinite(v))}


@dataclass
class VariantResult:
    """One alternative of one choice on one experiment."""

    choice: str
    label: str
    overrides: dict[str, Any]
    comparison: DrawComparison | None  # None if the variant is invalid
    outcomes: dict[str, str]  # pair key -> outcome
    verdicts: dict[str, str]  # pair key -> the variant's verdict
    unstable: tuple[str, ...] = ()  # controllers the gate refuses in the variant but not in the baseline
    diverged: tuple[str, ...] = ()  # controllers with a non-finite RMSE on some draw
    error: str | None = None


@dataclass
class ExperimentSensitivity:
    """Baseline verdicts of one experiment and its variants."""

    experiment: str
    baseline: DrawComparison
    refused: tuple[str, ...]  # controllers the gate refuses in the baseline already
    variants: list[VariantResult] = field(default_factory=list)

    @property
    def pairs(self) -> list[str]:
        """The compared pairs of the baseline, as ``"A vs B"`` keys."""
        return [_pair_key(p) for p in self.baseline.pairs]


def _json_value(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, list):
        return [_json_value(v) for v in x]
    return x


@dataclass
class SensitivityReport:
    """Every experiment's baseline verdicts and the outcome of each pair under each alternative."""

    n_draws: int
    seed: int
    experiments: list[ExperimentSensitivity] = field(default_factory=list)
    elapsed: float = 0.0  # wall time [s]
    choices: tuple[Choice, ...] = CHOICES
    config: dict[str, Any] = field(default_factory=dict)  # hashes of the baseline scenarios (config_summary)

    def columns(self) -> list[str]:
        """The alternatives (labels) that apply to at least one experiment, in the order of the choices."""
        seen: dict[str, None] = {}
        for e in self.experiments:
            for v in e.variants:
                seen.setdefault(v.label, None)
        order = {a.label: i for i, a in enumerate(a for c in self.choices for a in c.alternatives)}
        return sorted(seen, key=lambda k: order.get(k, len(order)))

    def table(self) -> list[dict[str, str]]:
        """One row per experiment and pair, with the outcome under each alternative.

        Keys: ``experiment``, ``pair``, ``baseline`` (verdict) and one key per alternative (:meth:`columns`) holding
        the outcome, or ``"n/a"`` where the choice does not apply.
        """
        cols = self.columns()
        rows = []
        for e in self.experiments:
            by_label = {v.label: v for v in e.variants}
            for p in e.baseline.pairs:
                key = _pair_key(p)
                row = {"experiment": e.experiment, "pair": key, "baseline": p.verdict}
                row.update({c: by_label[c].outcomes[key] if c in by_label else NOT_APPLICABLE for c in cols})
                rows.append(row)
        return rows

    def summary_counts(self) -> dict[str, int]:
        """How many (experiment, pair, alternative) cells have each outcome (every outcome listed, 0 included)."""
        counts = Counter(o for e in self.experiments for v in e.variants for o in v.outcomes.values())
        return {o: counts.get(o, 0) for o in OUTCOMES}

    def counts_by_alternative(self) -> dict[str, dict[str, int]]:
        """:meth:`summary_counts` per alternative."""
        out: dict[str, Counter] = {c: Counter() for c in self.columns()}
        for e in self.experiments:
            for v in e.variants:
                out[v.label].update(v.outcomes.values())
        return {c: {o: n for o, n in cnt.items()} for c, cnt in out.items()}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready report (non-finite override values as strings such as ``"inf"``)."""
        return {
            "version": __version__,
            "config": self.config,
            "n_draws": self.n_draws,
            "seed": self.seed,
            "elapsed_s": round(self.elapsed, 2),
            "outcomes": list(OUTCOMES),
            "choices": [
                {"name": c.name, "description": c.description, "alternatives": [a.label for a in c.alternatives]}
                for c in self.choices
            ],
            "summary": self.summary_counts(),
            "by_alternative": self.counts_by_alternative(),
            "experiments": [
                {
                    "experiment": e.experiment,
                    "baseline": e.baseline.to_dict(),
                    "refused_by_gate_at_baseline": list(e.refused),
                    "variants": [
                        {
                            "choice": v.choice,
                            "label": v.label,
                            "overrides": {k: _json_value(x) for k, x in v.overrides.items()},
                            "error": v.error,
                            "unstable": list(v.unstable),
                            "diverged": list(v.diverged),
                            "pairs": [
                                {"pair": k, "verdict": v.verdicts.get(k), "outcome": o} for k, o in v.outcomes.items()
                            ],
                            "controllers": v.comparison.to_dict()["controllers"] if v.comparison else None,
                        }
                        for v in e.variants
                    ],
                }
                for e in self.experiments
            ],
            "table": self.table(),
        }


def _variant(
    name: str,
    base: Scenario,
    baseline: DrawComparison,
    refused: tuple[str, ...],
    choice: Choice,
    alt: Alternative,
    *,
    n_draws: int,
    seed: int,
    gate: bool,
) -> VariantResult:
    keys = [_pair_key(p) for p in baseline.pairs]
    overrides: dict[str, Any] = {}
    try:
        overrides = alt.overrides_for(base)
        sc = load_scenario(f"paper/{name}", overrides)
    except (ConfigError, ValueError) as exc:
        return VariantResult(choice.name, alt.label, overrides, None, dict.fromkeys(keys, "invalid"), {},
                             error=str(exc))  # fmt: skip
    cmp = compare_over_draws(
        sc, list(base.compare), n_draws=n_draws, seed=seed, replicates=choice.replicates, check_stability=False
    )  # a refused variant is the outcome "unstable", not an error
    unstable = tuple(c for c in refused_by_gate(sc) if c not in refused) if gate and choice.gate else ()
    bad = _nonfinite(cmp) | _nonfinite(baseline)
    outcomes, verdicts = {}, {}
    for pb, pv in zip(baseline.pairs, cmp.pairs, strict=True):
        key = _pair_key(pb)
        verdicts[key] = pv.verdict
        outcomes[key] = pair_outcome(
            pb, pv, diverged=bool({pb.a, pb.b} & bad), unstable=bool({pb.a, pb.b} & set(unstable))
        )
    return VariantResult(choice.name, alt.label, overrides, cmp, outcomes, verdicts, unstable=unstable,
                         diverged=tuple(sorted(_nonfinite(cmp))))  # fmt: skip


def sensitivity(
    experiments: Sequence[str] = PAPER_EXPERIMENTS,
    *,
    n_draws: int = N_DRAWS,
    seed: int = SEED,
    choices: Sequence[Choice] = CHOICES,
    gate: bool = True,
    progress: Callable[[int, int, str], None] | None = None,
) -> SensitivityReport:
    """Baseline verdicts of each paper experiment and the outcome of every pair under each open choice.

    Parameters
    ----------
    experiments : names in :data:`auvtrack.scenarios.loader.PAPER_EXPERIMENTS`
    n_draws, seed : the seeded draws of :func:`auvtrack.comparison.compare_over_draws` (the same for the baseline
        and every variant: a changed verdict is due to the choice, not to other draws)
    choices : the open choices (default :data:`CHOICES`)
    gate : re-run the discrete-time stability gate on variants that can change stability (``unstable`` outcome)
    progress : called as ``progress(done, total, label)`` after each comparison
    """
    import time

    unknown = [e for e in experiments if e not in PAPER_EXPERIMENTS]
    if unknown:
        raise ConfigError("experiments", unknown[0], f"unknown experiment; choose from {', '.join(PAPER_EXPERIMENTS)}")
    t0 = time.perf_counter()
    bases = {name: load_scenario(f"paper/{name}") for name in experiments}
    plan = {name: [(c, a) for c in choices if c.applies(sc) for a in c.alternatives] for name, sc in bases.items()}
    total, done = sum(1 + len(p) for p in plan.values()), 0
    report = SensitivityReport(n_draws=n_draws, seed=seed, choices=tuple(choices))
    report.config = config_summary(list(bases.values()), n_draws, seed)
    for name, base in bases.items():
        baseline = compare_over_draws(base, n_draws=n_draws, seed=seed)
        refused = refused_by_gate(base) if gate else ()
        entry = ExperimentSensitivity(name, baseline, refused)
        done += 1
        if progress:
            progress(done, total, f"{name}: baseline")
        for choice, alt in plan[name]:
            entry.variants.append(
                _variant(name, base, baseline, refused, choice, alt, n_draws=n_draws, seed=seed, gate=gate)
            )
            done += 1
            if progress:
                progress(done, total, f"{name}: {alt.label}")
        report.experiments.append(entry)
    report.elapsed = time.perf_counter() - t0
    return report


COLOURS = {
    "survives": "#4daf4a",
    "weakens": "#ffd92f",
    "appears": "#80b1d3",
    "flips": "#e41a1c",
    "diverged": "#000000",
    "unstable": "#984ea3",
    "invalid": "#a65628",
    NOT_APPLICABLE: "#eeeeee",
}


def plot_sensitivity(report: SensitivityReport):
    """One combined grid: rows = experiment / pair, columns = alternatives, colour = outcome (with a legend)."""
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    rows, cols = report.table(), report.columns()
    keys = list(COLOURS)
    grid = np.array([[keys.index(r[c]) for c in cols] for r in rows], dtype=float).reshape(len(rows), len(cols))
    fig = Figure(figsize=(2.0 + 0.75 * max(len(cols), 1) + 2.6, 1.5 + 0.28 * max(len(rows), 1)), layout="constrained")
    ax = fig.add_subplot()
    ax.imshow(grid, cmap=ListedColormap(list(COLOURS.values())), vmin=-0.5, vmax=len(keys) - 0.5, aspect="auto")
    ax.set_xticks(range(len(cols)), cols, rotation=45, ha="right", fontsize=8)
    ax.set_yticks(range(len(rows)), [f"{r['experiment']}: {r['pair']}" for r in rows], fontsize=7)
    ax.set_xticks(np.arange(-0.5, len(cols)), minor=True)
    ax.set_yticks(np.arange(-0.5, len(rows)), minor=True)
    ax.grid(which="minor", color="white", linewidth=0.8)
    ax.tick_params(which="minor", length=0)
    for i in range(1, len(rows)):
        if rows[i]["experiment"] != rows[i - 1]["experiment"]:
            ax.axhline(i - 0.5, color="black", linewidth=1.2)
    ax.set_title(f"sensitivity of the verdicts to the open choices ({report.n_draws} draws, seed {report.seed})",
                 fontsize=9)  # fmt: skip
    ax.legend(handles=[Patch(facecolor=COLOURS[k], edgecolor="grey", label=k) for k in keys],
              loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)  # fmt: skip
    return fig
