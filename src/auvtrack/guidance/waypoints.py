"""Waypoint paths: straight segments between waypoints, the active segment, and the switching rule.

Segment k runs from waypoint k to waypoint k + 1 (0-based). The vehicle follows the active segment; it switches
to the next when the along-track distance left on the active one is shorter than the switching radius
(``L_k - x_e < R``, MSS ``ALOSpsi.m``'s rule: unlike a circle of acceptance it cannot be missed when the vehicle
passes the waypoint wide). After the last waypoint the vehicle continues along the last segment's bearing at the
last waypoint's depth. Along a segment the path's depth is interpolated linearly between its waypoints (MSS's
2-D demo instead steps the depth reference to the active waypoint's; its 3-D law interpolates, as here).
"""

from __future__ import annotations

import math

from numba import njit

from auvtrack.guidance.row import GUIDE


@njit(cache=True, inline="always")
def waypoint(g, k):
    """Waypoint ``k`` (0-based) of the packed row ``g``: ``(x, y, z)`` [m].

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    k : int
        Waypoint index.
    """
    i = GUIDE.wp + 3 * k
    return g[i], g[i + 1], g[i + 2]


@njit(cache=True, _nrt=False)
def segment(g, k):
    """Active segment ``k``: ``(x_k, y_k, z_k, bearing [rad], length [m], depth change [m])``.

    Beyond the last waypoint (``k >= n - 1``) the segment starts at the last waypoint, keeps the last bearing,
    has infinite length and no depth change.

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    k : int
        Active segment.
    """
    n = int(g[GUIDE.n_wp])
    if k < n - 1:
        xa, ya, za = waypoint(g, k)
        xb, yb, zb = waypoint(g, k + 1)
        return xa, ya, za, math.atan2(yb - ya, xb - xa), math.hypot(xb - xa, yb - ya), zb - za
    xa, ya, _ = waypoint(g, n - 2)
    xb, yb, zb = waypoint(g, n - 1)
    return xb, yb, zb, math.atan2(yb - ya, xb - xa), math.inf, 0.0


@njit(cache=True, _nrt=False)
def segment_errors(g, k, x, y):
    """Along-track x_e and cross-track y_e [m] of (x, y) on segment ``k`` (y_e positive to starboard).

    Also returns the path's depth at the along-track position and the segment's vertical path angle
    ``pi_v = atan2(-dz, L)`` (positive climbing): ``(x_e, y_e, z_path, bearing, pi_v, length)``.

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    k : int
        Active segment.
    x, y : float
        Vehicle position, north and east [m].
    """
    xk, yk, zk, chi, length, dz = segment(g, k)
    c, s = math.cos(chi), math.sin(chi)
    x_e = (x - xk) * c + (y - yk) * s
    y_e = -(x - xk) * s + (y - yk) * c
    frac = 0.0 if dz == 0.0 else min(max(x_e / length, 0.0), 1.0)
    return x_e, y_e, zk + dz * frac, chi, math.atan2(-dz, length), length


@njit(cache=True, inline="always")
def next_segment(g, k, x_e, length):
    """The active segment for the next sample: ``k + 1`` once ``length - x_e`` is below the switching radius.

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    k : int
        Active segment.
    x_e : float
        Along-track position on it [m].
    length : float
        Its length [m].
    """
    if k < int(g[GUIDE.n_wp]) - 1 and length - x_e < g[GUIDE.switch_radius]:
        return k + 1
    return k
