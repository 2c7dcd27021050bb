"""The C reference of the closed-loop step (benchmarks/c_reference/closed_loop.c) reproduces the kernel.

The benchmark compares the kernel's speed with this C code, so the comparison is like for like only if both
compute the same closed loop: the comprehensive FAPID case (pursuit guidance, three table-driven FAPID loops,
pitch PID, 2-substep RK4) must agree state by state over the whole run.
"""

from __future__ import annotations

import numpy as np
import pytest
from benchmarks.bench_c_reference import comprehensive_fapid, find_compiler, run_c

from auvtrack.control.laws import CP, CT_DFFL
from auvtrack.model.paper5dof import STATE
from auvtrack.sim.kernel import LOOP

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="no C compiler")


def test_c_reference_reproduces_kernel_trajectory():
    from auvtrack.sim.runner import pack_runs, run_packed

    sc, spec = comprehensive_fapid()
    arrays = pack_runs([spec])
    _, rec_k, _, acc_k, final_k = run_packed(arrays, sc.simulation, record=True)
    rec_c, acc_c, final_c = run_c(arrays, sc.simulation, record=True)
    assert rec_c.shape == rec_k.shape == (1, sc.simulation.n_steps, 10)
    assert np.all(np.isfinite(rec_c))
    # the run goes somewhere: 300 s at ~1.5 m/s and a 20 m dive
    assert rec_k[0, -1, STATE.x] > 300.0 and rec_k[0, -1, STATE.z] > 15.0
    np.testing.assert_allclose(rec_c, rec_k, rtol=0, atol=1e-9)
    np.testing.assert_allclose(final_c, final_k, rtol=0, atol=1e-9)
    np.testing.assert_allclose(acc_c, acc_k, rtol=1e-9, atol=1e-9)


def test_c_reference_batch_of_perturbed_runs():
    """Each scenario of a batch uses its own row (initial state, gains), in C as in the kernel."""
    from auvtrack.sim.runner import pack_runs, run_packed

    sc, spec = comprehensive_fapid(40.0)
    arrays = pack_runs([spec] * 3)
    arrays["x0"][1, STATE.y] = 2.0
    arrays["ctl"][2, LOOP.speed, CP.kp] *= 0.5
    _, rec_k, _, acc_k, _ = run_packed(arrays, sc.simulation, record=True)
    rec_c, acc_c, _ = run_c(arrays, sc.simulation, record=True)
    assert np.max(np.abs(rec_k[1] - rec_k[0])) > 1.0  # the rows really differ
    np.testing.assert_allclose(rec_c, rec_k, rtol=0, atol=1e-9)
    np.testing.assert_allclose(acc_c, acc_k, rtol=1e-9, atol=1e-9)


def test_c_reference_rejects_what_it_does_not_implement():
    from auvtrack.scenarios import scenario_runs
    from auvtrack.sim.runner import pack_runs

    sc, _ = comprehensive_fapid(1.0)
    dffl = scenario_runs(sc, ["FAPID"])[0]
    arrays = pack_runs([dffl])
    arrays["ctl"][0, LOOP.speed, CP.type] = CT_DFFL
    with pytest.raises(ValueError, match="DFFL"):
        run_c(arrays, sc.simulation)
