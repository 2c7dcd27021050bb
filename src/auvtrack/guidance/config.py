"""Guidance settings of a scenario; they pack into the kernel's guidance row (:data:`auvtrack.guidance.row.GUIDE`).

The row holds the guidance mode (a ``GUIDE_*`` code) and its gains, the vertical mode, and the path as
:meth:`auvtrack.guidance.paths.Path.pack_into` writes it (``PATH_NONE`` when the run has no path; the kernel also uses
the path for the cross-track metrics). Adding a guidance mode touches this module and :mod:`~auvtrack.guidance.row`
(its name, code and settings) and the dispatch in :mod:`auvtrack.guidance.laws`, nothing else.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from auvtrack.config import Config
from auvtrack.guidance.paths import Path
from auvtrack.guidance.row import (  # noqa: F401  (the codes are re-exported: the C reference reads them here)
    GUIDE,
    GUIDE_ALOS,
    GUIDE_CODES,
    GUIDE_ILOS,
    GUIDE_LOS,
    GUIDE_NONE,
    GUIDE_PURSUIT,
    N_GUID,
    VERTICAL_CODES,
)


class Guidance(Config):
    """Heading reference: the heading profile, pursuit of the path's reference point, or a line-of-sight law.

    All of them output a **heading** reference psi_d for the heading loop (none is a course law: the vehicle's
    course differs from its heading by the crab angle a current or sideslip gives it). With the path's tangent angle
    gamma and the cross-track error e (positive to starboard of the path's direction, east of a northward path):

    * ``los``: psi_d = gamma - atan(e / Delta). In a steady cross current the course differs from the heading by the
      crab angle beta, so it settles where atan(e / Delta) = beta: the offset e = Delta tan(beta) (tested).
    * ``ilos`` (integral LOS, Borhaug, Pavlov and Pettersen 2008; Fossen 2021, Section 12.4): psi_d = gamma -
      atan((e + sigma e_i) / Delta) with e_i' = Delta e / ((e + sigma e_i)^2 + Delta^2): the integral absorbs the
      crab angle and e goes to zero.
    * ``alos`` (adaptive LOS, Fossen, Lekkas and Pettersen; Fossen 2021, Section 12.4): psi_d = gamma - beta_hat -
      atan(e / Delta) with beta_hat' = gamma_a Delta e / sqrt(Delta^2 + e^2): the crab-angle estimate beta_hat
      converges and e goes to zero.

    The cross-track error is measured from the nearest point of the path (``auvtrack.guidance.geometry``; on
    waypoint paths, from the active segment) and the tangent gamma is the path's there.

    **Depth** (``vertical``): ``profile`` (default) keeps the scenario's depth profile; ``path`` makes the path's
    depth at the nearest point the depth loop's reference (2.5-D: helices, waypoints with depths); ``los`` is the 3-D
    form of the horizontal law (MSS ``ALOS3D.m``): a **pitch** reference theta_d = pi_v + atan(z_e / Delta_v)
    (pi_v the path's vertical angle, positive climbing; z_e the vertical-track error, positive below the path),
    with ILOS's integral or ALOS's estimate alpha_hat of the angle of attack, replacing the depth loop (limited to
    the autopilot's pitch-reference limit). It pitches the nose, not the flight path: a steady angle of attack
    alpha leaves LOS the offset z_e = Delta_v tan(alpha), which ILOS and ALOS remove.
    """

    mode: Literal["none", "pursuit", "los", "ilos", "alos"] = "none"
    min_distance: float = Field(0.5, gt=0, description="Hold the heading reference nearer than this [m].")
    lookahead: float = Field(20.0, gt=0, description="LOS lookahead distance Delta [m].")
    ilos_gain: float = Field(0.5, gt=0, le=10.0, description="ILOS integral gain sigma [-].")
    alos_gain: float = Field(0.001, gt=0, le=1.0, description="ALOS adaptation gain gamma [1/s] (MSS demo: 0.001).")
    vertical: Literal["profile", "path", "los"] = Field(
        "profile", description="Depth: the depth profile, the path's depth, or the 3-D LOS pitch reference."
    )
    vertical_lookahead: float = Field(20.0, gt=0, description="3-D LOS vertical lookahead Delta_v [m] (MSS: 20).")
    switch_radius: float = Field(
        5.0, gt=0, description="Waypoints: switch segment when less than this is left of it [m] (MSS: 5)."
    )

    def pack(self, path: Path | None = None) -> np.ndarray:
        """The kernel's guidance row (N_GUID) of a run following ``path`` (None: no path)."""
        g = np.zeros(N_GUID)
        g[GUIDE.mode] = GUIDE_CODES[self.mode]
        g[GUIDE.min_dist] = self.min_distance
        g[GUIDE.lookahead], g[GUIDE.ilos_gain], g[GUIDE.alos_gain] = self.lookahead, self.ilos_gain, self.alos_gain
        g[GUIDE.vertical] = VERTICAL_CODES[self.vertical]
        g[GUIDE.vertical_lookahead], g[GUIDE.switch_radius] = self.vertical_lookahead, self.switch_radius
        if path is not None:
            path.pack_into(g)
        return g
