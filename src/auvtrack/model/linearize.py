"""Analytic linearisation of the 5-DOF model about an operating point.

``A = df/dx`` and ``B = df/dtau`` of :func:`auvtrack.model.derivatives`, derived by hand from the equations of
paper-notes section 1 (tested against a numeric Jacobian). The quadratic damping ``d(u) u = (a + b|u|) u`` has
the derivative ``a + 2 b |u|``, which is continuous at ``u = 0``.
"""

from __future__ import annotations

import math

import numpy as np

from auvtrack.model.params import VehicleParams


def cruise_point(params: VehicleParams, speed: float, heading: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Equilibrium of straight, level flight at surge speed ``speed`` [m/s] and heading ``heading`` [rad].

    Parameters
    ----------
    params : VehicleParams
        The vehicle.
    speed : float
        Surge speed U0 [m/s].
    heading : float
        Heading psi [rad].

    Returns
    -------
    state : ndarray, shape (10,)
    tau : ndarray, shape (3,)
        ``[d11(U0) U0, 0, 0]``, the thrust that holds the speed.
    """
    state = np.zeros(10)
    state[4] = heading
    state[5] = speed
    tau_u = (-params.X_u - params.X_uu * abs(speed)) * speed
    return state, np.array([tau_u, 0.0, 0.0])


def trim_inputs(params: VehicleParams, state) -> np.ndarray:
    """Inputs that hold the body velocities of ``state`` steady (the trim of a trimmed start).

    Derived from :func:`auvtrack.model.derivatives`, not re-typed: the inputs enter the velocity equations
    affinely, so ``tau = argmin |f_nu(state, 0) + B_nu tau|`` (least squares; exact when the velocities can be
    held by the three actuated degrees of freedom, e.g. straight flight at any speed and pitch).

    Parameters
    ----------
    params : VehicleParams
    state : array_like, shape (10,)
        ``[x, y, z, theta, psi, u, v, w, q, r]`` (m, rad, m/s, rad/s).

    Returns
    -------
    ndarray, shape (3,)
        ``[tau_u, tau_q, tau_r]`` in N, N m, N m.
    """
    from auvtrack.model.dynamics import N_INPUTS, derivatives

    x = np.asarray(state, dtype=float)
    free = derivatives(x, np.zeros(N_INPUTS), params)[5:]
    columns = np.stack([derivatives(x, np.eye(N_INPUTS)[j], params)[5:] - free for j in range(N_INPUTS)], axis=1)
    tau, *_ = np.linalg.lstsq(columns, -free, rcond=None)
    return tau


def linearize(
    params: VehicleParams,
    state=None,
    tau=None,
    *,
    speed: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians A (10x10) and B (10x3) of the 5-DOF model.

    Parameters
    ----------
    params : VehicleParams
    state : array_like, shape (10,), optional
        Operating point. Default: rest (all zeros), or the cruise point if ``speed`` is given.
    tau : array_like, shape (3,), optional
        Input at the operating point (the model is affine in tau, so it does not change A or B).
    speed : float, optional
        Shortcut for the cruise equilibrium at this surge speed [m/s].

    Returns
    -------
    A : ndarray, shape (10, 10)
    B : ndarray, shape (10, 3)
    """
    if state is None:
        state = cruise_point(params, speed)[0] if speed is not None else np.zeros(10)
    x = np.asarray(state, dtype=float)
    if x.shape != (10,):
        raise ValueError(f"state must have shape (10,), got {x.shape}")
    _, _, _, th, ps, u, v, w, q, r = x
    inertia = params.inertia()
    m11, m22, m33, m55, m66 = (inertia[k] for k in ("m11", "m22", "m33", "m55", "m66"))
    ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    # derivative of d(y) y with d(y) = a + b|y|, in magnitudes (a = -X_u, b = -X_uu)
    dd11 = -params.X_u - 2 * params.X_uu * abs(u)
    dd22 = -params.Y_v - 2 * params.Y_vv * abs(v)
    dd33 = -params.Z_w - 2 * params.Z_ww * abs(w)
    dd55 = -params.M_q - 2 * params.M_qq * abs(q)
    dd66 = -params.N_r - 2 * params.N_rr * abs(r)
    k = params.restoring

    A = np.zeros((10, 10))
    # x'
    A[0, 3] = -u * cp * st + w * cp * ct
    A[0, 4] = -u * sp * ct - v * cp - w * sp * st
    A[0, 5], A[0, 6], A[0, 7] = cp * ct, -sp, cp * st
    # y'
    A[1, 3] = -u * sp * st + w * sp * ct
    A[1, 4] = u * cp * ct - v * sp + w * cp * st
    A[1, 5], A[1, 6], A[1, 7] = sp * ct, cp, sp * st
    # z'
    A[2, 3] = -u * ct - w * st
    A[2, 5], A[2, 7] = -st, ct
    # theta', psi'
    A[3, 8] = 1.0
    A[4, 3] = r * st / ct**2
    A[4, 9] = 1.0 / ct
    # u'
    A[5, 5] = -dd11 / m11
    A[5, 6], A[5, 9] = m22 * r / m11, m22 * v / m11
    A[5, 7], A[5, 8] = -m33 * q / m11, -m33 * w / m11
    # v'
    A[6, 5], A[6, 9], A[6, 6] = -m11 * r / m22, -m11 * u / m22, -dd22 / m22
    # w'
    A[7, 5], A[7, 8], A[7, 7] = m11 * q / m33, m11 * u / m33, -dd33 / m33
    # q'
    A[8, 5], A[8, 7] = (m33 - m11) * w / m55, (m33 - m11) * u / m55
    A[8, 8], A[8, 3] = -dd55 / m55, -k * ct / m55
    # r'
    A[9, 5], A[9, 6], A[9, 9] = (m11 - m22) * v / m66, (m11 - m22) * u / m66, -dd66 / m66

    B = np.zeros((10, 3))
    B[5, 0], B[8, 1], B[9, 2] = 1.0 / m11, 1.0 / m55, 1.0 / m66
    return A, B
