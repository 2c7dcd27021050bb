"""Closed-loop state matrices of the single PID loops in the kernel's controller realisation.

The private ``_plant_ss`` / ``_pid_closed_loop`` (and ``_IllPosedError``) are also the vertex matrices of
:mod:`auvtrack.control.stability.lyapunov`.
"""

from __future__ import annotations

import numpy as np

from auvtrack.control.stability._common import _check_channel, _check_tf, _finite, _gains3, _plant_raw
from auvtrack.errors import ConfigError
from auvtrack.model.params import VehicleParams

__all__ = ["loop_state_matrix"]


class _IllPosedError(Exception):
    """The ideal-derivative loop has no proper state-space form (``1 + Kd C B <= 0``)."""


def _plant_ss(channel: str, params: VehicleParams, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    c = _plant_raw(channel, params, speed)
    m, d, k = c["m"], c["d"], c["k"]
    if channel == "surge":  # state u
        return np.array([[-d / m]]), np.array([1.0 / m]), np.array([1.0])
    # states (angle, rate)
    a = np.array([[0.0, 1.0], [-k / m, -d / m]])
    return a, np.array([0.0, 1.0 / m]), np.array([1.0, 0.0])


def _pid_closed_loop(ap, bp, cp, kp, ki, kd, tf) -> np.ndarray:
    """State matrix of plant (ap, bp, cp) under ``u = Kp e + I + Kd e_rate``, ``I' = Ki e``, ``e = -cp x``.

    States: plant, integrator I, and (tf > 0) the filter state xf with ``xf' = (e - xf)/tf``,
    ``e_rate = (e - xf)/tf``.
    """
    n = ap.shape[0]
    nx = n + 1 + (1 if tf > 0 else 0)
    pad = np.zeros(nx)
    e = pad.copy()
    e[:n] = -cp
    ix = pad.copy()
    ix[n] = 1.0
    if tf > 0:
        xf = pad.copy()
        xf[n + 1] = 1.0
        rate = (e - xf) / tf
        u = kp * e + ix + kd * rate
    else:
        rate_x = pad.copy()
        rate_x[:n] = -cp @ ap
        rate_u = -float(cp @ bp)  # direct feed-through of u into e' (surge: -1/m11)
        den = 1.0 - kd * rate_u
        if not den > 0:
            raise _IllPosedError
        u = (kp * e + ix + kd * rate_x) / den
    a = np.zeros((nx, nx))
    a[:n, :n] = ap
    a[:n] += np.outer(bp, u)
    a[n] = ki * e
    if tf > 0:
        a[n + 1] = rate
    return a


def loop_state_matrix(
    channel: str,
    kp: float,
    ki: float,
    kd: float,
    params: VehicleParams,
    *,
    speed: float = 0.0,
    tf: float = 0.0,
) -> np.ndarray:
    """Closed-loop state matrix of one PID loop, in the kernel's controller realisation.

    States: surge ``(u, I)``; pitch ``(theta, q, I)``; yaw ``(psi, r, I)``; plus the derivative-filter state
    when ``tf > 0``. ``I`` is the integral of ``Ki e`` (as in the kernel), so the matrix is affine in the
    gains for pitch and yaw and for ``tf > 0``; for the ideal-derivative surge loop it is
    ``[[-(d+Kp) c, c], [-Ki, 0]]`` with ``c = 1/(m11 + Kd)``, multi-affine in ``(c, Kp, Ki)``.

    Its eigenvalues are the roots of :func:`loop_polynomial`.

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw"}
        The loop.
    kp, ki, kd : float
        PID gains (units of the channel: surge Kp [N s/m], Ki [N/m], Kd [kg]; pitch and yaw Kp [N m/rad],
        Ki [N m/(rad s)], Kd [N m s/rad]).
    params : VehicleParams
        The vehicle.
    speed : float
        Surge operating speed U0 [m/s] for the surge damping (default 0: rest, ``d11 = -X_u``).
    tf : float
        Derivative filter time constant [s]; 0 is the paper's ideal derivative.

    Returns
    -------
    ndarray, shape (n, n)
        The closed-loop state matrix (its eigenvalues in [1/s]).

    Raises
    ------
    ConfigError
        ``kd`` if the ideal-derivative surge loop is ill-posed (``m11 + Kd <= 0``).
    """
    _check_channel(channel)
    kp, ki, kd = _gains3((kp, ki, kd), "gains")
    speed, tf = _finite("speed", speed), _check_tf(tf)
    ap, bp, cp = _plant_ss(channel, params, speed)
    try:
        return _pid_closed_loop(ap, bp, cp, kp, ki, kd, tf)
    except _IllPosedError:
        raise ConfigError("kd", kd, "ideal-derivative surge loop is ill-posed: m11 + Kd must be > 0") from None
