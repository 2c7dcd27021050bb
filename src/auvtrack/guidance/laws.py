"""The guidance step the kernel calls each sample: the path's errors, then the law of the row's mode code.

A guidance law reads the packed settings ``g`` (:data:`auvtrack.guidance.row.GUIDE`) and carries its own state
``gs`` (:data:`GSTATE`, one row per run that the kernel allocates and passes through). Each sample
:func:`heading_reference` first tracks the path (:func:`track_path`: the nearest point, along-track progress,
cross-track and vertical-track errors, the tangent), then runs the horizontal law (a heading reference) and, with
``vertical = "los"``, the 3-D form of the same law (a pitch reference). Adding a guidance mode is a code and its
settings in :mod:`auvtrack.guidance.config` and :mod:`auvtrack.guidance.row`, its law in this package, its state
fields in :data:`GSTATE` and a branch here; the kernel does not change.
"""

from __future__ import annotations

import math

from numba import njit

from auvtrack.guidance.geometry import (
    arc_length,
    is_arc_length,
    is_graph,
    path_offset,
    path_point,
    path_slope,
    project,
)
from auvtrack.guidance.pursuit import pursuit_heading
from auvtrack.guidance.row import (
    GUIDE,
    GUIDE_ALOS,
    GUIDE_ILOS,
    GUIDE_LOS,
    GUIDE_PURSUIT,
    PATH_NONE,
    PATH_WAYPOINTS,
    VERTICAL_LOS,
    VERTICAL_PROFILE,
)
from auvtrack.guidance.waypoints import next_segment, segment_errors
from auvtrack.layout import layout, size

GSTATE = layout(
    "GuidanceState",
    [
        ("psi_ref", "rad", "heading reference of the previous sample (held by pursuit near the target point)"),
        ("theta_ref", "rad", "3-D LOS: pitch reference of this sample"),
        ("e_int", "m", "ILOS: integral state e_i of the cross-track error"),
        ("beta_hat", "rad", "ALOS: crab-angle estimate"),
        ("z_int", "m", "3-D ILOS: integral state of the vertical-track error"),
        ("alpha_hat", "rad", "3-D ALOS: estimate of the angle of attack (vertical crab angle)"),
        ("w", "-", "path parameter of the nearest point (geometry module doc)"),
        ("segment", "-", "waypoints: active segment"),
        ("along_base", "m", "waypoints: length of the segments already left"),
        ("along", "m", "along-track progress: horizontal arc length from the path's start to the nearest point"),
        ("cross", "m", "cross-track error, positive to starboard of the path's direction"),
        ("vertical", "m", "vertical-track error, positive below the path"),
        ("z_path", "m", "depth of the path at the nearest point"),
        ("gamma", "rad", "direction of the path's tangent at the nearest point"),
    ],
    "State of the guidance law of one run.",
)
N_GSTATE = size(GSTATE)


@njit(cache=True, _nrt=False)
def guidance_init(g, gs, x, y, psi0):
    """Reset the guidance state ``gs`` (N_GSTATE,) at the start of a run at (x, y) [m] heading ``psi0`` [rad].

    The path parameter is projected from the path's start (graph paths: it is north x itself).

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    gs : ndarray, shape (N_GSTATE,)
        Guidance state (written).
    x, y : float
        Initial position, north and east [m].
    psi0 : float
        Initial heading [rad].
    """
    for i in range(gs.shape[0]):
        gs[i] = 0.0
    gs[GSTATE.psi_ref] = psi0
    kind = g[GUIDE.path_kind]
    if kind == PATH_NONE or kind == PATH_WAYPOINTS:
        return
    if is_graph(kind):
        gs[GSTATE.w], gs[GSTATE.along] = x, x - g[GUIDE.path_x0]
        return
    w = project(g, 0.0, x, y)
    gs[GSTATE.w] = w
    gs[GSTATE.along] = arc_length(g, 0.0, w, 64)


@njit(cache=True, _nrt=False)
def track_path(g, gs, x, y, z):
    """Nearest point, tangent and errors of this sample; returns the path's vertical angle pi_v [rad].

    Writes ``w``, ``along``, ``cross``, ``vertical``, ``z_path`` and ``gamma`` of ``gs`` (pi_v positive climbing).

    The paper's graph paths y = f(x) are parameterised by north: their along-track progress is x - x0 and the laws
    use the first-order perpendicular ``(y - f(x)) cos(gamma)`` as their cross-track error (the recorded and scored
    error on them is the paper's lateral error y - f(x), :func:`path_errors`).

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    gs : ndarray, shape (N_GSTATE,)
        Guidance state (updated).
    x, y, z : float
        Vehicle position, north, east and down [m].
    """
    kind = g[GUIDE.path_kind]
    pi_v = 0.0
    if kind == PATH_WAYPOINTS:
        k = int(gs[GSTATE.segment])
        x_e, y_e, z_p, chi, pi_v, length = segment_errors(g, k, x, y)
        gs[GSTATE.along] = gs[GSTATE.along_base] + x_e
        gs[GSTATE.cross], gs[GSTATE.gamma], gs[GSTATE.z_path] = y_e, chi, z_p
        k_next = next_segment(g, k, x_e, length)
        if k_next != k:
            gs[GSTATE.segment] = k_next
            gs[GSTATE.along_base] += length
    elif is_graph(kind):
        x0, amp, wl = g[GUIDE.path_x0], g[GUIDE.path_amp], g[GUIDE.path_wl]
        gamma = math.atan(path_slope(kind, x0, 0.0, amp, wl, x))  # the tangent (direction of increasing x)
        z_p = g[GUIDE.path_z0]
        gs[GSTATE.w], gs[GSTATE.along], gs[GSTATE.gamma], gs[GSTATE.z_path] = x, x - x0, gamma, z_p
        gs[GSTATE.cross] = (y - path_offset(kind, x0, g[GUIDE.path_y0], amp, wl, x)) * math.cos(gamma)
    else:
        w_old = gs[GSTATE.w]
        w = project(g, w_old, x, y)
        px, py, z_p, tx, ty, tz, _, _ = path_point(g, w)
        gamma = math.atan2(ty, tx)
        speed = math.sqrt(tx * tx + ty * ty)
        gs[GSTATE.cross] = (-(x - px) * ty + (y - py) * tx) / speed
        gs[GSTATE.along] = w if is_arc_length(kind) else gs[GSTATE.along] + arc_length(g, w_old, w, 1)
        gs[GSTATE.w], gs[GSTATE.gamma], gs[GSTATE.z_path] = w, gamma, z_p
        pi_v = -math.atan2(tz, speed)
    gs[GSTATE.vertical] = (z - z_p) * math.cos(pi_v)
    return pi_v


@njit(cache=True, inline="always")
def _los_angle(g, gs, e, delta, i_int, i_est, ts):
    """The angle a line-of-sight law turns from the path's direction for the error ``e`` [m], its state advanced.

    LOS: atan(e / Delta); ILOS: atan((e + sigma e_i) / Delta) with e_i' = Delta e / ((e + sigma e_i)^2 + Delta^2)
    (state ``gs[i_int]``); ALOS: est + atan(e / Delta) with est' = gamma Delta e / sqrt(Delta^2 + e^2) (state
    ``gs[i_est]``); the states are integrated by forward Euler over ``ts`` [s]. The horizontal law subtracts it
    from the path's direction, the vertical one adds it to the path's angle (see
    :class:`~auvtrack.guidance.config.Guidance`).
    """
    mode = g[GUIDE.mode]
    if mode == GUIDE_ILOS:
        sigma = g[GUIDE.ilos_gain]
        ei = gs[i_int]
        arg = e + sigma * ei
        gs[i_int] = ei + ts * delta * e / (arg * arg + delta * delta)
        return math.atan(arg / delta)
    if mode == GUIDE_ALOS:
        est = gs[i_est]
        gs[i_est] = est + ts * g[GUIDE.alos_gain] * delta * e / math.sqrt(delta * delta + e * e)
        return est + math.atan(e / delta)
    return math.atan(e / delta)


@njit(cache=True, _nrt=False, inline="always")
def heading_reference(g, gs, x, y, z, x_ref, y_ref, psi_input, ts):
    """Heading reference [rad] of this sample; the path errors, the 3-D pitch reference and the laws' states in ``gs``.

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row (:data:`auvtrack.guidance.row.GUIDE`).
    gs : ndarray, shape (N_GSTATE,)
        Guidance state, updated in place.
    x, y, z : float
        Vehicle position, north, east and down [m].
    x_ref, y_ref : float
        Reference point [m] (pursuit).
    psi_input : float
        Heading reference of the scenario's profile [rad] (mode ``none``).
    ts : float
        Sample time [s] (the ILOS and ALOS states are integrated by forward Euler over it).
    """
    pi_v = 0.0
    mode = g[GUIDE.mode]
    if needs_tracking(g):
        pi_v = track_path(g, gs, x, y, z)
    if mode == GUIDE_PURSUIT:
        psi = pursuit_heading(x, y, x_ref, y_ref, gs[GSTATE.psi_ref], g[GUIDE.min_dist])
    elif mode == GUIDE_LOS or mode == GUIDE_ILOS or mode == GUIDE_ALOS:
        psi = gs[GSTATE.gamma] - _los_angle(g, gs, gs[GSTATE.cross], g[GUIDE.lookahead], GSTATE.e_int,
                                            GSTATE.beta_hat, ts)  # fmt: skip
    else:
        psi = psi_input
    if g[GUIDE.vertical] == VERTICAL_LOS:
        # the 3-D form (MSS ALOS3D.m's vertical channel): below the path (z_e > 0) pitches the nose up
        gs[GSTATE.theta_ref] = pi_v + _los_angle(g, gs, gs[GSTATE.vertical], g[GUIDE.vertical_lookahead],
                                                 GSTATE.z_int, GSTATE.alpha_hat, ts)  # fmt: skip
    gs[GSTATE.psi_ref] = psi
    return psi


@njit(cache=True, _nrt=False)
def has_path(g):
    """The run follows a path (so cross-track errors are defined); ``g`` the guidance row."""
    return g[GUIDE.path_kind] != PATH_NONE


@njit(cache=True, _nrt=False)
def needs_tracking(g):
    """The guidance needs :func:`track_path` every sample.

    It does for a line-of-sight law, the path's depth, or a path other than the paper's graphs (whose errors
    :func:`path_errors` computes directly, so pursuit on them costs nothing).

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    """
    kind = g[GUIDE.path_kind]
    if kind == PATH_NONE:
        return False
    if not is_graph(kind):
        return True
    mode = g[GUIDE.mode]
    return mode == GUIDE_LOS or mode == GUIDE_ILOS or mode == GUIDE_ALOS or g[GUIDE.vertical] != VERTICAL_PROFILE


@njit(cache=True, _nrt=False)
def path_errors(g, gs, x, y, z):
    """The scored path errors ``(cross-track, vertical-track, along-track)`` [m] of this sample.

    On the paper's graph paths: ``(y - f(x), z - z0, x - x0)`` from the position itself; on the others the
    guidance state's (after :func:`track_path` of this sample).

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    gs : ndarray, shape (N_GSTATE,)
        Guidance state.
    x, y, z : float
        Vehicle position, north, east and down [m].
    """
    kind = g[GUIDE.path_kind]
    if is_graph(kind):
        x0 = g[GUIDE.path_x0]
        lateral = y - path_offset(kind, x0, g[GUIDE.path_y0], g[GUIDE.path_amp], g[GUIDE.path_wl], x)
        return lateral, z - g[GUIDE.path_z0], x - x0
    return gs[GSTATE.cross], gs[GSTATE.vertical], gs[GSTATE.along]


@njit(cache=True, _nrt=False)
def cross_track(g, gs, x, y):
    """The scored cross-track error [m]: y - f(x) on the paper's graph paths, else the guidance's perpendicular one.

    Parameters
    ----------
    g : ndarray, shape (N_GUID,)
        Packed guidance row.
    gs : ndarray, shape (N_GSTATE,)
        Guidance state of this sample (after :func:`heading_reference`).
    x, y : float
        Vehicle position, north and east [m].
    """
    kind = g[GUIDE.path_kind]
    if is_graph(kind):
        return y - path_offset(kind, g[GUIDE.path_x0], g[GUIDE.path_y0], g[GUIDE.path_amp], g[GUIDE.path_wl], x)
    return gs[GSTATE.cross]
