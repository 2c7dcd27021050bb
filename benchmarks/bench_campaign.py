"""Benchmark: a 10,000-run Monte Carlo campaign of the comprehensive scenario, locally and on a LocalCluster.

The campaign is the shipped ``campaigns/hydrodynamic`` (15 coefficients +-20 %, PID vs FLC vs FAPID, 300 s each,
metrics only): 10,000 runs x 3 controllers = 30,000 closed-loop simulations, in chunks of 500 runs. It runs

1. locally: chunks one after another through the numba-parallel batch kernel on every core;
2. through a two-worker loopback LocalCluster (each worker single-threaded with ``cores // 2`` numba threads),
   timed with the cluster already started and warm (kernel loaded), and also including the cluster's start.

The Dask overhead is ``dask_warm / local - 1`` (target < 20 % for large chunks). The two result tables must be
equal to the last bit. ``run(quick=True)`` does 600 runs instead.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

from auvtrack.campaign import load_campaign, run_campaign


def run(quick: bool = False) -> dict:
    """Time the campaign both ways; returns the wall times [s], throughput and the Dask overhead."""
    from dask.distributed import Client

    from auvtrack.campaign.runner import local_cluster

    runs = 600 if quick else 10_000
    chunk = 100 if quick else 500
    campaign = load_campaign("campaigns/hydrodynamic", {"runs": runs, "chunk_size": chunk})
    warm = load_campaign("campaigns/hydrodynamic", {"runs": 4, "chunk_size": 4, "seed": 1})
    n_sims = runs * len(campaign.controllers)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        run_campaign(warm, tmp / "warm_local", progress=False)  # load the compiled kernel from numba's cache
        t0 = time.perf_counter()
        local = run_campaign(campaign, tmp / "local", progress=False)
        t_local = time.perf_counter() - t0

        t0 = time.perf_counter()
        cluster = local_cluster(2)
        client = Client(cluster)
        run_campaign(warm, tmp / "warm_dask", client=client, progress=False)
        t_start = time.perf_counter() - t0
        try:
            t0 = time.perf_counter()
            dask = run_campaign(campaign, tmp / "dask", client=client, progress=False)
            t_dask = time.perf_counter() - t0
        finally:
            client.close()
            cluster.close()
        equal = local.results.equals(dask.results)
    return {
        "runs": runs,
        "simulations": n_sims,
        "chunk_size": chunk,
        "cores": os.cpu_count(),
        "local_s": t_local,
        "dask_2_workers_s": t_dask,
        "dask_cluster_start_and_warmup_s": t_start,
        "local_sims_per_s": n_sims / t_local,
        "dask_sims_per_s": n_sims / t_dask,
        "dask_overhead": t_dask / t_local - 1.0,
        "bitwise_equal": bool(equal),
    }


if __name__ == "__main__":
    out = run(quick="--quick" in sys.argv)
    for key, value in out.items():
        print(f"{key:34s} {value:.4g}" if isinstance(value, float) else f"{key:34s} {value}")
    print(f"dask overhead {100 * out['dask_overhead']:+.1f}% (target < +20%)")
