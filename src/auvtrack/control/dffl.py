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
    """Thrust [N] that makes the model's surge error obey e' + k e = 0."""
    u, v, w, q, r = s[5], s[6], s[7], s[8], s[9]
    d11 = p[P_XU] + p[P_XUU] * abs(u)
    accel = u_ref_dot + cp[C_DF1] * (u_ref - u)
    return p[P_M11] * accel - p[P_M22] * v * r + p[P_M33] * w * q + d11 * u


@njit(cache=True)
def dffl_pitch(cp, p, s, th_ref, th_ref_dot, th_ref_ddot):
    """Pitch moment [N m] that makes the model's pitch error obey e'' + k1 e' + k2 e = 0."""
    th, u, w, q = s[3], s[5], s[7], s[8]
    d55 = p[P_MQ] + p[P_MQQ] * abs(q)
    accel = th_ref_ddot + cp[C_DF1] * (th_ref_dot - q) + cp[C_DF2] * (th_ref - th)
    return p[P_M55] * accel - (p[P_M33] - p[P_M11]) * u * w + d55 * q + p[P_GMLB] * math.sin(th)


@njit(cache=True)
def dffl_yaw(cp, p, s, psi_ref, psi_ref_dot, psi_ref_ddot):
    """Yaw moment [N m] that makes the model's heading error obey e'' + k1 e' + k2 e = 0."""
    th, psi, u, v, q, r = s[3], s[4], s[5], s[6], s[8], s[9]
    ct, st = math.cos(th), math.sin(th)
    psi_dot = r / ct
    psi_dd = psi_ref_ddot + cp[C_DF1] * (psi_ref_dot - psi_dot) + cp[C_DF2] * wrap_angle(psi_ref - psi)
    r_dot = ct * (psi_dd - r * q * st / (ct * ct))
    d66 = p[P_NR] + p[P_NRR] * abs(r)
    return p[P_M66] * r_dot - (p[P_M11] - p[P_M22]) * u * v + d66 * r
