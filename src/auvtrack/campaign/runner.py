"""Run a campaign in chunks: on this machine through the batch kernel, or on a Dask cluster, resumably.

A campaign of ``runs`` runs is cut into chunks of ``chunk_size`` consecutive run indices. A chunk is one call of
the compiled kernel (``pack_runs`` + ``run_packed(record=False)``, numba-parallel over its
``chunk_size x len(controllers)`` closed-loop runs, metrics only) and one pure task: its result depends only on
the campaign and the chunk index (see :mod:`auvtrack.campaign.spec` for the common random numbers), so a Dask
worker that dies mid-chunk costs only a retry of the same task, with the same numbers.

The output directory::

    DIR/campaign.json            manifest: campaign, resolved base scenario, spec hash, chunk size, version
    DIR/chunks/chunk_00012.parquet   one finished chunk (written to a temporary name, then renamed)
    DIR/results.parquet          every chunk, one row per (run, controller), once all chunks are done

A chunk file exists only if its chunk finished, so rerunning the same campaign into the same directory computes
only the missing chunks; a different campaign (another spec hash) is refused. Every chunk file carries its
provenance in its Parquet schema metadata (key ``auvtrack.chunk``: the spec hash of the campaign that made it, its
chunk index and its run range). Resuming checks every chunk file first and refuses, naming the file and saying to
delete it (it is then recomputed), one that is not a readable Parquet file, was made by another campaign (copied
in by hand, another seed), covers other runs, or does not hold each of its (run, controller) rows exactly once.
Chunk files are written by the process that runs :func:`run_campaign` (the workers return tables), so a cluster
needs no shared file system.

Row columns: ``run``, ``controller``, ``chunk``, every sampled parameter (``vehicle.*`` scale factors,
``initial.*``, ``waves.*``, ``scenario.*``), every metric of :func:`auvtrack.sim.result.summarize_accumulators`
(including the paper's tracked errors ``rms_cross_track`` and ``rms_tracking_3d``), and the flags ``diverged`` (the
kernel stopped the run: NaN or beyond the physical bounds), ``invalid`` (the sampled parameters do not make a
valid scenario; ``error`` says why; metrics NaN) and ``failed = diverged or invalid``. A failed run never stops
the campaign.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import os
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack._version import __version__
from auvtrack.campaign.spec import VEHICLE_GROUPS, Campaign, sample_run, spec_hash
from auvtrack.disturbance.waves import Waves
from auvtrack.errors import ConfigError
from auvtrack.io import atomic_write, atomic_write_text, check_output_dir, output_path
from auvtrack.scenarios.schema import Initial, Scenario
from auvtrack.sim.result import TRACKED_ERROR_KEY
from auvtrack.sim.runner import RunSpec

MANIFEST = "campaign.json"
RESULTS = "results.parquet"
CHUNK_DIR = "chunks"

# the scenario's tracked error (Scenario.metric) as a campaign metric column
PRIMARY_METRIC = TRACKED_ERROR_KEY

_KERNEL_LOCK = threading.Lock()  # numba's default workqueue layer must not be entered from two threads at once


def metric_names() -> list[str]:
    """Names of the metric columns of a campaign table (float columns; flags excluded)."""
    from auvtrack.sim.kernel import N_ACC
    from auvtrack.sim.result import summarize_accumulators

    return [k for k in summarize_accumulators(np.zeros(N_ACC), 1.0) if k != "diverged"]


def _metrics(acc_row: np.ndarray, ts: float, tracks_path: bool) -> dict[str, Any]:
    from auvtrack.sim.result import summarize_accumulators

    # without a reference path the position errors would be distances to the origin: NaN, as for a single run
    return summarize_accumulators(acc_row, ts, tracks_path)


# ------------------------------------------------------------------ the plan: base scenario and runs
def resolve_scenario_data(campaign: Campaign) -> dict[str, Any]:
    """The base scenario's raw data with the campaign's overrides applied and its controller library merged."""
    from auvtrack.scenarios.loader import apply_overrides, merge_controller_library, read_toml

    data, _ = read_toml(campaign.scenario)
    return merge_controller_library(apply_overrides(data, campaign.overrides))


@dataclass
class CampaignPlan:
    """A validated campaign with its base scenario built once (what every chunk needs).

    Attributes
    ----------
    campaign : Campaign
    scenario_data : dict
        The resolved base scenario (overrides applied, controller library merged): JSON-able, self-contained.
    scenario : Scenario
    base_specs : list of RunSpec
        The unperturbed run of each controller, in ``campaign.controllers`` order.
    spec_hash : str
        See :func:`auvtrack.campaign.spec.spec_hash`.
    """

    campaign: Campaign
    scenario_data: dict[str, Any]
    scenario: Scenario
    base_specs: list[RunSpec]
    spec_hash: str
    _refs: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    def payload(self) -> dict[str, Any]:
        """Everything a worker needs to rebuild the plan (no file access)."""
        return {
            "campaign": self.campaign.model_dump(mode="json"),
            "scenario": self.scenario_data,
            "hash": self.spec_hash,
        }


def _scenario(data: Mapping[str, Any]) -> Scenario:
    return Scenario(**data)


def check_campaign_memory(campaign: Campaign, scenario: Scenario) -> None:
    """Refuse (:class:`ConfigError`) a campaign whose chunks or report would exceed the memory limit.

    A chunk simulates ``chunk_size x controllers`` runs without recording (one reference per run when
    ``vary.scenario`` is used, else one shared); the report re-simulates one run of every controller with
    recording on. See :mod:`auvtrack.sim.limits` for the estimate and how to raise the limit.

    Parameters
    ----------
    campaign : Campaign
        The campaign (chunk size, controllers, varied fields).
    scenario : Scenario
        Its resolved base scenario.
    """
    from auvtrack.sim.limits import check_memory

    sim, n_ctrl = scenario.simulation, len(campaign.controllers)
    n_refs = campaign.chunk_size if campaign.vary.scenario else 1
    check_memory(sim, campaign.chunk_size * n_ctrl, record=False, n_references=n_refs,
                 what=f"each chunk of the campaign ({campaign.chunk_size} runs x {n_ctrl} controllers)")  # fmt: skip
    check_memory(sim, n_ctrl, record=True, what="re-simulating a worst run for the campaign report")


def build_plan(campaign: Campaign, *, check_stability: bool = True) -> CampaignPlan:
    """Resolve and validate the base scenario, the controllers and the varied fields of ``campaign``.

    With ``check_stability`` the compared controllers' gains must pass the scenario's stability certificate on
    the nominal vehicle (as for ``auvtrack run``); sampled perturbations are not checked (a destabilising one is
    what a campaign wants to see: it is recorded as diverged).

    Parameters
    ----------
    campaign : Campaign
        The campaign.
    check_stability : bool
        Require the compared controllers to pass the stability check on the nominal vehicle.
    """
    from auvtrack.scenarios.loader import apply_overrides
    from auvtrack.sim.build import scenario_runs

    data = resolve_scenario_data(campaign)
    scenario = _scenario(data)
    check_campaign_memory(campaign, scenario)  # before the references of the base runs are sampled
    for name in campaign.controllers:
        if name not in scenario.controllers:
            raise ConfigError("controllers", name, f"unknown controller; known: {sorted(scenario.controllers)}")
    if campaign.vary.waves and not scenario.disturbance.waves.enabled:
        key = next(iter(campaign.vary.waves))
        raise ConfigError(
            f"vary.waves.{key}", None,
            "the base scenario has no waves: add overrides 'disturbance.waves.enabled' = true",
        )  # fmt: skip
    for key, dist in campaign.vary.scenario.items():
        try:
            _scenario(apply_overrides(data, {key: dist.center}))
        except ConfigError as exc:
            raise ConfigError(f"vary.scenario.{key}", dist.center, f"does not make a valid scenario: {exc}") from None
    metrics = metric_names()
    for m in campaign.metrics:
        if m not in metrics:
            raise ConfigError("metrics", m, f"unknown metric; known: {', '.join(metrics)}")
    base = scenario_runs(scenario, campaign.controllers, check_stability=check_stability)
    return CampaignPlan(campaign, data, scenario, base, spec_hash(campaign, data))


def plan_from_payload(payload: Mapping[str, Any]) -> CampaignPlan:
    """Rebuild a plan from :meth:`CampaignPlan.payload` (on a worker; the driver already checked stability)."""
    from auvtrack.sim.build import scenario_runs

    campaign = Campaign(**payload["campaign"])
    scenario = _scenario(payload["scenario"])
    base = scenario_runs(scenario, campaign.controllers, check_stability=False)
    return CampaignPlan(campaign, dict(payload["scenario"]), scenario, base, payload["hash"])


def primary_metric(plan_or_scenario: CampaignPlan | Scenario) -> str:
    """The campaign metric column of the scenario's tracked error (e.g. ``rms_tracking_3d``)."""
    sc = plan_or_scenario.scenario if isinstance(plan_or_scenario, CampaignPlan) else plan_or_scenario
    return PRIMARY_METRIC[sc.metric]


def build_specs(plan: CampaignPlan, params: Mapping[str, float]) -> list[RunSpec]:
    """The runs (one per controller) of one sampled parameter set ``{column: value}``.

    Used for the campaign and, from the recorded parameters of a results row, to re-simulate a run. Raises
    :class:`ConfigError` if the parameters do not make a valid vehicle or scenario.

    Parameters
    ----------
    plan : CampaignPlan
        The campaign.
    params : mapping
        Sampled parameters ``{column: value}`` (:func:`auvtrack.campaign.spec.sample_run`): vehicle entries are
        scale factors [-], the others in their fields' SI units.
    """
    from auvtrack.scenarios.loader import apply_overrides
    from auvtrack.sim.build import scenario_runs

    generic = {k.removeprefix("scenario."): v for k, v in params.items() if k.startswith("scenario.")}
    if generic:
        scenario = _scenario(apply_overrides(plan.scenario_data, generic))
        specs = scenario_runs(scenario, plan.campaign.controllers, check_stability=False)
        ref = specs[0].reference
        key = hashlib.sha1(np.ascontiguousarray(ref).tobytes()).hexdigest()
        ref = plan._refs.setdefault(key, ref)  # share identical references: pack_runs stores each object once
        if len(plan._refs) > 256:
            plan._refs.clear()
        specs = [dataclasses.replace(s, reference=ref) for s in specs]
    else:
        scenario, specs = plan.scenario, plan.base_specs
    factors: dict[str, float] = {}
    initial: dict[str, float] = {}
    waves: dict[str, float] = {}
    for col, value in params.items():
        table, _, key = col.partition(".")
        if table == "vehicle":
            for member in VEHICLE_GROUPS.get(key, (key,)):
                factors[member] = float(value)
        elif table == "initial":
            initial[key] = float(value)
        elif table == "waves":
            waves[key] = float(value)
    plant = specs[0].plant.scaled(factors) if factors else specs[0].plant
    x0 = Initial(**{**scenario.initial.model_dump(), **initial}).vector() if initial else specs[0].x0
    sea = Waves(**{**scenario.disturbance.waves.model_dump(), **waves}) if waves else specs[0].waves
    return [dataclasses.replace(s, plant=plant, x0=x0, waves=sea) for s in specs]


def run_chunk(plan: CampaignPlan, chunk: int) -> Any:
    """Simulate chunk ``chunk`` of the campaign: a DataFrame, one row per (run, controller) (module doc).

    Pure: the same plan and chunk give the same table, bit for bit, in any process.

    Parameters
    ----------
    plan : CampaignPlan
        The campaign.
    chunk : int
        Chunk index, ``0 <= chunk < campaign.n_chunks``.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    from auvtrack.sim.runner import pack_runs, run_packed

    campaign = plan.campaign
    runs = campaign.chunk_runs(chunk)
    params = [sample_run(campaign, i) for i in runs]
    specs: list[RunSpec] = []
    errors: dict[int, str] = {}
    for i, p in zip(runs, params, strict=True):
        try:
            specs.extend(build_specs(plan, p))
        except (ConfigError, ValueError) as exc:
            errors[i] = str(exc)
    ts = plan.scenario.simulation.sample_time
    acc = np.empty((0, 0))
    if specs:
        with _KERNEL_LOCK:
            _, _, _, acc, _ = run_packed(pack_runs(specs), plan.scenario.simulation, record=False)
    names = metric_names()
    nan_metrics = dict.fromkeys(names, math.nan)
    rows = []
    j = 0
    for i, p in zip(runs, params, strict=True):
        for ctrl in campaign.controllers:
            if i in errors:
                m, diverged, invalid, err = nan_metrics, False, True, errors[i]
            else:
                m = _metrics(acc[j], ts, specs[j].tracks_path)
                diverged, invalid, err = bool(m["diverged"]), False, ""
                j += 1
            rows.append({
                "run": i, "controller": ctrl, "chunk": chunk, **p, **{k: m[k] for k in names},
                "diverged": diverged, "invalid": invalid, "failed": diverged or invalid, "error": err,
            })  # fmt: skip
    df = pd.DataFrame(rows)
    df["run"] = df["run"].astype("int64")
    df["chunk"] = df["chunk"].astype("int64")
    return df


# ------------------------------------------------------------------ worker entry point (Dask)
_PLANS: dict[str, CampaignPlan] = {}


def chunk_task(payload: Mapping[str, Any], chunk: int) -> Any:
    """Dask task: the table of one chunk. Pure and idempotent; the plan is cached per worker process.

    ``AUVTRACK_NUMBA_THREADS`` in the worker's environment (set by :func:`local_cluster`) caps the kernel's
    threads, so that several workers on one machine share its cores instead of oversubscribing them.

    Parameters
    ----------
    payload : mapping
        :meth:`CampaignPlan.payload` of the campaign (key ``"hash"`` identifies the cached plan).
    chunk : int
        Chunk index.

    Returns
    -------
    pandas.DataFrame
        The table of :func:`run_chunk`.
    """
    threads = os.environ.get("AUVTRACK_NUMBA_THREADS")
    if threads:
        import numba

        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    plan = _PLANS.get(payload["hash"])
    if plan is None:
        if len(_PLANS) > 4:
            _PLANS.clear()
        plan = _PLANS[payload["hash"]] = plan_from_payload(payload)
    return run_chunk(plan, chunk)


# ------------------------------------------------------------------ the output directory
def chunk_path(out: Path, chunk: int) -> Path:
    """Path of the file of chunk ``chunk``.

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    chunk : int
        Chunk index.
    """
    return Path(out) / CHUNK_DIR / f"chunk_{chunk:05d}.parquet"


def finished_chunks(out: str | Path) -> set[int]:
    """Indices of the chunks whose files exist in ``out`` (each written atomically: present = complete)."""
    folder = Path(out) / CHUNK_DIR
    done = set()
    for p in folder.glob("chunk_*.parquet"):
        try:
            done.add(int(p.stem.removeprefix("chunk_")))
        except ValueError:
            continue
    return done


MANIFEST_KEYS = ("spec_hash", "chunk_size", "n_chunks", "runs", "controllers", "campaign", "scenario")
_MANIFEST_FIX = "restore it, or delete the directory and run the campaign again"


def read_manifest(out: str | Path) -> dict[str, Any]:
    """The manifest of a campaign directory (:class:`ConfigError` naming the file if it is absent or damaged)."""
    path = Path(out) / MANIFEST
    if not path.is_file():
        raise ConfigError("directory", str(out), f"is not a campaign directory (no {MANIFEST})")
    try:
        data = json.loads(path.read_text())
    except RecursionError:
        raise ConfigError(str(path), None, f"damaged campaign manifest (nested too deeply); {_MANIFEST_FIX}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), None, f"damaged campaign manifest (not JSON: {exc}); {_MANIFEST_FIX}") from None
    if not isinstance(data, dict):
        raise ConfigError(str(path), None, f"damaged campaign manifest (not a JSON object); {_MANIFEST_FIX}")
    missing = [k for k in MANIFEST_KEYS if k not in data]
    if missing:
        raise ConfigError(
            str(path), None, f"damaged campaign manifest: missing key(s) {', '.join(missing)}; {_MANIFEST_FIX}"
        )
    return data


# ------------------------------------------------------------------ chunk files and their provenance
CHUNK_META = "auvtrack.chunk"  # Parquet schema metadata key of a chunk file: JSON provenance (module doc)
_DELETE_CHUNK = "delete this chunk file to have it recomputed"


def _chunk_provenance(plan: CampaignPlan, chunk: int) -> dict[str, Any]:
    runs = plan.campaign.chunk_runs(chunk)
    return {"spec_hash": plan.spec_hash, "chunk": chunk, "runs": [runs.start, runs.stop], "version": __version__}


def read_chunk(path: str | Path, plan: CampaignPlan, chunk: int) -> Any:
    """The table of a chunk file after checking it belongs to chunk ``chunk`` of ``plan`` (module doc).

    Raises :class:`ConfigError` naming the file, what is wrong and what to do when the file is not a readable
    Parquet file, carries no or another campaign's provenance, covers other runs, or misses or repeats a row.

    Parameters
    ----------
    path : str or Path
        The chunk file.
    plan : CampaignPlan
        The campaign.
    chunk : int
        The chunk index the file must hold.

    Returns
    -------
    pandas.DataFrame
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    try:
        if not path.is_file():
            raise ValueError("not a regular file")
        table = pq.read_table(path)
    except (pa.ArrowException, ValueError, OSError) as exc:
        if isinstance(exc, PermissionError):
            raise
        raise ConfigError(str(path), None, f"not a readable Parquet file (truncated, empty or damaged: {exc}); "
                          f"{_DELETE_CHUNK}") from None  # fmt: skip
    raw = (table.schema.metadata or {}).get(CHUNK_META.encode())
    try:
        prov = json.loads(raw) if raw is not None else None
    except (json.JSONDecodeError, UnicodeDecodeError):
        prov = None
    if not isinstance(prov, dict):
        raise ConfigError(str(path), None, f"carries no campaign provenance (not written by this campaign); "
                          f"{_DELETE_CHUNK}")  # fmt: skip
    want = _chunk_provenance(plan, chunk)
    if prov.get("spec_hash") != want["spec_hash"]:
        raise ConfigError(
            str(path), None,
            f"was made by another campaign (spec hash {str(prov.get('spec_hash'))[:12]} != {plan.spec_hash[:12]}: "
            f"another seed, scenario or distribution); {_DELETE_CHUNK}",
        )  # fmt: skip
    if prov.get("chunk") != chunk or prov.get("runs") != want["runs"]:
        raise ConfigError(
            str(path), None,
            f"holds chunk {prov.get('chunk')} (runs {prov.get('runs')}), not chunk {chunk} (runs {want['runs']}); "
            f"{_DELETE_CHUNK}",
        )  # fmt: skip
    df = table.to_pandas()
    expected = {(i, ctrl) for i in plan.campaign.chunk_runs(chunk) for ctrl in plan.campaign.controllers}
    if not {"run", "controller"} <= set(df.columns):
        raise ConfigError(str(path), None, f"has no run/controller columns; {_DELETE_CHUNK}")
    pairs = list(zip(df["run"].tolist(), df["controller"].tolist(), strict=True))
    if len(pairs) != len(expected) or set(pairs) != expected:
        dup = len(pairs) - len(set(pairs))
        raise ConfigError(
            str(path), None,
            f"holds {len(pairs)} rows ({dup} duplicated, {len(expected - set(pairs))} missing) where chunk {chunk} "
            f"has {len(expected)} (one per run and controller); {_DELETE_CHUNK}",
        )  # fmt: skip
    return df


def verify_chunks(out: str | Path, plan: CampaignPlan) -> set[int]:
    """Check every chunk file of a campaign directory with :func:`read_chunk`; returns the finished chunks.

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    plan : CampaignPlan
        The campaign.

    Returns
    -------
    set of int
        Indices of the finished chunks.
    """
    done = finished_chunks(out)
    for k in sorted(done):
        if k >= plan.campaign.n_chunks:
            n = plan.campaign.n_chunks
            reason = f"is beyond the campaign's {n} chunk(s); {_DELETE_CHUNK}"
            raise ConfigError(str(chunk_path(Path(out), k)), None, reason)
        read_chunk(chunk_path(Path(out), k), plan, k)
    return done


def prepare_directory(out: str | Path, plan: CampaignPlan) -> set[int]:
    """Create or check the campaign directory; returns the chunks already finished there.

    Refuses (:class:`ConfigError`) a directory that holds another campaign (a different spec hash), was made
    with another chunk size, or is not empty and not a campaign directory.

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    plan : CampaignPlan
        The campaign.

    Returns
    -------
    set of int
        Indices of the finished chunks (empty for a new directory).
    """
    done = check_directory(out, plan)
    if done is None:
        create_directory(out, plan)
    return done or set()


def check_directory(out: str | Path, plan: CampaignPlan) -> set[int] | None:
    """Check the campaign directory without writing anything: the verified finished chunks, or None if it is new.

    Raises :class:`ConfigError` as :func:`prepare_directory` does, and for a path that cannot be a directory.

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    plan : CampaignPlan
        The campaign.
    """
    out = Path(out)
    manifest_path = out / MANIFEST
    c = plan.campaign
    check_output_dir(out, "--out")
    if manifest_path.is_file():
        old = read_manifest(out)
        if old.get("spec_hash") != plan.spec_hash:
            raise ConfigError(
                "out", str(out),
                f"holds results of a different campaign (spec hash {str(old.get('spec_hash'))[:12]} != "
                f"{plan.spec_hash[:12]}); choose another output directory or delete this one",
            )  # fmt: skip
        if old.get("chunk_size") != c.chunk_size:
            raise ConfigError(
                "chunk_size", c.chunk_size,
                f"differs from the chunk size {old.get('chunk_size')} of the campaign already in {out}; "
                "rerun with that chunk size to continue it",
            )  # fmt: skip
        return verify_chunks(out, plan)  # before computing anything: a damaged or foreign chunk is named now
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigError("out", str(out), "exists and is not a campaign directory (choose a new or empty one)")
    return None


def create_directory(out: str | Path, plan: CampaignPlan) -> None:
    """Write the manifest and the chunk folder of a new campaign directory (checked by :func:`check_directory`).

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    plan : CampaignPlan
        The campaign.
    """
    out, c = Path(out), plan.campaign
    manifest = {
        "spec_hash": plan.spec_hash,
        "name": c.name,
        "chunk_size": c.chunk_size,
        "n_chunks": c.n_chunks,
        "runs": c.runs,
        "controllers": c.controllers,
        "version": __version__,
        "campaign": c.model_dump(mode="json"),
        "scenario": plan.scenario_data,
    }
    atomic_write_text(output_path(out, MANIFEST), json.dumps(manifest, indent=1, default=str))
    (out / CHUNK_DIR).mkdir(parents=True, exist_ok=True)


def plan_from_directory(out: str | Path) -> CampaignPlan:
    """The plan recorded in a campaign directory's manifest (for the report and re-simulations)."""
    m = read_manifest(out)
    path = Path(out) / MANIFEST
    try:
        plan = plan_from_payload({"campaign": m["campaign"], "scenario": m["scenario"], "hash": m["spec_hash"]})
    except (ConfigError, TypeError) as exc:
        raise ConfigError(str(path), None, f"damaged campaign manifest ({exc}); {_MANIFEST_FIX}") from None
    if spec_hash(plan.campaign, plan.scenario_data) != plan.spec_hash:
        raise ConfigError(str(path), None, f"damaged campaign manifest (its spec hash does not match the campaign it "
                          f"records: edited by hand?); {_MANIFEST_FIX}")  # fmt: skip
    return plan


def write_chunk(out: str | Path, chunk: int, table: Any, plan: CampaignPlan) -> Path:
    """Write one chunk's table atomically (temporary file, then rename), with its provenance (module doc).

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    chunk : int
        Chunk index.
    table : pandas.DataFrame
        The chunk's table (:func:`run_chunk`).
    plan : CampaignPlan
        The campaign.

    Returns
    -------
    Path
        The chunk file written.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrow = pa.Table.from_pandas(table, preserve_index=False)
    meta = {CHUNK_META: json.dumps(_chunk_provenance(plan, chunk))}
    arrow = arrow.replace_schema_metadata({**(arrow.schema.metadata or {}), **meta})
    target = output_path(out, CHUNK_DIR, chunk_path(Path(out), chunk).name)  # stays inside out, links followed
    return atomic_write(target, lambda p: pq.write_table(arrow, p))


def assemble(out: str | Path, plan: CampaignPlan) -> Any:
    """Concatenate every chunk file into ``results.parquet`` after checking each (run, controller) is there once.

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    plan : CampaignPlan
        The campaign.

    Returns
    -------
    pandas.DataFrame
        The whole campaign table, sorted by run and controller (also written to ``results.parquet``).
    """
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out)
    c = plan.campaign
    missing = sorted(set(range(c.n_chunks)) - finished_chunks(out))
    if missing:
        raise ConfigError(str(out / CHUNK_DIR), None, f"campaign incomplete: chunk(s) {missing[:10]} missing; "
                          "rerun the campaign to compute them")  # fmt: skip
    df = pd.concat([read_chunk(chunk_path(out, k), plan, k) for k in range(c.n_chunks)], ignore_index=True)
    order = {name: i for i, name in enumerate(c.controllers)}
    df = df.sort_values(["run", "controller"], key=lambda s: s.map(order) if s.name == "controller" else s)
    df = df.reset_index(drop=True)
    pairs = set(zip(df["run"], df["controller"], strict=True))
    if len(df) != c.runs * len(c.controllers) or len(pairs) != len(df):  # read_chunk checked each: cannot happen
        raise RuntimeError(f"campaign table has {len(df)} rows for {c.runs} runs x {len(c.controllers)} controllers")
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = {"auvtrack.spec_hash": plan.spec_hash, "auvtrack.version": __version__,
            "auvtrack.campaign": json.dumps(c.model_dump(mode="json"))}  # fmt: skip
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    atomic_write(output_path(out, RESULTS), lambda p: pq.write_table(table, p))
    return df


# ------------------------------------------------------------------ running
@dataclass
class CampaignOutcome:
    """What :func:`run_campaign` did.

    Attributes
    ----------
    directory : Path
    results : DataFrame
        The whole campaign table (one row per run and controller).
    computed : list of int
        Chunks computed by this call, in completion order.
    reused : list of int
        Chunks found finished in the directory (not recomputed).
    plan : CampaignPlan
    """

    directory: Path
    results: Any
    computed: list[int]
    reused: list[int]
    plan: CampaignPlan


def _progress(enabled: bool, console=None):
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("runs"),
        TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), console=console, disable=not enabled,
    )  # fmt: skip


def _run_local(plan, pending, on_done):
    for k in pending:
        on_done(k, run_chunk(plan, k))


def local_cluster(n_workers: int, **kwargs: Any):
    """A loopback-only LocalCluster of ``n_workers`` single-threaded processes sharing the cores for numba."""
    from dask.distributed import LocalCluster

    if n_workers < 1:
        raise ConfigError("--dask-local", n_workers, "must be >= 1")
    threads = max(1, (os.cpu_count() or 1) // n_workers)
    opts = dict(n_workers=n_workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                dashboard_address=None, env={"AUVTRACK_NUMBA_THREADS": str(threads)})  # fmt: skip
    opts.update(kwargs)
    return LocalCluster(**opts)


def _run_dask(plan, pending, on_done, client):
    from dask.distributed import as_completed

    payload = plan.payload()
    futures = {
        client.submit(chunk_task, payload, k, key=f"auvtrack-chunk-{plan.spec_hash[:16]}-{k:05d}", pure=True): k
        for k in pending
    }
    try:
        for fut in as_completed(list(futures)):
            k = futures[fut]
            on_done(k, fut.result())
            fut.release()
    finally:
        client.cancel([f for f in futures if not f.done()])


def run_campaign(
    campaign: Campaign,
    out: str | Path,
    *,
    scheduler: str | None = None,
    dask_local: int | None = None,
    client: Any = None,
    chunk_size: int | None = None,
    progress: bool = True,
    on_chunk: Callable[[int, int, int], None] | None = None,
    console: Any = None,
) -> CampaignOutcome:
    """Run (or continue) ``campaign`` into directory ``out``.

    Parameters
    ----------
    campaign : Campaign
    out : path
        Campaign directory (created; an interrupted campaign there is continued, see the module doc).
    scheduler : str, optional
        Address of an existing dask.distributed scheduler (``tcp://HOST:PORT``): the chunks run there.
    dask_local : int, optional
        Start a loopback LocalCluster with this many worker processes for the campaign.
    client : dask.distributed.Client, optional
        Use this client (takes precedence over ``scheduler`` and ``dask_local``; not closed here).
    chunk_size : int, optional
        Overrides ``campaign.chunk_size``.
    progress : bool
        Show a progress bar with ETA (rich).
    on_chunk : callable, optional
        ``on_chunk(chunk, n_done, n_chunks)`` after each chunk file is written.

    Returns
    -------
    CampaignOutcome
        With the full results table (also in ``out/results.parquet``).

    Without ``scheduler``, ``dask_local`` or ``client`` the chunks run in this process, one after another, each
    using every core (numba-parallel over the batch). Whichever way, the same campaign gives the same numbers.
    """
    if chunk_size is not None:
        campaign = Campaign(**{**campaign.model_dump(mode="json"), "chunk_size": chunk_size})
    if scheduler is not None and dask_local is not None:
        raise ConfigError("--scheduler", scheduler, "give either --scheduler or --dask-local, not both")
    plan = build_plan(campaign)
    out = Path(out)
    existing = check_directory(out, plan)  # nothing is written before every check (and the cluster) passed
    done = existing or set()
    pending = [k for k in range(campaign.n_chunks) if k not in done]
    with _cluster(client, scheduler, dask_local, bool(pending)) as dask_client:
        if existing is None:
            create_directory(out, plan)
        return _run_pending(plan, out, done, pending, dask_client, progress, on_chunk, console)


@contextlib.contextmanager
def _cluster(client: Any, scheduler: str | None, dask_local: int | None, needed: bool):
    """The Dask client to run on (None: run here), connected before the campaign directory is touched."""
    if client is not None or not needed or (scheduler is None and dask_local is None):
        yield client
        return
    from dask.distributed import Client

    cluster = None
    try:
        if scheduler is not None:
            try:
                own = Client(scheduler, timeout="20s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise ConfigError("--scheduler", scheduler, f"cannot connect: {exc}") from None
        else:
            cluster = local_cluster(int(dask_local))
            own = Client(cluster)
        try:
            yield own
        finally:
            own.close()
    finally:
        if cluster is not None:
            cluster.close()


def _run_pending(plan, out, done, pending, dask_client, progress, on_chunk, console) -> CampaignOutcome:
    campaign = plan.campaign
    computed: list[int] = []
    n_ctrl = len(campaign.controllers)
    with _progress(progress, console) as bar:
        task = bar.add_task(campaign.name, total=campaign.runs,
                            completed=sum(len(campaign.chunk_runs(k)) for k in done))  # fmt: skip

        def on_done(k: int, table: Any) -> None:
            if len(table) != len(campaign.chunk_runs(k)) * n_ctrl:
                raise RuntimeError(f"chunk {k} returned {len(table)} rows")
            write_chunk(out, k, table, plan)
            computed.append(k)
            bar.advance(task, len(campaign.chunk_runs(k)))
            if on_chunk is not None:
                on_chunk(k, len(done) + len(computed), campaign.n_chunks)

        if pending:
            if dask_client is not None:
                _run_dask(plan, pending, on_done, dask_client)
            else:
                _run_local(plan, pending, on_done)
    results = assemble(out, plan)
    return CampaignOutcome(out, results, computed, sorted(done), plan)
