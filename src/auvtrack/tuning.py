"""One fair tuning protocol for every controller family (PID, FLC, FAPID), fixed before any tuning was run.

The paper tunes its baselines "once on the nominal case" and the FLC "with the same performance indices"
(Section 5) but gives neither the procedure nor the budget. A comparison is only as fair as its tuning, so here it
is, the same for every family and loop:

* **Plant and actuators**: the scenario's (every paper scenario has the same realistic actuators: thruster lag
  0.2 s and rate limit 1000 N/s, 0.05 s plane and rudder servos), the same 100 Hz sample time.
* **Cases**: each loop is tuned on its own case, on ``N_TUNE_DRAWS`` seeded draws (:mod:`auvtrack.comparison`,
  seed ``TUNE_SEED``; the reported comparison uses other draws): ``speed`` on tuning/speed and ``depth`` on
  tuning/depth (set-point steps of other sizes and times than paper/speed's and paper/depth's), ``heading`` on
  tuning/heading (a path in a beam sea: a heading scheduler must be tuned on a case with a disturbance to
  reject). No scenario that reports a verdict is seen by the tuning (``tests/test_tuning_tasks.py`` holds the
  two sets disjoint).
* **Cost** (fixed in advance): the mean over the draws of ``RMSE / RMSE_paper + EFFORT_WEIGHT * TV / (limit T)``,
  where RMSE is the case's tracked error, RMSE_paper the paper PID's on the same draw (a normalisation
  constant), TV the total variation of the loop's applied actuator (N, N m) over the run, ``limit`` the actuator's
  limit and T the duration: a controller that swings its actuator full scale once per second pays as much as one
  that doubles its tracking error. Caps: a run that diverges, saturates the loop's actuator more than
  ``SATURATION_CAP`` of the time, or (speed and depth cases) overshoots a set-point step by more than
  ``OVERSHOOT_CAP`` of the step, costs infinity.
* **Gate** (the same for every family): a candidate is *admissible* only if its autopilot passes
  :func:`auvtrack.control.gate.gate` on the simulated plant (discrete time, heave, filters, actuator lags;
  PID exactly, FAPID at the vertices of the gains its rule base can reach, FLC at the corners of its slope sector
  on the operating envelope) with a sensitivity peak ``Ms <= MS_MAX`` on every loop. Inadmissible candidates are
  not simulated and do not count; CMA-ES ranks them by their distance from the gate (:func:`gate_violation`).
* **Budget**: ``N_ADMISSIBLE`` admissible candidates per family and loop (at most ``MAX_PROPOSALS`` proposals),
  proposed by CMA-ES (the ``cma`` package, seeded, population ``POPSIZE``, initial step 0.25, in the unit cube of
  the parameters: log-uniform ranges for gains and scalings, uniform fractions of K0 for the FAPID gain
  increments), started from :func:`start_point`.
* **Order**: the PID baseline is retuned first (each loop with the other loops at the paper's gains); FLC and
  FAPID are then tuned with the other loops at the tuned PID, and FAPID's base gains K0 are the tuned PID's
  (Section 3: the fuzzy layer improves an existing PID). The paper's printed gains stay available as the family
  ``PIDpaper``.

Rerunning gives the shipped values exactly (everything is seeded); ``auvtrack tune --write`` rewrites the tuned
section of ``scenarios/paper/controllers.toml``.

The same protocol tunes the REMUS 100's controllers (``auvtrack tune --vehicle remus100``, suite
:data:`REMUS_SUITE`): its own tuning cases (``tuning/remus_speed``, ``tuning/remus_depth``,
``tuning/remus_heading``, in currents; the shipped ``remus100/depth_heading`` comparison is never seen), Fossen's
published depth cascade (family ``PIDfossen``) as the baseline and normaliser, and ranges in the REMUS actuators'
units (rpm, rad); ``--write`` rewrites the tuned section of ``scenarios/remus100/controllers.toml``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack.comparison import draw_scenarios, replicate_name
from auvtrack.control.gate.envelope import OPERATING_ENVELOPE
from auvtrack.control.spec import Autopilot, FAPIDSpec, FLCSpec, GainBounds, LoopSpec
from auvtrack.experiments import STEP_CHANNEL, run_step_metrics
from auvtrack.failures import SATURATION_CAP  # the one cap: a run saturated longer fails (auvtrack.failures)
from auvtrack.scenarios.loader import load_scenario, scenario_runs
from auvtrack.scenarios.schema import Scenario
from auvtrack.sim.result import TRACKED_ERROR_KEY
from auvtrack.sim.runner import RunSpec, run_batch_specs

TUNE_SEED = 20250926  # the paper's publication date
N_TUNE_DRAWS = 3
N_ADMISSIBLE = 384  # the paper suite's budget: every stage's 5 replicates agree within 1 % from here (96: 2 of 9)
MAX_PROPOSALS = 1920  # a cap on the proposals of a stage (no stage of the shipped tunings reached it)
POPSIZE = 12
EFFORT_WEIGHT = 1.0
OVERSHOOT_CAP = 0.25  # of the step, on the speed and depth cases
OVERSHOOT_RECORD_EVERY = 10  # the overshoot is read from samples 0.1 s apart
MS_MAX = 2.0

FAMILIES = ("PID", "FLC", "FAPID")


@dataclass(frozen=True)
class TuningSuite:
    """What the protocol needs to know of one vehicle: its cases, baseline, search ranges and library.

    Attributes
    ----------
    cases : dict
        Tuning scenario of each loop (shipped names).
    baseline : str
        The family every loop starts from and whose RMSE normalises the cost (the published gains).
    typical : mapping
        Typical error and error-rate magnitude of each loop (SI), centring the ranges of ke and kec: the vehicle's
        operating envelope (:mod:`auvtrack.control.gate.envelope`), over which the gate checks an FLC.
    ku_range : dict
        Range of the FLC's output scaling of each loop, in the loop's command units.
    flc_mode : dict
        FLC form of each loop ("incremental" or "absolute").
    library : tuple of str
        The shipped controller library whose tuned section ``--write`` rewrites (folder, file).
    pid_gains : dict
        The PID gains tuned on each loop (a gain the baseline does not use, zero, stays zero).
    budget : int
        Admissible candidates per stage that ``auvtrack tune`` uses by default (the shipped library's).
    """

    cases: dict[str, str]
    baseline: str
    typical: Mapping[str, tuple[float, float]]
    ku_range: dict[str, tuple[float, float]]
    flc_mode: dict[str, str]
    library: tuple[str, str]
    pid_gains: dict[str, tuple[str, ...]]
    budget: int = N_ADMISSIBLE


PAPER_SUITE = TuningSuite(
    cases={"speed": "tuning/speed", "depth": "tuning/depth", "heading": "tuning/heading"},
    baseline="PIDpaper",
    typical=OPERATING_ENVELOPE["paper5dof"],
    ku_range={"speed": (30.0, 30000.0), "depth": (0.02, 2.0), "heading": (30.0, 5000.0)},
    flc_mode={"speed": "incremental", "depth": "absolute", "heading": "absolute"},
    library=("paper", "controllers.toml"),
    pid_gains={"speed": ("kp", "ki"), "depth": ("kp", "ki", "kd"), "heading": ("kp", "ki", "kd")},  # speed: PI
)
REMUS_SUITE = TuningSuite(
    cases={"speed": "tuning/remus_speed", "depth": "tuning/remus_depth", "heading": "tuning/remus_heading"},
    baseline="PIDfossen",
    typical=OPERATING_ENVELOPE["remus100"],
    ku_range={"speed": (10.0, 10000.0), "depth": (0.02, 2.0), "heading": (0.01, 1.0)},  # rpm(/s), rad, rad
    flc_mode={"speed": "incremental", "depth": "absolute", "heading": "absolute"},
    library=("remus100", "controllers.toml"),
    pid_gains={"speed": ("kp", "ki"), "depth": ("kp", "ki"), "heading": ("kp", "ki", "kd")},  # Fossen's depth PI
    budget=96,  # shipped at 96: its FLC speed replicates do not agree there (nor at 192, partly run)
)
SUITES = {"paper": PAPER_SUITE, "remus100": REMUS_SUITE}
TUNING_CASES = PAPER_SUITE.cases
PAPER_FAMILY = PAPER_SUITE.baseline
PID_RANGE = 30.0  # PID gains searched in [K_paper / 30, 30 K_paper] (with 10x the speed PID hit both edges)
MAX_FRACTION = 2.0  # FAPID: |dK| <= 2 K0 ...
_PENALTY = 1e3  # CMA-ES value of a refused or failed proposal, plus its gate violation
GAIN_FLOOR = 0.1  # ... with the scheduled gains projected to >= 0.1 K0, so that no gain changes sign
# the actuator of each loop: (summary suffix, how to get its limit from the scenario)
_ACTUATOR = {"speed": "tau_u", "depth": "tau_q", "heading": "tau_r"}


@dataclass(frozen=True)
class Dim:
    """One tuned parameter: name and range; log-uniform if ``log``."""

    name: str
    lo: float
    hi: float
    log: bool = True

    def value(self, x: float) -> float:
        """Map x in [0, 1] to the parameter's range."""
        x = min(max(float(x), 0.0), 1.0)
        if self.log:
            return float(math.exp(math.log(self.lo) + x * (math.log(self.hi) - math.log(self.lo))))
        return float(self.lo + x * (self.hi - self.lo))


def search_space(family: str, loop: str, base: LoopSpec, suite: TuningSuite = PAPER_SUITE) -> list[Dim]:
    """The tuned parameters of ``family`` on ``loop``; ``base`` is the paper PID (PID) or K0 (FAPID).

    Parameters
    ----------
    family : {"PID", "FLC", "FAPID"}
        The controller family.
    loop : {"speed", "depth", "heading"}
        The tuned loop.
    base : LoopSpec
        The paper PID of the loop (PID) or the FAPID's K0 (its tuned PID).
    suite : TuningSuite
        The vehicle's ranges (default: the paper's).

    Returns
    -------
    list of Dim
        The tuned parameters and their ranges, in the parameters' own units (gains in the loop's units, ``ke``
        and ``kec`` in 1/(error unit) and 1/(error unit per s), ``frac_*`` [-]).
    """
    if family == "PID":
        return [Dim(g, getattr(base, g) / PID_RANGE, getattr(base, g) * PID_RANGE) for g in suite.pid_gains[loop]]
    e, ec = suite.typical[loop]
    # the input universes are [-3, 3]: ke ~ 3 / e puts a typical error at the universe edge
    dims = [Dim("ke", 0.1 / e, 100.0 / e), Dim("kec", 0.1 / ec, 100.0 / ec)]
    if family == "FLC":
        lo, hi = suite.ku_range[loop]
        return [*dims, Dim("ku", lo, hi)]
    if family == "FAPID":
        return [*dims, *(Dim(f"frac_{g}", 0.0, MAX_FRACTION, log=False) for g in ("kp", "ki", "kd"))]
    raise ValueError(f"cannot tune family {family!r}")


def candidate_spec(
    family: str, loop: str, base: LoopSpec, dims: Sequence[Dim], x: np.ndarray, suite: TuningSuite = PAPER_SUITE
) -> LoopSpec:
    """The loop spec of one candidate point ``x`` in the unit cube.

    Parameters
    ----------
    family : {"PID", "FLC", "FAPID"}
        The controller family.
    loop : {"speed", "depth", "heading"}
        The tuned loop.
    base : LoopSpec
        The paper PID of the loop (PID) or the FAPID's K0 (its tuned PID).
    dims : sequence of Dim
        The search space (:func:`search_space`).
    x : ndarray, shape (len(dims),)
        The candidate point in the unit cube [-].
    suite : TuningSuite
        The vehicle's FLC forms (default: the paper's).
    """
    v = {d.name: d.value(xi) for d, xi in zip(dims, x, strict=True)}
    if family == "PID":
        return base.model_copy(update=v)
    if family == "FLC":
        return FLCSpec(ke=v["ke"], kec=v["kec"], ku=v["ku"], flc_mode=suite.flc_mode[loop])
    kd_scale = base.kd if base.kd > 0 else base.kp
    floor = GainBounds(
        kp=(GAIN_FLOOR * base.kp, math.inf), ki=(GAIN_FLOOR * base.ki, math.inf), kd=(GAIN_FLOOR * base.kd, math.inf)
    )
    return FAPIDSpec(
        kp=base.kp, ki=base.ki, kd=base.kd, ke=v["ke"], kec=v["kec"],
        dkp=v["frac_kp"] * base.kp, dki=v["frac_ki"] * base.ki, dkd=v["frac_kd"] * kd_scale, gain_bounds=floor,
    )  # fmt: skip


def start_point(dims: Sequence[Dim]) -> list[float]:
    """CMA-ES's initial mean in the unit cube: the centre, except FAPID's gain increments, which start at zero.

    The centre is the paper's gains for PID; zero increments are the PID the fuzzy layer improves. Started at the
    centre (dK = K0) the search lost 1,920 of 1,920 heading proposals to the gate: the tuned PID sits near Ms = 2,
    so only a small box around it is admissible.
    """
    return [0.0 if d.name.startswith("frac_") else 0.5 for d in dims]


@dataclass(frozen=True)
class TuningCase:
    """A loop's tuning case: the scenario, its seeded draws, and the paper PID's RMSE on each draw."""

    loop: str
    scenario: Scenario
    draws: tuple[Scenario, ...]
    runs: tuple[RunSpec, ...]  # one template run per draw (the paper PID autopilot)
    reference_rmse: np.ndarray  # (n_draws,)

    @property
    def actuator_limit(self) -> float:
        """Limit of the loop's actuator (N or N m)."""
        return self.scenario.actuators.limits(self.scenario.reference.speed.value or 1.0)[_ACTUATOR[self.loop]]


def tuning_case(
    loop: str,
    n_draws: int = N_TUNE_DRAWS,
    seed: int = TUNE_SEED,
    suite: TuningSuite = PAPER_SUITE,
    overrides: dict[str, Any] | None = None,
) -> TuningCase:
    """Build the tuning case of ``loop`` (see module doc).

    Parameters
    ----------
    loop : {"speed", "depth", "heading"}
        The tuned loop.
    n_draws : int
        Number of seeded draws of the case's scenario.
    seed : int
        Seed of the draws.
    suite : TuningSuite
        The vehicle's cases and baseline (default: the paper's).
    overrides : dict, optional
        Dotted assignments applied to the case's scenario (e.g. ``{"simulation.duration": 60.0}`` [s] for a short
        case in tests and measurements); the protocol's cases have none.
    """
    scenario, draws = case_draws(loop, n_draws, seed, suite, overrides)
    runs = tuple(scenario_runs(sc, [suite.baseline], check_stability=False)[0] for sc in draws)
    case = TuningCase(loop, scenario, draws, runs, np.ones(n_draws))
    rmse, _ = _costs_of(case, [runs[0].autopilot])
    return replace(case, reference_rmse=rmse[0])


def case_draws(
    loop: str,
    n_draws: int = N_TUNE_DRAWS,
    seed: int = TUNE_SEED,
    suite: TuningSuite = PAPER_SUITE,
    overrides: dict[str, Any] | None = None,
) -> tuple[Scenario, tuple[Scenario, ...]]:
    """The scenario of ``loop``'s tuning case and its seeded draws, without simulating (see :func:`tuning_case`).

    Parameters
    ----------
    loop : {"speed", "depth", "heading"}
        The tuned loop.
    n_draws : int
        Number of seeded draws of the case's scenario.
    seed : int
        Seed of the draws.
    suite : TuningSuite
        The vehicle's cases (default: the paper's).
    overrides : dict, optional
        Dotted assignments applied to the case's scenario.

    Returns
    -------
    tuple
        (scenario, draws): the case's scenario and its ``n_draws`` drawn scenarios.
    """
    # every active loop of the case takes the paper's printed gains (the pitch loop: the paper's per-degree inner
    # loop); none falls back to the library's tuned PID, so the tuning never depends on its own previous output
    active = load_scenario(suite.cases[loop]).loops
    compared = {"compared_loops": [lp for lp in active if lp != "pitch"], **(overrides or {})}
    scenario = load_scenario(suite.cases[loop], compared)
    return scenario, tuple(draw_scenarios(scenario, n_draws, seed))


def _costs_of(case: TuningCase, autopilots: Sequence[Autopilot]) -> tuple[np.ndarray, np.ndarray]:
    """(RMSE, cost) arrays of shape (n_candidates, n_draws), all candidates x draws in one kernel batch."""
    runs = [replace(run, autopilot=ap) for ap in autopilots for run in case.runs]
    metric = case.scenario.metric
    steps = metric in STEP_CHANNEL  # the overshoot cap needs the trajectory (decimated: metrics stay exact)
    sim = case.scenario.simulation
    if steps:
        sim = sim.model_copy(update={"record_every": OVERSHOOT_RECORD_EVERY})
    results = run_batch_specs(runs, sim, record=steps)
    n_draws = len(case.runs)
    key, act = TRACKED_ERROR_KEY[metric], _ACTUATOR[case.loop]
    rmse = np.empty((len(autopilots), n_draws))
    cost = np.empty_like(rmse)
    for k, res in enumerate(results):
        i, j = divmod(k, n_draws)
        s = res.summary
        rmse[i, j] = s[key]
        tv = s[f"total_variation_{act}"] / (case.actuator_limit * s["simulated_time"])
        bad = res.diverged or not math.isfinite(s[key]) or s[f"saturated_{act}"] > SATURATION_CAP
        if steps and not bad:
            measured = run_step_metrics(res, metric, sim.sample_time * sim.record_every)
            bad = measured is not None and measured["overshoot_max"] > OVERSHOOT_CAP
        cost[i, j] = math.inf if bad else s[key] / case.reference_rmse[j] + EFFORT_WEIGHT * tv
    return rmse, cost


def gate_violation(autopilot: Autopilot, case: TuningCase) -> float:
    """How far a candidate is from admissible: 0 if it passes the gate (see module doc), else > 0.

    A stable candidate that misses the robustness target scores ``max Ms - MS_MAX`` (capped at 100); an unstable
    one scores ``100 + 100 (rho - 1)`` (rho: the largest spectral radius over the vertices, capped at 1e3), so it
    ranks after every stable one. CMA-ES ranks a refused proposal by this, which leads the search back into the
    admissible set.

    Parameters
    ----------
    autopilot : Autopilot
        The candidate.
    case : TuningCase
        The tuning case (scenario, vehicle, actuators and sample time of the gate).
    """
    from auvtrack.control.gate import gate

    sc = case.scenario
    report = gate(
        autopilot, sc.vehicle.nominal(), sc.actuators, sample_time=sc.simulation.sample_time,
        speed=sc.reference.speed.value or 1.0, ms_max=MS_MAX,
    )  # fmt: skip
    if report.passed:
        return 0.0
    if not report.stable:
        return float(min(100.0 + 100.0 * (report.spectral_radius - 1.0), 1e3))
    ms = max((m.ms for m in report.margins.values()), default=0.0)
    return float(min(max(ms - MS_MAX, 0.0), 100.0)) if math.isfinite(ms) else 100.0


@dataclass(frozen=True)
class TuneResult:
    """The best spec of one family on one loop, its cost, and the search record."""

    family: str
    loop: str
    spec: LoopSpec
    cost: float
    baseline_cost: float  # the paper PID's cost on the same case
    evaluations: int  # admissible candidates simulated
    rejected: int  # proposals refused by the gate
    proposals: int = 0  # proposals CMA-ES made (admissible ones beyond the budget in the last generation included)
    replicate: int = 0  # index of the tuning replicate (auvtrack.tuning_replicates); 0: the protocol's seed
    seed: int = TUNE_SEED  # CMA-ES seed


def tune_loop(
    family: str,
    loop: str,
    *,
    others: dict[str, LoopSpec] | None = None,
    n_admissible: int = N_ADMISSIBLE,
    seed: int = TUNE_SEED,
    case: TuningCase | None = None,
    progress: Callable[[int], None] | None = None,
    suite: TuningSuite = PAPER_SUITE,
) -> TuneResult:
    """Tune ``family`` on ``loop`` with CMA-ES until ``n_admissible`` admissible candidates were simulated.

    Parameters
    ----------
    family : "PID", "FLC" or "FAPID"
    loop : "speed", "depth" or "heading"
    others : dict, optional
        Specs of the case's other loops (default: the paper PID's). For FAPID ``others[loop]``, if given, is K0.
    n_admissible : int
        Budget of admissible (gated, simulated) candidates.
    seed : int
        Seed of CMA-ES.
    case : TuningCase, optional
        The loop's tuning case (default: built from ``suite``).
    progress : callable, optional
        Called with the number of admissible candidates simulated in each generation.
    suite : TuningSuite
        The vehicle's cases, baseline and ranges (default: the paper's).
    """
    import cma

    case = case or tuning_case(loop, suite=suite)
    others = dict(others or {})
    paper = case.runs[0].autopilot
    base_ap = paper.model_copy(update={k: v for k, v in others.items() if k != loop and k in case.scenario.loops})
    base = others.get(loop, getattr(paper, loop)) if family == "FAPID" else getattr(paper, loop)
    dims = search_space(family, loop, base, suite)
    es = cma.CMAEvolutionStrategy(
        start_point(dims), 0.25, {"bounds": [0.0, 1.0], "popsize": POPSIZE, "seed": seed, "verbose": -9}
    )
    best_spec, best_cost, n_eval, n_rejected, n_prop = None, math.inf, 0, 0, 0
    while n_eval < n_admissible and n_prop < MAX_PROPOSALS:
        xs = es.ask()
        n_prop += len(xs)
        specs = [candidate_spec(family, loop, base, dims, np.asarray(x), suite) for x in xs]
        aps = [base_ap.model_copy(update={loop: s}) for s in specs]
        violation = np.array([gate_violation(ap, case) for ap in aps])
        ok = violation == 0.0
        values = np.full(len(xs), math.inf)
        idx = [i for i, good in enumerate(ok) if good][: n_admissible - n_eval]
        if idx:
            _, cost = _costs_of(case, [aps[i] for i in idx])
            values[idx] = cost.mean(axis=1)
        n_eval += len(idx)
        n_rejected += int(np.sum(~ok))
        for i in idx:
            if values[i] < best_cost:
                best_spec, best_cost = specs[i], float(values[i])
        # CMA needs a finite value for every proposal: the refused rank after every admissible one, ordered by
        # how far they are from the gate; admissible runs that diverged or saturated rank just before them
        es.tell(xs, [float(v) if np.isfinite(v) else _PENALTY + violation[i] for i, v in enumerate(values)])
        if progress:
            progress(len(idx))
    if best_spec is None:
        raise RuntimeError(f"no admissible {family} candidate on the {loop} loop in {n_prop} proposals")
    _, baseline = _costs_of(case, [paper])
    return TuneResult(family, loop, best_spec, best_cost, float(baseline.mean()), n_eval, n_rejected, n_prop)


TUNED_MARKER = "# --- tuned families"
_BASELINE_LABEL = {"PIDpaper": "paper PID"}  # how the comments of the paper's library have always named it

_FIELDS = {
    "PID": ("type", "kp", "ki", "kd"),
    "FAPID": ("type", "kp", "ki", "kd", "ke", "kec", "dkp", "dki", "dkd", "gain_bounds"),
    "FLC": ("type", "ke", "kec", "ku", "flc_mode"),
}


def _fmt(v: Any) -> str:
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, GainBounds):
        parts = (f"{g} = [{_fmt(lo)}, {'inf' if hi == math.inf else _fmt(hi)}]" for g, (lo, hi) in v)
        return "{ " + ", ".join(parts) + " }"
    return repr(float(f"{v:.6g}"))


def tuned_section(
    results: Sequence[TuneResult], baseline: str = PAPER_FAMILY, *, budget: int = N_ADMISSIBLE, replicates: int = 1
) -> str:
    """TOML text of the tuned families (replaces everything after ``TUNED_MARKER`` in controllers.toml).

    Replicate ``k >= 1`` of a family is written as the family :func:`replicate_name` (``PID_r1``, ...).

    Parameters
    ----------
    results : sequence of TuneResult
        The tuned loops (of every replicate).
    baseline : str
        Name of the baseline family the costs are normalised by (shown in the comments).
    budget : int
        Admissible candidates per stage the results were tuned with (shown in the header).
    replicates : int
        Number of replicates per stage (shown in the header).
    """
    seeds = f"seed {TUNE_SEED}" if replicates == 1 else f"{replicates} replicates, replicate 0 with seed {TUNE_SEED}"
    lines = [
        f"{TUNED_MARKER} (written by `auvtrack tune --write`; {seeds}, {budget} admissible "
        f"candidates per family and loop, {N_TUNE_DRAWS} draws each, gate Ms <= {MS_MAX}) ---"
    ]
    for r in results:
        lines.append("")
        label = _BASELINE_LABEL.get(baseline, baseline)
        name = replicate_name(r.family, r.replicate)
        seed = f", CMA-ES seed {r.seed}" if r.replicate else ""
        lines.append(
            f"# {name} {r.loop}: cost {r.cost:.6g} ({label} {r.baseline_cost:.6g}); "
            f"{r.evaluations} admissible candidates, {r.rejected} proposals refused by the gate{seed}"
        )
        lines.append(f"[controllers.{name}.{r.loop}]")
        # the family's fields, and any other the tuned spec carries away from its default (e.g. a baseline's
        # derivative on the measurement), so that the file holds exactly the spec that was tuned
        fields = type(r.spec).model_fields
        extra = [n for n, f in fields.items() if n not in _FIELDS[r.family] and getattr(r.spec, n) != f.default]
        for field_name in (*_FIELDS[r.family], *extra):
            lines.append(f"{field_name} = {_fmt(getattr(r.spec, field_name))}")
    return "\n".join(lines) + "\n"


def write_tuned(results: Sequence[TuneResult], path: Path, baseline: str = PAPER_FAMILY, **section: Any) -> None:
    """Replace the tuned section of a controller library file.

    Parameters
    ----------
    results : sequence of TuneResult
        The tuned loops.
    path : Path
        The controller library file (TOML); everything from its tuned-section marker on is replaced.
    baseline : str
        Name of the baseline family (comments).
    **section
        ``budget`` and ``replicates``, passed on to :func:`tuned_section`.
    """
    from auvtrack.io import atomic_write_text

    text = path.read_text()
    head = text.split(TUNED_MARKER)[0].rstrip() + "\n\n"
    atomic_write_text(path, head + tuned_section(results, baseline, **section))
