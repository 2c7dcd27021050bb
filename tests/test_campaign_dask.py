"""Campaigns on a loopback Dask LocalCluster: same numbers as locally, and completion despite a killed worker."""

from __future__ import annotations

import os
import signal

import pandas as pd
import pytest

from auvtrack.campaign import campaign_from_dict, run_campaign

distributed = pytest.importorskip("dask.distributed")


def _campaign(**changes):
    data = dict(
        name="dask", scenario="paper/comprehensive", controllers=["PID", "FAPID"], runs=16, seed=5, chunk_size=4,
        overrides={"simulation.duration": 15.0},
        vary={"vehicle": {"added_mass": {"dist": "uniform", "lo": 0.8, "hi": 1.2}},
              "initial": {"psi_deg": {"dist": "normal", "mean": 0.0, "std": 10.0, "lo": -30.0, "hi": 30.0}}},
    )  # fmt: skip
    data.update(changes)
    return campaign_from_dict(data)


@pytest.fixture(scope="module")
def client():
    from auvtrack.campaign.runner import local_cluster

    cluster = local_cluster(2)  # loopback only, two worker processes
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_local_cluster_gives_the_same_numbers_to_the_last_bit(client, tmp_path):
    c = _campaign()
    local = run_campaign(c, tmp_path / "local", progress=False)
    dask = run_campaign(c, tmp_path / "dask", client=client, progress=False)
    assert sorted(dask.computed) == list(range(c.n_chunks))
    pd.testing.assert_frame_equal(local.results, dask.results, check_exact=True)


def test_killed_worker_chunks_are_retried_and_every_run_is_there_once(client, tmp_path):
    c = _campaign(runs=24, chunk_size=2, overrides={"simulation.duration": 40.0})
    killed: list[int] = []

    def kill_one_worker(k, n_done, n_total):
        if not killed:
            pids = client.run(os.getpid)  # {worker address: pid}; both workers are busy with a chunk
            pid = sorted(pids.values())[0]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    out = run_campaign(c, tmp_path / "k", client=client, progress=False, on_chunk=kill_one_worker)
    assert killed
    df = out.results
    assert len(df) == c.runs * 2 and not df.duplicated(["run", "controller"]).any()
    assert sorted(out.computed) == list(range(c.n_chunks))  # each chunk written exactly once
    local = run_campaign(c, tmp_path / "local", progress=False)
    pd.testing.assert_frame_equal(local.results, df, check_exact=True)
    assert killed[0] not in client.run(os.getpid).values()  # the worker really died (the nanny restarted it)


def test_scheduler_address_and_dask_local_paths_give_the_same_numbers(client, tmp_path):
    """`--scheduler tcp://...` (an existing cluster, by address) and `--dask-local N` (a cluster of our own)."""
    c = _campaign(runs=8)
    local = run_campaign(c, tmp_path / "local", progress=False)
    by_address = run_campaign(c, tmp_path / "addr", scheduler=client.scheduler.address, progress=False)
    own = run_campaign(c, tmp_path / "own", dask_local=2, progress=False)
    assert client.scheduler.address.startswith("tcp://127.0.0.1:")
    pd.testing.assert_frame_equal(local.results, by_address.results, check_exact=True)
    pd.testing.assert_frame_equal(local.results, own.results, check_exact=True)
