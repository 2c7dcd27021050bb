"""Shared helpers: integrate the model with the kernel's own compiled RK4 step."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

# CI runs on two shared, noisy cores: no per-example deadline, and a fixed example sequence so that a red run can be
# reproduced (property tests still explore hundreds of inputs).
settings.register_profile("auvtrack", deadline=None, derandomize=True)
settings.load_profile("auvtrack")

# the benchmarks package (benchmarks/pure_python.py is a test reference too) lives beside tests/
_ROOT = str(Path(__file__).resolve().parent.parent)
if _ROOT not in sys.path:
    sys.path.insert(0, _ROOT)

from auvtrack.disturbance.waves import N_DIST  # noqa: E402
from auvtrack.model.registry import MODEL_PAPER5  # noqa: E402
from auvtrack.sim.kernel import rk4_step  # noqa: E402


def rk4_integrate(s0, tau, p, h, n_steps, record=False):
    """``n_steps`` kernel RK4 steps of size h with constant tau = (tau_u, tau_q, tau_r), no disturbance.

    Returns the final state, or the (n_steps + 1, 10) trajectory if ``record``.
    """
    s = np.array(s0, dtype=float)
    d = np.zeros(N_DIST)  # no disturbance
    k1, k2, k3, k4, tmp, rel = (np.empty(10) for _ in range(6))
    traj = np.empty((n_steps + 1, 10)) if record else None
    if record:
        traj[0] = s
    t = 0.0
    for i in range(n_steps):
        rk4_step(
            MODEL_PAPER5,
            t,
            s,
            h,
            float(tau[0]),
            float(tau[1]),
            float(tau[2]),
            p,
            d,
            0.0,
            0.0,
            0.0,
            0.0,
            k1,
            k2,
            k3,
            k4,
            tmp,
            rel,
        )
        t += h
        if record:
            traj[i + 1] = s
    return traj if record else s


@pytest.fixture
def cli(monkeypatch, capsys, tmp_path):
    """Run ``auvtrack ARGS`` in-process in an empty working directory; returns (exit code, stdout, stderr).

    ``cli.cwd`` is that directory.
    """
    from auvtrack.cli import main

    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)

    def call(*args):
        monkeypatch.setattr(sys, "argv", ["auvtrack", *map(str, args)])
        with pytest.raises(SystemExit) as info:
            main()
        out = capsys.readouterr()
        code = info.value.code
        return (0 if code is None else code), out.out, out.err

    call.cwd = cwd
    return call
