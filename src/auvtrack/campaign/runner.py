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

Modules (every name is re-exported here, so ``from auvtrack.campaign.runner import ...`` keeps working):

* :mod:`~auvtrack.campaign.plan`: the base scenario resolved and validated once, the runs of a parameter set;
* :mod:`~auvtrack.campaign.chunks`: simulating one chunk, here or as a Dask task;
* :mod:`~auvtrack.campaign.chunk_files`: the chunk files (provenance, checked reading, writing, assembling);
* :mod:`~auvtrack.campaign.directory`: the campaign directory and its manifest;
* this module: :func:`run_campaign`, which runs the missing chunks here or on a Dask cluster.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from auvtrack.campaign.chunk_files import (
    CHUNK_DIR,
    CHUNK_META,
    RESULTS,
    assemble,
    chunk_path,
    finished_chunks,
    read_chunk,
    verify_chunks,
    write_chunk,
)
from auvtrack.campaign.chunks import _metrics as _metrics
from auvtrack.campaign.chunks import chunk_task, run_chunk
from auvtrack.campaign.directory import (
    MANIFEST,
    MANIFEST_KEYS,
    check_directory,
    create_directory,
    plan_from_directory,
    prepare_directory,
    read_manifest,
)
from auvtrack.campaign.plan import (
    PRIMARY_METRIC,
    CampaignPlan,
    build_plan,
    build_specs,
    check_campaign_memory,
    metric_names,
    plan_from_payload,
    primary_metric,
    resolve_scenario_data,
)
from auvtrack.campaign.spec import Campaign
from auvtrack.errors import ConfigError

__all__ = [
    "CHUNK_DIR",
    "CHUNK_META",
    "MANIFEST",
    "MANIFEST_KEYS",
    "PRIMARY_METRIC",
    "RESULTS",
    "CampaignOutcome",
    "CampaignPlan",
    "assemble",
    "build_plan",
    "build_specs",
    "check_campaign_memory",
    "check_directory",
    "chunk_path",
    "chunk_task",
    "create_directory",
    "finished_chunks",
    "local_cluster",
    "metric_names",
    "plan_from_directory",
    "plan_from_payload",
    "prepare_directory",
    "primary_metric",
    "read_chunk",
    "read_manifest",
    "resolve_scenario_data",
    "run_campaign",
    "run_chunk",
    "verify_chunks",
    "write_chunk",
]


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
    with dask_client(client, scheduler, dask_local, bool(pending)) as connected:
        if existing is None:
            create_directory(out, plan)
        return _run_pending(plan, out, done, pending, connected, progress, on_chunk, console)


@contextlib.contextmanager
def dask_client(client: Any, scheduler: str | None, dask_local: int | None, needed: bool):
    """The Dask client to run on (None: run here), connected before any output is touched; closed afterwards.

    Shared by the campaigns and the replicated tuning (:mod:`auvtrack.tuning_replicates`).

    Parameters
    ----------
    client : dask.distributed.Client, optional
        A client the caller already holds (used as is, not closed).
    scheduler : str, optional
        Address of an existing dask.distributed scheduler (``tcp://HOST:PORT``).
    dask_local : int, optional
        Worker processes of a loopback LocalCluster (:func:`local_cluster`).
    needed : bool
        Whether there is work to run (no cluster is started for none).
    """
    if client is not None or not needed or (scheduler is None and dask_local is None):
        yield client
        return
    from dask.distributed import Client

    cluster = None
    try:
        if scheduler is not None:
            try:
                own = Client(scheduler, timeout="20s")
            except Exception as exc:  # any failure to connect is the address's (under load, distributed
                # can also fail to start its IO loop in time: an AssertionError with no message)
                reason = str(exc) or type(exc).__name__
                raise ConfigError("--scheduler", scheduler, f"cannot connect: {reason}") from None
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
