"""Gymnasium environments of any scenario, with the policy in the loops it owns (extra ``[rl]``).

``make(scenario, controlled=None, controller="PID", num_envs=None)`` gives a
:class:`gymnasium.Env` (``num_envs=None``) or a native :class:`gymnasium.vector.VectorEnv` of ``num_envs``
vehicles that one compiled, parallel function steps per call (:mod:`auvtrack.gym.compiled`: the kernel's building
blocks in the kernel's order, not N Python envs). The task is the scenario: its vehicle (any registered model),
actuators (saturation, lag, rate limits), references, guidance, waves and current all apply; the policy's action
is written where the controlled loops' commands would be, before the actuators, and the other loops keep the
scenario's controller family ``controller``. One step is one controller sample ``Ts`` (``n_sub`` RK4 steps of the
model).

**Actions** (``Box``, one entry per controlled loop, in the order of ``controlled``), before the actuators:

| loop | command (normalised: action x limit) | limit (paper vehicle; REMUS: rpm, stern-plane and rudder angle) |
|---|---|---|
| speed | thrust tau_u [N] | thrust limit (700 N) |
| depth | pitch reference theta_ref [rad] | the autopilot's pitch-reference limit (30 deg) |
| pitch | pitch moment tau_q [N m] | plane limit x plane gain (1000 N m) |
| heading | yaw moment tau_r [N m] | rudder limit (1000 N m) |

``actions="normalized"`` (default): the action is in [-1, 1] and the command is ``action * limit`` (then clipped
to the loop's range); ``actions="physical"``: the action is the command itself, in the units above. A policy that
owns ``depth`` gives the pitch reference of the scenario's pitch loop (a set-point); the others drive actuators.

**Observation** (``Box``, float32 by default, ``dtype=np.float64`` for exact values), at the sample the action
will be applied to:

| entry | unit | meaning |
|---|---|---|
| e_speed | m/s | u_ref - u |
| e_depth | m | z_ref - z (positive: the reference is deeper) |
| e_pitch | rad | theta_ref - theta (theta_ref: the depth loop's output; the previous action if the policy owns it) |
| e_heading | rad | wrap(psi_ref - psi) in (-pi, pi] (psi_ref from the scenario's guidance) |
| u, v, w | m/s | body velocities (surge, sway, heave) |
| q, r | rad/s | pitch and yaw rates |
| theta | rad | pitch |
| psi | rad | heading, wrapped to (-pi, pi] |
| ``prev_LOOP`` | action | what each controlled loop's previous action applied, in action units (see below) |

Entries a vehicle model does not have are 0 (the 3-DOF model has no w, q, theta); non-finite values (a diverged
state) are written as 0. ``prev_LOOP`` is the command that was applied, not the raw action: an action inside the
loop's range is observed as itself, one beyond it (``1e6``, ``inf``) as the bound it was clipped to, over the
action scale (normalised: +-1 for a symmetric range; physical: the bound in N, N m or rad); it is 0 at the start
of an episode. A NaN action is applied as given: the commands and the vehicle's state become NaN, the step
terminates (divergence) with the penalty, and its ``prev_LOOP`` entry is 0 like every non-finite value, so the
observation is always finite (a ``NormalizeObservation`` of the vector env is not poisoned).

**Reward, termination, truncation** (of the step from sample k to k+1; the errors are those of sample k+1, the
commands those applied over the step):

| quantity | definition | default (``make`` argument) |
|---|---|---|
| reward | ``-(sum_owned (e / scale)^2 + effort_weight * sum_owned (command / limit)^2)`` [-] | |
| scale | the error that costs 1 per step | 0.5 m/s, 2 m, 0.2 rad, 0.5 rad (``error_scale``) |
| effort_weight | weight of the squared normalised commands [-] | 0.01 (``effort_weight``) |
| terminating step | reward ``-terminal_penalty`` [-] instead | 100 (``terminal_penalty``) |
| divergence | non-finite state, abs(u) > 50 m/s, abs(theta) > 85 deg, a rate > 20 rad/s | the kernel's test |
| out of bounds | abs(z_ref - z) > ``depth_bound`` [m] | 20 m (``depth_bound``) |
| out of bounds | (pursuit) distance to the reference point > ``position_bound`` [m] | 100 m (``position_bound``) |
| truncated | ``max_steps`` samples of Ts | the scenario's duration / Ts (``max_steps``) |

``terminated`` is divergence or out of bounds; ``truncated`` is the end of the episode's samples (30,000 for
``paper/comprehensive``). The scales are those of speed, depth, pitch and heading, in that order.

**Reset**: each episode starts from the scenario's start (its trim: actuators and integrators of the scenario's
controllers at the trim of the unperturbed start) with the state perturbed by seeded normal draws, in this order,
scaled by ``reset_noise`` (default 1): x, y ~ N(0, 1 m), z ~ N(0, 0.5 m), psi ~ N(0, 0.05 rad), u ~ N(0, 0.05 m/s)
(entries the model lacks are skipped), and the seed of a Gauss-Markov current drawn too. ``reset_noise=0``
starts exactly as the scenario (and its current's seed): the episode is then the kernel's run of the scenario with
the policy in place of the owned loops. ``reset(seed=s)`` reproduces an episode bit for bit. The vector env seeds
environment ``i`` with ``s + i`` and equals ``num_envs`` single envs seeded so; its autoreset is Gymnasium's
next-step mode (the step after the end returns the new episode's first observation, reward 0, and ignores that
environment's action).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from typing import Any

# The vector env enters a parallel region every step (~1 ms of work at N = 4096). With OpenMP's default active
# wait, the idle worker spins between steps; on a machine whose cores are busy it then competes with the thread
# that has work, and a 4096-vehicle step ran 7x slower than on one thread (5.3e5 against 3.5e6 env-steps/s,
# measured under load on this project's 2-core machine); with a passive wait it ran as fast as one thread, and
# on free cores it costs a futex wake-up (~tens of us) per step. It only takes effect if no parallel numba
# function has run yet in this process, and a value the user set is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "passive")

try:
    import gymnasium  # noqa: F401
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError("auvtrack.gym needs Gymnasium: python -m pip install 'auvtrack[rl]'") from exc

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.gym.compiled import OBS, TASK
from auvtrack.gym.env import (
    DEFAULT_ERROR_SCALE,
    RESET_SIGMA,
    AuvTrackEnv,
    AuvTrackVectorEnv,
    EnvSetup,
    autoreset_mode_of,
    build_setup,
)

__all__ = [
    "DEFAULT_ERROR_SCALE",
    "ENV_IDS",
    "OBS",
    "RESET_SIGMA",
    "TASK",
    "AuvTrackEnv",
    "AuvTrackVectorEnv",
    "EnvSetup",
    "build_setup",
    "make",
]


def make(
    scenario: Any,
    controlled: str | Iterable[str] | None = None,
    controller: str = "PID",
    num_envs: int | None = None,
    seed: int | None = None,
    *,
    autoreset_mode: Any = None,
    render_mode: str | None = None,
    max_steps: int | None = None,
    reset_noise: float = 1.0,
    actions: str = "normalized",
    dtype: Any = np.float32,
    error_scale: Mapping[str, float] | None = None,
    effort_weight: float = 0.01,
    terminal_penalty: float = 100.0,
    depth_bound: float = 20.0,
    position_bound: float = 100.0,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
) -> AuvTrackEnv | AuvTrackVectorEnv:
    """A Gymnasium env (``num_envs=None``) or vector env of a scenario with the policy in the ``controlled`` loops.

    Parameters
    ----------
    scenario : str, Path or Scenario
        Shipped name (``"paper/comprehensive"``, ``"remus100/depth_heading"``, ...), a scenario file, or a
        validated :class:`auvtrack.scenarios.Scenario`.
    controlled : str or iterable of str, optional
        Loops the policy owns, in action order: ``speed``, ``depth`` (gives the pitch reference), ``pitch``,
        ``heading``. None: ``("heading", "depth")`` restricted to the loops the scenario runs, or its speed loop
        if it runs neither (:func:`auvtrack.gym.env.default_controlled`; ``paper/horizontal``: ``("heading",)``).
    controller : str
        The scenario's controller family for the other loops (``PID``, ``FAPID``, ``FLC``, ...).
    num_envs : int, optional
        None: a single :class:`AuvTrackEnv`; N >= 1: an :class:`AuvTrackVectorEnv` of N vehicles.
    seed : int, optional
        Seed of the first ``reset()`` when it is called without one (and of the action space).
    autoreset_mode : gymnasium.vector.AutoresetMode or str, optional
        Vector env only: ``NEXT_STEP`` (default) or ``SAME_STEP``; ``DISABLED`` is refused.
    render_mode : {None, "rgb_array"}
        Single env only: ``"rgb_array"`` makes ``render()`` return a frame of the track
        (:func:`auvtrack.gym.render.track_frame`).
    max_steps : int, optional
        Episode length [samples] (default and upper bound: the scenario's duration / sample time).
    reset_noise : float
        Scale of the seeded start perturbation (:data:`RESET_SIGMA`); 0 starts exactly as the scenario.
    actions : {"normalized", "physical"}
        Actions in [-1, 1] times each loop's limit, or the commands themselves (N, N m, rad).
    dtype : numpy dtype
        Observation and action dtype, ``np.float32`` (default) or ``np.float64``.
    error_scale : mapping, optional
        Reward error scale of a loop [m/s, m, rad, rad] (defaults: :data:`DEFAULT_ERROR_SCALE`).
    effort_weight : float
        Reward weight of the squared normalised commands.
    terminal_penalty : float
        The reward of a terminating step is ``-terminal_penalty``.
    depth_bound : float
        Terminate when the depth error exceeds this [m].
    position_bound : float
        With pursuit guidance, terminate when the distance to the reference point exceeds this [m].
    overrides : mapping or iterable of str, optional
        Dotted scenario overrides, e.g. ``{"simulation.duration": 60}``.

    Returns
    -------
    AuvTrackEnv or AuvTrackVectorEnv

    Raises
    ------
    ConfigError
        Unknown scenario, controller or loop, ``num_envs < 1``, or a bad option (the error names the field).

    Notes
    -----
    The shipped scenarios are also registered with Gymnasium when this module is imported (:data:`ENV_IDS`):
    ``gymnasium.make("auvtrack/PaperComprehensive-v0", ...)`` and ``gymnasium.make_vec(..., num_envs=N)`` take
    the keyword arguments of this function (``make_vec`` builds the native vector env).
    """
    if num_envs is not None and (
        isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1
    ):
        raise ConfigError("num_envs", num_envs, "must be an integer >= 1 (or None for a single env)")
    if num_envs is None and autoreset_mode is not None:
        raise ConfigError("autoreset_mode", autoreset_mode, "a single env has no autoreset mode: give num_envs")
    if num_envs is not None:
        autoreset_mode_of(autoreset_mode)  # refused before the scenario is packed
        if render_mode is not None:
            raise ConfigError("render_mode", render_mode, "the vector env does not render: use a single env")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise ConfigError("seed", seed, "must be an integer >= 0")
    setup = build_setup(
        scenario, controlled, controller, max_steps=max_steps, reset_noise=reset_noise, actions=actions,
        dtype=dtype, error_scale=error_scale, effort_weight=effort_weight, terminal_penalty=terminal_penalty,
        depth_bound=depth_bound, position_bound=position_bound, overrides=overrides,
    )  # fmt: skip
    if num_envs is None:
        return AuvTrackEnv(setup, seed=seed, render_mode=render_mode)
    return AuvTrackVectorEnv(setup, int(num_envs), seed=seed, autoreset_mode=autoreset_mode)


from auvtrack.gym.registration import ENV_IDS, register_envs  # noqa: E402 (needs make, above)

register_envs()
