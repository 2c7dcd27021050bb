"""Integrals of sampled signals, written once for the compiled kernel and for :mod:`auvtrack.metrics`.

A *sampled* signal (an error, a state) is read as the piecewise-linear interpolant of its samples; a *held* signal
(an actuator input under the zero-order hold) is constant over each sample. The kernel accumulates these integrals
while it runs (for campaigns, which keep no trajectories) and :mod:`auvtrack.metrics` computes them from a recorded
trajectory: both call the functions below, so a metric of one name has one value.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, _nrt=False)
def abs_interval_integral(a, b, h):
    """Exact integral of ``|e(t)|`` over one interval of length ``h`` [s] where ``e`` goes linearly from a to b.

    The trapezoid ``h (|a| + |b|) / 2`` where ``e`` keeps its sign; two triangles ``h (a² + b²) / (2 |a - b|)`` where
    it crosses zero.

    Parameters
    ----------
    a, b : float
        The signal at the start and the end of the interval [unit].
    h : float
        Length of the interval [s].

    Returns
    -------
    float
        The integral [unit s], >= 0.
    """
    if a * b >= 0.0:
        return 0.5 * h * (abs(a) + abs(b))
    return h * (a * a + b * b) / (2.0 * abs(a - b))


@njit(cache=True)
def _abs_integral_rows(e, h, out):
    for i in range(e.shape[0]):
        total = 0.0
        for k in range(e.shape[1] - 1):
            total += abs_interval_integral(e[i, k], e[i, k + 1], h[k])
        out[i] = total


def abs_integral(e: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Exact integral of the absolute piecewise-linear interpolant of a sampled signal.

    Parameters
    ----------
    e : ndarray, shape (..., n)
        Samples [unit], n >= 2.
    t : ndarray, shape (n,)
        Sample times [s], increasing.

    Returns
    -------
    ndarray, shape (...)
        The integral [unit s] of each row.
    """
    e = np.asarray(e, dtype=float)
    rows = np.ascontiguousarray(e.reshape(-1, e.shape[-1]))
    out = np.empty(rows.shape[0])
    _abs_integral_rows(rows, np.ascontiguousarray(np.diff(np.asarray(t, dtype=float))), out)
    return out.reshape(e.shape[:-1])


def held_abs_integral(u: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Integral of ``|u(t)|`` for an input held from each sample to the next (zero-order hold).

    Sample k holds over ``[t_k, t_{k+1})``; the last sample holds for one more interval of the same length, as the
    kernel applies it over its last sample.

    Parameters
    ----------
    u : ndarray, shape (..., n)
        Input samples [unit], n >= 2.
    t : ndarray, shape (n,)
        Sample times [s], increasing.

    Returns
    -------
    ndarray, shape (...)
        The integral [unit s] of each row.
    """
    u = np.abs(np.asarray(u, dtype=float))
    h = np.diff(np.asarray(t, dtype=float))
    return np.sum(u[..., :-1] * h, axis=-1) + u[..., -1] * h[-1]
