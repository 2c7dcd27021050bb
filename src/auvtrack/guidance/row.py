"""The kernel's guidance row: one declaration of the guidance settings and the path they follow.

One row of ``N_GUID`` floats per run holds the guidance mode (a ``GUIDE_*`` code) and its gains, the vertical
mode (a ``VERTICAL_*`` code), and the path (a ``PATH_*`` code with its parameters and up to :data:`MAX_WAYPOINTS`
waypoints). :class:`auvtrack.guidance.config.Guidance` and :class:`auvtrack.guidance.paths.Path` pack it; the
compiled path geometry (:mod:`auvtrack.guidance.geometry`) and laws (:mod:`auvtrack.guidance.laws`) read it.
The first ``path_*`` fields keep the names the C reference in ``benchmarks/`` reads.
"""

from __future__ import annotations

from auvtrack.layout import layout, size

MAX_WAYPOINTS = 32  # waypoints a path may have (the row has a fixed length, so the batch is one array)

GUIDE = layout(
    "GuidanceRow",
    [
        ("mode", "-", "guidance mode code (GUIDE_NONE, GUIDE_PURSUIT, GUIDE_LOS, GUIDE_ILOS, GUIDE_ALOS)"),
        ("min_dist", "m", "pursuit: hold the heading closer than this to the target point"),
        ("lookahead", "m", "LOS, ILOS, ALOS: horizontal lookahead distance Delta_h"),
        ("ilos_gain", "-", "ILOS: integral gain sigma"),
        ("alos_gain", "1/s", "ALOS: adaptation gain gamma of the crab-angle estimate"),
        ("vertical", "-", "vertical mode code (VERTICAL_PROFILE, VERTICAL_PATH, VERTICAL_LOS)"),
        ("vertical_lookahead", "m", "3-D LOS: vertical lookahead distance Delta_v"),
        ("switch_radius", "m", "waypoints: switch when the along-track distance left is below this"),
        ("path_kind", "-", "path code (PATH_NONE, PATH_LINE, PATH_SINUSOID, PATH_PULSE, PATH_CIRCLE, ...)"),
        ("path_x0", "m", "path start, north"),
        ("path_y0", "m", "path start, east"),
        ("path_amp", "m", "sinusoid amplitude or pulse height"),
        ("path_wl", "m", "sinusoid or pulse wavelength along north"),
        ("path_z0", "m", "path depth at the start"),
        ("path_heading", "rad", "initial direction of the path (line, circle, helix, lawnmower; lemniscate axis)"),
        ("path_radius", "m", "circle, helix and lawnmower turn radius; lemniscate half-length"),
        ("path_length", "m", "lawnmower leg length"),
        ("path_legs", "-", "lawnmower number of legs"),
        ("path_turn", "-", "+1: the first turn is to starboard (clockwise seen from above), -1: to port"),
        ("path_grade", "-", "line and helix: depth gained per metre of horizontal path dz/ds"),
        ("n_wp", "-", "waypoints: how many"),
        ("wp", 3 * MAX_WAYPOINTS, "m", "waypoints: x, y, z of each, in order"),
    ],
    "Packed guidance settings and path of one run.",
)
N_GUID = size(GUIDE)

GUIDE_NONE, GUIDE_PURSUIT, GUIDE_LOS, GUIDE_ILOS, GUIDE_ALOS = 0, 1, 2, 3, 4
GUIDE_CODES = {"none": GUIDE_NONE, "pursuit": GUIDE_PURSUIT, "los": GUIDE_LOS, "ilos": GUIDE_ILOS, "alos": GUIDE_ALOS}

VERTICAL_PROFILE, VERTICAL_PATH, VERTICAL_LOS = 0, 1, 2
VERTICAL_CODES = {"profile": VERTICAL_PROFILE, "path": VERTICAL_PATH, "los": VERTICAL_LOS}

(PATH_NONE, PATH_LINE, PATH_SINUSOID, PATH_PULSE, PATH_CIRCLE, PATH_HELIX, PATH_LEMNISCATE, PATH_LAWNMOWER,
 PATH_WAYPOINTS) = range(9)  # fmt: skip
PATH_CODES = {
    "line": PATH_LINE,
    "sinusoid": PATH_SINUSOID,
    "pulse": PATH_PULSE,
    "circle": PATH_CIRCLE,
    "helix": PATH_HELIX,
    "lemniscate": PATH_LEMNISCATE,
    "lawnmower": PATH_LAWNMOWER,
    "waypoints": PATH_WAYPOINTS,
}
