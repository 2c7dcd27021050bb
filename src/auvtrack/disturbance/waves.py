"""Sinusoidal wave accelerations in surge and sway (paper Section 5.6), compiled.

``a_u = A_u sin(2 pi f (t - t0) + phi_u)``, ``a_v = A_v sin(2 pi f (t - t0) + phi_v)`` [m/s^2], added to u' and v'
while the vehicle is inside the window ``x_min <= x <= x_max`` and zero outside. The paper gives A_u = 0.3,
A_v = 0.5, f = 0.1 Hz, window 60-120 m, and "a phase difference" between surge and sway (chosen in the scenario
file). The phase reference ``t0`` is 0 (phase referenced to absolute time) or, by default, the first sample at
which the vehicle is inside the window (``WAVE.phase_ref = 1``): then every controller meets the wave with the same
phase, whatever its speed, so a comparison is not decided by when each vehicle happened to arrive. Before that
sample the kernel passes ``t0 < 0`` and the wave is off.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from auvtrack.config import Config
from auvtrack.layout import layout, size

# the packed disturbance row, declared once: ``WAVE.<name>`` is the index of a field
WAVE = layout(
    "WaveRow",
    [
        ("wave_on", "-", "1: the wave acts"),
        ("au", "m/s^2", "surge acceleration amplitude"),
        ("av", "m/s^2", "sway acceleration amplitude"),
        ("freq", "Hz", "wave frequency"),
        ("phase_u", "rad", "surge phase"),
        ("phase_v", "rad", "sway phase"),
        ("x_min", "m", "start of the wave window (north position)"),
        ("x_max", "m", "end of the wave window"),
        ("phase_ref", "-", "1: the phase is referenced to the window entry, 0: to t = 0"),
    ],
    "Packed wave disturbance of one run.",
)
N_DIST = size(WAVE)


@njit(cache=True, inline="always")
def wave_acceleration(d, t, x, t0):
    """(a_u, a_v) [m/s^2] of the wave disturbance ``d`` (packed, N_DIST) at time t [s] and position x [m].

    ``t0`` [s] is the phase reference (see module doc); ``t0 < 0`` means the wave has not started.

    Parameters
    ----------
    d : ndarray, shape (N_DIST,)
        Packed disturbance (:meth:`Waves.pack`).
    t : float
        Time [s].
    x : float
        North position of the vehicle [m]; the wave acts only inside ``[d[WAVE.x_min], d[WAVE.x_max]]``.
    t0 : float
        Phase reference [s] (:func:`wave_phase_reference`); negative before the wave starts.

    Returns
    -------
    a_u, a_v : float
        Surge and sway accelerations [m/s^2]; zero outside the window or when the wave is off.
    """
    if d[WAVE.wave_on] == 0.0 or t0 < 0.0 or x < d[WAVE.x_min] or x > d[WAVE.x_max]:
        return 0.0, 0.0
    w = 2.0 * math.pi * d[WAVE.freq] * (t - t0)
    return d[WAVE.au] * math.sin(w + d[WAVE.phase_u]), d[WAVE.av] * math.sin(w + d[WAVE.phase_v])


@njit(cache=True)
def _wave_many(d, t, x, t0, au, av):
    for i in range(t.shape[0]):
        au[i], av[i] = wave_acceleration(d, t[i], x[i], t0)


def wave_accelerations(d: np.ndarray, t, x, t0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`wave_acceleration` over arrays of times [s] and positions [m], phase reference t0 [s].

    Parameters
    ----------
    d : ndarray, shape (N_DIST,)
        Packed disturbance (:meth:`Waves.pack`).
    t : array_like, shape (n,)
        Times [s].
    x : float or array_like, broadcastable to ``t``
        North positions [m].
    t0 : float
        Phase reference [s]; negative means the wave has not started.

    Returns
    -------
    a_u, a_v : ndarray, shape (n,)
        Surge and sway accelerations [m/s^2].
    """
    t = np.ascontiguousarray(t, dtype=float)
    x = np.ascontiguousarray(np.broadcast_to(x, t.shape), dtype=float)
    au, av = np.empty_like(t), np.empty_like(t)
    _wave_many(np.asarray(d, dtype=float), t, x, float(t0), au, av)
    return au, av


@njit(cache=True, inline="always")
def wave_phase_reference(d, t0, t, x):
    """The phase reference after the sample at time t [s] and position x [m]: set once, on window entry.

    Parameters
    ----------
    d : ndarray, shape (N_DIST,)
        Packed disturbance (:meth:`Waves.pack`).
    t0 : float
        Current phase reference [s]; negative while the wave has not started.
    t : float
        Time of the sample [s].
    x : float
        North position at the sample [m].

    Returns
    -------
    float
        ``t`` if the vehicle has just entered the wave window of an active wave, otherwise ``t0`` [s].
    """
    if t0 < 0.0 and d[WAVE.wave_on] != 0.0 and d[WAVE.x_min] <= x <= d[WAVE.x_max]:
        return t
    return t0


class Waves(Config):
    """Sinusoidal surge/sway accelerations inside an x window (paper Section 5.6)."""

    enabled: bool = False
    amplitude_u: float = Field(0.3, ge=0, description="Surge acceleration amplitude A_u [m/s^2].")
    amplitude_v: float = Field(0.5, ge=0, description="Sway acceleration amplitude A_v [m/s^2].")
    frequency: float = Field(0.1, gt=0, description="Wave frequency f [Hz].")
    phase_u_deg: float = 0.0
    phase_v_deg: float = Field(90.0, description="Sway phase [deg]; the paper only says 'a phase difference'.")
    x_min: float = Field(60.0, description="Window start [m].")
    x_max: float = Field(120.0, description="Window end [m].")
    phase_reference: Literal["window_entry", "time"] = Field(
        "window_entry",
        description="t = 0 of the wave phase: the first sample inside the window (every controller meets the "
        "same wave), or absolute time (each vehicle meets the wave at the phase its arrival time gives).",
    )

    def pack(self) -> np.ndarray:
        """Packed vector (N_DIST) for the kernel."""
        d = np.zeros(N_DIST)
        d[WAVE.wave_on] = 1.0 if self.enabled else 0.0
        d[WAVE.au], d[WAVE.av], d[WAVE.freq] = self.amplitude_u, self.amplitude_v, self.frequency
        d[WAVE.phase_u], d[WAVE.phase_v] = math.radians(self.phase_u_deg), math.radians(self.phase_v_deg)
        d[WAVE.x_min], d[WAVE.x_max] = self.x_min, self.x_max
        d[WAVE.phase_ref] = 1.0 if self.phase_reference == "window_entry" else 0.0
        return d
