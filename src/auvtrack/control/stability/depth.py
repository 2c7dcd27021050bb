"""The depth cascade (outer depth PID around the inner pitch PID): state matrix, poles, frozen-gain verdict."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from auvtrack.control.stability._common import _check_tf, _finite, _gains3, _plant_raw
from auvtrack.errors import ConfigError
from auvtrack.model.linearize import linearize
from auvtrack.model.paper5dof import STATE
from auvtrack.model.params import VehicleParams

__all__ = ["depth_cascade_is_stable", "depth_cascade_matrix", "depth_cascade_poles"]


def _longitudinal(params: VehicleParams, speed: float, heave: bool):
    """Plant from tau_q: (A, b, row selecting z, row selecting theta)."""
    if heave:
        a_full, b_full = linearize(params, speed=speed)
        idx = [STATE.z, STATE.theta, STATE.w, STATE.q]  # decoupled from the other states at the cruise point
        a = a_full[np.ix_(idx, idx)]
        b = b_full[idx, 1]
        n = 4
    else:
        plant = _plant_raw("pitch", params, speed)
        m55, d55, k = plant["m"], plant["d"], plant["k"]
        a = np.array([[0.0, -speed, 0.0], [0.0, 0.0, 1.0], [0.0, -k / m55, -d55 / m55]])
        b = np.array([0.0, 0.0, 1.0 / m55])
        n = 3
    cz = np.zeros(n)
    cz[0] = 1.0
    cth = np.zeros(n)
    cth[1] = 1.0
    return a, b, cz, cth


def depth_cascade_matrix(
    outer: Sequence[float],
    inner: Sequence[float],
    params: VehicleParams,
    *,
    speed: float,
    tf: float = 0.0,
    heave: bool = False,
    inner_derivative: str = "error",
) -> np.ndarray:
    """Closed-loop state matrix of the depth cascade, linearised at cruise speed ``speed``.

    Outer loop: ``e_z = z_ref - z`` [m] (z positive down), ``theta_ref = -(Kp e_z + I_o + Kd e_z')`` [rad]:
    the minus sign makes a deeper reference pitch the nose down, which dives (``z' = -U0 theta``). Inner
    loop: ``e_theta = theta_ref - theta``, ``tau_q = Kp e_theta + I_i + Kd e_theta'`` [N m] on the pitch plant
    ``m55 q' = -d55 q - k theta + tau_q``. Integrators hold ``int(Ki e dt)`` (the kernel's form).

    Included: pitch dynamics, restoring moment and the linearised depth kinematics ``z' = -U0 theta``.
    With ``heave=True`` the heave velocity ``w`` is added from :func:`auvtrack.model.linearize` at the cruise
    point: ``z' = -U0 theta + w``, ``m33 w' = m11 U0 q - d33 w`` and the Munk moment ``(m33 - m11) U0 w``
    in the pitch equation (at cruise these four states decouple exactly from surge, sway and yaw).
    Not included: stern-plane dynamics, saturations, the sampled implementation.

    Parameters
    ----------
    outer : (kp, ki, kd)
        Depth PID, Kp [rad/m], Ki [rad/(m s)], Kd [rad s/m].
    inner : (kp, ki, kd)
        Pitch PID, Kp [N m/rad], Ki [N m/(rad s)], Kd [N m s/rad].
    params : VehicleParams
    speed : float
        Cruise speed U0 [m/s]. At U0 = 0 depth is uncontrollable (a pole at 0: not stable).
    tf : float
        Derivative filter time constant [s] of both loops (0 = ideal derivatives).
    heave : bool
        Include the heave velocity (see above).
    inner_derivative : {"error", "measurement"}
        The inner derivative acts on ``e_theta`` (default) or on ``-theta`` (derivative on measurement, the
        kernel's ``dmeas`` option); this changes the zeros of the inner loop and hence the cascade poles.

    Returns
    -------
    ndarray, shape (n, n)
        States ``(z, theta, [w,] q, I_o, I_i)`` then, for ``tf > 0``, the outer and inner filter states.
    """
    kpo, kio, kdo = _gains3(outer, "outer")
    kpi, kii, kdi = _gains3(inner, "inner")
    speed, tf = _finite("speed", speed), _check_tf(tf)
    if inner_derivative not in ("error", "measurement"):
        raise ConfigError("inner_derivative", inner_derivative, "must be 'error' or 'measurement'")
    ap, bp, cz, cth = _longitudinal(params, speed, bool(heave))
    n = ap.shape[0]
    nx = n + 2 + (2 if tf > 0 else 0)

    def emb(row):
        out = np.zeros(nx)
        out[:n] = row
        return out

    def unit(i):
        out = np.zeros(nx)
        out[i] = 1.0
        return out

    io, ii = unit(n), unit(n + 1)
    # rows (linear functionals of the state); tau_q enters neither z' nor theta', so z'' and theta'
    # are state rows too
    ez, dez, ddez = emb(-cz), emb(-cz @ ap), emb(-cz @ ap @ ap)
    th, dth = emb(cth), emb(cth @ ap)
    dio = kio * ez
    if tf > 0:
        fo, fi = unit(n + 2), unit(n + 3)
        eco = (ez - fo) / tf
        deco = (dez - eco) / tf
    else:
        eco, deco = dez, ddez
    uo = -(kpo * ez + io + kdo * eco)
    duo = -(kpo * dez + dio + kdo * deco)
    eth, deth = uo - th, duo - dth
    if inner_derivative == "error":
        sig, dsig = eth, deth
    else:
        sig, dsig = -th, -dth
    if tf > 0:
        eci = (sig - fi) / tf
    else:
        eci = dsig
    tau = kpi * eth + ii + kdi * eci
    a = np.zeros((nx, nx))
    a[:n, :n] = ap
    a[:n] += np.outer(bp, tau)
    a[n] = dio
    a[n + 1] = kii * eth
    if tf > 0:
        a[n + 2] = eco
        a[n + 3] = eci
    return a


def depth_cascade_poles(
    outer: Sequence[float],
    inner: Sequence[float],
    params: VehicleParams,
    *,
    speed: float,
    tf: float = 0.0,
    heave: bool = False,
    inner_derivative: str = "error",
) -> np.ndarray:
    """Poles [1/s] of the depth cascade: eigenvalues of :func:`depth_cascade_matrix` (complex ndarray).

    Parameters
    ----------
    outer : (kp, ki, kd)
        Depth PID, Kp [rad/m], Ki [rad/(m s)], Kd [rad s/m].
    inner : (kp, ki, kd)
        Pitch PID, Kp [N m/rad], Ki [N m/(rad s)], Kd [N m s/rad].
    params : VehicleParams
        The vehicle.
    speed : float
        Cruise speed U0 [m/s].
    tf : float
        Derivative filter time constant [s] of both loops (0 = ideal derivatives).
    heave : bool
        Include the heave velocity.
    inner_derivative : {"error", "measurement"}
        The inner derivative acts on ``e_theta`` or on ``-theta`` (derivative on measurement).
    """
    a = depth_cascade_matrix(outer, inner, params, speed=speed, tf=tf, heave=heave, inner_derivative=inner_derivative)
    return np.linalg.eigvals(a).astype(complex)


def depth_cascade_is_stable(
    outer: Sequence[float],
    inner: Sequence[float],
    params: VehicleParams,
    *,
    speed: float,
    tf: float = 0.0,
    heave: bool = False,
    inner_derivative: str = "error",
) -> bool:
    """Frozen-gain stability of the depth cascade: all eigenvalues of its state matrix have Re < 0.

    Numerical (floating-point eigenvalues), not an exact test; see :func:`depth_cascade_matrix`.

    Parameters
    ----------
    outer : (kp, ki, kd)
        Depth PID, Kp [rad/m], Ki [rad/(m s)], Kd [rad s/m].
    inner : (kp, ki, kd)
        Pitch PID, Kp [N m/rad], Ki [N m/(rad s)], Kd [N m s/rad].
    params : VehicleParams
        The vehicle.
    speed : float
        Cruise speed U0 [m/s].
    tf : float
        Derivative filter time constant [s] of both loops (0 = ideal derivatives).
    heave : bool
        Include the heave velocity.
    inner_derivative : {"error", "measurement"}
        The inner derivative acts on ``e_theta`` or on ``-theta`` (derivative on measurement).
    """
    poles = depth_cascade_poles(
        outer, inner, params, speed=speed, tf=tf, heave=heave, inner_derivative=inner_derivative
    )
    return bool(np.all(poles.real < 0))
