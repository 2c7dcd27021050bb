"""Differential-flatness feedback linearisation (DFFL), the paper's Section 5.6 baseline, compiled.

Flat outputs u, theta, psi. With the controller's own model of the vehicle (packed parameters ``p``, the nominal
vehicle: DFFL does not know about a drifted plant), the input cancels the model's nonlinear terms and imposes

* surge: ``e_u' + k e_u = 0`` (paper: k = 1.5 1/s), e_u = u_ref - u;
* pitch and yaw: ``e'' + k1 e' + k2 e = 0`` (paper: k1 = 2 zeta omega_n = 4 1/s, k2 = omega_n^2 = 4 1/s^2).

Reference rates come from :func:`auvtrack.control.laws.reference_rates` (zero for constant references). The
yaw channel linearises ``psi'' = r'/cos(theta) + r q sin(theta)/cos(theta)^2``.
"""

from __future__ import annotations

import math

from numba import njit

from auvtrack.control.laws import C_DF1, C_DF2, wrap_angle
from auvtrack.model.params import (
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
)


@njit(cache=True)
def dffl_surge(cp, p, s, u_ref, u_ref_dot):
    """Thrust [N] that makes the model's surge error obey e' + k e = 0.

    Parameters
    ----------
    cp : ndarray, shape (N_CP,)
        Packed controller parameters of the loop; the error-dynamics gains are ``cp[C_DF1]``, ``cp[C_DF2]``.
    p : ndarray, shape (N_PARAMS,)
        Packed parameters of the controller's vehicle model (the nominal vehicle).
    s : ndarray, shape (10,)
        State ``[x, y, z, theta, psi, u, v, w, q, r]`` [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s].
    u_ref : float
        Surge speed reference [m/s].
    u_ref_dot : float
        Its time derivative [m/s^2].

    Returns
    -------
    float
        Surge thrust tau_u [N] (before actuator limits).
    """
    u, v, w, q, r = s[5], s[6], s[7], s[8], s[9]
    d11 = p[P_XU] + p[P_XUU] * abs(u)
    accel = u_ref_dot + cp[C_DF1] * (u_ref - u)
    return p[P_M11] * accel - p[P_M22] * v * r + p[P_M33] * w * q + d11 * u


@njit(cache=True)
def dffl_pitch(cp, p, s, th_ref, th_ref_dot, th_ref_ddot):
    """Pitch moment [N m] that makes the model's pitch error obey e'' + k1 e' + k2 e = 0.

    Parameters
    ----------
    cp : ndarray, shape (N_CP,)
        Packed controller parameters of the loop; the error-dynamics gains are ``cp[C_DF1]``, ``cp[C_DF2]``.
    p : ndarray, shape (N_PARAMS,)
        Packed parameters of the controller's vehicle model (the nominal vehicle).
    s : ndarray, shape (10,)
        State ``[x, y, z, theta, psi, u, v, w, q, r]`` [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s].
    th_ref, th_ref_dot, th_ref_ddot : float
        Pitch reference [rad] and its first and second time derivatives [rad/s, rad/s^2].

    Returns
    -------
    float
        Pitch moment tau_q [N m] (before actuator limits).
    """
    th, u, w, q = s[3], s[5], s[7], s[8]
    d55 = p[P_MQ] + p[P_MQQ] * abs(q)
    accel = th_ref_ddot + cp[C_DF1] * (th_ref_dot - q) + cp[C_DF2] * (th_ref - th)
    return p[P_M55] * accel - (p[P_M33] - p[P_M11]) * u * w + d55 * q + p[P_GMLB] * math.sin(th)


@njit(cache=True)
def dffl_yaw(cp, p, s, psi_ref, psi_ref_dot, psi_ref_ddot):
    """Yaw moment [N m] that makes the model's heading error obey e'' + k1 e' + k2 e = 0.

    Parameters
    ----------
    cp : ndarray, shape (N_CP,)
        Packed controller parameters of the loop; the error-dynamics gains are ``cp[C_DF1]``, ``cp[C_DF2]``.
    p : ndarray, shape (N_PARAMS,)
        Packed parameters of the controller's vehicle model (the nominal vehicle).
    s : ndarray, shape (10,)
        State ``[x, y, z, theta, psi, u, v, w, q, r]`` [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s].
    psi_ref, psi_ref_dot, psi_ref_ddot : float
        Heading reference [rad] and its first and second time derivatives [rad/s, rad/s^2].

    Returns
    -------
    float
        Yaw moment tau_r [N m] (before actuator limits).
    """
    th, psi, u, v, q, r = s[3], s[4], s[5], s[6], s[8], s[9]
    ct, st = math.cos(th), math.sin(th)
    psi_dot = r / ct
    psi_dd = psi_ref_ddot + cp[C_DF1] * (psi_ref_dot - psi_dot) + cp[C_DF2] * wrap_angle(psi_ref - psi)
    r_dot = ct * (psi_dd - r * q * st / (ct * ct))
    d66 = p[P_NR] + p[P_NRR] * abs(r)
    return p[P_M66] * r_dot - (p[P_M11] - p[P_M22]) * u * v + d66 * r
