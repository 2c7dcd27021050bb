"""The compiled, batch-first closed loop: guidance -> controllers -> actuators -> RK4 of the model.

One function, :func:`run_batch`, runs N scenarios in parallel (numba ``prange`` over the batch); a single run is
N = 1 through the same code. Every scenario has its own vehicle, controller model, actuators, controller
parameters, reference (an index into a stack of sampled references), disturbance, guidance settings and initial
state. Nothing here allocates per step.

Sampling: the controllers run every ``ts`` seconds; their outputs are held (zero-order hold) while the model is
integrated with ``n_sub`` classical RK4 steps of ``ts / n_sub``. Row k of a recording is the state at
``t_k = k ts`` and the inputs applied over ``[t_k, t_k + ts)``.

Loops (rows of ``ctl``): 0 speed (u_ref - u -> tau_u), 1 depth outer (z_ref - z -> theta_ref, sign -1 so that a
deeper reference pitches the nose down), 2 pitch inner (theta_ref - theta -> tau_q via the stern plane),
3 heading (wrap(psi_ref - psi) -> tau_r). A loop of type ``off`` gives zero (for the depth loop: theta_ref is taken
from the reference instead).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from auvtrack.control.dffl import dffl_pitch, dffl_surge, dffl_yaw
from auvtrack.control.laws import (
    C_HI,
    C_LO,
    C_TYPE,
    CT_DFFL,
    CT_OFF,
    N_CS,
    S_KD,
    S_KI,
    S_KP,
    loop_command_into,
    loop_update,
    reference_rates,
    wrap_angle,
)
from auvtrack.disturbance.waves import D_PHASE_REF, wave_acceleration, wave_phase_reference
from auvtrack.fuzzy.compiled import exact_work_size
from auvtrack.guidance.config import (  # the guidance row, declared beside the guidance config
    G_MIN_DIST,
    G_MODE,
    G_PATH_AMP,
    G_PATH_KIND,
    G_PATH_WL,
    G_PATH_X0,
    G_PATH_Y0,
    GUIDE_PURSUIT,
)
from auvtrack.guidance.paths import PATH_NONE, path_offset
from auvtrack.guidance.pursuit import pursuit_heading
from auvtrack.integrals import abs_interval_integral
from auvtrack.model.actuators import (
    A_DELTA_MAX,
    A_INIT_D,
    A_INIT_R,
    A_INIT_U,
    A_TAUR_MAX,
    A_TAUU_MAX,
    actuator_step,
    plane_gain,
)
from auvtrack.model.dynamics import model_rhs

L_SPEED, L_DEPTH, L_PITCH, L_HEADING = 0, 1, 2, 3
N_LOOPS = 4
LOOP_NAMES = ("speed", "depth", "pitch", "heading")

# reference channels (columns of refs)
R_U, R_Z, R_X, R_Y, R_PSI, R_THETA = range(6)
N_REF = 6
REF_NAMES = ("u_ref", "z_ref", "x_ref", "y_ref", "psi_ref_input", "theta_ref_input")

# recorded signals (last axis of rec_sig)
(SG_TAU_U, SG_TAU_Q, SG_TAU_R, SG_DELTA, SG_U_REF, SG_Z_REF, SG_THETA_REF, SG_PSI_REF, SG_X_REF, SG_Y_REF,
 SG_E_SPEED, SG_E_DEPTH, SG_E_PITCH, SG_E_HEADING, SG_GAINS) = range(15)  # fmt: skip
N_SIG = SG_GAINS + 3 * N_LOOPS
SIGNAL_NAMES = (
    "tau_u", "tau_q", "tau_r", "delta", "u_ref", "z_ref", "theta_ref", "psi_ref", "x_ref", "y_ref",
    "e_speed", "e_depth", "e_pitch", "e_heading",
    *(f"{g}_{loop}" for loop in LOOP_NAMES for g in ("kp", "ki", "kd")),
)  # fmt: skip
SIGNAL_UNITS = (
    "N", "N m", "N m", "rad", "m/s", "m", "rad", "rad", "m", "m", "m/s", "m", "rad", "rad",
    *("-" for _ in range(3 * N_LOOPS)),
)  # fmt: skip

# per-scenario accumulators (metrics without trajectories)
A_SSE, A_IAE, A_EFFORT, A_SAT = 0, 4, 8, 11
A_STEPS, A_DIVERGED, A_DIV_STEP, A_POS_SSE, A_POS_MAX, A_LAT_SSE = 14, 15, 16, 17, 18, 19
A_XT_SSE, A_3D_SSE = 20, 21  # cross-track y - f(x), and (y - f(x))^2 + (z_ref - z)^2 (the paper's tracked errors)
A_TV = 22  # total variation sum |tau_k - tau_{k-1}| of the applied tau_u, tau_q, tau_r (the tuning cost's effort term)
N_ACC = 25

# a state beyond these is treated as diverged (the run stops and is flagged)
MAX_SPEED = 50.0  # m/s
MAX_RATE = 20.0  # rad/s
MAX_PITCH = math.radians(85.0)  # psi' = r / cos(theta) is singular at 90 deg


@njit(cache=True, inline="always")
def _rhs(t, s, tau_u, tau_q, tau_r, p, d, t0, out):
    model_rhs(s, tau_u, tau_q, tau_r, p, out)
    au, av = wave_acceleration(d, t, s[0], t0)
    out[5] += au
    out[6] += av


@njit(cache=True, _nrt=False)
def rk4_step(t, s, h, tau_u, tau_q, tau_r, p, d, t0, k1, k2, k3, k4, tmp):
    """One classical RK4 step of size h [s] of the model (with the disturbance), inputs held, ``s`` in place.

    Parameters
    ----------
    t : float
        Time at the start of the step [s].
    s : ndarray, shape (10,)
        State ``[x, y, z, theta, psi, u, v, w, q, r]`` [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s]; advanced
        in place.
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
    k1, k2, k3, k4, tmp : ndarray, shape (10,)
        Scratch (contents overwritten).
    """
    n = s.shape[0]
    _rhs(t, s, tau_u, tau_q, tau_r, p, d, t0, k1)
    for i in range(n):
        tmp[i] = s[i] + 0.5 * h * k1[i]
    _rhs(t + 0.5 * h, tmp, tau_u, tau_q, tau_r, p, d, t0, k2)
    for i in range(n):
        tmp[i] = s[i] + 0.5 * h * k2[i]
    _rhs(t + 0.5 * h, tmp, tau_u, tau_q, tau_r, p, d, t0, k3)
    for i in range(n):
        tmp[i] = s[i] + h * k3[i]
    _rhs(t + h, tmp, tau_u, tau_q, tau_r, p, d, t0, k4)
    for i in range(n):
        s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True, inline="always")
def _clamp(x, lo, hi):
    return min(max(x, lo), hi)


@njit(cache=True, inline="always")
def _diverged(s):
    for i in range(s.shape[0]):
        if not math.isfinite(s[i]):
            return True
    return abs(s[5]) > MAX_SPEED or abs(s[3]) > MAX_PITCH or abs(s[8]) > MAX_RATE or abs(s[9]) > MAX_RATE


@njit(cache=True)
def simulate_one(x0, p, pc, a, ctl, bank, ref, d, g, ts, n_sub, n_steps, rec_every, rec_s, rec_g, acc):
    """Run one scenario for ``n_steps`` samples; record every ``rec_every`` samples if rec_s has rows.

    Parameters
    ----------
    x0 : ndarray, shape (10,)
        Initial state ``[x, y, z, theta, psi, u, v, w, q, r]`` [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s].
    p : ndarray, shape (N_PARAMS,)
        Packed plant parameters.
    pc : ndarray, shape (N_PARAMS,)
        Packed parameters of the controller's model (DFFL); usually the nominal vehicle.
    a : ndarray, shape (N_ACT,)
        Packed actuators.
    ctl : ndarray, shape (4, N_CP)
        Packed loop parameters (speed, depth, pitch, heading).
    bank : FuzzyBank
        Compiled fuzzy systems of the loops.
    ref : ndarray, shape (n_steps, N_REF)
        Sampled reference, in SI units (m, m/s, rad).
    d : ndarray, shape (N_DIST,)
        Packed disturbance.
    g : ndarray, shape (N_GUID,)
        Guidance settings.
    ts : float
        Sample time [s].
    n_sub : int
        RK4 steps per sample.
    n_steps : int
        Number of samples.
    rec_every : int
        Record stride, in samples.
    rec_s : ndarray, shape (n_rec, 10)
        Recorded states (out; ``n_rec`` may be 0).
    rec_g : ndarray, shape (n_rec, N_SIG)
        Recorded signals (out).
    acc : ndarray, shape (N_ACC,)
        Accumulators (out).

    Returns
    -------
    ndarray, shape (10,)
        Final state.
    """
    s = x0.copy()
    work = np.zeros((8, 10))  # k1, k2, k3, k4, tmp (RK4); act, achievable (actuators)
    cs = np.zeros((N_LOOPS, N_CS))
    fz = np.empty(exact_work_size(bank))
    _simulate_core(s, p, pc, a, ctl, bank, ref, d, g, ts, n_sub, n_steps, rec_every, rec_s, rec_g, acc, work, cs, fz)
    return s


# No reference counting in the per-step code (``_nrt=False``: it never allocates; the caller owns every array).
# Counting costs an atomic add per array view or argument, and the counters of the arrays shared by the batch
# (ctl, refs, bank) then bounce between cores.
@njit(cache=True, _nrt=False)
def _simulate_core(s, p, pc, a, ctl, bank, ref, d, g, ts, n_sub, n_steps, rec_every, rec_s, rec_g, acc, work, cs, fz):
    """The loop of :func:`simulate_one` on preallocated state ``s`` (10,), scratch ``work`` (8, 10), ``cs``."""
    k1, k2, k3, k4, tmp = work[0], work[1], work[2], work[3], work[4]
    act = work[5, 0:3]
    achievable = work[6, 0:3]
    n_rec = rec_s.shape[0]
    h = ts / n_sub
    psi_ref = s[4]
    act[0], act[1], act[2] = a[A_INIT_U], a[A_INIT_D], a[A_INIT_R]  # trim (or zero: cold start)
    wave_t0 = -1.0 if d[D_PHASE_REF] != 0.0 else 0.0  # phase reference of the waves (set on window entry)
    for i in range(acc.shape[0]):
        acc[i] = 0.0
    prev_u, prev_q, prev_r = act[0], plane_gain(a, s[5]) * act[1], act[2]
    prev_es = prev_ed = prev_ep = prev_eh = 0.0  # the errors at the previous sample (for the IAE)
    for k in range(n_steps):
        t = k * ts
        r = ref[k]
        # guidance
        if g[G_MODE] == GUIDE_PURSUIT:
            psi_ref = pursuit_heading(s[0], s[1], r[R_X], r[R_Y], psi_ref, g[G_MIN_DIST])
        else:
            psi_ref = r[R_PSI]
        # depth outer loop -> pitch reference
        e_depth = r[R_Z] - s[2]
        if ctl[L_DEPTH, C_TYPE] != CT_OFF:
            theta_ref = loop_command_into(ctl[L_DEPTH], cs[L_DEPTH], bank, e_depth, s[2], ts, fz)
        else:
            theta_ref = r[R_THETA]
        e_speed = r[R_U] - s[5]
        e_pitch = theta_ref - s[3]
        e_head = wrap_angle(psi_ref - s[4])
        # inner loops -> commands
        cmd_u = 0.0
        typ = ctl[L_SPEED, C_TYPE]
        if typ == CT_DFFL:
            rd, _ = reference_rates(ctl[L_SPEED], cs[L_SPEED], r[R_U], ts)
            cmd_u = _clamp(dffl_surge(ctl[L_SPEED], pc, s, r[R_U], rd), ctl[L_SPEED, C_LO], ctl[L_SPEED, C_HI])
        elif typ != CT_OFF:
            cmd_u = loop_command_into(ctl[L_SPEED], cs[L_SPEED], bank, e_speed, s[5], ts, fz)
        cmd_q = 0.0
        typ = ctl[L_PITCH, C_TYPE]
        if typ == CT_DFFL:
            rd, rdd = reference_rates(ctl[L_PITCH], cs[L_PITCH], theta_ref, ts)
            cmd_q = _clamp(dffl_pitch(ctl[L_PITCH], pc, s, theta_ref, rd, rdd), ctl[L_PITCH, C_LO], ctl[L_PITCH, C_HI])
        elif typ != CT_OFF:
            cmd_q = loop_command_into(ctl[L_PITCH], cs[L_PITCH], bank, e_pitch, s[3], ts, fz)
        cmd_r = 0.0
        typ = ctl[L_HEADING, C_TYPE]
        if typ == CT_DFFL:
            rd, rdd = reference_rates(ctl[L_HEADING], cs[L_HEADING], psi_ref, ts)
            cmd_r = _clamp(
                dffl_yaw(ctl[L_HEADING], pc, s, psi_ref, rd, rdd), ctl[L_HEADING, C_LO], ctl[L_HEADING, C_HI]
            )
        elif typ != CT_OFF:
            cmd_r = loop_command_into(ctl[L_HEADING], cs[L_HEADING], bank, e_head, s[4], ts, fz)
        # actuators, then anti-windup with what they could apply
        tau_u, tau_q, tau_r = actuator_step(a, cmd_u, cmd_q, cmd_r, s[5], act, ts, achievable)
        for j, lp in enumerate((L_SPEED, L_PITCH, L_HEADING)):  # actuator j serves loop lp
            if ctl[lp, C_TYPE] != CT_OFF and ctl[lp, C_TYPE] != CT_DFFL:
                loop_update(ctl[lp], cs[lp], achievable[j], ts)
        if ctl[L_DEPTH, C_TYPE] != CT_OFF:
            loop_update(ctl[L_DEPTH], cs[L_DEPTH], theta_ref, ts)
        # bookkeeping
        acc[A_SSE + 0] += e_speed * e_speed
        acc[A_SSE + 1] += e_depth * e_depth
        acc[A_SSE + 2] += e_pitch * e_pitch
        acc[A_SSE + 3] += e_head * e_head
        if k > 0:  # the exact integral of the linear interpolant between samples, as metrics.iae
            acc[A_IAE + 0] += abs_interval_integral(prev_es, e_speed, ts)
            acc[A_IAE + 1] += abs_interval_integral(prev_ed, e_depth, ts)
            acc[A_IAE + 2] += abs_interval_integral(prev_ep, e_pitch, ts)
            acc[A_IAE + 3] += abs_interval_integral(prev_eh, e_head, ts)
        prev_es, prev_ed, prev_ep, prev_eh = e_speed, e_depth, e_pitch, e_head
        acc[A_EFFORT + 0] += abs(tau_u) * ts
        acc[A_EFFORT + 1] += abs(tau_q) * ts
        acc[A_EFFORT + 2] += abs(tau_r) * ts
        acc[A_TV + 0] += abs(tau_u - prev_u)
        acc[A_TV + 1] += abs(tau_q - prev_q)
        acc[A_TV + 2] += abs(tau_r - prev_r)
        prev_u, prev_q, prev_r = tau_u, tau_q, tau_r
        if abs(achievable[0]) >= a[A_TAUU_MAX]:
            acc[A_SAT + 0] += 1.0
        if abs(achievable[1]) >= abs(plane_gain(a, s[5])) * a[A_DELTA_MAX] * (1.0 - 1e-12) and cmd_q != 0.0:
            acc[A_SAT + 1] += 1.0
        if abs(achievable[2]) >= a[A_TAUR_MAX]:
            acc[A_SAT + 2] += 1.0
        dx = r[R_X] - s[0]
        dy = r[R_Y] - s[1]
        pos2 = dx * dx + dy * dy
        acc[A_POS_SSE] += pos2
        acc[A_POS_MAX] = max(acc[A_POS_MAX], math.sqrt(pos2))
        acc[A_LAT_SSE] += dy * dy
        if g[G_PATH_KIND] != PATH_NONE:
            xt = s[1] - path_offset(g[G_PATH_KIND], g[G_PATH_X0], g[G_PATH_Y0], g[G_PATH_AMP], g[G_PATH_WL], s[0])
            acc[A_XT_SSE] += xt * xt
            acc[A_3D_SSE] += xt * xt + e_depth * e_depth
        acc[A_STEPS] += 1.0
        if n_rec > 0 and k % rec_every == 0:
            row = k // rec_every
            if row < n_rec:
                for i in range(10):
                    rec_s[row, i] = s[i]
                rec_g[row, SG_TAU_U], rec_g[row, SG_TAU_Q], rec_g[row, SG_TAU_R] = tau_u, tau_q, tau_r
                rec_g[row, SG_DELTA] = act[1]
                rec_g[row, SG_U_REF], rec_g[row, SG_Z_REF] = r[R_U], r[R_Z]
                rec_g[row, SG_THETA_REF], rec_g[row, SG_PSI_REF] = theta_ref, psi_ref
                rec_g[row, SG_X_REF], rec_g[row, SG_Y_REF] = r[R_X], r[R_Y]
                rec_g[row, SG_E_SPEED], rec_g[row, SG_E_DEPTH] = e_speed, e_depth
                rec_g[row, SG_E_PITCH], rec_g[row, SG_E_HEADING] = e_pitch, e_head
                for lp in range(N_LOOPS):
                    rec_g[row, SG_GAINS + 3 * lp] = cs[lp, S_KP]
                    rec_g[row, SG_GAINS + 3 * lp + 1] = cs[lp, S_KI]
                    rec_g[row, SG_GAINS + 3 * lp + 2] = cs[lp, S_KD]
        # integrate the model over the sample with the inputs held
        wave_t0 = wave_phase_reference(d, wave_t0, t, s[0])
        for _ in range(n_sub):
            rk4_step(t, s, h, tau_u, tau_q, tau_r, p, d, wave_t0, k1, k2, k3, k4, tmp)
            t += h
        if _diverged(s):
            acc[A_DIVERGED] = 1.0
            acc[A_DIV_STEP] = k + 1
            first = (k // rec_every) + 1
            for row in range(first, n_rec):
                for i in range(10):
                    rec_s[row, i] = np.nan
                for i in range(rec_g.shape[1]):
                    rec_g[row, i] = np.nan
            break


@njit(cache=True, parallel=True)
def run_batch(x0, vp, vc, act, ctl, bank, refs, ref_idx, dist, guid, ts, n_sub, n_steps, rec_every, rec_s, rec_g, acc,
              final):  # fmt: skip
    """Run N scenarios in parallel.

    Parameters
    ----------
    x0 : (N, 10) initial states.
    vp : (N, N_PARAMS) packed plant parameters.
    vc : (N, N_PARAMS) packed parameters of the controller's model (DFFL); usually the nominal vehicle.
    act : (N, N_ACT) packed actuators.
    ctl : (N, 4, N_CP) packed loop parameters.
    bank : FuzzyBank shared by all scenarios.
    refs : (R, n_steps, N_REF) sampled references; ref_idx : (N,) int64 row of refs for each scenario.
    dist : (N, N_DIST) packed disturbances.  guid : (N, N_GUID) guidance settings.
    ts : sample time [s]; n_sub : RK4 steps per sample; n_steps : samples to run.
    rec_every : record stride; rec_s : (N, n_rec, 10), rec_g : (N, n_rec, N_SIG) (n_rec may be 0).
    acc : (N, N_ACC) accumulators (out).  final : (N, 10) final states (out).
    """
    n = x0.shape[0]
    for i in prange(n):
        final[i] = simulate_one(
            x0[i], vp[i], vc[i], act[i], ctl[i], bank, refs[ref_idx[i]], dist[i], guid[i], ts, n_sub, n_steps,
            rec_every, rec_s[i], rec_g[i], acc[i],
        )  # fmt: skip
