"""Simulating one chunk of a campaign: :func:`run_chunk` here, :func:`chunk_task` on a Dask worker.

A chunk is one call of the compiled batch kernel over its runs and controllers, metrics only; its table (one row
per run and controller, the columns of :mod:`auvtrack.campaign.runner`, and ``failure``: the kinds of
:func:`auvtrack.failures.failure_kinds`, ``""`` when none) depends only on the plan and the chunk index.
"""

from __future__ import annotations

import math
import os
import threading
from collections.abc import Mapping
from typing import Any

import numpy as np

from auvtrack.campaign.plan import CampaignPlan, build_specs, metric_names, plan_from_payload
from auvtrack.campaign.spec import sample_run
from auvtrack.errors import ConfigError
from auvtrack.failures import failure_kinds, failure_label
from auvtrack.sim.runner import RunSpec

__all__ = ["chunk_task", "run_chunk"]

_KERNEL_LOCK = threading.Lock()  # numba's default workqueue layer must not be entered from two threads at once


def _metrics(acc_row: np.ndarray, ts: float, tracks_path: bool) -> dict[str, Any]:
    from auvtrack.sim.result import summarize_accumulators

    # without a reference path the position errors would be distances to the origin: NaN, as for a single run
    return summarize_accumulators(acc_row, ts, tracks_path)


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
                m, diverged, invalid, err, failure = nan_metrics, False, True, errors[i], ""
            else:
                m = _metrics(acc[j], ts, specs[j].tracks_path)
                diverged, invalid, err = bool(m["diverged"]), False, ""
                failure = failure_label(failure_kinds(m))  # auvtrack.failures: the one definition of a failure
                j += 1
            # failed (no metrics: they stop at the divergence or do not exist) is narrower than failure (any kind)
            rows.append({
                "run": i, "controller": ctrl, "chunk": chunk, **p, **{k: m[k] for k in names},
                "diverged": diverged, "invalid": invalid, "failed": diverged or invalid, "failure": failure,
                "error": err,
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
