"""Horizontal reference paths y = f(x), compiled once for the kernel and for Python (one implementation).

Kinds (``PATH_*`` codes): ``line`` y = y0; ``sinusoid`` y = y0 + A sin(2 pi (x - x0) / wavelength); ``pulse`` a square
wave, y0 for the first half of every wavelength of x and y0 + A for the second. Before x0 the path continues
straight at y0 (f(x) = f(x0)). See :class:`auvtrack.scenarios.references.Path`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

PATH_NONE, PATH_LINE, PATH_SINUSOID, PATH_PULSE = 0, 1, 2, 3
PATH_CODES = {"line": PATH_LINE, "sinusoid": PATH_SINUSOID, "pulse": PATH_PULSE}


@njit(cache=True, inline="always")
def path_offset(kind, x0, y0, amplitude, wavelength, x):
    """Lateral position f(x) [m] of the path at x [m] (``kind`` a PATH_* code; PATH_NONE gives 0)."""
    if kind == PATH_NONE:
        return 0.0
    if kind == PATH_LINE:
        return y0
    phase = max(x - x0, 0.0) / wavelength
    if kind == PATH_SINUSOID:
        return y0 + amplitude * math.sin(2.0 * math.pi * phase)
    frac = phase - math.floor(phase)
    return y0 + amplitude if frac >= 0.5 else y0


@njit(cache=True)
def _offsets(kind, x0, y0, amplitude, wavelength, x, out):
    for i in range(x.shape[0]):
        out[i] = path_offset(kind, x0, y0, amplitude, wavelength, x[i])


def path_offsets(kind: int, x0: float, y0: float, amplitude: float, wavelength: float, x) -> np.ndarray:
    """Vectorised :func:`path_offset` over an array of x [m] (any shape)."""
    xa = np.asarray(x, dtype=float)
    flat = np.ascontiguousarray(xa.ravel())
    out = np.empty_like(flat)
    _offsets(int(kind), float(x0), float(y0), float(amplitude), float(wavelength), flat, out)
    return out.reshape(xa.shape)
