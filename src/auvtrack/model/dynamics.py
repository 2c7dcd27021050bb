"""The 5-DOF model of paper-notes section 1, written once.

``model_rhs`` is the compiled form the closed-loop kernel calls at every RK4 stage; :func:`derivatives` is the
same function for users, over one state or a batch. There is no second copy of the equations.

State order ``[x, y, z, theta, psi, u, v, w, q, r]`` (NED, z positive down, radians, m/s, rad/s);
input order ``[tau_u, tau_q, tau_r]`` (N, N m, N m).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from auvtrack.model.params import (
    N_PARAMS,
    P_GMLB,
    P_M11,
    P_M22,
    P_M33,
    P_M55,
    P_M66,
    P_MQ,
    P_MQQ,
    P_NR,
    P_NRR,
    P_XU,
    P_XUU,
    P_YV,
    P_YVV,
    P_ZW,
    P_ZWW,
    VehicleParams,
)

STATE_NAMES = ("x", "y", "z", "theta", "psi", "u", "v", "w", "q", "r")
STATE_UNITS = ("m", "m", "m", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s")
INPUT_NAMES = ("tau_u", "tau_q", "tau_r")
INPUT_UNITS = ("N", "N m", "N m")
N_STATES = 10
N_INPUTS = 3
IX, IY, IZ, ITHETA, IPSI, IU, IV, IW, IQ, IR = range(10)


@njit(cache=True, fastmath=False, inline="always")
def model_rhs(s, tau_u, tau_q, tau_r, p, out):
    """Write d(state)/dt of the 5-DOF model into ``out`` (compiled; no allocation).

    Parameters
    ----------
    s : ndarray, shape (10,)
        State ``[x, y, z, theta, psi, u, v, w, q, r]``.
    tau_u, tau_q, tau_r : float
        Surge force [N], pitch moment [N m], yaw moment [N m].
    p : ndarray, shape (N_PARAMS,)
        Packed vehicle parameters (:meth:`VehicleParams.pack`).
    out : ndarray, shape (10,)
        Receives the derivative.
    """
    theta, psi = s[3], s[4]
    u, v, w, q, r = s[5], s[6], s[7], s[8], s[9]
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    m11, m22, m33, m55, m66 = p[P_M11], p[P_M22], p[P_M33], p[P_M55], p[P_M66]
    d11 = p[P_XU] + p[P_XUU] * abs(u)
    d22 = p[P_YV] + p[P_YVV] * abs(v)
    d33 = p[P_ZW] + p[P_ZWW] * abs(w)
    d55 = p[P_MQ] + p[P_MQQ] * abs(q)
    d66 = p[P_NR] + p[P_NRR] * abs(r)
    out[0] = u * cp * ct - v * sp + w * cp * st
    out[1] = u * sp * ct + v * cp + w * sp * st
    out[2] = -u * st + w * ct
    out[3] = q
    out[4] = r / ct
    out[5] = (m22 * v * r - m33 * w * q - d11 * u + tau_u) / m11
    out[6] = (-m11 * u * r - d22 * v) / m22
    out[7] = (m11 * u * q - d33 * w) / m33
    out[8] = ((m33 - m11) * u * w - d55 * q - p[P_GMLB] * st + tau_q) / m55
    out[9] = ((m11 - m22) * u * v - d66 * r + tau_r) / m66


@njit(cache=True)
def _derivatives_batch(states, taus, params, out):
    n = states.shape[0]
    for i in range(n):
        model_rhs(states[i], taus[i, 0], taus[i, 1], taus[i, 2], params[i], out[i])


def _as_param_matrix(params, n: int) -> np.ndarray:
    if isinstance(params, VehicleParams):
        return np.broadcast_to(params.pack(), (n, N_PARAMS))
    if isinstance(params, list | tuple) and all(isinstance(x, VehicleParams) for x in params):
        if len(params) != n:
            raise ValueError(f"got {len(params)} parameter sets for {n} states")
        return np.stack([x.pack() for x in params])
    arr = np.asarray(params, dtype=float)
    if arr.shape == (N_PARAMS,):
        return np.broadcast_to(arr, (n, N_PARAMS))
    if arr.shape == (n, N_PARAMS):
        return arr
    raise ValueError(f"params must be a VehicleParams, a list of them, or packed arrays; got shape {arr.shape}")


def derivatives(state, tau, params) -> np.ndarray:
    """Time derivative of the 5-DOF state (paper-notes section 1).

    A pure function of its arguments, for one state or a batch.

    Parameters
    ----------
    state : array_like, shape (10,) or (N, 10)
        ``[x, y, z, theta, psi, u, v, w, q, r]`` in m, rad, m/s, rad/s.
    tau : array_like, shape (3,) or (N, 3)
        ``[tau_u, tau_q, tau_r]`` in N, N m, N m. A single input is used for every state of a batch.
    params : VehicleParams, list of VehicleParams, or packed array (N_PARAMS,) / (N, N_PARAMS)
        The vehicle(s).

    Returns
    -------
    ndarray, same shape as ``state``
        d(state)/dt.
    """
    s = np.asarray(state, dtype=float)
    single = s.ndim == 1
    s2 = np.ascontiguousarray(np.atleast_2d(s))
    if s2.shape[1] != N_STATES:
        raise ValueError(f"state must have {N_STATES} entries per row, got shape {s.shape}")
    n = s2.shape[0]
    t = np.asarray(tau, dtype=float)
    if t.shape == (N_INPUTS,):
        t2 = np.broadcast_to(t, (n, N_INPUTS))
    elif t.shape == (n, N_INPUTS):
        t2 = t
    else:
        raise ValueError(f"tau must have shape (3,) or ({n}, 3), got {t.shape}")
    p2 = _as_param_matrix(params, n)
    out = np.empty_like(s2)
    _derivatives_batch(s2, np.ascontiguousarray(t2), np.ascontiguousarray(p2), out)
    return out[0] if single else out
