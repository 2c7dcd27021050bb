"""Replicated tuning: every stage of the protocol tuned R times with independent CMA-ES seeds, resumably.

A tuning is an experiment with a seed: the shipped values are one draw of the optimiser's luck. Here every
*stage* (one family on one loop, :func:`auvtrack.tuning.tune_loop`) is tuned ``R`` times with the same case, cost,
gate and budget (``budget`` admissible candidates), and the spread of the replicates' costs answers, per stage,
whether the budget has converged: do the replicates agree within the practical margin
(:data:`auvtrack.comparison.RELEVANCE`, 1 %)?

**Seeds.** Replicate ``k`` of stage (vehicle suite, family, loop) seeds CMA-ES with :func:`replicate_seed`:
replicate 0 uses ``TUNE_SEED`` itself, the seed of every shipped stage, so replicate 0 *is* the shipped protocol
(same values at the same budget); replicate ``k >= 1`` uses the first 32-bit word of
``numpy.random.SeedSequence([TUNE_SEED, k, h(suite), h(family), h(loop)])``, ``h`` the first four bytes
(little-endian) of the SHA-256 of the name: independent across replicates and stages, stable across processes and
machines (Python's ``hash`` is not). The case's draws are the protocol's (seed ``TUNE_SEED``) in every replicate:
only the optimiser's seed changes.

**Order.** Within replicate ``k`` the protocol's order holds: PID first on every loop; FLC and FAPID on a loop are
tuned with the case's other loops at replicate ``k``'s tuned PID, and FAPID's K0 is replicate ``k``'s PID of that
loop. Stages that do not depend on each other (different replicates, PID of different loops, ...) run in parallel
on a Dask client when one is given, else one after another in this process.

**The stage directory** (one JSON file per finished stage, written atomically by this process, so a cluster needs
no shared file system)::

    DIR/PID_heading_r00.json   family, loop, replicate, seed, params (the spec), cost, baseline cost,
                               proposals, admissible and refused counts, seconds, depends_on, settings

``settings`` are the protocol's constants, the budget, the vehicle and a hash of each loop's case (its drawn
scenarios); ``depends_on`` holds a hash of the PID spec each dependent stage was tuned with. A rerun into the same
directory reuses every stage file whose settings match and computes only the missing ones (resume after an
interruption; raising R adds replicates); a file written with other settings is refused, naming the field, before
any work. Infinite gain bounds are written as ``Infinity`` (Python's JSON).
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack import tuning
from auvtrack.comparison import RELEVANCE
from auvtrack.errors import ConfigError

REPLICATES = 5  # the R >= 5
SCHEMA = 1  # version of the stage files' layout
LOOPS = ("speed", "depth", "heading")


def _name_hash(name: str) -> int:
    """A stable 32-bit hash of a name (the first four bytes of its SHA-256, little-endian)."""
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:4], "little")


def replicate_seed(vehicle: str, family: str, loop: str, replicate: int) -> int:
    """CMA-ES seed of replicate ``replicate`` of a stage (see module doc): ``TUNE_SEED`` for replicate 0.

    Parameters
    ----------
    vehicle : str
        Name of the tuning suite (a key of :data:`auvtrack.tuning.SUITES`).
    family : str
        The tuned family.
    loop : str
        The tuned loop.
    replicate : int
        Replicate index (>= 0).

    Returns
    -------
    int
        The seed, in [1, 2**32) (cma reads seed 0 as "from the clock").
    """
    if replicate == 0:
        return tuning.TUNE_SEED
    entropy = [tuning.TUNE_SEED, replicate, _name_hash(vehicle), _name_hash(family), _name_hash(loop)]
    seed = int(np.random.SeedSequence(entropy).generate_state(1, dtype=np.uint32)[0])
    return seed or 1


@dataclass(frozen=True, order=True)
class Stage:
    """One stage: a family tuned on a loop, in one replicate."""

    replicate: int
    family: str
    loop: str

    @property
    def filename(self) -> str:
        """Name of the stage's file in the stage directory."""
        return f"{self.family}_{self.loop}_r{self.replicate:02d}.json"

    def label(self) -> str:
        """Human-readable name, e.g. ``FLC heading #2``."""
        return f"{self.family} {self.loop} #{self.replicate}"


def protocol_settings(vehicle: str, budget: int, case_hashes: dict[str, str]) -> dict[str, Any]:
    """The settings a stage file must share with a rerun to be reused (see module doc).

    Parameters
    ----------
    vehicle : str
        Name of the tuning suite.
    budget : int
        Admissible candidates per stage.
    case_hashes : dict
        Hash of each loop's tuning case (:func:`case_hash`).
    """
    return {
        "schema": SCHEMA, "vehicle": vehicle, "budget": int(budget), "tune_seed": tuning.TUNE_SEED,
        "n_tune_draws": tuning.N_TUNE_DRAWS, "max_proposals": tuning.MAX_PROPOSALS, "popsize": tuning.POPSIZE,
        "effort_weight": tuning.EFFORT_WEIGHT, "saturation_cap": tuning.SATURATION_CAP,
        "overshoot_cap": tuning.OVERSHOOT_CAP, "ms_max": tuning.MS_MAX, "pid_range": tuning.PID_RANGE,
        "max_fraction": tuning.MAX_FRACTION, "gain_floor": tuning.GAIN_FLOOR,
        **{f"case.{lp}": h for lp, h in sorted(case_hashes.items())},
    }  # fmt: skip


def case_hash(vehicle: str, loop: str, overrides: dict[str, Any] | None = None) -> str:
    """SHA-256 (hex) of a loop's tuning case: its drawn scenarios, as JSON (no simulation).

    Parameters
    ----------
    vehicle : str
        Name of the tuning suite.
    loop : str
        The loop.
    overrides : dict, optional
        Dotted assignments applied to the case's scenario (:func:`auvtrack.tuning.tuning_case`).
    """
    return _case_info(vehicle, loop, overrides)[0]


def _case_info(vehicle: str, loop: str, overrides: dict[str, Any] | None) -> tuple[str, tuple[str, ...]]:
    """(hash, active loops) of a loop's tuning case, from its drawn scenarios (no simulation).

    A draw enters the hash without its controller library and with the baseline's autopilot instead: the case
    simulates only that autopilot (the tuned loop replaced by each candidate), so rewriting the library's tuned
    section (``auvtrack tune --write``) leaves the case, and the stage files tuned on it, valid.
    """
    suite = tuning.SUITES[vehicle]
    scenario, draws = tuning.case_draws(loop, tuning.N_TUNE_DRAWS, tuning.TUNE_SEED, suite, overrides)
    dumps = [
        {
            **d.model_dump(mode="json", exclude={"controllers"}),
            "baseline": d.autopilot(suite.baseline).model_dump(mode="json"),
        }
        for d in draws
    ]
    text = json.dumps(dumps, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest(), tuple(scenario.loops)


def _spec_hash(params: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(params, sort_keys=True).encode()).hexdigest()[:16]


def spec_of(record: dict[str, Any]):
    """The tuned loop spec of a stage record (its ``params``)."""
    from pydantic import TypeAdapter

    from auvtrack.control.spec import LoopSpec

    return TypeAdapter(LoopSpec).validate_python(record["params"])


@lru_cache(maxsize=16)
def _case(vehicle: str, loop: str, overrides_json: str) -> tuning.TuningCase:
    # one case per process and loop: a Dask worker builds it once, whatever the number of stages it runs
    overrides = json.loads(overrides_json) or None
    return tuning.tuning_case(loop, tuning.N_TUNE_DRAWS, tuning.TUNE_SEED, tuning.SUITES[vehicle], overrides)


def run_stage(
    vehicle: str,
    stage: Stage,
    budget: int,
    others: dict[str, dict[str, Any]],
    overrides_json: str = "{}",
    progress: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Tune one stage (a pure task: its record depends only on its arguments); the record without settings.

    Parameters
    ----------
    vehicle : str
        Name of the tuning suite.
    stage : Stage
        The stage.
    budget : int
        Admissible candidates.
    others : dict
        Records of the PID stages it depends on, by loop (the other loops' specs; FAPID: K0).
    overrides_json : str
        JSON of the dotted assignments applied to the case's scenario.
    progress : callable, optional
        Called with the admissible candidates simulated in each generation.
    """
    seed = replicate_seed(vehicle, stage.family, stage.loop, stage.replicate)
    specs = {lp: spec_of(rec) for lp, rec in others.items()}
    case = _case(vehicle, stage.loop, overrides_json)
    t0 = time.perf_counter()  # the search alone: the case is built once per process
    r = tuning.tune_loop(
        stage.family, stage.loop, others=specs, n_admissible=budget, seed=seed, case=case, progress=progress,
        suite=tuning.SUITES[vehicle],
    )  # fmt: skip
    return {
        "family": stage.family, "loop": stage.loop, "replicate": stage.replicate, "seed": seed,
        "params": r.spec.model_dump(), "cost": r.cost, "baseline_cost": r.baseline_cost, "proposals": r.proposals,
        "admissible": r.evaluations, "rejected": r.rejected,
        "depends_on": {lp: _spec_hash(rec["params"]) for lp, rec in sorted(others.items())},
        "seconds": time.perf_counter() - t0,
    }  # fmt: skip


def _dependencies(stage: Stage, loops: Sequence[str], active: Sequence[str]) -> list[str]:
    """The loops whose PID (same replicate) ``stage`` is tuned with: the case's other ``active`` loops (what
    :func:`auvtrack.tuning.tune_loop` reads of ``others``); FAPID: its own loop too (K0)."""
    if stage.family == "PID":
        return []
    return [lp for lp in loops if (lp in active and lp != stage.loop) or (lp == stage.loop and stage.family == "FAPID")]


def plan_stages(families: Sequence[str], loops: Sequence[str], replicates: int) -> list[Stage]:
    """Every stage of ``replicates`` replicates, in the protocol's order (PID first within each replicate).

    Parameters
    ----------
    families : sequence of str
        Families to tune; PID is always tuned (the others are tuned with it).
    loops : sequence of str
        Loops to tune.
    replicates : int
        Number of replicates.
    """
    fams = ["PID", *(f for f in tuning.FAMILIES if f in families and f != "PID")]
    return [Stage(k, f, lp) for k in range(replicates) for f in fams for lp in loops]


@dataclass(frozen=True)
class ReplicatedTuning:
    """Outcome of :func:`tune_replicates`: every stage record, and which were computed now or reused."""

    out: Path
    records: dict[Stage, dict[str, Any]]
    computed: list[Stage]
    reused: list[Stage]

    def spread(self) -> list[StageSpread]:
        """The spread of the replicates' costs of each (family, loop) (:func:`spread_report`)."""
        return spread_report(self.records.values())


def _read_stage(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ConfigError(str(path), None, f"not a readable stage file ({exc}); delete it to recompute it") from None


def _check_record(path: Path, record: dict[str, Any], settings: dict[str, Any], stage: Stage) -> None:
    """Refuse a stage file tuned with other settings, naming the first field that differs."""
    old = record.get("settings", {})
    for field in sorted(set(settings) | set(old)):
        if field.startswith("case.") and field.removeprefix("case.") != stage.loop:
            continue  # a stage depends only on its own loop's case
        if old.get(field) != settings.get(field):
            raise ConfigError(
                field, settings.get(field), f"the stage directory {path.parent} holds {path.name}, tuned with "
                f"{field} = {old.get(field)!r}: use another --out, or delete the directory to retune",
            )  # fmt: skip
    got = (record.get("family"), record.get("loop"), record.get("replicate"))
    if got != (stage.family, stage.loop, stage.replicate):
        raise ConfigError(str(path), None, f"holds stage {got}, not {stage.label()}: delete it to recompute it")


def _finished(
    out: Path, stages: Sequence[Stage], settings: dict[str, Any], deps: dict[Stage, list[str]]
) -> dict[Stage, dict[str, Any]]:
    """The records of the stages already in ``out`` that a run with ``settings`` reuses (others refused)."""
    records: dict[Stage, dict[str, Any]] = {}
    for s in stages:
        path = out / s.filename
        if path.exists():
            rec = _read_stage(path)
            _check_record(path, rec, settings, s)
            records[s] = rec
    for s in stages:  # a dependent stage is reused only with the PID it was tuned with
        if s in records and any(Stage(s.replicate, "PID", lp) not in records for lp in deps[s]):
            del records[s]  # its PID is recomputed (the same, being seeded), then so is it
        elif s in records:
            want = {lp: _spec_hash(records[Stage(s.replicate, "PID", lp)]["params"]) for lp in deps[s]}
            if records[s].get("depends_on") != want:
                pids = ", ".join(Stage(s.replicate, "PID", lp).filename for lp in deps[s])
                raise ConfigError("depends_on", None, f"{out / s.filename} was tuned with another PID than {pids}")
    return records


def _atomic_json(path: Path, record: dict[str, Any]) -> None:
    from auvtrack.io import atomic_write_text

    atomic_write_text(path, json.dumps(record, indent=1, sort_keys=True) + "\n")


def tune_replicates(
    out: str | Path,
    *,
    replicates: int = REPLICATES,
    budget: int = tuning.N_ADMISSIBLE,
    families: Sequence[str] = tuning.FAMILIES,
    loops: Sequence[str] = LOOPS,
    vehicle: str = "paper",
    overrides: dict[str, Any] | None = None,
    client: Any = None,
    scheduler: str | None = None,
    dask_local: int | None = None,
    on_stage: Callable[[Stage | None, int, int], None] | None = None,
    on_candidates: Callable[[int], None] | None = None,
) -> ReplicatedTuning:
    """Tune ``replicates`` replicates of every stage into the stage directory ``out`` (see module doc).

    Parameters
    ----------
    out : path
        The stage directory (created; finished stages there are reused, other settings refused).
    replicates : int
        Replicates per stage (>= 1); replicate 0 is the shipped protocol's seed.
    budget : int
        Admissible candidates per stage (>= 1; the protocol's is ``N_ADMISSIBLE``).
    families : sequence of str
        Families to tune (PID is always tuned: the others are tuned with it).
    loops : sequence of str
        Loops to tune.
    vehicle : str
        Tuning suite (``paper`` or ``remus100``).
    overrides : dict, optional
        Dotted assignments applied to every case's scenario (shortened cases in tests and measurements).
    client : dask.distributed.Client, optional
        Run the stages there (in parallel where they do not depend on each other; not closed here).
    scheduler : str, optional
        Address ``tcp://HOST:PORT`` of a dask.distributed scheduler to run the stages on.
    dask_local : int, optional
        Start a loopback Dask LocalCluster of this many worker processes for the stages. Without ``client``,
        ``scheduler`` or ``dask_local`` the stages run in this process. The cluster is started only after every
        check passed, and only if a stage is missing.
    on_stage : callable, optional
        ``on_stage(stage, n_done, n_total)``: once with ``stage=None`` before any stage runs (``n_done`` = the
        stages reused), then after each stage file is written.
    on_candidates : callable, optional
        Called with the admissible candidates of each generation (in-process runs only).

    Returns
    -------
    ReplicatedTuning
    """
    if isinstance(replicates, bool) or not isinstance(replicates, int) or replicates < 1:
        raise ConfigError("--replicates", replicates, "must be an integer >= 1")
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
        raise ConfigError("--budget", budget, "must be an integer >= 1 (admissible candidates per stage)")
    if scheduler is not None and dask_local is not None:
        raise ConfigError("--scheduler", scheduler, "give either --scheduler or --dask-local, not both")
    if dask_local is not None and (isinstance(dask_local, bool) or not isinstance(dask_local, int) or dask_local < 1):
        raise ConfigError("--dask-local", dask_local, "must be an integer >= 1")
    if vehicle not in tuning.SUITES:
        raise ConfigError("--vehicle", vehicle, f"must be one of {', '.join(tuning.SUITES)}")
    for f in families:
        if f not in tuning.FAMILIES:
            raise ConfigError("--family", f, f"must be one of {', '.join(tuning.FAMILIES)}")
    for lp in loops:
        if lp not in tuning.SUITES[vehicle].cases:
            raise ConfigError("loops", lp, f"must be among {', '.join(tuning.SUITES[vehicle].cases)}")
    from auvtrack.io import check_output_dir

    out = check_output_dir(Path(out), "--out")
    info = {lp: _case_info(vehicle, lp, overrides) for lp in loops}
    settings = protocol_settings(vehicle, budget, {lp: h for lp, (h, _) in info.items()})
    stages = plan_stages(families, loops, replicates)
    deps = {s: _dependencies(s, loops, info[s.loop][1]) for s in stages}
    records = _finished(out, stages, settings, deps)  # every check before any work
    reused = [s for s in stages if s in records]
    pending = [s for s in stages if s not in records]
    out.mkdir(parents=True, exist_ok=True)
    computed: list[Stage] = []
    if on_stage is not None:
        on_stage(None, len(reused), len(stages))

    def done(stage: Stage, record: dict[str, Any]) -> None:
        record = {**record, "settings": settings}
        _atomic_json(out / stage.filename, record)
        records[stage] = record
        computed.append(stage)
        if on_stage is not None:
            on_stage(stage, len(reused) + len(computed), len(stages))

    overrides_json = json.dumps(overrides or {}, sort_keys=True)
    from auvtrack.campaign.runner import dask_client

    with dask_client(client, scheduler, dask_local, bool(pending)) as dask:
        if dask is None:
            for s in pending:
                others = {lp: records[Stage(s.replicate, "PID", lp)] for lp in deps[s]}
                done(s, run_stage(vehicle, s, budget, others, overrides_json, on_candidates))
        else:
            _run_dask(dask, vehicle, pending, deps, records, budget, overrides_json, settings, done)
    return ReplicatedTuning(out, dict(sorted(records.items())), computed, reused)


def _run_dask(client, vehicle, pending, deps, records, budget, overrides_json, settings, done) -> None:
    """Submit every pending stage at once; a dependent stage's PID records are futures Dask resolves first."""
    from dask.distributed import as_completed

    tag = hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()[:12]
    futures: dict[Stage, Any] = {}
    for s in pending:  # the protocol's order: every PID is submitted before the stages that need it
        pids = [Stage(s.replicate, "PID", lp) for lp in deps[s]]
        others = {p.loop: futures[p] if p in futures else records[p] for p in pids}
        key = f"auvtrack-tune-{tag}-{s.family}-{s.loop}-r{s.replicate:02d}"
        futures[s] = client.submit(run_stage, vehicle, s, budget, others, overrides_json, key=key, pure=True)
    stage_of = {f.key: s for s, f in futures.items()}
    try:
        for fut in as_completed(list(futures.values())):
            done(stage_of[fut.key], fut.result())
    finally:
        client.cancel([f for f in futures.values() if not f.done()])


@dataclass(frozen=True)
class StageSpread:
    """The replicates' costs of one (family, loop) and whether they agree within the practical margin."""

    family: str
    loop: str
    costs: tuple[float, ...]  # by replicate [-]
    seeds: tuple[int, ...]

    @property
    def min(self) -> float:
        """Lowest cost [-]."""
        return min(self.costs)

    @property
    def median(self) -> float:
        """Median cost [-]."""
        return float(np.median(self.costs))

    @property
    def max(self) -> float:
        """Highest cost [-]."""
        return max(self.costs)

    @property
    def spread(self) -> float:
        """(max - min) / median [-]."""
        return (self.max - self.min) / self.median if self.median > 0 else math.inf

    @property
    def agree(self) -> bool | None:
        """Whether the replicates agree within ``RELEVANCE`` (None with one replicate: cannot tell)."""
        return None if len(self.costs) < 2 else self.spread <= RELEVANCE


def spread_report(records: Sequence[dict[str, Any]] | Any) -> list[StageSpread]:
    """Per (family, loop), the replicates' costs, in the protocol's order.

    Parameters
    ----------
    records : iterable of dict
        Stage records (:attr:`ReplicatedTuning.records` values).
    """
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["family"], r["loop"]), []).append(r)
    order = {f: i for i, f in enumerate(tuning.FAMILIES)}
    out = []
    for (family, loop), rs in sorted(groups.items(), key=lambda kv: (order.get(kv[0][0], 9), LOOPS.index(kv[0][1]))):
        rs = sorted(rs, key=lambda r: r["replicate"])
        out.append(StageSpread(family, loop, tuple(r["cost"] for r in rs), tuple(r["seed"] for r in rs)))
    return out


def tune_results(records: Sequence[dict[str, Any]] | Any) -> list[tuning.TuneResult]:
    """The stage records as :class:`auvtrack.tuning.TuneResult`, by replicate, then family and loop order.

    Parameters
    ----------
    records : iterable of dict
        Stage records (:attr:`ReplicatedTuning.records` values).

    Returns
    -------
    list of TuneResult
        Ready for :func:`auvtrack.tuning.tuned_section` (replicate ``k >= 1`` is written as ``<family>_r<k>``).
    """
    order = {f: i for i, f in enumerate(tuning.FAMILIES)}
    ranked = sorted(records, key=lambda r: (r["replicate"], order.get(r["family"], 9), LOOPS.index(r["loop"])))
    return [_tune_result(r) for r in ranked]


def _tune_result(r: dict[str, Any]) -> tuning.TuneResult:
    return tuning.TuneResult(
        family=r["family"], loop=r["loop"], spec=spec_of(r), cost=r["cost"], baseline_cost=r["baseline_cost"],
        evaluations=r["admissible"], rejected=r["rejected"], proposals=r["proposals"],
        replicate=r["replicate"], seed=r["seed"],
    )  # fmt: skip


RECORD_NAME = "tuning_record.json"  # the shipped replicates' stage records, beside the controller library


def record_path(vehicle: str = "paper") -> Path:
    """The shipped tuning record of a vehicle's suite: ``scenarios/<folder>/tuning_record.json``.

    Parameters
    ----------
    vehicle : str
        A key of :data:`auvtrack.tuning.SUITES`.
    """
    from importlib import resources

    folder = tuning.SUITES[vehicle].library[0]
    return Path(str(resources.files("auvtrack.scenarios").joinpath(folder, RECORD_NAME)))


def write_record(records: Sequence[dict[str, Any]] | Any, path: str | Path) -> None:
    """Write every stage record of a replicated tuning into one JSON file (sorted, atomically).

    Parameters
    ----------
    records : iterable of dict
        Stage records (:attr:`ReplicatedTuning.records` values).
    path : path
        The file (:func:`record_path` for the shipped one).
    """
    from auvtrack.io import atomic_write_text

    order = {f: i for i, f in enumerate(tuning.FAMILIES)}
    ranked = sorted(records, key=lambda r: (order.get(r["family"], 9), LOOPS.index(r["loop"]), r["replicate"]))
    atomic_write_text(Path(path), json.dumps({"schema": SCHEMA, "stages": ranked}, indent=1, sort_keys=True) + "\n")


def read_record(path: str | Path) -> list[dict[str, Any]]:
    """The stage records of a tuning record file (:func:`write_record`).

    Parameters
    ----------
    path : path
        The file.

    Returns
    -------
    list of dict
        The stage records, as in a stage directory.
    """
    data = _read_stage(Path(path))
    if data.get("schema") != SCHEMA:
        raise ConfigError(f"{path}.schema", data.get("schema"), f"must be {SCHEMA}")
    return list(data["stages"])


EDGE = 0.02  # a tuned parameter within 2 % of its search range (in the unit cube) is "at the edge"


def range_edges(records: Sequence[dict[str, Any]] | Any, vehicle: str = "paper") -> dict[tuple[str, str], list[str]]:
    """Per (family, loop), the tuned parameters that end at an edge of their search range, in how many replicates.

    A replicate's parameter is at an edge when it lies within :data:`EDGE` of either end of its range
    (:func:`auvtrack.tuning.search_space`, log-scaled ranges measured in the log). Replicates that agree because they
    all stop at the same edge have found the range, not the optimum: the range should be widened.

    Parameters
    ----------
    records : iterable of dict
        Stage records.
    vehicle : str
        The tuning suite the records were tuned with.

    Returns
    -------
    dict
        ``{(family, loop): ["ki at hi (5 of 5)", ...]}``, empty lists for stages with no parameter at an edge.
    """
    suite = tuning.SUITES[vehicle]
    records = list(records)
    pid = {(r["replicate"], r["loop"]): spec_of(r) for r in records if r["family"] == "PID"}
    counts: dict[tuple[str, str], dict[str, int]] = {}
    totals: dict[tuple[str, str], int] = {}
    for r in records:
        family, loop = r["family"], r["loop"]
        base = pid[(r["replicate"], loop)] if family == "FAPID" else _baseline_spec(vehicle, loop)
        spec = spec_of(r)
        key = (family, loop)
        totals[key] = totals.get(key, 0) + 1
        for d in tuning.search_space(family, loop, base, suite):
            if d.name.startswith("frac_"):  # the FAPID increments' range starts at 0 by design (no increment)
                scale = {"frac_kp": base.kp, "frac_ki": base.ki, "frac_kd": base.kd if base.kd > 0 else base.kp}
                value = getattr(spec, "d" + d.name[5:]) / scale[d.name]
            else:
                value = getattr(spec, d.name)
            x = (math.log(value / d.lo) / math.log(d.hi / d.lo)) if d.log else (value - d.lo) / (d.hi - d.lo)
            side = "lo" if x <= EDGE else "hi" if x >= 1.0 - EDGE else None
            if side and not (d.name.startswith("frac_") and side == "lo"):
                label = f"{d.name} at {side}"
                counts.setdefault(key, {})[label] = counts.setdefault(key, {}).get(label, 0) + 1
    return {k: [f"{lab} ({n} of {totals[k]})" for lab, n in counts.get(k, {}).items()] for k in totals}


@lru_cache(maxsize=16)
def _baseline_spec(vehicle: str, loop: str):
    """The baseline's spec of ``loop`` in its tuning case (the centre of the PID's range; no simulation)."""
    suite = tuning.SUITES[vehicle]
    scenario, _ = tuning.case_draws(loop, 1, tuning.TUNE_SEED, suite)
    return getattr(scenario.autopilot(suite.baseline), loop)


def format_spread(spreads: Sequence[StageSpread], edges: dict[tuple[str, str], list[str]] | None = None) -> str:
    """A Markdown table of :func:`spread_report`: "do the replicates agree?" answered per stage.

    Parameters
    ----------
    spreads : sequence of StageSpread
        The report.
    edges : dict, optional
        :func:`range_edges` of the same records: adds a column naming the parameters that end at a range edge.
    """
    head = f"| stage | replicates | min | median | max | (max - min) / median | agree within {RELEVANCE:.0%}? |"
    rule = "|---|---|---|---|---|---|---|"
    if edges is not None:
        head, rule = head + " at a range edge |", rule + "---|"
    lines = [head, rule]
    answer = {True: "yes", False: "no", None: "one replicate: cannot tell"}
    for s in spreads:
        line = (
            f"| {s.family} {s.loop} | {len(s.costs)} | {s.min:.4g} | {s.median:.4g} | {s.max:.4g} | "
            f"{s.spread:.2%} | {answer[s.agree]} |"
        )
        if edges is not None:
            line += f" {', '.join(edges.get((s.family, s.loop), [])) or '-'} |"
        lines.append(line)
    return "\n".join(lines)
