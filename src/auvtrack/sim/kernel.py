"""The compiled, batch-first closed loop: guidance -> controllers -> actuators -> RK4 of the model.

One function, :func:`run_batch`, runs N scenarios in parallel (threads over chunks of the batch, each running the
closed loop compiled for the batch's vehicle model, :func:`_batch_loop_for`, without the GIL); a single run is
N = 1 through the same code. Every scenario has its own vehicle, controller model, actuators, controller
parameters, reference (an index into a stack of sampled references), disturbance, guidance settings and initial
state. Nothing here allocates per step.

Sampling: the controllers run every ``ts`` seconds; their outputs are held (zero-order hold) while the model is
integrated with ``n_sub`` classical RK4 steps of ``ts / n_sub``. Row k of a recording is the state at
``t_k = k ts`` and the inputs applied over ``[t_k, t_k + ts)``.

The vehicle is any registered model (:mod:`auvtrack.model.registry`, a code shared by the batch); the
controllers read its 10-entry autopilot view ``(x, y, z, theta, psi, u, v, w, q, r)``. Its three inputs are the
paper's thrust and moments (N, N m) or the REMUS 100's propeller rpm, stern-plane and rudder angles (rad); the
signals ``tau_u, tau_q, tau_r`` carry them in those units. An ocean current (a packed
:class:`~auvtrack.disturbance.current.Current` per run, its Gauss-Markov state advanced once per sample) enters
:func:`_rhs` through the relative velocity; in still water the model sees the state itself. Every packed block is a
named layout (:mod:`auvtrack.layout`): :data:`LOOP`, :data:`REF`, :data:`SIG`, :data:`ACC` here, ``CP``/``CS``
in :mod:`auvtrack.control.laws`, ``VP``, ``ACT``, ``WAVE``, ``GUIDE`` beside their configs.

Guidance (:func:`guidance_sample`: pursuit, LOS, ILOS, ALOS and their 3-D forms on the path library) runs first in
each sample. With sensors on (a packed :class:`~auvtrack.navigation.Sensors` per run), guidance and controllers
see the navigation's view of the state (measurements or the EKF's estimate); every score and recorded error is
the truth's. With sensors off nothing of it is computed.

Loops (rows of ``ctl``): 0 speed (u_ref - u_w -> tau_u), 1 depth outer (z_ref - z -> theta_ref, sign -1 so that a
deeper reference pitches the nose down), 2 pitch inner (theta_ref - theta -> tau_q via the stern plane),
3 heading (wrap(psi_ref - psi) -> tau_r). A loop of type ``off`` gives zero (for the depth loop: theta_ref is taken
from the reference instead).

Speed through the water: the speed loop measures and regulates ``u_w = u - u_c``, the surge relative to the water
(``u_c`` the current's surge component in the body frame, :func:`current_surge`), as a vehicle's speed loop does
with a DVL in water-track mode or a propeller model; the model's state is over ground. With sensors on, the loop
measures the navigation's surge estimate minus the true ``u_c`` (a water-relative speed sensor with the estimate's
error). The scored and recorded speed error (``e_speed``, ``rms_e_speed``) is the truth's ``u_ref - u_w``: what the
loop regulates. In still water ``u_c = 0`` and ``u_w`` is ``u`` itself, bit for bit.
"""

from __future__ import annotations

import itertools
import math
import threading
from concurrent.futures import ThreadPoolExecutor, wait
from functools import lru_cache

import numba
import numpy as np
from numba import njit

from auvtrack.control.dffl import dffl_input
from auvtrack.control.laws import (
    CP,
    CS,
    CT_DFFL,
    CT_OFF,
    N_CS,
    loop_command_into,
    loop_update,
    reference_rates,
    wrap_angle,
)
from auvtrack.disturbance.current import CURRENT, body_current, current_ned, current_start, current_step
from auvtrack.disturbance.waves import WAVE, wave_acceleration, wave_phase_reference
from auvtrack.fuzzy.compiled import exact_work_size
from auvtrack.guidance.laws import (
    GSTATE,
    N_GSTATE,
    cross_track,
    guidance_init,
    has_path,
    heading_reference,
    needs_tracking,
    path_errors,
    track_path,
)
from auvtrack.guidance.row import GUIDE, VERTICAL_LOS, VERTICAL_PROFILE
from auvtrack.integrals import abs_interval_integral
from auvtrack.layout import fields, layout, size
from auvtrack.model.actuators import ACT, actuator_step, plane_gain
from auvtrack.model.registry import (
    MODEL_CODES,
    current_rows,
    ground_velocity,
    state_size,
    vehicle_attitude,
    vehicle_outputs,
    vehicle_rhs,
    vehicle_with_view,
)
from auvtrack.navigation.layouts import N_NAVSTATE, N_VIEW, NAV
from auvtrack.navigation.step import navigation_init, navigation_sample

LOOP = layout(
    "Loops",
    [
        ("speed", "-", "u_ref - u_w -> tau_u (u_w: surge through the water)"),
        ("depth", "-", "z_ref - z -> theta_ref (outer loop of the depth cascade)"),
        ("pitch", "-", "theta_ref - theta -> tau_q (inner loop)"),
        ("heading", "-", "wrap(psi_ref - psi) -> tau_r"),
    ],
    "Rows of the kernel's controller arrays.",
)
N_LOOPS = size(LOOP)
LOOP_NAMES = tuple(f.name for f in fields(LOOP))

# reference channels (columns of refs)
REF = layout(
    "References",
    [
        ("u", "m/s", "surge speed reference"),
        ("z", "m", "depth reference"),
        ("x", "m", "north position of the reference point (pursuit)"),
        ("y", "m", "east position of the reference point"),
        ("psi", "rad", "heading reference (guidance mode none)"),
        ("theta", "rad", "pitch reference (depth loop off)"),
    ],
    "Sampled references, one row per sample.",
)
N_REF = size(REF)

# recorded signals (last axis of rec_sig)
SIG = layout(
    "Signals",
    [
        ("tau_u", "N", "applied thrust"),
        ("tau_q", "N m", "applied pitch moment"),
        ("tau_r", "N m", "applied yaw moment"),
        ("delta", "rad", "stern-plane angle"),
        ("u_ref", "m/s", "speed reference"),
        ("z_ref", "m", "depth reference"),
        ("theta_ref", "rad", "pitch reference (depth loop output)"),
        ("psi_ref", "rad", "heading reference (guidance output)"),
        ("x_ref", "m", "reference point north"),
        ("y_ref", "m", "reference point east"),
        ("current_n", "m/s", "north component of the ocean current"),
        ("current_e", "m/s", "east component of the ocean current"),
        ("crab", "rad", "crab angle: course over ground minus heading"),
        ("crab_hat", "rad", "ALOS estimate of the crab angle (0 for the other laws)"),
        ("cross_track", "m", "cross-track error to the path, positive to starboard (graph paths: y - f(x))"),
        ("vertical_track", "m", "vertical-track error to the path, positive below it"),
        ("along_track", "m", "along-track progress: horizontal arc length from the path's start (graph paths: x - x0)"),
        ("nav_x", "m", "north position the controllers saw (the truth without sensors)"),
        ("nav_y", "m", "east position the controllers saw"),
        ("nav_z", "m", "depth the controllers saw"),
        ("nav_psi", "rad", "heading the controllers saw"),
        ("e_speed", "m/s", "speed error through the water u_ref - u_w (u_w = u - u_c)"),
        ("e_depth", "m", "depth error"),
        ("e_pitch", "rad", "pitch error"),
        ("e_heading", "rad", "wrapped heading error"),
        ("gains", 3 * N_LOOPS, "-", "kp, ki, kd of each loop at this sample"),
    ],
    "Signals recorded beside the state.",
)
N_SIG = size(SIG)
SIGNAL_NAMES = (
    *(f.name for f in fields(SIG)[:-1]),
    *(f"{g}_{loop}" for loop in LOOP_NAMES for g in ("kp", "ki", "kd")),
)
SIGNAL_UNITS = (*(f.unit for f in fields(SIG)[:-1]), *("-" for _ in range(3 * N_LOOPS)))

# per-scenario accumulators (metrics without trajectories)
ACC = layout(
    "Accumulators",
    [
        ("sse", N_LOOPS, "loop units^2", "sum of squared errors of each loop"),
        ("iae", N_LOOPS, "loop units s", "integral of the absolute error (exact for the linear interpolant)"),
        ("effort", 3, "N s, N m s", "integral of |tau_u|, |tau_q|, |tau_r|"),
        ("sat", 3, "samples", "samples with each actuator saturated"),
        ("steps", "samples", "samples run"),
        ("diverged", "-", "1 if the run diverged"),
        ("div_step", "samples", "sample at which it diverged"),
        ("pos_sse", "m^2", "sum of squared distances to the reference point"),
        ("pos_max", "m", "largest distance to the reference point"),
        ("lat_sse", "m^2", "sum of squared east errors to the reference point"),
        ("xt_sse", "m^2", "sum of squared cross-track errors y - f(x)"),
        ("sse_3d", "m^2", "sum of (y - f(x))^2 + (z_ref - z)^2 (the paper's tracked 3-D error)"),
        ("tv", 3, "N, N m", "total variation sum |tau_k - tau_{k-1}| of the applied inputs"),
        # the late window (the last LATE_FRACTION of the samples) for auvtrack.failures: a failure is what persists
        # after the start transient, so these see only the end of the run; appended last, so every accumulator
        # before them keeps its index
        ("late_steps", "samples", "samples run in the late window"),
        ("late_sse_heading", "rad^2", "sum of squared wrapped heading errors in the late window"),
        ("late_sse_track", "m^2", "sum of (y - f(x))^2 + (z_ref - z)^2 in the late window (no path: depth only)"),
    ],
    "Per-run metric accumulators.",
)
N_ACC = size(ACC)
# the late window of the accumulators: the last quarter of the samples, which starts after the transients of every
# shipped scenario (their starts recover within the first half; auvtrack.failures has the measurements)
LATE_FRACTION = 0.25

# a state beyond these is treated as diverged (the run stops and is flagged)
MAX_SPEED = 50.0  # m/s
MAX_RATE = 20.0  # rad/s
MAX_PITCH = math.radians(85.0)  # psi' = r / cos(theta) is singular at 90 deg


@njit(cache=True, _nrt=False, inline="always")
def _rhs(model, t, s, tau_u, tau_q, tau_r, p, d, t0, vcn, vce, vcd, rel, out):
    """d(state)/dt of the model in the current and the waves into ``out`` (inlined once, in :func:`rk4_step`)."""
    ix, iy, iz, iu, iv, iw = current_rows(model)  # where the current and the waves enter
    still = vcn == 0.0 and vce == 0.0 and vcd == 0.0
    x = s  # still water: the model sees the state itself
    if not still:  # the hydrodynamics see nu_r = nu - R^T v_c (auvtrack.disturbance.current)
        phi, theta, psi, pr, q, r = vehicle_attitude(model, s)
        uc, vc, wc = body_current(vcn, vce, vcd, phi, theta, psi)
        for i in range(s.shape[0]):
            rel[i] = s[i]
        rel[iu] -= uc
        rel[iv] -= vc
        if iw >= 0:
            rel[iw] -= wc
        x = rel
    vehicle_rhs(model, x, tau_u, tau_q, tau_r, p, out)  # one call site: the models are inlined once
    if not still:
        out[ix] += vcn  # positions move with nu = nu_r + nu_c: J(eta) nu_c = v_c
        out[iy] += vce
        if iz >= 0:
            out[iz] += vcd
        out[iu] += r * vc - q * wc  # nu_c' = -omega x nu_c (constant in NED, turning with the body)
        out[iv] += pr * wc - r * uc
        if iw >= 0:
            out[iw] += q * uc - pr * vc
    au, av = wave_acceleration(d, t, s[0], t0)
    out[iu] += au
    out[iv] += av


# Inlined into the kernel, as are loop_update, actuator_step and loop_command_into (at its two call sites: the depth
# loop and one site for the three inner loops): a call passes every array argument as a struct of 5 + 2 ndim words,
# and the fuzzy bank alone is ~100 words, so the calls cost ~40 % of one thread's throughput (measured on the
# comprehensive FAPID batch, one thread: 2.4e6 steps/s with the calls, 3.3e6 inlined). ``_rhs`` is inlined at one
# site, in a loop over the four RK4 stages (four sites cost ~5 s of cold compile: numba's IR inlining is slow), with
# the state's length a constant of the model (``state_size``) and the numpy error model in the kernel (no
# division-by-zero branch between cos and sin, which LLVM then fuses into sincos): an instruction-level profile
# (``python -m benchmarks.profile_jit``) showed the call pushing ~20 words per stage and the state loops vectorised
# for any length; the 1000 s comprehensive FAPID run went 32.5 -> 27.7 ms (C 23 ms), bit for bit the same.
# Small helpers with few array arguments (vehicle_outputs, wrap_angle, _clamp, plane_gain, current_ned, the path
# predicates...) are plain ``_nrt=False`` calls: LLVM inlines them after numba links the modules, so the per-step
# time is the same (1000 s comprehensive FAPID run 32.6 vs 32.5-32.8 ms), while inlining them in numba's IR at
# every site cost 6.5 s of cold compile (54.2 -> 47.7 s to the first run). Keep ``inline="always"`` for what LLVM
# will not inline (large bodies, the fuzzy bank's ~100-word argument): the fuzzy helpers as calls doubled the step.
@njit(cache=True, _nrt=False, inline="always")
def rk4_step(model, t, s, h, tau_u, tau_q, tau_r, p, d, t0, vcn, vce, vcd, k1, k2, k3, k4, tmp, rel):
    """One classical RK4 step of size h [s] of the model (with the disturbance), inputs held, ``s`` in place.

    Parameters
    ----------
    model : int
        Vehicle model code (``auvtrack.model.registry.MODEL_*``).
    t : float
        Time at the start of the step [s].
    s : ndarray, shape (n_states,)
        The model's state (5-DOF: ``[x, y, z, theta, psi, u, v, w, q, r]``), SI units and radians; advanced in
        place.
    h : float
        Step size [s].
    tau_u : float
        Surge thrust [N], held over the step.
    tau_q, tau_r : float
        Pitch and yaw moments [N m], held over the step.
    p : ndarray, shape (N_PARAMS,)
        Packed plant parameters.
    d : ndarray, shape (N_DIST,)
        Packed disturbance.
    t0 : float
        Phase reference of the waves [s] (negative: not started).
    vcn, vce, vcd : float
        Ocean current in NED [m/s], held over the step.
    k1, k2, k3, k4, tmp, rel : ndarray, shape (>= n_states,)
        Scratch (contents overwritten).
    """
    n = state_size(model)  # a constant in the kernel: the loops below unroll
    # the four stages share one site of the inlined right-hand side (see the note above)
    for stage in range(4):
        x = s if stage == 0 else tmp
        k = k1 if stage == 0 else (k2 if stage == 1 else (k3 if stage == 2 else k4))
        tt = t if stage == 0 else (t + h if stage == 3 else t + 0.5 * h)
        _rhs(model, tt, x, tau_u, tau_q, tau_r, p, d, t0, vcn, vce, vcd, rel, k)
        if stage < 3:
            c = h if stage == 2 else 0.5 * h
            for i in range(n):
                tmp[i] = s[i] + c * k[i]
    for i in range(n):
        s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True, _nrt=False)
def _clamp(x, lo, hi):
    return min(max(x, lo), hi)


@njit(cache=True, _nrt=False)
def diverged(model, s):
    """The state left the physical bounds (non-finite, speed, pitch or rates beyond the limits above).

    Parameters
    ----------
    model : int
        Vehicle model code.
    s : ndarray, shape (n_states,)
        The model's state.
    """
    for i in range(s.shape[0]):
        if not math.isfinite(s[i]):
            return True
    y = vehicle_outputs(model, s)
    return abs(y[5]) > MAX_SPEED or abs(y[3]) > MAX_PITCH or abs(y[8]) > MAX_RATE or abs(y[9]) > MAX_RATE


@njit(cache=True, _nrt=False)
def crab_angle(model, s):
    """Crab angle [rad]: the course over ground minus the heading, wrapped (0 at rest).

    The course is the direction of the model's horizontal ground velocity, from its own kinematics
    (:func:`~auvtrack.model.registry.ground_velocity`).

    Parameters
    ----------
    model : int
        Vehicle model code.
    s : ndarray, shape (n_states,)
        The model's state (its velocities are over ground).
    """
    xd, yd = ground_velocity(model, s)
    if xd == 0.0 and yd == 0.0:
        return 0.0
    return wrap_angle(math.atan2(yd, xd) - vehicle_outputs(model, s)[4])


INNER_LOOPS = (LOOP.speed, LOOP.pitch, LOOP.heading)  # the loops actuator 0, 1, 2 serves


@njit(cache=True, _nrt=False)
def current_surge(model, s, cu, speed, direction):
    """The current's surge component in the body frame u_c [m/s] at the attitude of ``s`` (0 in still water).

    Parameters
    ----------
    model : int
        Vehicle model code.
    s : ndarray, shape (n_states,)
        The model's state (its attitude).
    cu : ndarray, shape (N_CURRENT,)
        Packed current (its vertical component).
    speed, direction : float
        Horizontal current speed [m/s] and the direction it flows toward [rad] at this sample.
    """
    if speed == 0.0 and cu[CURRENT.vertical] == 0.0:
        return 0.0
    phi, theta, psi, _, _, _ = vehicle_attitude(model, s)
    vcn, vce, vcd = current_ned(cu, speed, direction)
    uc, _, _ = body_current(vcn, vce, vcd, phi, theta, psi)
    return uc


@njit(cache=True, _nrt=False)
def water_speed(model, s, cu, speed, direction):
    """Surge speed through the water u_w = u - u_c [m/s] (u itself in still water, bit for bit).

    What the speed loop regulates and the control surfaces' authority follows; the state's surge u is over ground.

    Parameters
    ----------
    model : int
        Vehicle model code.
    s : ndarray, shape (n_states,)
        The model's state.
    cu : ndarray, shape (N_CURRENT,)
        Packed current.
    speed, direction : float
        Horizontal current speed [m/s] and the direction it flows toward [rad] at this sample.
    """
    return vehicle_outputs(model, s)[5] - current_surge(model, s, cu, speed, direction)


# The per-sample pieces every closed loop shares: this kernel, the Gymnasium step (auvtrack.gym.compiled) and the
# C export's parity loop (auvtrack.export.closed_loop). A policy or an exported controller "owns" a loop: its
# command is given, and the scenario's law neither computes it nor winds up on it.
@njit(cache=True, _nrt=False, inline="always")
def guidance_sample(model, s, g, gs, ctl, r, ts):
    """Guidance of this sample: ``(psi_ref, z_ref, theta_input)``, the laws' state advanced in ``gs``.

    The depth reference is the profile's, or the path's depth at the nearest point (``vertical = "path"`` or
    ``"los"``); ``theta_input`` is the pitch reference used when the depth loop is off: the profile's, or the 3-D
    LOS law's, limited to the autopilot's pitch-reference limit (the depth row's output limits).

    Parameters
    ----------
    model : int
        Vehicle model code.
    s : ndarray, shape (n_states,)
        The state the guidance sees.
    g, gs : ndarray, shape (N_GUID,) and (N_GSTATE,)
        Packed guidance row and guidance state (advanced).
    ctl : ndarray, shape (N_LOOPS, N_CP)
        Loop parameters (the pitch-reference limit).
    r : ndarray, shape (N_REF,)
        This sample's references.
    ts : float
        Sample time [s].
    """
    x, y, z, _, _, _, _, _, _, _ = vehicle_outputs(model, s)
    psi_ref = heading_reference(g, gs, x, y, z, r[REF.x], r[REF.y], r[REF.psi], ts)
    z_ref, theta_input = r[REF.z], r[REF.theta]
    vertical = g[GUIDE.vertical]
    if vertical != VERTICAL_PROFILE and has_path(g):
        z_ref = gs[GSTATE.z_path]
        if vertical == VERTICAL_LOS:
            theta_input = _clamp(gs[GSTATE.theta_ref], ctl[LOOP.depth, CP.lo], ctl[LOOP.depth, CP.hi])
    return psi_ref, z_ref, theta_input


@njit(cache=True, _nrt=False, inline="always")
def pitch_reference(model, s, ctl, cs, bank, z_ref, theta_input, ts, fz):
    """The depth outer loop's output, the pitch reference [rad] (``theta_input`` when the loop is off).

    Parameters
    ----------
    model : int
        Vehicle model code.
    s : ndarray, shape (n_states,)
        The model's state.
    ctl, cs : ndarray, shape (N_LOOPS, N_CP) and (N_LOOPS, N_CS)
        Loop parameters and states (the depth row's state is advanced).
    bank : FuzzyBank
        Compiled fuzzy systems.
    z_ref : float
        Depth reference [m].
    theta_input : float
        Pitch reference when the depth loop is off [rad] (:func:`guidance_sample`).
    ts : float
        Sample time [s].
    fz : ndarray
        Fuzzy scratch.
    """
    sd = ctl[LOOP.depth]
    if sd[CP.type] != CT_OFF:
        z = vehicle_outputs(model, s)[2]
        return loop_command_into(sd, cs[LOOP.depth], bank, z_ref - z, z, ts, fz)
    return theta_input


@njit(cache=True, _nrt=False, inline="always")
def control_sample(model, s, sv, pc, a, ctl, cs, bank, fz, cu, cur_speed, cur_dir, u_ref, theta_ref, psi_ref, ts, act,
                   achievable, cmds, owned, depth_owned):  # fmt: skip
    """Inner loops -> actuators -> anti-windup for one sample; returns (tau_u, tau_q, tau_r, flow speed).

    ``cmds[j]`` holds the given command of an ``owned[j]`` inner loop (actuator j serves ``INNER_LOOPS[j]``) and
    receives the others'; ``depth_owned`` skips the depth loop's integrator update (its output came from outside).
    The loops' errors are those of the state the controllers see (``sv``); callers score the truth's. The speed
    loop measures the surge through the water: the seen surge minus the true current's surge component (without
    sensors, :func:`water_speed` of ``s``); a DFFL speed loop, whose model knows no current, tracks
    ``u_ref + u_c`` over ground, the same error ``u_ref - u_w``.

    Parameters
    ----------
    model : int
        Vehicle model code.
    s : ndarray, shape (n_states,)
        The model's state (the flow over the stern plane, the current's surge component).
    sv : ndarray, shape (n_states,)
        The state the controllers see (``s`` itself without sensors; see :mod:`auvtrack.navigation`).
    pc : ndarray
        Packed parameters of the controller's model (DFFL).
    a : ndarray, shape (N_ACT,)
        Packed actuators.
    ctl, cs : ndarray
        Loop parameters and states (advanced).
    bank : FuzzyBank
        Compiled fuzzy systems.
    fz : ndarray
        Fuzzy scratch.
    cu : ndarray, shape (N_CURRENT,)
        Packed current.
    cur_speed, cur_dir : float
        Current speed [m/s] and direction [rad] at this sample.
    u_ref, theta_ref, psi_ref : float
        Speed [m/s], pitch and heading references [rad].
    ts : float
        Sample time [s].
    act, achievable, cmds : ndarray, shape (3,)
        Actuator states (advanced), what the actuators could apply (out), the commands (in for owned loops, out).
    owned : tuple of 3 bool
        Inner loops whose command is given.
    depth_owned : bool
        The depth loop's output was given.
    """
    _, _, _, theta, psi, u_seen, _, _, _, _ = vehicle_outputs(model, sv)
    # a water-relative speed sensor (DVL water track, propeller model): the true current's component, so that with
    # sensors on the measurement carries the estimate's surge error; 0.0 in still water (u - 0.0 is u, bit for bit)
    u_c = current_surge(model, s, cu, cur_speed, cur_dir)
    u = u_seen - u_c
    e_speed = u_ref - u
    e_pitch = theta_ref - theta
    e_head = wrap_angle(psi_ref - psi)
    # one call site for the three loops (loop_command_into is inlined, once here); DFFL's inverse dynamics run on
    # the seen (over-ground) state, so its surge reference is over ground: u_ref + u_c - u_seen = u_ref - u_w
    errors, measured, dffl_refs = (e_speed, e_pitch, e_head), (u, theta, psi), (u_ref + u_c, theta_ref, psi_ref)
    for j in range(3):
        if owned[j]:
            continue
        lp = INNER_LOOPS[j]
        row = ctl[lp]
        typ = row[CP.type]
        cmd = 0.0
        if typ == CT_DFFL:
            rd, rdd = reference_rates(row, cs[lp], dffl_refs[j], ts)
            cmd = _clamp(dffl_input(j, model, row, pc, sv, dffl_refs[j], rd, rdd), row[CP.lo], row[CP.hi])
        elif typ != CT_OFF:
            cmd = loop_command_into(row, cs[lp], bank, errors[j], measured[j], ts, fz)
        cmds[j] = cmd
    # actuators (the plane's authority follows the flow), then anti-windup with what they could apply
    u_flow = water_speed(model, s, cu, cur_speed, cur_dir)
    tau_u, tau_q, tau_r = actuator_step(a, cmds[0], cmds[1], cmds[2], u_flow, act, ts, achievable)
    for j in range(3):
        lp = INNER_LOOPS[j]
        if not owned[j] and ctl[lp, CP.type] != CT_OFF and ctl[lp, CP.type] != CT_DFFL:
            loop_update(ctl[lp], cs[lp], achievable[j], ts)
    if not depth_owned and ctl[LOOP.depth, CP.type] != CT_OFF:
        loop_update(ctl[LOOP.depth], cs[LOOP.depth], theta_ref, ts)
    return tau_u, tau_q, tau_r, u_flow


@njit(cache=True, _nrt=False, inline="always")
def plant_sample(model, s, p, d, cu, t, ts, n_sub, tau_u, tau_q, tau_r, wave_t0, cur_speed, cur_dir, rng, work):
    """Integrate the model over one sample with the inputs held, then advance the current.

    Returns ``(wave_t0, cur_speed, cur_dir, rng)``.

    Parameters
    ----------
    model : int
        Vehicle model code.
    s : ndarray, shape (n_states,)
        The model's state (advanced in place).
    p, d, cu : ndarray
        Packed plant parameters, disturbance and current.
    t : float
        Time at the start of the sample [s].
    ts : float
        Sample time [s].
    n_sub : int
        RK4 steps per sample.
    tau_u, tau_q, tau_r : float
        Inputs held over the sample (the model's units).
    wave_t0 : float
        Phase reference of the waves [s].
    cur_speed, cur_dir : float
        Current speed [m/s] and direction [rad].
    rng : uint64
        The current's generator state.
    work : ndarray, shape (>= 9, >= n_states)
        Scratch: RK4 in rows 0-4, the relative state in row 8.
    """
    k1, k2, k3, k4, tmp, rel = work[0], work[1], work[2], work[3], work[4], work[8]
    vcn, vce, vcd = current_ned(cu, cur_speed, cur_dir)
    wave_t0 = wave_phase_reference(d, wave_t0, t, vehicle_outputs(model, s)[0])
    h = ts / n_sub
    for _ in range(n_sub):
        rk4_step(model, t, s, h, tau_u, tau_q, tau_r, p, d, wave_t0, vcn, vce, vcd, k1, k2, k3, k4, tmp, rel)
        t += h
    cur_speed, cur_dir, rng = current_step(cu, cur_speed, cur_dir, rng, ts)
    return wave_t0, cur_speed, cur_dir, rng


_NOT_OWNED = (False, False, False)


@njit(cache=True, _nrt=False)
def _view_into(model, s, out):
    """Write the autopilot view of state ``s`` into ``out`` (N_VIEW,)."""
    out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7], out[8], out[9] = vehicle_outputs(model, s)


# No reference counting in the per-step code (``_nrt=False``: it never allocates; the caller owns every array).
# Counting costs an atomic add per array view or argument, and the counters of the arrays shared by the batch
# (ctl, refs, bank) then bounce between cores.
def _batch_loop_for(model):
    """The closed loop compiled for one vehicle model: runs ``lo`` to ``hi`` of a batch on one thread's scratch.

    The model's code is a constant here, so the branches of the other models are pruned before typing and only this
    model's right-hand side, inverse dynamics (DFFL) and kinematics are compiled: a cold start compiles one model.
    The loop is written here rather than inlined from a function of its own: numba's IR inlining deep-copies the
    callee block by block with its whole scope (quadratic in its size: 9.4 s of the cold compile for this body),
    and a function around it (the per-run function that allocated the scratch, a ``prange`` wrapper) re-optimised
    the whole loop in LLVM once per layer, because numba optimises a module again with every callee linked in.

    Per run ``i`` (rows of the batch arrays; see :func:`run_batch`), with the scratch of the thread:

    work : ndarray, shape (9, >= max(n_states, 3))
        RK4 stages, actuator states, achievable inputs, commands, the relative state.
    cs : ndarray, shape (N_LOOPS, N_CS)
        The loops' states (zeroed for each run).
    fz : ndarray, shape (exact_work_size(bank),)
        Scratch of the exact fuzzy inference.
    gs_both : ndarray, shape (2, N_GSTATE)
        Guidance states: what the guidance sees, and the truth's for scoring (zeroed for each run).
    ns : ndarray, shape (N_NAVSTATE,)
        Navigation state.
    views : ndarray, shape (2, N_VIEW)
        The true and the seen autopilot view.
    sv_buf : ndarray, shape (n_states,)
        The state the controllers see.

    With sensors on, guidance and controllers see ``sv`` (the state with the navigation's view) while every score
    and recorded error is the truth's: a second guidance state tracks the path from the true position.
    """

    @njit(cache=True, _nrt=False, nogil=True, error_model="numpy")
    def batch_loop(lo, hi, x0, vp, vc, acts, ctls, bank, refs, ref_idx, dist, cur, guid, navs, ts, n_sub, n_steps,
                   rec_every, rec_ss, rec_gs, accs, final, work, cs, fz, gs_both, ns, views, sv_buf):  # fmt: skip
        for run in range(lo, hi):
            s, p, pc, a, ctl, ref = final[run], vp[run], vc[run], acts[run], ctls[run], refs[ref_idx[run]]
            d, cu, g, nav = dist[run], cur[run], guid[run], navs[run]
            rec_s, rec_g, acc = rec_ss[run], rec_gs[run], accs[run]
            for j in range(s.shape[0]):
                s[j] = x0[run, j]
            work[:] = 0.0
            cs[:] = 0.0
            gs_both[:] = 0.0
            ns[:] = 0.0
            views[:] = 0.0
            sv_buf[:] = 0.0
            act = work[5, 0:3]
            achievable = work[6, 0:3]
            cmds = work[7, 0:3]
            n_rec = rec_s.shape[0]
            n_x = s.shape[0]
            sensing = nav[NAV.active] != 0.0
            gs = gs_both[0]
            gt = gs_both[1] if sensing else gs_both[0]  # the path errors scored: from the truth
            truth, seen = views[0], views[1]
            sv = sv_buf if sensing else s
            x, y, _, _, psi, _, _, _, _, _ = vehicle_outputs(model, s)
            guidance_init(g, gs, x, y, psi)
            if sensing:
                guidance_init(g, gt, x, y, psi)  # the truth's own state (without sensors gt is gs)
                _view_into(model, s, truth)
                navigation_init(nav, ns, truth)
            act[0], act[1], act[2] = a[ACT.init_u], a[ACT.init_d], a[ACT.init_r]  # trim (or zero: cold start)
            wave_t0 = -1.0 if d[WAVE.phase_ref] != 0.0 else 0.0  # phase reference of the waves (set on window entry)
            cur_speed, cur_dir, rng = current_start(cu)
            for i in range(acc.shape[0]):
                acc[i] = 0.0
            prev_u, prev_q, prev_r = (
                act[0],
                plane_gain(a, water_speed(model, s, cu, cur_speed, cur_dir)) * act[1],
                act[2],
            )
            prev_es = prev_ed = prev_ep = prev_eh = 0.0  # the errors at the previous sample (for the IAE)
            late_from = n_steps - int(n_steps * LATE_FRACTION)  # first sample of the late window
            for k in range(n_steps):
                t = k * ts
                r = ref[k]
                x, y, z, theta, psi, _, _, _, _, _ = vehicle_outputs(model, s)
                if sensing:  # what the controllers and the guidance see (auvtrack.navigation)
                    _view_into(model, s, truth)
                    navigation_sample(nav, ns, truth, k, ts, seen)
                    vehicle_with_view(model, s, seen, sv)
                psi_ref, z_ref, theta_input = guidance_sample(model, sv, g, gs, ctl, r, ts)
                theta_ref = pitch_reference(model, sv, ctl, cs, bank, z_ref, theta_input, ts, fz)
                z_scored = z_ref
                if sensing and needs_tracking(g):
                    track_path(g, gt, x, y, z)
                    if g[GUIDE.vertical] != VERTICAL_PROFILE:
                        z_scored = gt[GSTATE.z_path]
                tau_u, tau_q, tau_r, u_flow = control_sample(
                    model, s, sv, pc, a, ctl, cs, bank, fz, cu, cur_speed, cur_dir, r[REF.u], theta_ref, psi_ref, ts,
                    act, achievable, cmds, _NOT_OWNED, False,
                )  # fmt: skip
                # the scored errors are the truth's (the controllers' own are the same without sensors); the speed
                # error is through the water (u_flow, the truth's u_w at this sample), as the speed loop regulates it
                e_speed = r[REF.u] - u_flow
                e_depth = z_scored - z
                e_pitch = theta_ref - theta
                e_head = wrap_angle(psi_ref - psi)
                cmd_q = cmds[1]
                # bookkeeping
                acc[ACC.sse + 0] += e_speed * e_speed
                acc[ACC.sse + 1] += e_depth * e_depth
                acc[ACC.sse + 2] += e_pitch * e_pitch
                acc[ACC.sse + 3] += e_head * e_head
                if k > 0:  # the exact integral of the linear interpolant between samples, as metrics.iae
                    acc[ACC.iae + 0] += abs_interval_integral(prev_es, e_speed, ts)
                    acc[ACC.iae + 1] += abs_interval_integral(prev_ed, e_depth, ts)
                    acc[ACC.iae + 2] += abs_interval_integral(prev_ep, e_pitch, ts)
                    acc[ACC.iae + 3] += abs_interval_integral(prev_eh, e_head, ts)
                prev_es, prev_ed, prev_ep, prev_eh = e_speed, e_depth, e_pitch, e_head
                acc[ACC.effort + 0] += abs(tau_u) * ts
                acc[ACC.effort + 1] += abs(tau_q) * ts
                acc[ACC.effort + 2] += abs(tau_r) * ts
                acc[ACC.tv + 0] += abs(tau_u - prev_u)
                acc[ACC.tv + 1] += abs(tau_q - prev_q)
                acc[ACC.tv + 2] += abs(tau_r - prev_r)
                prev_u, prev_q, prev_r = tau_u, tau_q, tau_r
                if abs(achievable[0]) >= a[ACT.tauu_max]:
                    acc[ACC.sat + 0] += 1.0
                if abs(achievable[1]) >= abs(plane_gain(a, u_flow)) * a[ACT.delta_max] * (1.0 - 1e-12) and cmd_q != 0.0:
                    acc[ACC.sat + 1] += 1.0
                if abs(achievable[2]) >= a[ACT.taur_max]:
                    acc[ACC.sat + 2] += 1.0
                dx = r[REF.x] - x
                dy = r[REF.y] - y
                pos2 = dx * dx + dy * dy
                acc[ACC.pos_sse] += pos2
                acc[ACC.pos_max] = max(acc[ACC.pos_max], math.sqrt(pos2))
                acc[ACC.lat_sse] += dy * dy
                xt2 = 0.0
                if has_path(g):
                    xt = cross_track(g, gt, x, y)
                    xt2 = xt * xt
                    acc[ACC.xt_sse] += xt2
                    acc[ACC.sse_3d] += xt2 + e_depth * e_depth
                acc[ACC.steps] += 1.0
                if k >= late_from:
                    acc[ACC.late_steps] += 1.0
                    acc[ACC.late_sse_heading] += e_head * e_head
                    acc[ACC.late_sse_track] += xt2 + e_depth * e_depth
                if n_rec > 0 and k % rec_every == 0:
                    row = k // rec_every
                    if row < n_rec:
                        for i in range(n_x):
                            rec_s[row, i] = s[i]
                        rec_g[row, SIG.tau_u], rec_g[row, SIG.tau_q], rec_g[row, SIG.tau_r] = tau_u, tau_q, tau_r
                        rec_g[row, SIG.delta] = act[1]
                        rec_g[row, SIG.u_ref], rec_g[row, SIG.z_ref] = r[REF.u], z_scored
                        rec_g[row, SIG.theta_ref], rec_g[row, SIG.psi_ref] = theta_ref, psi_ref
                        rec_g[row, SIG.x_ref], rec_g[row, SIG.y_ref] = r[REF.x], r[REF.y]
                        rec_g[row, SIG.current_n], rec_g[row, SIG.current_e], _ = current_ned(cu, cur_speed, cur_dir)
                        rec_g[row, SIG.crab] = crab_angle(model, s)
                        rec_g[row, SIG.crab_hat] = gs[GSTATE.beta_hat]
                        if has_path(g):
                            rec_g[row, SIG.cross_track], rec_g[row, SIG.vertical_track], rec_g[row, SIG.along_track] = (
                                path_errors(g, gt, x, y, z))  # fmt: skip
                        sx, sy, sz, _, spsi, _, _, _, _, _ = vehicle_outputs(model, sv)
                        rec_g[row, SIG.nav_x], rec_g[row, SIG.nav_y], rec_g[row, SIG.nav_z], rec_g[row, SIG.nav_psi] = (
                            sx, sy, sz, spsi)  # fmt: skip
                        rec_g[row, SIG.e_speed], rec_g[row, SIG.e_depth] = e_speed, e_depth
                        rec_g[row, SIG.e_pitch], rec_g[row, SIG.e_heading] = e_pitch, e_head
                        for lp in range(N_LOOPS):
                            rec_g[row, SIG.gains + 3 * lp] = cs[lp, CS.kp]
                            rec_g[row, SIG.gains + 3 * lp + 1] = cs[lp, CS.ki]
                            rec_g[row, SIG.gains + 3 * lp + 2] = cs[lp, CS.kd]
                # integrate the model over the sample with the inputs held
                wave_t0, cur_speed, cur_dir, rng = plant_sample(
                    model, s, p, d, cu, t, ts, n_sub, tau_u, tau_q, tau_r, wave_t0, cur_speed, cur_dir, rng, work
                )
                if diverged(model, s):
                    acc[ACC.diverged] = 1.0
                    acc[ACC.div_step] = k + 1
                    first = (k // rec_every) + 1
                    for row in range(first, n_rec):
                        for i in range(n_x):
                            rec_s[row, i] = np.nan
                        for i in range(rec_g.shape[1]):
                            rec_g[row, i] = np.nan
                    break

    return batch_loop


_BATCH_LOOPS = {m: _batch_loop_for(m) for m in MODEL_CODES}
# runs per chunk a thread takes at a time: small enough that threads finish together when runs stop early (diverged)
_CHUNK_PER_THREAD = 8


@lru_cache(maxsize=4)
def _thread_pool(n_threads: int) -> ThreadPoolExecutor:
    return ThreadPoolExecutor(n_threads, thread_name_prefix="auvtrack-kernel")


def run_batch(model, x0, vp, vc, act, ctl, bank, refs, ref_idx, dist, cur, guid, nav, ts, n_sub, n_steps, rec_every,
              rec_s, rec_g, acc, final):  # fmt: skip
    """Run N scenarios of one vehicle model on ``numba.get_num_threads()`` threads (the compiled loop releases the GIL).

    Each thread owns its scratch and takes chunks of runs from a shared counter. Results do not depend on the
    number of threads or the chunking: a run reads only its own rows and the shared read-only inputs.

    Parameters
    ----------
    model : int
        Vehicle model code (``auvtrack.model.registry.MODEL_*``), shared by the batch.
    x0 : ndarray, shape (N, n_states)
        Initial states.
    vp : ndarray, shape (N, N_PARAMS)
        Packed plant parameters.
    vc : ndarray, shape (N, N_PARAMS)
        Packed parameters of the controller's model (DFFL); usually the nominal vehicle.
    act : ndarray, shape (N, N_ACT)
        Packed actuators.
    ctl : ndarray, shape (N, N_LOOPS, N_CP)
        Packed loop parameters.
    bank : FuzzyBank
        Compiled fuzzy systems shared by all scenarios.
    refs : ndarray, shape (R, n_steps, N_REF)
        Sampled references.
    ref_idx : ndarray, shape (N,), int64
        Row of refs for each scenario.
    dist : ndarray, shape (N, N_DIST)
        Packed disturbances.
    cur : ndarray, shape (N, N_CURRENT)
        Packed ocean currents.
    guid : ndarray, shape (N, N_GUID)
        Guidance settings.
    nav : ndarray, shape (N, N_NAV)
        Packed sensors and estimators.
    ts : float
        Sample time [s].
    n_sub : int
        RK4 steps per sample.
    n_steps : int
        Samples to run.
    rec_every : int
        Record stride [samples].
    rec_s : ndarray, shape (N, n_rec, n_states)
        Recorded states (out; n_rec may be 0).
    rec_g : ndarray, shape (N, n_rec, N_SIG)
        Recorded signals (out).
    acc : ndarray, shape (N, N_ACC)
        Accumulators (out).
    final : ndarray, shape (N, n_states)
        Final states (out).
    """
    loop = _BATCH_LOOPS[model]
    n, n_x = x0.shape
    fz_size = exact_work_size.py_func(bank)  # the same formula, without compiling a call for Python

    stop = threading.Event()  # set when the caller is interrupted or a thread failed: no new chunks are taken

    def work_through(chunks, n_chunks, size):
        scratch = (np.zeros((9, max(n_x, 3))), np.zeros((N_LOOPS, N_CS)), np.empty(fz_size),
                   np.zeros((2, N_GSTATE)), np.zeros(N_NAVSTATE), np.zeros((2, N_VIEW)), np.zeros(n_x))  # fmt: skip
        while not stop.is_set() and (c := next(chunks)) < n_chunks:
            try:
                loop(c * size, min(n, (c + 1) * size), x0, vp, vc, act, ctl, bank, refs, ref_idx, dist, cur, guid,
                     nav, ts, n_sub, n_steps, rec_every, rec_s, rec_g, acc, final, *scratch)  # fmt: skip
            except BaseException:
                stop.set()
                raise

    n_threads = max(1, min(numba.get_num_threads(), n))
    size = max(1, math.ceil(n / (n_threads * _CHUNK_PER_THREAD)))
    n_chunks = math.ceil(n / size)
    chunks = itertools.count()  # next() on it is atomic under the GIL
    if n_threads == 1:
        work_through(chunks, n_chunks, size)
        return
    futures = [_thread_pool(n_threads).submit(work_through, chunks, n_chunks, size) for _ in range(n_threads)]
    try:
        for f in futures:
            f.result()
    except BaseException:  # Ctrl-C or a failed chunk: the other threads finish the chunk they run, then stop
        stop.set()
        wait(futures)  # so that nothing writes into the caller's arrays after this returns
        raise
