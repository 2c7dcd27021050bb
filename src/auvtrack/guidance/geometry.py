"""Compiled geometry of the path library: points, tangents and curvature, and the projection onto a path.

Every path is a curve ``p(w) = (x, y, z)`` of a parameter ``w`` (:data:`auvtrack.guidance.row.GUIDE` holds its kind
and parameters). :func:`path_point` gives the point and the first and second derivatives with respect to ``w``, so
the tangent direction is ``gamma = atan2(y', x')`` and the signed horizontal curvature
``kappa = (x' y'' - y' x'') / (x'^2 + y'^2)^(3/2)`` (positive turning to starboard, i.e. clockwise seen from above,
in NED). The parameter is the horizontal arc length for lines, circles, helices and lawnmowers; the north
coordinate for the paper's graph paths y = f(x) (sinusoid, pulse train); the curve's angle for the lemniscate.
Waypoint paths are straight segments and live in :mod:`auvtrack.guidance.waypoints`.

Every path starts at ``(x0, y0, z0)``; lines, circles, helices and lawnmowers leave it in direction ``heading``; the
lemniscate of Bernoulli (half-length ``radius``, major axis along ``heading``) starts at its crossing point
heading 45 deg to starboard of the axis and runs the far lobe first. The lawnmower runs ``legs`` legs of ``length``
joined by half circles of ``radius`` (legs ``2 radius`` apart, the first turn to the side ``turn``) and continues
straight after its last leg.

:func:`project` finds the path parameter of the point nearest the vehicle by Newton's method on
``(p(w) - r) . p'(w) = 0`` started from the previous sample's parameter: a local projection that follows the
vehicle along the path (it does not jump to another part of the path that happens to be nearer).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from auvtrack.guidance.row import (
    GUIDE,
    PATH_CIRCLE,
    PATH_HELIX,
    PATH_LAWNMOWER,
    PATH_LEMNISCATE,
    PATH_LINE,
    PATH_NONE,
    PATH_PULSE,
    PATH_SINUSOID,
)

NEWTON_ITERATIONS = 4  # a fixed count, so a run's arithmetic does not depend on a tolerance test


@njit(cache=True, _nrt=False)
def path_offset(kind, x0, y0, amplitude, wavelength, x):
    """Lateral position f(x) [m] of a graph path y = f(x) at x [m] (``kind`` a PATH_* code; others give y0).

    Parameters
    ----------
    kind : int
        Path shape, a PATH_* code (PATH_NONE gives 0).
    x0 : float
        North position where the sinusoid or pulse train starts [m]; before it the path runs straight at y0.
    y0 : float
        Lateral offset of the path [m].
    amplitude : float
        Amplitude of the sinusoid or pulse train [m].
    wavelength : float
        Wavelength along north [m] (> 0).
    x : float
        North position [m].

    Returns
    -------
    float
        Lateral (east) position of the path at ``x`` [m].
    """
    if kind == PATH_NONE:
        return 0.0
    if kind != PATH_SINUSOID and kind != PATH_PULSE:
        return y0
    phase = max(x - x0, 0.0) / wavelength
    if kind == PATH_SINUSOID:
        return y0 + amplitude * math.sin(2.0 * math.pi * phase)
    frac = phase - math.floor(phase)
    return y0 + amplitude if frac >= 0.5 else y0


@njit(cache=True, _nrt=False)
def path_slope(kind, x0, y0, amplitude, wavelength, x):
    """df/dx [-] of a graph path at x [m] (a pulse train between its steps: 0).

    Parameters
    ----------
    kind : int
        Path shape, a PATH_* code.
    x0, y0 : float
        Start of the sinusoid or pulse train [m] and lateral offset [m].
    amplitude : float
        Amplitude [m].
    wavelength : float
        Wavelength [m] (> 0).
    x : float
        North position [m].
    """
    if kind != PATH_SINUSOID or x < x0:
        return 0.0
    k = 2.0 * math.pi / wavelength
    return amplitude * k * math.cos(k * (x - x0))


@njit(cache=True, _nrt=False)
def is_graph(kind):
    """The path is a graph y = f(x) along north (sinusoid, pulse train), parameterised by x.

    Parameters
    ----------
    kind : int
        Path shape, a PATH_* code.
    """
    return kind == PATH_SINUSOID or kind == PATH_PULSE


@njit(cache=True, inline="always")
def _quotient(n, n1, n2, d, d1, d2):
    """(N/D), (N/D)' and (N/D)'' from N, D and their first two derivatives."""
    q = n / d
    q1 = (n1 * d - n * d1) / (d * d)
    q2 = (n2 * d - n * d2) / (d * d) - 2.0 * d1 * q1 / d
    return q, q1, q2


@njit(cache=True, _nrt=False)
def path_point(g, w):
    """Point of the path at parameter ``w`` and its first and second derivatives with respect to ``w``.

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row (its path fields).
    w : float
        Path parameter (see the module doc: arc length [m], north [m] or angle [rad]).

    Returns
    -------
    tuple of 8 float
        ``(x, y, z, x', y', z', x'', y'')`` [m and m per unit of w]; z is positive down. PATH_NONE and
        waypoint paths give the start point and a northward tangent.
    """
    kind = g[GUIDE.path_kind]
    x0, y0, z0 = g[GUIDE.path_x0], g[GUIDE.path_y0], g[GUIDE.path_z0]
    chi = g[GUIDE.path_heading]
    c, s = math.cos(chi), math.sin(chi)
    if kind == PATH_LINE:
        grade = g[GUIDE.path_grade]
        return x0 + w * c, y0 + w * s, z0 + grade * w, c, s, grade, 0.0, 0.0
    if kind == PATH_SINUSOID or kind == PATH_PULSE:
        amp, wl = g[GUIDE.path_amp], g[GUIDE.path_wl]
        y = path_offset(kind, x0, y0, amp, wl, w)
        slope = path_slope(kind, x0, y0, amp, wl, w)
        curv = 0.0
        if kind == PATH_SINUSOID and w >= x0:
            k = 2.0 * math.pi / wl
            curv = -amp * k * k * math.sin(k * (w - x0))
        return w, y, z0, 1.0, slope, 0.0, 0.0, curv
    r = g[GUIDE.path_radius]
    d = g[GUIDE.path_turn]
    if kind == PATH_CIRCLE or kind == PATH_HELIX:
        cx = x0 + r * math.cos(chi + d * 0.5 * math.pi)  # the centre lies to the side of the turn
        cy = y0 + r * math.sin(chi + d * 0.5 * math.pi)
        a = chi - d * 0.5 * math.pi + d * w / r
        ca, sa = math.cos(a), math.sin(a)
        grade = g[GUIDE.path_grade]
        return cx + r * ca, cy + r * sa, z0 + grade * w, -d * sa, d * ca, grade, -ca / r, -sa / r
    if kind == PATH_LEMNISCATE:
        t = w + 0.5 * math.pi  # the crossing point
        st, ct = math.sin(t), math.cos(t)
        s2, c2 = math.sin(2.0 * t), math.cos(2.0 * t)
        den, den1, den2 = 1.0 + st * st, s2, 2.0 * c2
        # local axes: along the major axis and to starboard of it; mirrored so the far lobe comes first
        u, u1, u2 = _quotient(-r * ct, r * st, r * ct, den, den1, den2)
        v, v1, v2 = _quotient(-0.5 * r * s2, -r * c2, 2.0 * r * s2, den, den1, den2)
        return (x0 + c * u - s * v, y0 + s * u + c * v, z0, c * u1 - s * v1, s * u1 + c * v1, 0.0,
                c * u2 - s * v2, s * u2 + c * v2)  # fmt: skip
    if kind == PATH_LAWNMOWER:
        length = g[GUIDE.path_length]
        legs = int(g[GUIDE.path_legs])
        cycle = length + math.pi * r
        i = math.floor(max(w, 0.0) / cycle)
        if i > legs - 1:
            i = legs - 1
        sl = w - i * cycle  # along the leg (straight after the last leg, and before the start)
        sign = 1.0 if i % 2 == 0 else -1.0
        tx, ty = sign * c, sign * s  # leg direction
        nx, ny = d * -s, d * c  # the side the legs step toward (starboard of the first leg for d = +1)
        bx = x0 + (0.0 if i % 2 == 0 else length * c) + 2.0 * r * i * nx
        by = y0 + (0.0 if i % 2 == 0 else length * s) + 2.0 * r * i * ny
        if sl <= length or i == legs - 1:
            return bx + sl * tx, by + sl * ty, z0, tx, ty, 0.0, 0.0, 0.0
        phi = (sl - length) / r  # on the half circle after leg i
        ex, ey = bx + length * tx, by + length * ty
        cx, cy = ex + r * nx, ey + r * ny
        cp, sp = math.cos(phi), math.sin(phi)
        return (cx + r * (-nx * cp + tx * sp), cy + r * (-ny * cp + ty * sp), z0, nx * sp + tx * cp,
                ny * sp + ty * cp, 0.0, (nx * cp - tx * sp) / r, (ny * cp - ty * sp) / r)  # fmt: skip
    return x0, y0, z0, 1.0, 0.0, 0.0, 0.0, 0.0


@njit(cache=True, _nrt=False)
def project(g, w, x, y):
    """Path parameter of the point of the path nearest (x, y) [m], by Newton's method from ``w``.

    Graph paths return x itself (their parameter is north); lines are exact after one step; the others take
    :data:`NEWTON_ITERATIONS` steps, each limited to half the path's radius along the path and with the Newton
    denominator kept above a tenth of |p'|^2 (it vanishes where the vehicle is at the centre of curvature).

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    w : float
        Start (the previous sample's parameter).
    x, y : float
        Vehicle position, north and east [m].
    """
    kind = g[GUIDE.path_kind]
    if is_graph(kind):
        return x
    n_iter = 1 if kind == PATH_LINE else NEWTON_ITERATIONS
    max_step = 0.5 * g[GUIDE.path_radius]
    for _ in range(n_iter):
        px, py, _, tx, ty, _, ax, ay = path_point(g, w)
        dx, dy = x - px, y - py
        t2 = tx * tx + ty * ty
        den = max(t2 - (dx * ax + dy * ay), 0.1 * t2)
        step = (dx * tx + dy * ty) / den
        if kind != PATH_LINE:
            lim = max_step / math.sqrt(t2)
            step = min(max(step, -lim), lim)
        w += step
    return w


@njit(cache=True, inline="always")
def speed_along(g, w):
    """|dp/dw|: horizontal metres of path per unit of the parameter at ``w``.

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    w : float
        Path parameter.
    """
    _, _, _, tx, ty, _, _, _ = path_point(g, w)
    return math.sqrt(tx * tx + ty * ty)


@njit(cache=True, _nrt=False)
def is_arc_length(kind):
    """The path's parameter is its horizontal arc length (line, circle, helix, lawnmower).

    Parameters
    ----------
    kind : int
        Path shape, a PATH_* code.
    """
    return kind == PATH_LINE or kind == PATH_CIRCLE or kind == PATH_HELIX or kind == PATH_LAWNMOWER


@njit(cache=True, _nrt=False)
def arc_length(g, w_from, w_to, n):
    """Horizontal arc length [m] of the path from ``w_from`` to ``w_to`` (signed), Simpson's rule on ``n`` panels.

    Exact (``w_to - w_from``) for the arc-length-parameterised kinds.

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    w_from, w_to : float
        Path parameters.
    n : int
        Panels (the kernel advances the progress by one panel per sample).
    """
    if is_arc_length(g[GUIDE.path_kind]):
        return w_to - w_from
    h = (w_to - w_from) / n
    total = 0.0
    for i in range(n):
        a = w_from + i * h
        total += (speed_along(g, a) + 4.0 * speed_along(g, a + 0.5 * h) + speed_along(g, a + h)) * h / 6.0
    return total


@njit(cache=True)
def _points(g, w, out):
    for i in range(w.shape[0]):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4], out[i, 5], out[i, 6], out[i, 7] = path_point(g, w[i])


def path_points(g: np.ndarray, w) -> np.ndarray:
    """Vectorised :func:`path_point` for Python callers: shape ``w.shape + (8,)``.

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    w : array_like
        Path parameters.
    """
    wa = np.asarray(w, dtype=float)
    flat = np.ascontiguousarray(wa.ravel())
    out = np.empty((flat.size, 8))
    _points(np.ascontiguousarray(g, dtype=float), flat, out)
    return out.reshape((*wa.shape, 8))
