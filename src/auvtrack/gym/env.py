"""Gymnasium classes around the compiled step: a single :class:`AuvTrackEnv`, a native :class:`AuvTrackVectorEnv`.

Both hold a batch of environments in preallocated arrays (one environment for the single env) and step it with
:func:`auvtrack.gym.compiled.step_batch`; the vector env is not N Python envs. See :mod:`auvtrack.gym` for the
observation, action, reward, termination and reset conventions.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numba
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from auvtrack.compile_notice import announce_compilation, print_notice
from auvtrack.control.laws import CP, CT_OFF, N_CS
from auvtrack.disturbance.current import CURRENT
from auvtrack.errors import ConfigError
from auvtrack.fuzzy.compiled import exact_work_size
from auvtrack.guidance.laws import N_GSTATE
from auvtrack.gym.compiled import ES, N_ES, N_OBS_BASE, N_TASK, OBS, TASK, _step_range, reset_batch, step_batch
from auvtrack.layout import fields
from auvtrack.sim.kernel import LOOP, LOOP_NAMES, N_LOOPS

__all__ = [
    "DEFAULT_ERROR_SCALE",
    "RESET_SIGMA",
    "AuvTrackEnv",
    "AuvTrackVectorEnv",
    "EnvSetup",
    "autoreset_mode_of",
    "build_setup",
    "default_controlled",
]

DEFAULT_ERROR_SCALE = {"speed": 0.5, "depth": 2.0, "pitch": 0.2, "heading": 0.5}  # m/s, m, rad, rad
RESET_SIGMA = {"x": 1.0, "y": 1.0, "z": 0.5, "psi": 0.05, "u": 0.05}  # m, m, m, rad, m/s; drawn in this order
SERIAL_BELOW = 128  # batches smaller than this are stepped on one thread
_SEED_RANGE = 2**53  # a current seed is stored as a float64: exact below 2^53


@dataclass(frozen=True, eq=False)
class EnvSetup:
    """Everything an environment batch shares: the scenario's packed arrays, the task row and the spaces.

    Attributes
    ----------
    scenario : Scenario
        The validated scenario.
    controller : str
        Controller family that drives the loops the policy does not own.
    controlled : tuple of str
        Loops the policy owns, in action order.
    arrays : dict
        The kernel arrays of the run (:func:`auvtrack.sim.runner.pack_runs`).
    task : ndarray, shape (N_TASK,)
        The task row (:data:`auvtrack.gym.compiled.TASK`).
    sample_time : float
        Controller sample time = one environment step [s].
    substeps : int
        RK4 steps per sample.
    max_steps : int
        Episode length [samples].
    reset_noise : float
        Scale of the start perturbation (times :data:`RESET_SIGMA`; 0: the scenario's start exactly).
    dtype : numpy dtype
        Observation and action dtype.
    single_observation_space, single_action_space : gymnasium.spaces.Box
        Spaces of one environment.
    observation_names, action_names : tuple of str
        Names of the observation and action entries.
    state_names : tuple of str
        Names of the vehicle state entries.
    """

    scenario: Any
    controller: str
    controlled: tuple[str, ...]
    arrays: dict
    task: np.ndarray
    sample_time: float
    substeps: int
    max_steps: int
    reset_noise: float
    dtype: Any
    single_observation_space: spaces.Box
    single_action_space: spaces.Box
    observation_names: tuple[str, ...]
    action_names: tuple[str, ...]
    state_names: tuple[str, ...]

    @property
    def action_scale(self) -> np.ndarray:
        """Command per unit action of each action entry, shape (n_actions,) [N, rad, N m; 1 for physical actions]."""
        return np.array([self.task[TASK.scale + LOOP_NAMES.index(n)] for n in self.controlled])


def _controlled(controlled: str | Iterable[str]) -> tuple[str, ...]:
    names = (controlled,) if isinstance(controlled, str) else tuple(controlled)
    if not names:
        raise ConfigError("controlled", list(names), f"give at least one loop of {list(LOOP_NAMES)}")
    for n in names:
        if n not in LOOP_NAMES:
            raise ConfigError("controlled", n, f"unknown loop; known: {', '.join(LOOP_NAMES)}")
    if len(set(names)) != len(names):
        raise ConfigError("controlled", list(names), "a loop is named twice")
    return names


def default_controlled(ctl: np.ndarray) -> tuple[str, ...]:
    """The loops a policy owns by default: heading and depth where the scenario runs them, else its speed loop.

    Parameters
    ----------
    ctl : ndarray, shape (N_LOOPS, N_CP)
        Packed loop parameters of the scenario (``arrays["ctl"][0]``).

    Returns
    -------
    tuple of str
        ``("heading", "depth")`` restricted to the loops that are on (``paper/horizontal``: ``("heading",)``);
        ``("speed",)`` when neither is on (``paper/speed``).

    Raises
    ------
    ConfigError
        No loop of the scenario is on.
    """
    on = [n for n in LOOP_NAMES if ctl[LOOP_NAMES.index(n), CP.type] != CT_OFF]
    names = tuple(n for n in ("heading", "depth") if n in on) or tuple(on[:1])
    if not names:
        raise ConfigError("controlled", None, "the scenario runs no loop a policy could own: name them")
    return names


def _positive(field: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(field, value, "must be a number") from None
    if not v > 0.0:
        raise ConfigError(field, value, "must be > 0")
    return v


def build_setup(
    scenario: Any,
    controlled: str | Iterable[str] | None = None,
    controller: str = "PID",
    *,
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
) -> EnvSetup:
    """Validate the arguments of :func:`auvtrack.gym.make` and pack the scenario (see there for their meaning).

    Parameters
    ----------
    scenario : str, Path or Scenario
        Shipped name (``"paper/comprehensive"``), scenario file, or a validated scenario.
    controlled : str or iterable of str, optional
        Loops the policy owns (``speed``, ``depth``, ``pitch``, ``heading``; None: :func:`default_controlled`).
    controller : str
        Controller family of the scenario for the other loops.
    max_steps : int, optional
        Episode length [samples] (default: the scenario's duration / sample time).
    reset_noise : float
        Scale of the seeded start perturbation (0: none).
    actions : {"normalized", "physical"}
        Action units.
    dtype : numpy dtype
        ``float32`` or ``float64``.
    error_scale : mapping, optional
        Error scale of each controlled loop [m/s, m, rad, rad].
    effort_weight : float
        Weight of the squared normalised commands.
    terminal_penalty : float
        Reward of a terminating step is ``-terminal_penalty``.
    depth_bound : float
        Out-of-bounds depth error [m].
    position_bound : float
        Out-of-bounds distance to the reference point [m] (pursuit guidance).
    overrides : mapping or iterable of str, optional
        Dotted scenario overrides (:func:`auvtrack.scenarios.apply_overrides`).

    Returns
    -------
    EnvSetup
    """
    from auvtrack.model.registry import vehicle_model
    from auvtrack.scenarios import Scenario, load_scenario
    from auvtrack.sim.build import scenario_runs
    from auvtrack.sim.runner import pack_runs

    if isinstance(scenario, Scenario):
        sc = scenario if overrides is None else load_scenario_from(scenario, overrides)
    elif isinstance(scenario, str) or hasattr(scenario, "__fspath__"):
        sc = load_scenario(scenario, overrides)
    else:
        raise ConfigError("scenario", scenario, "give a shipped scenario name, a scenario file or a Scenario")
    if not isinstance(controller, str):
        raise ConfigError("controller", controller, "give a controller family name")
    from auvtrack.sim.limits import check_memory

    # the episode's references are sampled over the whole duration: the estimate and limit of `auvtrack run`
    check_memory(sc.simulation, 1, record=False, what="the environment's references")
    if actions not in ("normalized", "physical"):
        raise ConfigError("actions", actions, "must be 'normalized' or 'physical'")
    dt = np.dtype(dtype)
    if dt not in (np.dtype(np.float32), np.dtype(np.float64)):
        raise ConfigError("dtype", dtype, "must be float32 or float64")
    scales = dict(DEFAULT_ERROR_SCALE)
    for key, value in (error_scale or {}).items():
        if key not in scales:
            raise ConfigError(f"error_scale.{key}", value, f"unknown loop; known: {', '.join(LOOP_NAMES)}")
        scales[key] = _positive(f"error_scale.{key}", value)
    noise = float(reset_noise)
    if not (math.isfinite(noise) and noise >= 0.0):
        raise ConfigError("reset_noise", reset_noise, "must be >= 0")
    effort = float(effort_weight)
    if not (math.isfinite(effort) and effort >= 0.0):
        raise ConfigError("effort_weight", effort_weight, "must be >= 0")
    penalty = float(terminal_penalty)
    if not (math.isfinite(penalty) and penalty >= 0.0):
        raise ConfigError("terminal_penalty", terminal_penalty, "must be >= 0")
    depth_b = _positive("depth_bound", depth_bound)
    pos_b = _positive("position_bound", position_bound)
    if sc.sensors.enabled:  # the observation is built from the true state (see the observation table)
        raise ConfigError("sensors.enabled", True, "the Gymnasium environment observes the true state: switch "
                          "[sensors] off (sensor noise in the observation is not implemented)")  # fmt: skip
    spec = scenario_runs(sc, [controller], check_stability=False)[0]
    arrays = pack_runs([spec])
    ctl = arrays["ctl"][0]
    names = default_controlled(ctl) if controlled is None else _controlled(controlled)
    vm = vehicle_model(sc.vehicle.model)
    if "z" not in vm.state_names and ({"depth", "pitch"} & set(names)):
        raise ConfigError("controlled", list(names), f"the vehicle model {vm.name} has no depth or pitch")
    if "depth" in names and "pitch" not in names and ctl[LOOP.pitch, CP.type] == CT_OFF:
        raise ConfigError("controlled", list(names), "the depth loop commands the pitch loop, which is off here")
    n_steps = sc.simulation.n_steps
    steps = n_steps if max_steps is None else max_steps
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or not 1 <= steps <= n_steps:
        raise ConfigError("max_steps", max_steps, f"must be an integer in [1, {n_steps}] (the scenario's samples)")
    task = np.zeros(N_TASK)
    lo = np.empty(len(names))
    hi = np.empty(len(names))
    for lp in range(N_LOOPS):
        task[TASK.action_of + lp] = -1.0
        task[TASK.limit + lp] = max(abs(ctl[lp, CP.lo]), abs(ctl[lp, CP.hi]))
    for j, name in enumerate(names):
        lp = LOOP_NAMES.index(name)
        limit = task[TASK.limit + lp]
        if not limit > 0.0:
            raise ConfigError("controlled", name, "the loop has no output range in this scenario")
        task[TASK.action_of + lp] = j
        task[TASK.scale + lp] = limit if actions == "normalized" else 1.0
        task[TASK.weight + lp] = 1.0 / scales[name] ** 2
        lo[j], hi[j] = ctl[lp, CP.lo], ctl[lp, CP.hi]
    task[TASK.effort_weight] = effort
    task[TASK.penalty] = penalty
    task[TASK.depth_bound] = depth_b
    task[TASK.position_bound] = pos_b
    task[TASK.max_steps] = float(steps)
    if actions == "normalized":
        act_space = spaces.Box(-1.0, 1.0, (len(names),), dtype=dt)
    else:
        act_space = spaces.Box(lo.astype(dt), hi.astype(dt), (len(names),), dtype=dt)
    n_obs = N_OBS_BASE + len(names)
    obs_space = spaces.Box(-np.inf, np.inf, (n_obs,), dtype=dt)
    return EnvSetup(
        scenario=sc, controller=controller, controlled=names, arrays=arrays, task=task,
        sample_time=float(sc.simulation.sample_time), substeps=int(sc.simulation.substeps), max_steps=int(steps),
        reset_noise=noise, dtype=dt, single_observation_space=obs_space, single_action_space=act_space,
        observation_names=(*(f.name for f in fields(OBS)), *(f"prev_{n}" for n in names)),
        action_names=names, state_names=vm.state_names,
    )  # fmt: skip


def load_scenario_from(scenario: Any, overrides: Mapping[str, Any] | Iterable[str]) -> Any:
    """A validated scenario with dotted ``overrides`` applied (:func:`auvtrack.scenarios.apply_overrides`).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    overrides : mapping or iterable of str
        Dotted assignments.
    """
    from auvtrack.scenarios import apply_overrides, scenario_from_dict

    return scenario_from_dict(apply_overrides(scenario.model_dump(), overrides))


def autoreset_mode_of(value: Any) -> AutoresetMode:
    """The vector env's autoreset mode from an :class:`~gymnasium.vector.AutoresetMode` or its value.

    Parameters
    ----------
    value : AutoresetMode, str or None
        ``AutoresetMode.NEXT_STEP`` / ``"NextStep"`` (None: this), or ``AutoresetMode.SAME_STEP`` / ``"SameStep"``.

    Raises
    ------
    ConfigError
        Not a mode, or ``DISABLED``: the compiled step restarts an ended episode itself, so it cannot leave one
        ended until the caller resets it.
    """
    if value is None:
        return AutoresetMode.NEXT_STEP
    try:
        mode = AutoresetMode(value)
    except ValueError:
        known = ", ".join(m.value for m in AutoresetMode)
        raise ConfigError("autoreset_mode", value, f"unknown; Gymnasium's modes are {known}") from None
    if mode == AutoresetMode.DISABLED:
        raise ConfigError("autoreset_mode", value, "not supported: use NextStep or SameStep (the compiled step "
                          "restarts an ended episode itself)")  # fmt: skip
    return mode


_announced = False  # the compile notice is said once per process
_warm: set[str] = set()  # compiled functions already called in this process (no compilation to announce)


def _notice() -> None:
    global _announced
    if not _announced:
        _announced = True
        print_notice()


def _first_call(name: str, fn: Any, *args: Any) -> None:
    """Call ``fn(*args)``; on its first call in this process, announce a numba compilation if one happens."""
    if name in _warm:
        fn(*args)
        return
    with announce_compilation(_notice):
        fn(*args)
    _warm.add(name)


class _Batch:
    """N environments of one setup in preallocated arrays, stepped by the compiled functions."""

    def __init__(self, setup: EnvSetup, n: int):
        a = setup.arrays
        self.setup = setup
        self.n = n
        self.model = int(a["model"].code)
        self.p, self.pc, self.a, self.ctl = a["vp"][0], a["vc"][0], a["act"][0], a["ctl"][0]
        self.bank = a["bank"]
        self.ref = a["refs"][a["ref_idx"][0]]
        self.d, self.g = a["dist"][0], a["guid"][0]
        self.x0 = a["x0"][0]
        self.cu = a["cur"][0]
        n_x = self.x0.shape[0]
        self.rows = {name: i for i, name in enumerate(setup.state_names)}
        self.X0 = np.tile(self.x0, (n, 1))
        self.CU = np.tile(self.cu, (n, 1))
        # below SERIAL_BELOW environments one thread steps them: the launch of a parallel region (tens of us on a
        # loaded machine) costs more than the work (~0.2-0.5 us per environment-step)
        self.n_chunks = 1 if n < SERIAL_BELOW else min(n, 4 * numba.get_num_threads())
        self.S = np.zeros((n, n_x))
        self.W = np.zeros((self.n_chunks, 9, max(n_x, 3)))
        self.CS = np.zeros((n, N_LOOPS, N_CS))
        self.FZ = np.zeros((self.n_chunks, max(exact_work_size(self.bank), 1)))
        self.GS = np.zeros((n, N_GSTATE))
        self.ES = np.zeros((n, N_ES))
        self.RNG = np.zeros(n, dtype=np.uint64)
        n_act = len(setup.controlled)
        self.OBS = np.zeros((n, N_OBS_BASE + n_act))  # float64 always: one compiled version of the step
        self.REW = np.zeros(n)
        self.TERM = np.zeros(n, dtype=np.bool_)
        self.TRUNC = np.zeros(n, dtype=np.bool_)
        self.ACT = np.zeros((n, n_act))

    def draw_start(self, i: int, rng: np.random.Generator) -> None:
        """Write environment ``i``'s next start (state, current seed) from the scenario's, perturbed by ``rng``."""
        noise = self.setup.reset_noise
        self.X0[i] = self.x0
        self.CU[i] = self.cu
        if noise == 0.0:
            return
        z = rng.standard_normal(len(RESET_SIGMA))
        for zj, (name, sigma) in zip(z, RESET_SIGMA.items(), strict=True):
            if name in self.rows:
                self.X0[i, self.rows[name]] += noise * sigma * zj
        self.CU[i, CURRENT.seed] = float(rng.integers(0, _SEED_RANGE))

    def reset(self, mask: np.ndarray) -> None:
        """Start the masked environments from their drawn starts (compiled)."""
        s = self.setup
        _first_call("reset", reset_batch, mask, self.model, self.a, self.ctl, self.bank, self.ref, self.d, self.g,
                    s.task, s.sample_time,
                    self.X0, self.CU, self.S, self.CS, self.FZ[0], self.GS, self.ES, self.RNG, self.OBS)  # fmt: skip

    def step(self, actions: Any) -> None:
        """Write the actions and step every environment once (compiled, in parallel)."""
        s = self.setup
        np.copyto(self.ACT, np.reshape(actions, self.ACT.shape), casting="unsafe")
        if self.n_chunks == 1:  # the same per-environment code, without the parallel launch
            _first_call("serial", _step_range, 0, self.n, self.model, self.p, self.pc, self.a, self.ctl, self.bank,
                        self.ref, self.d, self.g,
                        s.task, s.sample_time, s.substeps, self.X0, self.CU, self.ACT, self.S, self.W[0], self.CS,
                        self.FZ[0], self.GS, self.ES, self.RNG, self.OBS, self.REW, self.TERM, self.TRUNC)  # fmt: skip
            return
        _first_call("parallel", step_batch, self.model, self.p, self.pc, self.a, self.ctl, self.bank, self.ref,
                    self.d, self.g, s.task, s.sample_time, s.substeps, self.n_chunks, self.X0, self.CU, self.ACT,
                    self.S, self.W, self.CS, self.FZ, self.GS, self.ES, self.RNG, self.OBS, self.REW, self.TERM,
                    self.TRUNC)  # fmt: skip

    def observations(self) -> np.ndarray:
        """A copy of the observations in the setup's dtype, shape (n, n_obs)."""
        return self.OBS.astype(self.setup.dtype)

    def pending_resets(self) -> np.ndarray:
        """Indices of the environments whose next step starts a new episode."""
        return np.flatnonzero(self.ES[:, ES.done] != 0.0)


class AuvTrackEnv(gymnasium.Env):
    """One vehicle of a scenario with the policy in the loops it owns (see :mod:`auvtrack.gym`).

    Build it with :func:`auvtrack.gym.make` (``num_envs=None``).

    Parameters
    ----------
    setup : EnvSetup
        The packed scenario and task (:func:`build_setup`).
    seed : int, optional
        Seed of the first :meth:`reset` when it is called without one.
    """

    metadata = {"render_modes": ["rgb_array"]}  # noqa: RUF012 (Gymnasium's class attribute)

    def __init__(self, setup: EnvSetup, seed: int | None = None, render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError("render_mode", render_mode, "must be 'rgb_array' or None")
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / setup.sample_time)}  # one frame a step
        self._track: list[tuple[float, float]] = []  # (x, y) of each sample of the episode [m], when rendering
        self.setup = setup
        self.observation_space = setup.single_observation_space
        self.action_space = setup.single_action_space
        self._batch = _Batch(setup, 1)
        self._first_seed = seed
        self._mask = np.ones(1, dtype=np.bool_)
        if seed is not None:
            self.action_space.seed(seed)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode: the scenario's start, perturbed by the seeded draw (:data:`RESET_SIGMA`).

        Parameters
        ----------
        seed : int, optional
            Seeds the environment's generator (Gymnasium convention); the same seed gives the same episode.
        options : dict, optional
            Not used.

        Returns
        -------
        observation : ndarray, shape (n_obs,)
        info : dict
        """
        if seed is None and self._first_seed is not None:
            seed, self._first_seed = self._first_seed, None
        super().reset(seed=seed)
        self._first_seed = None
        self._batch.draw_start(0, self.np_random)
        self._batch.reset(self._mask)
        self._record(restart=True)
        return self._batch.observations()[0], {}

    def step(self, action: Any):
        """Apply ``action`` for one sample time and return the next observation.

        Parameters
        ----------
        action : array_like, shape (n_actions,)
            The commands of the controlled loops (normalised to [-1, 1] unless ``actions="physical"``).

        Returns
        -------
        observation : ndarray, shape (n_obs,)
        reward : float
        terminated : bool
            Diverged or out of bounds.
        truncated : bool
            The episode reached ``max_steps``.
        info : dict
            ``{"time": t}``, the time of the observation [s].
        """
        b = self._batch
        restart = b.ES[0, ES.done] != 0.0
        if restart:  # stepping past the end restarts, as the vector env's next-step autoreset
            b.draw_start(0, self.np_random)
        b.step(action)
        self._record(restart)
        info = {"time": b.ES[0, ES.k] * self.setup.sample_time}
        return b.observations()[0], float(b.REW[0]), bool(b.TERM[0]), bool(b.TRUNC[0]), info

    def _record(self, restart: bool) -> None:
        if self.render_mode is None:
            return
        if restart:
            self._track.clear()
        rows = self._batch.rows
        s = self._batch.S[0]
        self._track.append((s[rows["x"]], s[rows["y"]]))

    def render(self) -> np.ndarray | None:
        """A frame of the episode (``render_mode="rgb_array"``; None otherwise).

        Returns
        -------
        ndarray, shape (400, 400, 3), uint8, or None
            North-east plane (east to the right, north up, metres): the reference point's track over the
            episode's samples (dashed), the vehicle's track so far, its position and its heading (arrow).
        """
        if self.render_mode is None:
            return None
        from auvtrack.gym.render import track_frame

        s = self._batch.S[0]
        ref = self._batch.ref[: self.setup.max_steps + 1]
        return track_frame(ref, np.array(self._track), float(s[self._batch.rows["psi"]]))

    @property
    def action_scale(self) -> np.ndarray:
        """Command per unit action, shape (n_actions,) (:attr:`EnvSetup.action_scale`)."""
        return self.setup.action_scale

    @property
    def vehicle_state(self) -> np.ndarray:
        """Copy of the vehicle state, shape (n_states,) (names: ``setup.state_names``; SI units, radians)."""
        return self._batch.S[0].copy()

    @property
    def controller_state(self) -> np.ndarray:
        """Copy of the scenario controllers' states, shape (N_LOOPS, N_CS) (:data:`auvtrack.control.laws.CS`)."""
        return self._batch.CS[0].copy()


class AuvTrackVectorEnv(VectorEnv):
    """N vehicles of a scenario stepped by one compiled call per step (see :mod:`auvtrack.gym`).

    Build it with :func:`auvtrack.gym.make` (``num_envs=N``). Environment ``i`` of ``reset(seed=s)`` is the single
    env's ``reset(seed=s + i)``, bit for bit, and so are its later episodes (each environment has its own generator).
    Autoreset (``autoreset_mode``) is Gymnasium's next-step mode by default: the step after an episode ended
    returns the new episode's first observation with reward 0, ``terminated = truncated = False``, and ignores that
    environment's action. In same-step mode the step that ends an episode returns the new episode's first
    observation, with the last one in ``infos["final_obs"]`` (mask ``infos["_final_obs"]``); the episodes (and
    their seeded starts) are the same in both modes.

    Parameters
    ----------
    setup : EnvSetup
        The packed scenario and task (:func:`build_setup`).
    num_envs : int
        Number of environments.
    seed : int, optional
        Seed of the first :meth:`reset` when it is called without one.
    autoreset_mode : AutoresetMode or str, optional
        ``NEXT_STEP`` (default) or ``SAME_STEP`` (:func:`autoreset_mode_of`).
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012

    def __init__(self, setup: EnvSetup, num_envs: int, seed: int | None = None, autoreset_mode: Any = None):
        self.autoreset_mode = autoreset_mode_of(autoreset_mode)
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        self.setup = setup
        self.num_envs = num_envs
        self.single_observation_space = setup.single_observation_space
        self.single_action_space = setup.single_action_space
        self.observation_space = batch_space(setup.single_observation_space, num_envs)
        self.action_space = batch_space(setup.single_action_space, num_envs)
        self._batch = _Batch(setup, num_envs)
        self._first_seed = seed
        self._generators: list[np.random.Generator] | None = None
        if seed is not None:
            self.action_space.seed(seed)

    def _seed(self, seed: int | Sequence[int | None] | None) -> None:
        if seed is None:
            if self._generators is None:
                self._generators = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
            return
        seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, (int, np.integer)) else list(seed)
        if len(seeds) != self.num_envs:
            raise ConfigError("seed", seed, f"give one seed or {self.num_envs} of them")
        gens = self._generators or [None] * self.num_envs
        self._generators = [
            seeding.np_random(int(s))[0] if s is not None else (g or seeding.np_random(None)[0])
            for s, g in zip(seeds, gens, strict=True)
        ]

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None):
        """Start new episodes in every environment (or those of ``options["reset_mask"]``).

        Parameters
        ----------
        seed : int or sequence of int, optional
            ``s``: environment ``i`` is seeded with ``s + i``; a sequence gives each its seed (None: keep going).
        options : dict, optional
            ``{"reset_mask": bool array (num_envs,)}`` resets only those environments.

        Returns
        -------
        observations : ndarray, shape (num_envs, n_obs)
        infos : dict
        """
        if seed is None and self._first_seed is not None:
            seed = self._first_seed
        self._first_seed = None
        if isinstance(seed, (int, np.integer)):
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
        self._seed(seed)
        mask = np.ones(self.num_envs, dtype=np.bool_)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"], dtype=np.bool_).reshape(self.num_envs)
        for i in np.flatnonzero(mask):
            self._batch.draw_start(int(i), self._generators[i])
        self._batch.reset(mask)
        return self._batch.observations(), {}

    def step(self, actions: Any):
        """Step every environment once (one compiled, parallel call).

        Parameters
        ----------
        actions : array_like, shape (num_envs, n_actions)
            Commands of the controlled loops (ignored for environments that autoreset in this step).

        Returns
        -------
        observations : ndarray, shape (num_envs, n_obs)
        rewards : ndarray, shape (num_envs,)
        terminations, truncations : ndarray, shape (num_envs,), bool
        infos : dict
        """
        b = self._batch
        if self._generators is None:
            raise RuntimeError("call reset() before step()")
        for i in b.pending_resets():
            b.draw_start(int(i), self._generators[i])
        b.step(actions)
        infos: dict[str, Any] = {}
        ended = b.TERM | b.TRUNC
        if self.autoreset_mode == AutoresetMode.SAME_STEP and ended.any():
            final = b.observations()
            infos["final_obs"] = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(ended):
                infos["final_obs"][i] = final[i]
                b.draw_start(int(i), self._generators[i])
            infos["_final_obs"] = ended.copy()
            infos["final_info"] = {}
            infos["_final_info"] = ended.copy()
            b.reset(ended)  # clears ES.done: the next step continues the new episodes
        return b.observations(), b.REW.copy(), b.TERM.copy(), b.TRUNC.copy(), infos

    @property
    def action_scale(self) -> np.ndarray:
        """Command per unit action, shape (n_actions,) (:attr:`EnvSetup.action_scale`)."""
        return self.setup.action_scale

    @property
    def vehicle_states(self) -> np.ndarray:
        """Copy of the vehicle states, shape (num_envs, n_states) (SI units, radians)."""
        return self._batch.S.copy()
