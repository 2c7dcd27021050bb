"""Seeded sensor measurements of the autopilot view, from a counter-based generator.

The noise of view component ``j`` at controller sample ``k`` is ``xi(seed, k, j)``, the draw number
``n = k * N_VIEW + j`` of the splitmix64 + Box-Muller stream (:func:`auvtrack.disturbance.current.standard_normal`)
that starts at the state ``base(seed)``. splitmix64's state advances by a constant, and one normal draw takes two
steps, so draw ``n`` starts at the state ``base + 2 n gamma`` (mod 2**64, gamma its golden-ratio increment) and is
computed directly, without stepping through the draws before it: a run is reproducible from its seed alone, the
draw does not depend on the batch, on the calling order, or on which other channels are on, and no generator
state is carried. ``base(seed)`` is one splitmix64 output of ``seed XOR tag``, a bijection of the seed, so two
seeds start their streams at unrelated points, and the tag keeps the sensors' stream apart from the current's
(:func:`auvtrack.disturbance.current.current_start`) for the same seed.

A measurement is ``truth + bias + noise * xi`` in the view's units; the heading is wrapped to (-pi, pi] as a
compass reads it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from auvtrack.control.laws import wrap_angle
from auvtrack.disturbance.current import _GOLDEN, splitmix64, standard_normal
from auvtrack.navigation.layouts import N_VIEW, NAV, VIEW

NOISE_TAG = np.uint64(0x6E61766967617465)  # "navigate": XORed into the seed, keeps this stream off the current's
_STRIDE = np.uint64((2 * int(_GOLDEN)) % 2**64)  # the state advance of one standard_normal (two splitmix64 steps)


@njit(cache=True, inline="always")
def noise_base(seed):
    """Start state of the sensors' noise stream of a seed: one splitmix64 output of ``seed ^ NOISE_TAG`` (uint64).

    Parameters
    ----------
    seed : int
        The sensors' seed (0 <= seed < 2**53).
    """
    _, base = splitmix64(np.uint64(seed) ^ NOISE_TAG)
    return base


@njit(cache=True, inline="always")
def sensor_noise(base, k, j):
    """The standard normal draw ``xi(seed, k, j)`` of view component ``j`` at sample ``k`` (dimensionless).

    Parameters
    ----------
    base : uint64
        Start state of the seed's stream (:func:`noise_base`; from Python pass it as ``np.uint64``: numba returns
        it as a Python int, which it would type as int64).
    k : int
        Controller sample (>= 0).
    j : int
        View component (0 <= j < N_VIEW).
    """
    n = np.uint64(k) * np.uint64(N_VIEW) + np.uint64(j)
    _, xi = standard_normal(np.uint64(base) + _STRIDE * n)  # all uint64: a mixed int64 sum would be a float
    return xi


@njit(cache=True, inline="always")
def is_measured(nav, truth, k, j):
    """True if view component ``j`` gets a new measurement at sample ``k``.

    Its channel must be enabled and due (``k % period == 0``); a position fix (x, y) also needs the true depth
    ``truth[VIEW.z] <= max_fix_depth``.

    Parameters
    ----------
    nav : ndarray, shape (N_NAV,)
        Packed sensors (:meth:`auvtrack.navigation.Sensors.pack`).
    truth : ndarray, shape (N_VIEW,)
        The true view (SI units, rad).
    k : int
        Controller sample (>= 0).
    j : int
        View component.
    """
    if nav[NAV.measured + j] == 0.0:
        return False
    period = nav[NAV.period + j]
    if period != 1.0 and k % int(period) != 0:  # most channels measure every sample: skip the division
        return False
    if j == VIEW.x or j == VIEW.y:
        return truth[VIEW.z] <= nav[NAV.max_fix_depth]
    return True


@njit(cache=True, inline="always")
def measurement(nav, truth, base, k, j):
    """The measurement of view component ``j`` at sample ``k``: ``truth + bias + noise * xi(seed, k, j)``.

    The heading is wrapped to (-pi, pi]. Whether the component is measured at ``k`` is :func:`is_measured`'s
    question; this function only computes the value.

    Parameters
    ----------
    nav : ndarray, shape (N_NAV,)
        Packed sensors.
    truth : ndarray, shape (N_VIEW,)
        The true view (SI units, rad).
    base : uint64
        Start state of the seed's noise stream (:func:`noise_base`).
    k : int
        Controller sample (>= 0).
    j : int
        View component.

    Returns
    -------
    float
        The measured value, in the component's unit (m, rad, m/s or rad/s).
    """
    # a zero bias or noise is skipped, not added: truth + 0.0 would turn a true -0.0 into +0.0
    z = truth[j]
    bias, sigma = nav[NAV.bias + j], nav[NAV.noise + j]
    if bias != 0.0:
        z += bias
    if sigma != 0.0:
        z += sigma * sensor_noise(base, k, j)
    if j == VIEW.psi and not (-math.pi < z <= math.pi):  # a reading already in (-pi, pi] keeps its bits
        z = wrap_angle(z)
    return z
