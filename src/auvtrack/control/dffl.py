"""Differential-flatness feedback linearisation (DFFL), the paper's Section 5.6 baseline, compiled.

Flat outputs u, theta, psi. With the controller's own model of the vehicle (packed parameters ``p``, the nominal
vehicle: DFFL does not know about a drifted plant), the input cancels the model's nonlinear terms and imposes

* surge: ``e_u' + k e_u = 0`` (paper: k = 1.5 1/s), e_u = u_ref - u;
* pitch and yaw: ``e'' + k1 e' + k2 e = 0`` (paper: k1 = 2 zeta omega_n = 4 1/s, k2 = omega_n^2 = 4 1/s^2).

The inverse ``tau = M a + C(nu) nu + D(nu) nu + g(eta)`` is the vehicle model's own
(:func:`auvtrack.model.registry.input_for_acceleration`), composed of the same terms as its right-hand side.
Reference rates come from :func:`auvtrack.control.laws.reference_rates` (zero for constant references). The
yaw channel linearises ``psi'' = r'/cos(theta) + r q sin(theta)/cos(theta)^2``.

:func:`dffl_input` calls one compiled copy of the laws per vehicle model (the model's code a constant in it, so
only that model's inverse is compiled); inlined where it is called, the kernel, compiled per model, calls only
its model's copy.
"""

from __future__ import annotations

import math

from numba import njit

from auvtrack.control.laws import CP, wrap_angle
from auvtrack.model.registry import (
    MODEL_CODES,
    MODEL_HORIZONTAL3,
    MODEL_PAPER5,
    MODEL_REMUS100,
    input_for_acceleration,
    vehicle_outputs,
)


@njit(cache=True, inline="always")
def dffl_surge(model, cp, p, s, u_ref, u_ref_dot):
    """Thrust [N] that makes the model's surge error obey e' + k e = 0.

    Parameters
    ----------
    model : int
        Vehicle model code (``auvtrack.model.registry.MODEL_*``).
    cp : ndarray, shape (N_CP,)
        Packed controller parameters of the loop; the error-dynamics gains are ``cp[CP.df1]``, ``cp[CP.df2]``.
    p : ndarray, shape (N_PARAMS,)
        Packed parameters of the controller's vehicle model (the nominal vehicle).
    s : ndarray, shape (n_states,)
        The model's state (5-DOF: ``[x, y, z, theta, psi, u, v, w, q, r]``), SI units and radians.
    u_ref : float
        Surge speed reference [m/s].
    u_ref_dot : float
        Its time derivative [m/s^2].

    Returns
    -------
    float
        Surge thrust tau_u [N] (before actuator limits).
    """
    u = vehicle_outputs(model, s)[5]
    return input_for_acceleration(model, s, p, 0, u_ref_dot + cp[CP.df1] * (u_ref - u))


@njit(cache=True, inline="always")
def dffl_pitch(model, cp, p, s, th_ref, th_ref_dot, th_ref_ddot):
    """Pitch moment [N m] that makes the model's pitch error obey e'' + k1 e' + k2 e = 0.

    Parameters
    ----------
    model : int
        Vehicle model code (``auvtrack.model.registry.MODEL_*``).
    cp : ndarray, shape (N_CP,)
        Packed controller parameters of the loop; the error-dynamics gains are ``cp[CP.df1]``, ``cp[CP.df2]``.
    p : ndarray, shape (N_PARAMS,)
        Packed parameters of the controller's vehicle model (the nominal vehicle).
    s : ndarray, shape (n_states,)
        The model's state, SI units and radians.
    th_ref, th_ref_dot, th_ref_ddot : float
        Pitch reference [rad] and its first and second time derivatives [rad/s, rad/s^2].

    Returns
    -------
    float
        Pitch moment tau_q [N m] (before actuator limits).
    """
    y = vehicle_outputs(model, s)
    th, q = y[3], y[8]
    accel = th_ref_ddot + cp[CP.df1] * (th_ref_dot - q) + cp[CP.df2] * (th_ref - th)
    return input_for_acceleration(model, s, p, 1, accel)


@njit(cache=True, inline="always")
def dffl_yaw(model, cp, p, s, psi_ref, psi_ref_dot, psi_ref_ddot):
    """Yaw moment [N m] that makes the model's heading error obey e'' + k1 e' + k2 e = 0.

    Parameters
    ----------
    model : int
        Vehicle model code (``auvtrack.model.registry.MODEL_*``).
    cp : ndarray, shape (N_CP,)
        Packed controller parameters of the loop; the error-dynamics gains are ``cp[CP.df1]``, ``cp[CP.df2]``.
    p : ndarray, shape (N_PARAMS,)
        Packed parameters of the controller's vehicle model (the nominal vehicle).
    s : ndarray, shape (n_states,)
        The model's state, SI units and radians.
    psi_ref, psi_ref_dot, psi_ref_ddot : float
        Heading reference [rad] and its first and second time derivatives [rad/s, rad/s^2].

    Returns
    -------
    float
        Yaw moment tau_r [N m] (before actuator limits).
    """
    y = vehicle_outputs(model, s)
    th, psi, q, r = y[3], y[4], y[8], y[9]
    ct, st = math.cos(th), math.sin(th)
    psi_dot = r / ct
    psi_dd = psi_ref_ddot + cp[CP.df1] * (psi_ref_dot - psi_dot) + cp[CP.df2] * wrap_angle(psi_ref - psi)
    r_dot = ct * (psi_dd - r * q * st / (ct * ct))
    return input_for_acceleration(model, s, p, 2, r_dot)


def _dffl_for(model):
    """The three laws compiled for one vehicle model (its code a constant: only its inverse is compiled)."""

    @njit(cache=True)
    def dffl(k, cp, p, s, ref, ref_dot, ref_ddot):
        if k == 0:
            return dffl_surge(model, cp, p, s, ref, ref_dot)
        if k == 1:
            return dffl_pitch(model, cp, p, s, ref, ref_dot, ref_ddot)
        return dffl_yaw(model, cp, p, s, ref, ref_dot, ref_ddot)

    return dffl


#: the laws compiled per model code, for Python callers: ``DFFL_BY_MODEL[code](k, cp, p, s, ref, ref', ref'')``
DFFL_BY_MODEL = {m: _dffl_for(m) for m in MODEL_CODES}
# named: the dispatch below calls globals
_DFFL_PAPER5, _DFFL_HORIZONTAL3, _DFFL_REMUS100 = (
    DFFL_BY_MODEL[m] for m in (MODEL_PAPER5, MODEL_HORIZONTAL3, MODEL_REMUS100)
)


@njit(cache=True, inline="always")
def dffl_input(k, model, cp, p, s, ref, ref_dot, ref_ddot):
    """The DFFL law of input ``k``: 0 surge thrust [N] (:func:`dffl_surge`), 1 pitch, 2 yaw moment [N m].

    Parameters
    ----------
    k : int
        Input index (the loop's actuator).
    model : int
        Vehicle model code (``auvtrack.model.registry.MODEL_*``).
    cp : ndarray, shape (N_CP,)
        Packed controller parameters of the loop.
    p : ndarray, shape (N_PARAMS,)
        Packed parameters of the controller's vehicle model.
    s : ndarray, shape (n_states,)
        The model's state, SI units and radians.
    ref, ref_dot, ref_ddot : float
        The loop's reference (m/s or rad) and its first and second time derivatives (the surge law ignores the
        second).
    """
    if model == MODEL_REMUS100:
        return _DFFL_REMUS100(k, cp, p, s, ref, ref_dot, ref_ddot)
    if model == MODEL_HORIZONTAL3:
        return _DFFL_HORIZONTAL3(k, cp, p, s, ref, ref_dot, ref_ddot)
    return _DFFL_PAPER5(k, cp, p, s, ref, ref_dot, ref_ddot)
