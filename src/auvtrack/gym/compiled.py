"""The environment's compiled sample step: the kernel's closed loop cut at the policy's action.

One environment step is one controller sample of :func:`auvtrack.sim.kernel.run_batch`, split in two halves
around the policy:

1. :func:`_observe` (sample k, state at ``t_k``): guidance (:func:`~auvtrack.sim.kernel.guidance_sample`),
   the depth loop's pitch reference (:func:`~auvtrack.control.laws.loop_command_into`, unless the policy owns
   the depth loop), the tracking errors; writes the observation.
2. :func:`_advance` (the policy's action for sample k): the inner loops' commands (the policy's where it owns the
   loop, the scenario's controllers elsewhere), :func:`~auvtrack.model.actuators.actuator_step`, anti-windup
   (:func:`~auvtrack.control.laws.loop_update`), ``n_sub`` RK4 steps (:func:`~auvtrack.sim.kernel.rk4_step`)
   with waves and current (:func:`~auvtrack.disturbance.current.current_step`), the divergence test.

Every operation is the kernel's, in the kernel's order, on the same values, so a policy that returns exactly what
the replaced controller would command reproduces the kernel's trajectory bit for bit (tested). The per-environment
state lives in preallocated arrays (``S``, ``CS``, ``GS``, ``ES``, ``RNG``), the scratch (``W``, ``FZ``) is one
row per chunk of environments (it is rewritten every sample, so it need not travel with an environment); nothing
here allocates. :func:`step_batch` runs a batch in parallel: ``prange`` over chunks of environments, each chunk one call
of a function compiled without reference counting (``_nrt=False``), so taking the row views of an environment
costs no atomic counter updates on arrays the threads share.
"""

from __future__ import annotations

import math

from numba import njit, prange

from auvtrack.control.laws import CP, wrap_angle
from auvtrack.disturbance.current import current_start
from auvtrack.disturbance.waves import WAVE
from auvtrack.guidance.config import GUIDE, GUIDE_PURSUIT
from auvtrack.guidance.laws import guidance_init
from auvtrack.layout import layout, size
from auvtrack.model.actuators import ACT
from auvtrack.model.registry import vehicle_outputs
from auvtrack.sim.kernel import (
    INNER_LOOPS,
    LOOP,
    REF,
    control_sample,
    diverged,
    guidance_sample,
    pitch_reference,
    plant_sample,
    water_speed,
)

# per-environment scalar state (rows of ES)
ES = layout(
    "EnvState",
    [
        ("k", "samples", "samples run in this episode (the next sample's index)"),
        ("done", "-", "1: the episode ended at the last step; the next step resets it (next-step autoreset)"),
        ("wave_t0", "s", "phase reference of the waves (negative: not started)"),
        ("cur_speed", "m/s", "ocean current speed V"),
        ("cur_dir", "rad", "ocean current direction beta"),
        ("theta_ref", "rad", "pitch reference of this sample (depth loop output or the policy's)"),
        ("psi_ref", "rad", "heading reference of this sample (guidance output)"),
        ("e", 4, "m/s, m, rad, rad", "errors of the loops at this sample (LOOP order)"),
        ("dist", "m", "horizontal distance to the reference point"),
        ("act", 3, "N, rad, N m", "actuator states (tau_u, plane angle, tau_r; REMUS: rpm, rad, rad)"),
    ],
    "Scalar state of one environment.",
)
N_ES = size(ES)

# the task: which loops the policy owns and how it is scored (one row shared by the batch)
TASK = layout(
    "Task",
    [
        ("action_of", 4, "-", "action index that drives each loop (LOOP order); -1: the scenario's controller"),
        ("scale", 4, "out", "command per unit action (normalised: the loop's output limit; physical: 1)"),
        ("limit", 4, "out", "the loop's output limit max(|lo|, |hi|) (normalises the effort)"),
        ("weight", 4, "1/err^2", "reward weight of each loop's squared error (1 / scale^2; 0: not scored)"),
        ("effort_weight", "-", "reward weight of the squared normalised commands"),
        ("penalty", "-", "reward of a terminating step is -penalty"),
        ("depth_bound", "m", "terminate when |z_ref - z| exceeds this"),
        ("position_bound", "m", "terminate when the distance to the reference point exceeds this (pursuit only)"),
        ("max_steps", "samples", "episode length (truncation)"),
    ],
    "Policy interface and reward of an environment.",
)
N_TASK = size(TASK)

# the observation (first N_OBS_BASE entries; then the previous action)
OBS = layout(
    "Observation",
    [
        ("e_speed", "m/s", "speed error through the water u_ref - u_w (the kernel's speed loop)"),
        ("e_depth", "m", "depth error z_ref - z (positive: the reference is deeper)"),
        ("e_pitch", "rad", "pitch error theta_ref - theta"),
        ("e_heading", "rad", "heading error wrap(psi_ref - psi), in (-pi, pi]"),
        ("u", "m/s", "surge velocity"),
        ("v", "m/s", "sway velocity"),
        ("w", "m/s", "heave velocity"),
        ("q", "rad/s", "pitch rate"),
        ("r", "rad/s", "yaw rate"),
        ("theta", "rad", "pitch angle"),
        ("psi", "rad", "heading, wrapped to (-pi, pi]"),
    ],
    "Observation of one environment (followed by the previous action, one entry per controlled loop).",
)
N_OBS_BASE = size(OBS)


@njit(cache=True, inline="always")
def _clamp(x, lo, hi):
    return min(max(x, lo), hi)


@njit(cache=True, inline="always")
def _finite(x):
    return x if math.isfinite(x) else 0.0


@njit(cache=True, _nrt=False, inline="always")
def _observe(model, ctl, bank, ref, g, task, ts, s, cs, fz, gs, es, obs, cu):
    """Guidance and the depth loop at the current sample, the errors, and the observation; returns out-of-bounds."""
    k = int(es[ES.k])
    r = ref[min(k, ref.shape[0] - 1)]  # after the last sample (truncation) the references hold their last value
    x, y, z, theta, psi, u, v, w, q, rr = vehicle_outputs(model, s)
    psi_ref, z_ref, theta_input = guidance_sample(model, s, g, gs, ctl, r, ts)
    e_depth = z_ref - z
    if task[TASK.action_of + LOOP.depth] < 0:
        theta_ref = pitch_reference(model, s, ctl, cs, bank, z_ref, theta_input, ts, fz)
        es[ES.theta_ref] = theta_ref
    else:
        theta_ref = es[ES.theta_ref]  # the policy's pitch reference of the previous sample
    es[ES.psi_ref] = psi_ref
    e_speed = r[REF.u] - water_speed(model, s, cu, es[ES.cur_speed], es[ES.cur_dir])  # as the kernel's loop
    e_pitch = theta_ref - theta
    e_head = wrap_angle(psi_ref - psi)
    es[ES.e + LOOP.speed], es[ES.e + LOOP.depth] = e_speed, e_depth
    es[ES.e + LOOP.pitch], es[ES.e + LOOP.heading] = e_pitch, e_head
    dx, dy = r[REF.x] - x, r[REF.y] - y
    dist = math.sqrt(dx * dx + dy * dy)
    es[ES.dist] = dist
    obs[OBS.e_speed], obs[OBS.e_depth] = _finite(e_speed), _finite(e_depth)
    obs[OBS.e_pitch], obs[OBS.e_heading] = _finite(e_pitch), _finite(e_head)
    obs[OBS.u], obs[OBS.v], obs[OBS.w] = _finite(u), _finite(v), _finite(w)
    obs[OBS.q], obs[OBS.r] = _finite(q), _finite(rr)
    obs[OBS.theta], obs[OBS.psi] = _finite(theta), _finite(wrap_angle(psi))
    out = not abs(e_depth) <= task[TASK.depth_bound]  # NaN counts as out of bounds
    if g[GUIDE.mode] == GUIDE_PURSUIT and not dist <= task[TASK.position_bound]:
        out = True
    return out


# _reset is a call (it runs once per episode); _observe and _advance are inlined into the step loop (see the note
# at auvtrack.sim.kernel.rk4_step: a call passes every array as a struct, the fuzzy bank alone ~100 words).
@njit(cache=True, _nrt=False)
def _reset(model, a, ctl, bank, ref, d, g, task, ts, x0, cu, s, cs, fz, gs, es, rng, i, obs):
    """Start environment ``i`` from ``x0`` with current row ``cu``, as the kernel starts a run; observe."""
    for j in range(s.shape[0]):
        s[j] = x0[j]
    for j in range(cs.shape[0]):
        for m in range(cs.shape[1]):
            cs[j, m] = 0.0
    for j in range(es.shape[0]):
        es[j] = 0.0
    y = vehicle_outputs(model, s)
    guidance_init(g, gs, y[0], y[1], y[4])
    es[ES.act], es[ES.act + 1], es[ES.act + 2] = a[ACT.init_u], a[ACT.init_d], a[ACT.init_r]  # trim (or 0: cold)
    es[ES.wave_t0] = -1.0 if d[WAVE.phase_ref] != 0.0 else 0.0
    es[ES.cur_speed], es[ES.cur_dir], rng[i] = current_start(cu)
    es[ES.theta_ref] = y[3]  # a policy-owned depth loop starts by holding the initial pitch
    for j in range(obs.shape[0]):
        obs[j] = 0.0  # the previous action of a fresh episode is zero
    _observe(model, ctl, bank, ref, g, task, ts, s, cs, fz, gs, es, obs, cu)


@njit(cache=True, inline="always")
def _applied(action, scale, command):
    """The ``command`` made of ``action`` (``action * scale``, clipped) in action units, finite (non-finite: 0).

    Inside the loop's range the action itself, exactly (``action * scale / scale`` may differ from it by an ulp);
    clipped, the bound over the scale; NaN (which propagates through the clip and diverges the vehicle) as 0,
    the rule of the observation for non-finite values.
    """
    if command == action * scale:
        return _finite(action)
    return _finite(command / scale)


@njit(cache=True, _nrt=False, inline="always")
def _advance(model, p, pc, a, ctl, bank, ref, d, g, task, ts, n_sub, cu, action, s, work, cs, fz, gs, es, rng, i,
             prev):  # fmt: skip
    """Apply the action for the current sample and integrate to the next; returns (diverged, effort cost).

    The scenario's own loops, the actuators, anti-windup and the integration are the kernel's
    (:func:`auvtrack.sim.kernel.control_sample`, :func:`~auvtrack.sim.kernel.plant_sample`); the policy owns the
    loops its actions drive. ``prev[j]`` receives what action ``j`` applied (:func:`_applied`): the next
    observation's previous-action entries.
    """
    act = es[ES.act : ES.act + 3]
    achievable = work[6, 0:3]
    cmds = work[7, 0:3]
    k = int(es[ES.k])
    r = ref[k]
    effort = 0.0
    jd = int(task[TASK.action_of + LOOP.depth])
    if jd >= 0:
        sd = ctl[LOOP.depth]
        theta_ref = _clamp(action[jd] * task[TASK.scale + LOOP.depth], sd[CP.lo], sd[CP.hi])
        es[ES.theta_ref] = theta_ref
        prev[jd] = _applied(action[jd], task[TASK.scale + LOOP.depth], theta_ref)
        c = theta_ref / task[TASK.limit + LOOP.depth]
        effort += c * c
    else:
        theta_ref = es[ES.theta_ref]
    for j in range(3):  # actuator j serves loop INNER_LOOPS[j]
        lp = INNER_LOOPS[j]
        ja = int(task[TASK.action_of + lp])
        if ja >= 0:
            row = ctl[lp]
            cmds[j] = _clamp(action[ja] * task[TASK.scale + lp], row[CP.lo], row[CP.hi])
            prev[ja] = _applied(action[ja], task[TASK.scale + lp], cmds[j])
            c = cmds[j] / task[TASK.limit + lp]
            effort += c * c
    owned = (task[TASK.action_of + INNER_LOOPS[0]] >= 0, task[TASK.action_of + INNER_LOOPS[1]] >= 0,
             task[TASK.action_of + INNER_LOOPS[2]] >= 0)  # fmt: skip
    cur_speed, cur_dir = es[ES.cur_speed], es[ES.cur_dir]
    tau_u, tau_q, tau_r, _ = control_sample(
        model, s, s, pc, a, ctl, cs, bank, fz, cu, cur_speed, cur_dir, r[REF.u], theta_ref, es[ES.psi_ref], ts, act,
        achievable, cmds, owned, jd >= 0,
    )  # fmt: skip
    es[ES.wave_t0], es[ES.cur_speed], es[ES.cur_dir], rng[i] = plant_sample(
        model, s, p, d, cu, k * ts, ts, n_sub, tau_u, tau_q, tau_r, es[ES.wave_t0], cur_speed, cur_dir, rng[i], work
    )
    es[ES.k] = k + 1
    return diverged(model, s), effort


@njit(cache=True, _nrt=False)
def _step_range(lo, hi, model, p, pc, a, ctl, bank, ref, d, g, task, ts, n_sub, X0, CU, actions, S, W, CSt, FZ, GS,
                ES_, RNG, OBS_, REW, TERM, TRUNC):  # fmt: skip
    """Step environments ``lo .. hi - 1`` (see :func:`step_batch`)."""
    n_base = OBS_.shape[1] - actions.shape[1]
    for i in range(lo, hi):
        es = ES_[i]
        obs = OBS_[i]
        if es[ES.done] != 0.0:  # next-step autoreset: this step starts the new episode, the action is ignored
            _reset(model, a, ctl, bank, ref, d, g, task, ts, X0[i], CU[i], S[i], CSt[i], FZ, GS[i], es, RNG, i, obs)
            REW[i] = 0.0
            TERM[i] = False
            TRUNC[i] = False
            continue
        action = actions[i]
        # the previous-action entries: what was applied (clipped, finite), not the raw action
        diverged, effort = _advance(model, p, pc, a, ctl, bank, ref, d, g, task, ts, n_sub, CU[i], action, S[i], W,
                                    CSt[i], FZ, GS[i], es, RNG, i, obs[n_base:])  # fmt: skip
        out = _observe(model, ctl, bank, ref, g, task, ts, S[i], CSt[i], FZ, GS[i], es, obs, CU[i])
        terminated = diverged or out
        if terminated:
            REW[i] = -task[TASK.penalty]
        else:
            cost = task[TASK.effort_weight] * effort
            for lp in range(4):
                e = es[ES.e + lp]
                cost += task[TASK.weight + lp] * e * e
            REW[i] = -cost
        TERM[i] = terminated
        TRUNC[i] = (not terminated) and es[ES.k] >= task[TASK.max_steps]
        es[ES.done] = 1.0 if (TERM[i] or TRUNC[i]) else 0.0


@njit(cache=True, parallel=True)
def step_batch(model, p, pc, a, ctl, bank, ref, d, g, task, ts, n_sub, n_chunks, X0, CU, actions, S, W, CSt, FZ, GS,
               ES_, RNG, OBS_, REW, TERM, TRUNC):  # fmt: skip
    """One step of every environment of a batch, in parallel (in place; nothing is allocated).

    Parameters
    ----------
    model : int
        Vehicle model code (``auvtrack.model.registry.MODEL_*``).
    p, pc : ndarray, shape (N_PARAMS,)
        Packed plant parameters, and those of the controller's model (DFFL).
    a : ndarray, shape (N_ACT,)
        Packed actuators (initial states: the scenario's trim).
    ctl : ndarray, shape (N_LOOPS, N_CP)
        Packed loop parameters (rows: :data:`auvtrack.sim.kernel.LOOP`).
    bank : FuzzyBank
        Compiled fuzzy systems of the loops.
    ref : ndarray, shape (n_steps, N_REF)
        Sampled references, SI units and radians.
    d : ndarray, shape (N_DIST,)
        Packed waves.
    g : ndarray, shape (N_GUID,)
        Packed guidance.
    task : ndarray, shape (N_TASK,)
        The task row (:data:`TASK`).
    ts : float
        Sample time [s].
    n_sub : int
        RK4 steps per sample.
    X0 : ndarray, shape (N, n_states)
        Start state of each environment's next episode (SI units, radians).
    CU : ndarray, shape (N, N_CURRENT)
        Packed current of each environment's episode (its seed is the episode's).
    actions : ndarray, shape (N, n_actions), float64
        The policy's actions (ignored for an environment that resets in this step).
    S : ndarray, shape (N, n_states)
        Vehicle states (in place).
    n_chunks : int
        Number of chunks the batch is split into for the threads (<= N).
    W : ndarray, shape (>= n_chunks, 9, >= max(n_states, 3))
        Scratch of each chunk (RK4 stages, achievable commands, commands, relative state).
    CSt : ndarray, shape (N, N_LOOPS, N_CS)
        Controller states.
    FZ : ndarray, shape (>= n_chunks, >= exact_work_size(bank))
        Fuzzy scratch of each chunk.
    GS : ndarray, shape (N, N_GSTATE)
        Guidance states.
    ES_ : ndarray, shape (N, N_ES)
        Scalar environment states (:data:`ES`).
    RNG : ndarray, shape (N,), uint64
        Generator states of the currents.
    OBS_ : ndarray, shape (N, N_OBS_BASE + n_actions), float64
        Observations (out; :data:`OBS`, then the previous action).
    REW : ndarray, shape (N,)
        Rewards (out).
    TERM, TRUNC : ndarray, shape (N,), bool
        Terminated and truncated flags (out).
    """
    n = S.shape[0]
    for c in prange(n_chunks):
        _step_range(c * n // n_chunks, (c + 1) * n // n_chunks, model, p, pc, a, ctl, bank, ref, d, g, task, ts,
                    n_sub, X0, CU, actions, S, W[c], CSt, FZ[c], GS, ES_, RNG, OBS_, REW, TERM, TRUNC)  # fmt: skip


@njit(cache=True, _nrt=False)
def reset_batch(mask, model, a, ctl, bank, ref, d, g, task, ts, X0, CU, S, CSt, FZ, GS, ES_, RNG, OBS_):
    """Start the environments where ``mask`` is true from ``X0`` / ``CU`` and write their observations.

    Parameters
    ----------
    mask : ndarray, shape (N,), bool
        Environments to reset.
    model, a, ctl, bank, ref, d, g, task, ts, X0, CU, S, CSt, GS, ES_, RNG, OBS_
        As in :func:`step_batch`.
    FZ : ndarray, shape (>= exact_work_size(bank),)
        Fuzzy scratch.
    """
    for i in range(S.shape[0]):
        if mask[i]:
            _reset(model, a, ctl, bank, ref, d, g, task, ts, X0[i], CU[i], S[i], CSt[i], FZ, GS[i], ES_[i], RNG, i,
                   OBS_[i])  # fmt: skip
