"""How much memory a simulation needs, estimated before anything is allocated, and the limit it must respect.

A long ``simulation.duration`` or a tiny ``simulation.sample_time`` makes the kernel's arrays grow without bound
(one recorded sample of one run holds ``10 + N_SIG`` float64 values; the references hold ``N_REF`` per sample).
Rather than let numpy fail half-way with an ``ArrayMemoryError`` (or the machine swap), every command checks the
estimate first and refuses with a :class:`~auvtrack.errors.ConfigError` naming the fields that set the size.

The limit is :data:`DEFAULT_MAX_MEMORY_GB` GiB; set the environment variable ``AUVTRACK_MAX_MEMORY_GB`` to
raise (or lower) it, e.g. ``AUVTRACK_MAX_MEMORY_GB=32 auvtrack run ...``.
"""

from __future__ import annotations

import math
import os
from typing import Any

from auvtrack.errors import ConfigError

ENV_VAR = "AUVTRACK_MAX_MEMORY_GB"
DEFAULT_MAX_MEMORY_GB = 4.0
GIB = 2.0**30
_FLOAT = 8  # bytes of one float64
_SIM_FIELDS = "simulation.duration / simulation.sample_time / simulation.record_every"


def max_memory_gb() -> float:
    """The memory limit [GiB]: ``$AUVTRACK_MAX_MEMORY_GB`` if set, else :data:`DEFAULT_MAX_MEMORY_GB`."""
    raw = os.environ.get(ENV_VAR, "").strip()
    if not raw:
        return DEFAULT_MAX_MEMORY_GB
    try:
        value = float(raw)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(ENV_VAR, raw, "must be a finite, positive number of GiB")
    return value


def estimate_bytes(sim: Any, n_runs: int, *, record: bool = True, n_references: int = 1) -> int:
    """Bytes of the arrays one kernel call allocates for ``n_runs`` runs of simulation settings ``sim``.

    Parameters
    ----------
    sim : Simulation
        Time settings (``duration``, ``sample_time``, ``record_every``).
    n_runs : int
        Closed-loop runs in the call (runs x controllers).
    record : bool
        The time series are recorded (``False``: campaign chunks keep only the accumulators).
    n_references : int
        Distinct reference arrays (one per distinct scenario in the batch).

    Returns
    -------
    int
        ``recorded samples x (10 states + N_SIG signals) x runs x 8`` plus the references
        (``n_steps x N_REF x 8`` each) and the per-run accumulators and final states.
    """
    from auvtrack.sim.kernel import N_ACC, N_REF, N_SIG

    n_steps = round(sim.duration / sim.sample_time)
    n_rec = math.ceil(n_steps / sim.record_every) if record else 0
    per_run = n_rec * (10 + N_SIG) + N_ACC + 10
    return int((n_runs * per_run + n_rec + n_references * n_steps * N_REF) * _FLOAT)


def check_memory(sim: Any, n_runs: int, *, record: bool = True, n_references: int = 1, what: str = "the run") -> int:
    """Refuse (:class:`ConfigError`) a simulation whose :func:`estimate_bytes` exceeds :func:`max_memory_gb`.

    Called before anything is allocated; returns the estimate [bytes] when it fits. ``what`` says what needs the
    memory in the message (e.g. ``"each chunk of the campaign"``).

    Parameters
    ----------
    sim : Simulation
        Duration, sample time and record stride of the runs.
    n_runs : int
        Number of runs simulated at once.
    record : bool
        The trajectories are recorded.
    n_references : int
        Number of distinct sampled references held.
    what : str
        What needs the memory, for the message.

    Returns
    -------
    int
        The estimate [bytes].
    """
    need = estimate_bytes(sim, n_runs, record=record, n_references=n_references)
    limit = max_memory_gb()
    if need > limit * GIB:
        shown = f"duration={sim.duration:g} s, sample_time={sim.sample_time:g} s, record_every={sim.record_every}"
        raise ConfigError(
            _SIM_FIELDS, shown,
            f"{what} would need about {need / GIB:.3g} GiB ({n_runs} run(s)), more than the limit of {limit:g} GiB; "
            f"shorten the duration, raise sample_time or record_every, or raise the limit with {ENV_VAR}=<GiB>",
        )  # fmt: skip
    return need


MAX_DRAWS = 10_000  # seeded draws of one comparison; a larger Monte Carlo streams to disk: `auvtrack campaign`


def check_draws(scenario: Any, n_draws: int, n_controllers: int, *, field: str = "--draws") -> int:
    """Refuse (:class:`ConfigError` on ``field``) a number of draws above :data:`MAX_DRAWS` or over the memory limit.

    The draws of a comparison run in one batch without recording (one sampled reference and the accumulators per
    run), so their memory is estimated by :func:`estimate_bytes` before any draw is made.

    Parameters
    ----------
    scenario : Scenario
        The nominal scenario (its ``simulation`` settings size the runs).
    n_draws : int
        Seeded draws asked for.
    n_controllers : int
        Controllers run on every draw.
    field : str
        Option or argument named in the error (``--draws``, ``n_draws``).

    Returns
    -------
    int
        The memory estimate [bytes].
    """
    if n_draws > MAX_DRAWS:
        raise ConfigError(field, n_draws, f"at most {MAX_DRAWS} draws per comparison; for a larger Monte Carlo "
                          "use `auvtrack campaign`, which streams its runs to disk")  # fmt: skip
    need = estimate_bytes(scenario.simulation, n_draws * n_controllers, record=False, n_references=n_draws)
    limit = max_memory_gb()
    if need > limit * GIB:
        raise ConfigError(
            field, n_draws,
            f"{n_draws} draws x {n_controllers} controller(s) of {scenario.name} would need about "
            f"{need / GIB:.3g} GiB, more than the limit of {limit:g} GiB; use fewer draws or raise the limit "
            f"with {ENV_VAR}=<GiB>",
        )  # fmt: skip
    return need
