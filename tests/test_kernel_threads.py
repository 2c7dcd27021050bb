"""The batch kernel's threads and its per-model compilation (:func:`auvtrack.sim.kernel.run_batch`)."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import threading
import time

import numba
import numpy as np
import pytest

from auvtrack.scenarios.loader import load_scenario
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.runner import pack_runs, run_packed


@pytest.fixture(scope="module")
def varied_batch():
    """21 different runs (4 controllers, each from several initial offsets): more runs than chunks divide evenly."""
    sc = load_scenario("paper/comprehensive", {"simulation.duration": 20.0})
    base = scenario_runs(sc)
    offsets = np.zeros_like(base[0].x0)
    specs = []
    for k in range(21):
        offsets[1] = -5.0 + 0.4 * k  # east offset from the path [m]
        spec = base[k % len(base)]
        specs.append(dataclasses.replace(spec, x0=spec.x0 + offsets, label=f"{spec.label}-{k}"))
    return sc, specs


def _run(specs, sim, threads):
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        return run_packed(pack_runs(specs), sim, record=True)
    finally:
        numba.set_num_threads(before)


def test_results_do_not_depend_on_threads_or_chunking(varied_batch):
    sc, specs = varied_batch
    one = _run(specs, sc.simulation, 1)
    two = _run(specs, sc.simulation, 2)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a, b)
    # the runs differ (else the comparison above proves little), and each equals itself run alone
    assert np.ptp(one[3][:, 0]) > 0.0
    for i in (0, 6, 20):
        alone = _run([specs[i]], sc.simulation, 2)
        for batch_part, single in zip(one[1:], alone[1:], strict=True):
            np.testing.assert_array_equal(batch_part[i], single[0])


_PROBE = """
import json, sys
from auvtrack.control.dffl import DFFL_BY_MODEL
from auvtrack.model import remus100
from auvtrack.model.registry import MODEL_PAPER5, MODEL_REMUS100
from auvtrack.scenarios.loader import load_scenario
from auvtrack.sim import kernel
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.runner import run_batch_specs

sc = load_scenario("paper/comprehensive", {"simulation.duration": 0.05})
run_batch_specs(scenario_runs(sc, ["FAPID", "DFFL"]), sc.simulation)
compiled = {
    "paper batch loop": kernel._BATCH_LOOPS[MODEL_PAPER5].signatures,
    "paper DFFL": DFFL_BY_MODEL[MODEL_PAPER5].signatures,
    "REMUS batch loop": kernel._BATCH_LOOPS[MODEL_REMUS100].signatures,
    "REMUS DFFL": DFFL_BY_MODEL[MODEL_REMUS100].signatures,
    "REMUS rhs": remus100.rhs.signatures,
    "REMUS inverse": remus100.input_for_acceleration.signatures,
}
json.dump({k: len(v) for k, v in compiled.items()}, sys.stdout)
"""


def test_a_paper_run_compiles_no_remus_code(tmp_path):
    # a fresh process with an empty numba cache: what a paper run compiles is all that exists afterwards
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    proc = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    counts = json.loads(proc.stdout.strip().splitlines()[-1])
    assert counts["paper batch loop"] == 1 and counts["paper DFFL"] == 1
    assert counts["REMUS batch loop"] == counts["REMUS DFFL"] == 0
    assert counts["REMUS rhs"] == counts["REMUS inverse"] == 0


def test_a_failing_chunk_stops_the_other_threads_and_is_raised(monkeypatch):
    from types import SimpleNamespace

    from auvtrack.model.registry import MODEL_PAPER5
    from auvtrack.sim import kernel

    done, lock = [], threading.Lock()

    def fake_loop(lo, hi, *arrays):  # stands for the compiled loop: records its chunks, fails on one
        time.sleep(0.02)
        with lock:
            done.append(lo)
        if lo == 8:
            raise FloatingPointError("chunk 8")

    monkeypatch.setitem(kernel._BATCH_LOOPS, MODEL_PAPER5, fake_loop)
    n = 64  # 2 threads x 8 chunks of 4 runs
    args = [None] * 20
    args[0], args[5] = np.zeros((n, 10)), SimpleNamespace(out_grid=np.zeros((1, 3)))
    before = numba.get_num_threads()
    numba.set_num_threads(2)
    try:
        with pytest.raises(FloatingPointError, match="chunk 8"):
            kernel.run_batch(MODEL_PAPER5, *args)
    finally:
        numba.set_num_threads(before)
    assert 8 in done and len(done) < 16  # the threads stopped taking chunks after the failure
