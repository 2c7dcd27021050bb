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
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from auvtrack.fuzzy.compiled import exact_work_size, fuzzy_eval_into

# controller types
CT_OFF, CT_PID, CT_FAPID, CT_FLC, CT_DFFL = 0, 1, 2, 3, 4
CONTROLLER_TYPES = {"off": CT_OFF, "PID": CT_PID, "FAPID": CT_FAPID, "FLC": CT_FLC, "DFFL": CT_DFFL}
AW_NONE, AW_CONDITIONAL, AW_BACK_CALCULATION = 0, 1, 2

# parameter row
(C_TYPE, C_KP, C_KI, C_KD, C_TF, C_LO, C_HI, C_SIGN, C_DMEAS, C_AW, C_KT, C_ANGLE,
 C_KE, C_KEC, C_DKP, C_DKI, C_DKD, C_KP_LO, C_KP_HI, C_KI_LO, C_KI_HI, C_KD_LO, C_KD_HI,
 C_FZ0, C_FZ1, C_FZ2, C_TABLE, C_KU, C_FLC_INC, C_DF1, C_DF2, C_U0) = range(32)  # fmt: skip
N_CP = 32

# state row
(S_I, S_EPREV, S_EC, S_YPREV, S_DY, S_INIT, S_UPREV, S_KP, S_KI, S_KD,
 S_RPREV, S_RD, S_RDPREV, S_RDD, S_V, S_E) = range(16)  # fmt: skip
N_CS = 16


@njit(cache=True, inline="always")
def wrap_angle(a):
    """Wrap an angle to (-pi, pi] [rad]."""
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


@njit(cache=True, inline="always")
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
    (incremental FLC) holds the trim command ``C_U0`` (output units, after the sign), so a run that starts in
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
    if cs[S_INIT] == 0.0:
        cs[S_EPREV] = e
        cs[S_YPREV] = y
        cs[S_EC] = 0.0
        cs[S_DY] = 0.0
        cs[S_I] = cp[C_SIGN] * cp[C_U0]
        cs[S_UPREV] = cp[C_SIGN] * cp[C_U0]
        cs[S_INIT] = 1.0
    de = e - cs[S_EPREV]
    dy = y - cs[S_YPREV]
    if cp[C_ANGLE] != 0.0:
        de = wrap_angle(de)
        dy = wrap_angle(dy)
    cs[S_EC] = _filtered_rate(cs[S_EC], de, cp[C_TF], ts)
    cs[S_DY] = _filtered_rate(cs[S_DY], dy, cp[C_TF], ts)
    cs[S_EPREV] = e
    cs[S_YPREV] = y
    cs[S_E] = e
    return cs[S_EC]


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
        The gains (also stored in ``cs[S_KP]``, ``cs[S_KI]``, ``cs[S_KD]``): command units per error unit for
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
        The gains (also stored in ``cs[S_KP]``, ``cs[S_KI]``, ``cs[S_KD]``): command units per error unit for
        ``kp``, per error unit and second for ``ki``, command units times seconds per error unit for ``kd``.
    """
    kp, ki, kd = cp[C_KP], cp[C_KI], cp[C_KD]
    if cp[C_TYPE] == CT_FAPID:
        en = cp[C_KE] * e
        ecn = cp[C_KEC] * ec
        tab = cp[C_TABLE] != 0.0
        kp = _clamp(kp + cp[C_DKP] * fuzzy_eval_into(bank, int(cp[C_FZ0]), en, ecn, tab, work), cp[C_KP_LO],
                    cp[C_KP_HI])  # fmt: skip
        ki = _clamp(ki + cp[C_DKI] * fuzzy_eval_into(bank, int(cp[C_FZ1]), en, ecn, tab, work), cp[C_KI_LO],
                    cp[C_KI_HI])  # fmt: skip
        kd = _clamp(kd + cp[C_DKD] * fuzzy_eval_into(bank, int(cp[C_FZ2]), en, ecn, tab, work), cp[C_KD_LO],
                    cp[C_KD_HI])  # fmt: skip
    cs[S_KP], cs[S_KI], cs[S_KD] = kp, ki, kd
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
        The command ``sign * v`` clamped to ``[cp[C_LO], cp[C_HI]]``, in the loop's output units (N for speed, rad of
        pitch reference for depth, N m for pitch and heading).
    """
    return loop_command_into(cp, cs, bank, e, y, ts, np.empty(exact_work_size(bank)))


@njit(cache=True, _nrt=False)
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
        The command ``sign * v`` clamped to ``[cp[C_LO], cp[C_HI]]``, in the loop's output units (N for speed, rad of
        pitch reference for depth, N m for pitch and heading).
    """
    ec = front_end(cp, cs, e, y, ts)
    typ = cp[C_TYPE]
    if typ == CT_FLC:
        f = fuzzy_eval_into(bank, int(cp[C_FZ0]), cp[C_KE] * e, cp[C_KEC] * ec, cp[C_TABLE] != 0.0, work)
        v = cp[C_KU] * f
        if cp[C_FLC_INC] != 0.0:
            v = cs[S_UPREV] + ts * v
        cs[S_KP], cs[S_KI], cs[S_KD] = 0.0, 0.0, 0.0
    else:
        kp, _, kd = scheduled_gains_into(cp, cs, bank, e, ec, work)
        rate = -cs[S_DY] if cp[C_DMEAS] != 0.0 else ec
        v = kp * e + cs[S_I] + kd * rate
    cs[S_V] = v
    return _clamp(cp[C_SIGN] * v, cp[C_LO], cp[C_HI])


@njit(cache=True, _nrt=False)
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
    u_pid = cp[C_SIGN] * u_sat  # back to the controller's own sign
    cs[S_UPREV] = u_pid
    if cp[C_TYPE] == CT_FLC:
        return
    v = cs[S_V]
    inc = cs[S_KI] * cs[S_E]
    aw = cp[C_AW]
    if aw == AW_CONDITIONAL:
        if (v > u_pid and inc > 0.0) or (v < u_pid and inc < 0.0):
            inc = 0.0
        cs[S_I] += ts * inc
    elif aw == AW_BACK_CALCULATION:
        kt = cp[C_KT]
        if kt <= 0.0:
            kt = cs[S_KI] / cs[S_KP] if cs[S_KP] > 0.0 else 0.0
        cs[S_I] += ts * (inc + kt * (u_pid - v))
    else:
        cs[S_I] += ts * inc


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
    if cs[S_INIT] == 0.0:
        cs[S_RPREV] = r
        cs[S_RD] = 0.0
        cs[S_RDPREV] = 0.0
        cs[S_RDD] = 0.0
        cs[S_INIT] = 1.0
    dr = r - cs[S_RPREV]
    if cp[C_ANGLE] != 0.0:
        dr = wrap_angle(dr)
    cs[S_RD] = _filtered_rate(cs[S_RD], dr, cp[C_TF], ts)
    cs[S_RDD] = _filtered_rate(cs[S_RDD], cs[S_RD] - cs[S_RDPREV], cp[C_TF], ts)
    cs[S_RPREV] = r
    cs[S_RDPREV] = cs[S_RD]
    return cs[S_RD], cs[S_RDD]
