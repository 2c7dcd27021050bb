"""Guidance settings of a scenario and the kernel's guidance row they pack into (one declaration of its fields).

The row (``N_GUID`` floats per run) holds the guidance mode (a ``GUIDE_*`` code), the hold distance, and the
horizontal path y = f(x) as :meth:`auvtrack.guidance.paths.Path.pack` gives it (``PATH_NONE`` when the run has no
path; the kernel also uses the path for the cross-track metrics). Adding a guidance mode touches this module (its
name, code and settings) and the kernel's dispatch on ``GUIDE.mode``, nothing else.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from auvtrack.config import Config
from auvtrack.guidance.paths import Path
from auvtrack.layout import layout, size

# guidance row: mode, hold distance, and the path y = f(x) (for the cross-track metrics; PATH_NONE if none)
GUIDE = layout(
    "GuidanceRow",
    [
        ("mode", "-", "guidance mode code (GUIDE_NONE, GUIDE_PURSUIT)"),
        ("min_dist", "m", "pursuit: hold the heading closer than this to the target point"),
        ("path_kind", "-", "path code (PATH_NONE, PATH_LINE, PATH_SINUSOID, PATH_PULSE)"),
        ("path_x0", "m", "path start (north)"),
        ("path_y0", "m", "path offset (east)"),
        ("path_amp", "m", "path amplitude"),
        ("path_wl", "m", "path wavelength"),
    ],
    "Packed guidance settings of one run.",
)
N_GUID = size(GUIDE)
GUIDE_NONE, GUIDE_PURSUIT = 0, 1
GUIDE_CODES = {"none": GUIDE_NONE, "pursuit": GUIDE_PURSUIT}


class Guidance(Config):
    """Heading reference: pursuit of the path's reference point, or the heading profile."""

    mode: Literal["none", "pursuit"] = "none"
    min_distance: float = Field(0.5, gt=0, description="Hold the heading reference nearer than this [m].")

    def pack(self, path: Path | None = None) -> np.ndarray:
        """The kernel's guidance row (N_GUID) of a run following ``path`` (None: no path)."""
        g = np.zeros(N_GUID)
        g[GUIDE.mode] = GUIDE_CODES[self.mode]
        g[GUIDE.min_dist] = self.min_distance
        if path is not None:
            g[GUIDE.path_kind : GUIDE.path_wl + 1] = path.pack()
        return g
