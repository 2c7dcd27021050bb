"""Sinusoidal wave accelerations in surge and sway (paper Section 5.6), compiled.

``a_u = A_u sin(2 pi f t + phi_u)``, ``a_v = A_v sin(2 pi f t + phi_v)`` [m/s^2], added to u' and v' while the
vehicle is inside the window ``x_min <= x <= x_max`` and zero outside. The paper gives A_u = 0.3, A_v = 0.5,
f = 0.1 Hz, window 60-120 m, and "a phase difference" between surge and sway (chosen in the scenario file).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

D_WAVE_ON, D_AU, D_AV, D_FREQ, D_PHASE_U, D_PHASE_V, D_X_MIN, D_X_MAX = range(8)
N_DIST = 8


@njit(cache=True, inline="always")
def wave_acceleration(d, t, x):
    """(a_u, a_v) [m/s^2] of the wave disturbance ``d`` (packed, N_DIST) at time t [s] and position x [m]."""
    if d[D_WAVE_ON] == 0.0 or x < d[D_X_MIN] or x > d[D_X_MAX]:
        return 0.0, 0.0
    w = 2.0 * math.pi * d[D_FREQ] * t
    return d[D_AU] * math.sin(w + d[D_PHASE_U]), d[D_AV] * math.sin(w + d[D_PHASE_V])


@njit(cache=True)
def _wave_many(d, t, x, au, av):
    for i in range(t.shape[0]):
        au[i], av[i] = wave_acceleration(d, t[i], x[i])


def wave_accelerations(d: np.ndarray, t, x) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`wave_acceleration` over arrays of times [s] and positions [m]."""
    t = np.ascontiguousarray(t, dtype=float)
    x = np.ascontiguousarray(np.broadcast_to(x, t.shape), dtype=float)
    au, av = np.empty_like(t), np.empty_like(t)
    _wave_many(np.asarray(d, dtype=float), t, x, au, av)
    return au, av
