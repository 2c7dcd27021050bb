"""A Stable-Baselines3 ``VecEnv`` of the native vector env (extra ``[sb3]``; stable-baselines3 imported lazily).

SB3's vector API differs from Gymnasium 1.x's: ``step`` returns ``(obs, rewards, dones, infos)`` with one info
dict per environment, an ended environment is reset in the same step (its last observation in
``infos[i]["terminal_observation"]``), and ``infos[i]["TimeLimit.truncated"]`` says the episode was cut by its
length, not terminated. :class:`SB3Steps` does that translation on a native :class:`~auvtrack.gym.AuvTrackVectorEnv`
in same-step autoreset mode without SB3; :func:`make_sb3_env` wraps it in SB3's ``VecEnv`` class.

Threads: one PPO update is many small torch operations. torch's intra-op OpenMP pool gains nothing on a 64-unit
MLP and its workers busy-wait between operations (the ``OMP_WAIT_POLICY`` that :mod:`auvtrack.gym` sets has no
effect when torch was imported first and loaded its OpenMP runtime), taking the cores the simulator needs. So
:func:`make_sb3_env` sets ``torch.set_num_threads(torch_threads)`` (default 1) whatever the import order.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from auvtrack.errors import ConfigError

__all__ = ["SB3Steps", "make_sb3_env", "set_torch_threads"]


class SB3Steps:
    """SB3's step and reset semantics on a native vector env in same-step autoreset mode (no SB3 needed).

    Parameters
    ----------
    venv : AuvTrackVectorEnv
        Built with ``autoreset_mode="SameStep"``.

    Raises
    ------
    ConfigError
        ``venv`` autoresets in another mode.
    """

    def __init__(self, venv: Any):
        mode = getattr(venv, "autoreset_mode", None)
        if mode != AutoresetMode.SAME_STEP:
            raise ConfigError("autoreset_mode", getattr(mode, "value", mode), "SB3 needs SameStep: make(..., "
                              "autoreset_mode='SameStep') or use make_sb3_env")  # fmt: skip
        self.venv = venv
        self.num_envs = int(venv.num_envs)

    def reset(self, seed: int | Sequence[int | None] | None = None) -> np.ndarray:
        """Start every environment; returns the observations, shape (num_envs, n_obs)."""
        obs, _ = self.venv.reset(seed=seed)
        return obs

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every environment; an ended one returns its new episode's first observation.

        Parameters
        ----------
        actions : array_like, shape (num_envs, n_actions)

        Returns
        -------
        obs : ndarray, shape (num_envs, n_obs)
        rewards : ndarray, shape (num_envs,), float32
        dones : ndarray, shape (num_envs,), bool
            Terminated or truncated at this step.
        infos : list of dict
            For an ended environment ``terminal_observation`` (its last observation) and ``TimeLimit.truncated``
            (truncated and not terminated).
        """
        obs, rewards, terminated, truncated, info = self.venv.step(actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, infos


def set_torch_threads(threads: int | None) -> None:
    """``torch.set_num_threads(threads)`` (None: leave torch alone).

    Parameters
    ----------
    threads : int or None
        torch's intra-op threads (>= 1).
    """
    if threads is None:
        return
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise ConfigError("torch_threads", threads, "must be an integer >= 1 (or None to leave torch alone)")
    import torch

    torch.set_num_threads(int(threads))


def _vec_env_class() -> type:
    try:
        from stable_baselines3.common.vec_env import VecEnv
    except ImportError as exc:
        raise ImportError(
            "auvtrack.gym.sb3 needs stable-baselines3: install torch's CPU build first "
            "(python -m pip install torch --index-url https://download.pytorch.org/whl/cpu), "
            "then python -m pip install 'auvtrack[sb3]'"
        ) from exc

    class AuvTrackSB3VecEnv(VecEnv):
        """SB3 ``VecEnv`` of a native :class:`~auvtrack.gym.AuvTrackVectorEnv` (see :mod:`auvtrack.gym.sb3`)."""

        def __init__(self, venv: Any):
            self.steps = SB3Steps(venv)
            self.venv = venv
            super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
            self._actions: Any = None

        def reset(self) -> np.ndarray:
            seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
            obs = self.steps.reset(seed=seeds)
            self._reset_seeds()
            self.reset_infos = [{} for _ in range(self.num_envs)]
            return obs

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = actions

        def step_wait(self):
            return self.steps.step(self._actions)

        def close(self) -> None:
            self.venv.close()

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            setattr(self.venv, attr_name, value)

        def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list[Any]:
            return [getattr(self.venv, method_name)(*args, **kwargs) for _ in self._get_indices(indices)]

        def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
            return [False for _ in self._get_indices(indices)]

    return AuvTrackSB3VecEnv


def make_sb3_env(
    scenario: Any, num_envs: int = 8, seed: int | None = None, *, torch_threads: int | None = 1, **kwargs: Any
) -> Any:
    """An SB3 ``VecEnv`` of ``num_envs`` vehicles of a scenario (one compiled call steps them all).

    Parameters
    ----------
    scenario : str, Path, Scenario or AuvTrackVectorEnv
        What :func:`auvtrack.gym.make` takes, or a native vector env built with ``autoreset_mode="SameStep"``.
    num_envs : int
        Number of environments (ignored when ``scenario`` is a vector env).
    seed : int, optional
        Environment ``i`` of the first reset is seeded ``seed + i`` (SB3's ``VecEnv.seed`` overrides it).
    torch_threads : int or None
        torch's intra-op threads, set here whatever the import order (None: leave torch alone).
    **kwargs
        The other keyword arguments of :func:`auvtrack.gym.make` (``controlled``, ``max_steps``, ...).

    Returns
    -------
    stable_baselines3.common.vec_env.VecEnv

    Raises
    ------
    ImportError
        stable-baselines3 is not installed (the message says how to install it without CUDA).
    ConfigError
        A bad argument of :func:`auvtrack.gym.make`, or a vector env in another autoreset mode.
    """
    cls = _vec_env_class()
    set_torch_threads(torch_threads)
    from auvtrack.gym import AuvTrackVectorEnv, make

    if isinstance(scenario, AuvTrackVectorEnv):
        venv = scenario
    else:
        venv = make(scenario, num_envs=num_envs, seed=seed, autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    return cls(venv)
