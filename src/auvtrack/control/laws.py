"""Compiled control laws of one loop: PID, fuzzy adaptive PID (FAPID), Mamdani FLC and DFFL.

A loop is described by a parameter row ``cp`` (float64, ``N_CP`` entries, indices ``C_*``) and carries an explicit
state row ``cs`` (float64, ``N_CS`` entries, indices ``S_*``). One sample of a loop is two calls:

1. :func:`loop_command` computes the command from the error ``e = reference - measurement`` and the measurement;
2. :func:`loop_update` advances the integrator once the actuator has said what it could apply (anti-windup).

Common front end (the same for every type, so the comparison is fair): the error rate ``ec`` is the first-order
filtered difference of the error, ``ec_k = a ec_{k-1} + (e_k - e_{k-1}) / (Tf + Ts)``, ``a = Tf / (Tf + Ts)``
(backward Euler of ``s / (Tf s + 1)``); angle errors are wrapped to (-pi, pi] before differencing.

PID (parallel form): ``v = Kp e + I + Kd ec`` (or ``- Kd dy/dt`` with derivative on measurement), where ``I`` is
the integral of ``Ki e``, so a change of gains does not bump the output. The command ``sign * v`` is clamped to
``[lo, hi]``. Anti-windup: conditional integration (stop integrating while saturated and the error pushes further
into saturation) or back-calculation (``I += Ts kt (u_sat - v)``).

FAPID: ``K = K0 + dK * f(Ke e, Kec ec)`` for each of Kp, Ki, Kd, with ``f`` a fuzzy system of the bank, then each
gain is projected into its certified interval ``[K_lo, K_hi]`` (never outside it).

FLC: ``v = Ku f(Ke e, Kec ec)`` (absolute, PD-like) or ``v_k = u_{k-1} + Ts Ku f`` (incremental, PI-like).

Manoeuvres (for checking a model before any controller is involved): ``open`` commands ``before`` until
``step_time`` and ``after`` from then on (PythonVehicleSimulator's ``stepInput``, a turning circle); ``relay`` is the
zig-zag law, ``v = +-amplitude``, switching to ``-amplitude`` when the error falls to ``-switch`` and back when it
rises to ``+switch`` (a 20/20 zig-zag: amplitude 20 deg, switch 20 deg about the initial heading).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from auvtrack.fuzzy.compiled import exact_work_size, fuzzy_eval_into
from auvtrack.layout import layout, size

# controller types
CT_OFF, CT_PID, CT_FAPID, CT_FLC, CT_DFFL, CT_OPEN, CT_RELAY = 0, 1, 2, 3, 4, 5, 6
CONTROLLER_TYPES = {
    "off": CT_OFF, "PID": CT_PID, "FAPID": CT_FAPID, "FLC": CT_FLC, "DFFL": CT_DFFL, "open": CT_OPEN,
    "relay": CT_RELAY,
}  # fmt: skip
AW_NONE, AW_CONDITIONAL, AW_BACK_CALCULATION = 0, 1, 2

# parameter row of a loop (``cp``), declared once: the index of each field is ``CP.<name>``
CP = layout(
    "ControllerParams",
    [
        ("type", "-", "controller type code (CT_OFF, CT_PID, CT_FAPID, CT_FLC, CT_DFFL)"),
        ("kp", "out/err", "proportional gain (FAPID: K0)"),
        ("ki", "out/(err s)", "integral gain (FAPID: K0)"),
        ("kd", "out s/err", "derivative gain (FAPID: K0)"),
        ("tf", "s", "time constant of the error-rate filter"),
        ("lo", "out", "lower command limit (after the sign)"),
        ("hi", "out", "upper command limit (after the sign)"),
        ("sign", "-", "+1 or -1: the command is sign * v"),
        ("dmeas", "-", "1: derivative on the measurement, 0: on the error"),
        ("aw", "-", "anti-windup code (AW_NONE, AW_CONDITIONAL, AW_BACK_CALCULATION)"),
        ("kt", "1/s", "back-calculation gain (<= 0: Ki/Kp)"),
        ("angle", "-", "1: the error is an angle (wrapped before differencing)"),
        ("ke", "1/err", "fuzzy input scaling of e"),
        ("kec", "s/err", "fuzzy input scaling of ec"),
        ("dkp", "out/err", "FAPID scale of the fuzzy Kp correction"),
        ("dki", "out/(err s)", "FAPID scale of the fuzzy Ki correction"),
        ("dkd", "out s/err", "FAPID scale of the fuzzy Kd correction"),
        ("kp_lo", "out/err", "certified box: lowest Kp"),
        ("kp_hi", "out/err", "certified box: highest Kp"),
        ("ki_lo", "out/(err s)", "certified box: lowest Ki"),
        ("ki_hi", "out/(err s)", "certified box: highest Ki"),
        ("kd_lo", "out s/err", "certified box: lowest Kd"),
        ("kd_hi", "out s/err", "certified box: highest Kd"),
        ("fz0", "-", "bank index of the fuzzy system of dKp (FLC: the controller)"),
        ("fz1", "-", "bank index of the fuzzy system of dKi"),
        ("fz2", "-", "bank index of the fuzzy system of dKd"),
        ("table", "-", "1: lookup-table inference, 0: exact centroid"),
        ("ku", "out", "FLC output scaling (incremental: out/s)"),
        ("flc_inc", "-", "1: incremental FLC v_k = u_{k-1} + Ts Ku f, 0: absolute"),
        ("df1", "1/s", "DFFL error-dynamics gain k (surge) or k1 (pitch, yaw)"),
        ("df2", "1/s^2", "DFFL error-dynamics gain k2 (pitch, yaw)"),
        ("u0", "out", "trim command the loop starts from (bumpless start)"),
        ("m_before", "out", "open loop: command before step_time"),
        ("m_after", "out", "open loop: command from step_time on"),
        ("m_time", "s", "open loop: time of the step"),
        ("m_amp", "out", "relay: amplitude of the command (controller's sign)"),
        ("m_switch", "err", "relay: error at which the command switches"),
    ],
    "Parameters of one control loop (a row of the kernel's ``ctl``).",
)
N_CP = size(CP)

# state row of a loop (``cs``), declared once: ``CS.<name>``
CS = layout(
    "ControllerState",
    [
        ("i", "out", "integrator I (the integral of Ki e)"),
        ("eprev", "err", "error at the previous sample"),
        ("ec", "err/s", "filtered error rate"),
        ("yprev", "err", "measurement at the previous sample"),
        ("dy", "err/s", "filtered measurement rate"),
        ("init", "-", "1 once the loop has run its first sample"),
        ("uprev", "out", "command applied at the previous sample (controller's sign)"),
        ("kp", "out/err", "Kp used at this sample"),
        ("ki", "out/(err s)", "Ki used at this sample"),
        ("kd", "out s/err", "Kd used at this sample"),
        ("rprev", "ref", "DFFL: reference at the previous sample"),
        ("rd", "ref/s", "DFFL: filtered reference rate"),
        ("rdprev", "ref/s", "DFFL: reference rate at the previous sample"),
        ("rdd", "ref/s^2", "DFFL: filtered reference acceleration"),
        ("v", "out", "unclamped PID output v of this sample (for anti-windup)"),
        ("e", "err", "error of this sample (for the integrator update)"),
        ("t", "s", "time the loop has run (open loop)"),
        ("relay", "-", "relay: +1 or -1, the side the command is on"),
    ],
    "State of one control loop (a row of the kernel's controller state).",
)
N_CS = size(CS)


@njit(cache=True, _nrt=False)
def wrap_angle(a):
    """Wrap an angle to (-pi, pi] [rad]."""
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


@njit(cache=True, _nrt=False)
def _clamp(x, lo, hi):
    return min(max(x, lo), hi)


@njit(cache=True, inline="always")
def _filtered_rate(rate, delta, tf, ts):
    """One step of the rate filter s / (Tf s + 1), backward Euler: ``a rate + delta / (Tf + Ts)``."""
    a = tf / (tf + ts)
    b = 1.0 / (tf + ts)
    return a * rate + b * delta


@njit(cache=True, inline="always")
def front_end(cp, cs, e, y, ts):
    """Update the filtered error rate ``ec`` and measurement rate; returns ``ec``.

    At the first sample the loop is initialised bumplessly: the integrator (PID, FAPID) or the previous output
    (incremental FLC) holds the trim command ``CP.u0`` (output units, after the sign), so a run that starts in
    trim stays there while the error is zero.

    Parameters
    ----------
    cp : ndarray, shape (N_CP,)
        Packed parameter row of the loop (indices ``C_*``).
    cs : ndarray, shape (N_CS,)
        State row of the loop (indices ``S_*``), updated in place.
    e : float
        Error ``reference - measurement``, in the loop's measurement units (m/s, m or rad; angles wrapped).
    y : float
        Measurement, same units.
    ts : float
        Sample time [s].

    Returns
    -------
    float
        The filtered error rate ``ec``, in the error's units per second.
    """
    if cs[CS.init] == 0.0:
        cs[CS.eprev] = e
        cs[CS.yprev] = y
        cs[CS.ec] = 0.0
        cs[CS.dy] = 0.0
        cs[CS.i] = cp[CP.sign] * cp[CP.u0]
        cs[CS.uprev] = cp[CP.sign] * cp[CP.u0]
        cs[CS.init] = 1.0
    de = e - cs[CS.eprev]
    dy = y - cs[CS.yprev]
    if cp[CP.angle] != 0.0:
        de = wrap_angle(de)
        dy = wrap_angle(dy)
    cs[CS.ec] = _filtered_rate(cs[CS.ec], de, cp[CP.tf], ts)
    cs[CS.dy] = _filtered_rate(cs[CS.dy], dy, cp[CP.tf], ts)
    cs[CS.eprev] = e
    cs[CS.yprev] = y
    cs[CS.e] = e
    return cs[CS.ec]


@njit(cache=True)
def scheduled_gains(cp, cs, bank, e, ec):
    """Gains of a PID or FAPID loop at this sample (FAPID: K0 + dK, projected into the certified box).

    Parameters
    ----------
    cp : ndarray, shape (N_CP,)
        Packed parameter row of the loop (indices ``C_*``).
    cs : ndarray, shape (N_CS,)
        State row of the loop (indices ``S_*``), updated in place.
    bank : FuzzyBank
        The compiled fuzzy systems the loop's ``C_FZ*`` indices refer to.
    e : float
        Error, in the loop's measurement units (m/s, m or rad).
    ec : float
        Filtered error rate (:func:`front_end`), in those units per second.

    Returns
    -------
    kp, ki, kd : float
        The gains (also stored in ``cs[CS.kp]``, ``cs[CS.ki]``, ``cs[CS.kd]``): command units per error unit for
        ``kp``, per error unit and second for ``ki``, command units times seconds per error unit for ``kd``.
    """
    return scheduled_gains_into(cp, cs, bank, e, ec, np.empty(exact_work_size(bank)))


@njit(cache=True, inline="always")
def scheduled_gains_into(cp, cs, bank, e, ec, work):
    """:func:`scheduled_gains` with ``work`` (float64, >= ``exact_work_size(bank)``) as the fuzzy scratch.

    Parameters
    ----------
    cp : ndarray, shape (N_CP,)
        Packed parameter row of the loop (indices ``C_*``).
    cs : ndarray, shape (N_CS,)
        State row of the loop (indices ``S_*``), updated in place.
    bank : FuzzyBank
        The compiled fuzzy systems the loop's ``C_FZ*`` indices refer to.
    e : float
        Error, in the loop's measurement units (m/s, m or rad).
    ec : float
        Filtered error rate (:func:`front_end`), in those units per second.
    work : ndarray, shape (>= exact_work_size(bank),)
        Float64 scratch for the exact fuzzy path (contents overwritten).

    Returns
    -------
    kp, ki, kd : float
        The gains (also stored in ``cs[CS.kp]``, ``cs[CS.ki]``, ``cs[CS.kd]``): command units per error unit for
        ``kp``, per error unit and second for ``ki``, command units times seconds per error unit for ``kd``.
    """
    kp, ki, kd = cp[CP.kp], cp[CP.ki], cp[CP.kd]
    if cp[CP.type] == CT_FAPID:
        en = cp[CP.ke] * e
        ecn = cp[CP.kec] * ec
        tab = cp[CP.table] != 0.0
        kp = _clamp(kp + cp[CP.dkp] * fuzzy_eval_into(bank, int(cp[CP.fz0]), en, ecn, tab, work), cp[CP.kp_lo],
                    cp[CP.kp_hi])  # fmt: skip
        ki = _clamp(ki + cp[CP.dki] * fuzzy_eval_into(bank, int(cp[CP.fz1]), en, ecn, tab, work), cp[CP.ki_lo],
                    cp[CP.ki_hi])  # fmt: skip
        kd = _clamp(kd + cp[CP.dkd] * fuzzy_eval_into(bank, int(cp[CP.fz2]), en, ecn, tab, work), cp[CP.kd_lo],
                    cp[CP.kd_hi])  # fmt: skip
    cs[CS.kp], cs[CS.ki], cs[CS.kd] = kp, ki, kd
    return kp, ki, kd


@njit(cache=True)
def loop_command(cp, cs, bank, e, y, ts):
    """Command of a PID, FAPID or FLC loop for error ``e`` and measurement ``y`` (clamped to [lo, hi]).

    Parameters
    ----------
    cp : ndarray, shape (N_CP,)
        Packed parameter row of the loop (indices ``C_*``).
    cs : ndarray, shape (N_CS,)
        State row of the loop (indices ``S_*``), updated in place.
    bank : FuzzyBank
        The compiled fuzzy systems the loop's ``C_FZ*`` indices refer to.
    e : float
        Error ``reference - measurement``, in the loop's measurement units (m/s, m or rad; angles wrapped).
    y : float
        Measurement, same units.
    ts : float
        Sample time [s].

    Returns
    -------
    float
        The command ``sign * v`` clamped to ``[cp[CP.lo], cp[CP.hi]]``, in the loop's output units (N for speed, rad of
        pitch reference for depth, N m for pitch and heading).
    """
    return loop_command_into(cp, cs, bank, e, y, ts, np.empty(exact_work_size(bank)))


@njit(cache=True, _nrt=False, inline="always")  # inlined into the kernel: see the note at sim.kernel.rk4_step
def loop_command_into(cp, cs, bank, e, y, ts, work):
    """:func:`loop_command` with ``work`` (float64, >= ``exact_work_size(bank)``) as the fuzzy scratch.

    Never allocates, and is compiled without reference counting (``_nrt=False``): the closed-loop kernel calls it
    every sample with views of arrays that every thread of a batch shares.

    Parameters
    ----------
    cp : ndarray, shape (N_CP,)
        Packed parameter row of the loop (indices ``C_*``).
    cs : ndarray, shape (N_CS,)
        State row of the loop (indices ``S_*``), updated in place.
    bank : FuzzyBank
        The compiled fuzzy systems the loop's ``C_FZ*`` indices refer to.
    e : float
        Error ``reference - measurement``, in the loop's measurement units (m/s, m or rad; angles wrapped).
    y : float
        Measurement, same units.
    ts : float
        Sample time [s].
    work : ndarray, shape (>= exact_work_size(bank),)
        Float64 scratch for the exact fuzzy path (contents overwritten).

    Returns
    -------
    float
        The command ``sign * v`` clamped to ``[cp[CP.lo], cp[CP.hi]]``, in the loop's output units (N for speed, rad of
        pitch reference for depth, N m for pitch and heading).
    """
    ec = front_end(cp, cs, e, y, ts)
    typ = cp[CP.type]
    if typ == CT_OPEN:  # a manoeuvre: the command is a function of time only, in actuator units
        v = cp[CP.m_before] if cs[CS.t] < cp[CP.m_time] - 0.5 * ts else cp[CP.m_after]
        cs[CS.t] += ts
        cs[CS.v] = v
        return _clamp(v, cp[CP.lo], cp[CP.hi])
    if typ == CT_RELAY:  # zig-zag: switch side when the error reaches the switching value
        if cs[CS.relay] == 0.0 or e >= cp[CP.m_switch]:
            cs[CS.relay] = 1.0
        elif e <= -cp[CP.m_switch]:
            cs[CS.relay] = -1.0
        v = cs[CS.relay] * cp[CP.m_amp]
        cs[CS.v] = v
        return _clamp(cp[CP.sign] * v, cp[CP.lo], cp[CP.hi])
    if typ == CT_FLC:
        f = fuzzy_eval_into(bank, int(cp[CP.fz0]), cp[CP.ke] * e, cp[CP.kec] * ec, cp[CP.table] != 0.0, work)
        v = cp[CP.ku] * f
        if cp[CP.flc_inc] != 0.0:
            v = cs[CS.uprev] + ts * v
        cs[CS.kp], cs[CS.ki], cs[CS.kd] = 0.0, 0.0, 0.0
    else:
        kp, _, kd = scheduled_gains_into(cp, cs, bank, e, ec, work)
        rate = -cs[CS.dy] if cp[CP.dmeas] != 0.0 else ec
        v = kp * e + cs[CS.i] + kd * rate
    cs[CS.v] = v
    return _clamp(cp[CP.sign] * v, cp[CP.lo], cp[CP.hi])


@njit(cache=True, _nrt=False, inline="always")  # inlined into the kernel: see the note at kernel.rk4_step
def loop_update(cp, cs, u_sat, ts):
    """Advance the integrator after the actuator applied ``u_sat`` (in output units, after all limits).

    Parameters
    ----------
    cp : ndarray, shape (N_CP,)
        Packed parameter row of the loop (indices ``C_*``).
    cs : ndarray, shape (N_CS,)
        State row of the loop (indices ``S_*``), updated in place.
    u_sat : float
        Command the actuator applied, in the loop's output units, after every limit.
    ts : float
        Sample time [s].
    """
    u_pid = cp[CP.sign] * u_sat  # back to the controller's own sign
    cs[CS.uprev] = u_pid
    if cp[CP.type] == CT_FLC or cp[CP.type] == CT_OPEN or cp[CP.type] == CT_RELAY:
        return
    v = cs[CS.v]
    inc = cs[CS.ki] * cs[CS.e]
    aw = cp[CP.aw]
    if aw == AW_CONDITIONAL:
        if (v > u_pid and inc > 0.0) or (v < u_pid and inc < 0.0):
            inc = 0.0
        cs[CS.i] += ts * inc
    elif aw == AW_BACK_CALCULATION:
        kt = cp[CP.kt]
        if kt <= 0.0:
            kt = cs[CS.ki] / cs[CS.kp] if cs[CS.kp] > 0.0 else 0.0
        cs[CS.i] += ts * (inc + kt * (u_pid - v))
    else:
        cs[CS.i] += ts * inc


@njit(cache=True)
def reference_rates(cp, cs, r, ts):
    """Filtered first and second derivatives of a reference signal (for DFFL); angles wrapped.

    Parameters
    ----------
    cp : ndarray, shape (N_CP,)
        Packed parameter row of the loop (indices ``C_*``).
    cs : ndarray, shape (N_CS,)
        State row of the loop (indices ``S_*``), updated in place.
    r : float
        Reference, in its own units (m/s or rad; angle differences wrapped).
    ts : float
        Sample time [s].

    Returns
    -------
    r_dot, r_ddot : float
        Filtered first and second time derivatives of the reference (units/s, units/s^2).
    """
    if cs[CS.init] == 0.0:
        cs[CS.rprev] = r
        cs[CS.rd] = 0.0
        cs[CS.rdprev] = 0.0
        cs[CS.rdd] = 0.0
        cs[CS.init] = 1.0
    dr = r - cs[CS.rprev]
    if cp[CP.angle] != 0.0:
        dr = wrap_angle(dr)
    cs[CS.rd] = _filtered_rate(cs[CS.rd], dr, cp[CP.tf], ts)
    cs[CS.rdd] = _filtered_rate(cs[CS.rdd], cs[CS.rd] - cs[CS.rdprev], cp[CP.tf], ts)
    cs[CS.rprev] = r
    cs[CS.rdprev] = cs[CS.rd]
    return cs[CS.rd], cs[CS.rdd]
