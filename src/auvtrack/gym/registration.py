"""Gymnasium IDs of the shipped scenarios, registered when :mod:`auvtrack.gym` is imported.

An ID is ``auvtrack/<Family><Scenario>-v<N>``: the shipped name in CamelCase (``paper/comprehensive`` ->
``auvtrack/PaperComprehensive-v0``, ``remus100/alos_waypoints`` -> ``auvtrack/Remus100AlosWaypoints-v0``).
The table is written out, not derived, because a version is a promise: ``-v0`` is the task as it is now, and a
change to a scenario, the reward, the observation or the termination that makes results incomparable registers
``-v1`` beside it. Scenarios with sensor noise (``*_noisy``) are not registered: the environment observes the
true state and refuses them.

The single env's entry point is :func:`make_env`, the vector entry point :func:`make_vector_env` (the native
:class:`~auvtrack.gym.AuvTrackVectorEnv`, one compiled call per step), so ``gymnasium.make_vec(id, num_envs=N)``
builds it rather than N Python envs. Both are strings, so ``gymnasium.spec(id).to_json()`` round-trips.
Gymnasium 1.x has no plugin entry points: import :mod:`auvtrack.gym` first, or name the module in the ID
(``gymnasium.make("auvtrack.gym:auvtrack/PaperComprehensive-v0")``).
"""

from __future__ import annotations

from typing import Any

import gymnasium

__all__ = ["ENV_IDS", "make_env", "make_vector_env", "register_envs"]

NAMESPACE = "auvtrack"

ENV_IDS: dict[str, str] = {
    "auvtrack/PaperAddedMass-v0": "paper/added_mass",
    "auvtrack/PaperComprehensive-v0": "paper/comprehensive",
    "auvtrack/PaperDepth-v0": "paper/depth",
    "auvtrack/PaperDepthRadian-v0": "paper/depth_radian",
    "auvtrack/PaperHorizontal-v0": "paper/horizontal",
    "auvtrack/PaperSpeed-v0": "paper/speed",
    "auvtrack/PaperWaves-v0": "paper/waves",
    "auvtrack/Remus100AlosWaypoints-v0": "remus100/alos_waypoints",
    "auvtrack/Remus100DepthHeading-v0": "remus100/depth_heading",
    "auvtrack/Remus100FinStep-v0": "remus100/fin_step",
    "auvtrack/Remus100Helix-v0": "remus100/helix",
    "auvtrack/Remus100Lawnmower-v0": "remus100/lawnmower",
    "auvtrack/Remus100TurningCircle-v0": "remus100/turning_circle",
    "auvtrack/Remus100Zigzag-v0": "remus100/zigzag",
    "auvtrack/TuningDepth-v0": "tuning/depth",
    "auvtrack/TuningHeading-v0": "tuning/heading",
    "auvtrack/TuningRemusDepth-v0": "tuning/remus_depth",
    "auvtrack/TuningRemusHeading-v0": "tuning/remus_heading",
    "auvtrack/TuningRemusSpeed-v0": "tuning/remus_speed",
    "auvtrack/TuningSpeed-v0": "tuning/speed",
}
"""Registered ID -> shipped scenario name."""


def make_env(scenario: str, **kwargs: Any) -> Any:
    """Gymnasium's entry point of a registered ID: :func:`auvtrack.gym.make` with ``num_envs=None``.

    Parameters
    ----------
    scenario : str
        Shipped scenario name (the spec's ``kwargs["scenario"]``).
    **kwargs
        The keyword arguments of :func:`auvtrack.gym.make` (``render_mode`` included).

    Returns
    -------
    AuvTrackEnv
    """
    from auvtrack.gym import make

    return make(scenario, num_envs=None, **kwargs)


def make_vector_env(scenario: str, num_envs: int, **kwargs: Any) -> Any:
    """Gymnasium's vector entry point of a registered ID: the native vector env of ``num_envs`` vehicles.

    Parameters
    ----------
    scenario : str
        Shipped scenario name.
    num_envs : int
        Number of environments.
    **kwargs
        The keyword arguments of :func:`auvtrack.gym.make` (``autoreset_mode`` included).

    Returns
    -------
    AuvTrackVectorEnv
    """
    from auvtrack.gym import make

    return make(scenario, num_envs=num_envs, **kwargs)


def register_envs() -> None:
    """Register every ID of :data:`ENV_IDS` that is not registered yet (importing twice registers once)."""
    for env_id, scenario in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            env_id,
            entry_point=f"{__name__}:make_env",
            vector_entry_point=f"{__name__}:make_vector_env",
            kwargs={"scenario": scenario},
        )
