"""The path library: the validated config of a scenario's path and its Python-side evaluation.

Kinds (``reference.path.kind``), each parameterised so that results on the same path are comparable across tools;
the geometry (points, tangents, curvature, projection) is compiled once in :mod:`auvtrack.guidance.geometry`:

``line``        from (x0, y0, z0) toward ``heading_deg``; ``grade`` dz/ds makes it a glide slope
``sinusoid``    y = y0 + A sin(2 pi (x - x0) / wavelength) along north (the paper's horizontal case)
``pulse``       a square wave along north: y0 for the first half of every wavelength, y0 + A for the second (the
                paper's comprehensive case); before x0 the graph paths run straight at y0
``circle``      radius ``radius`` from (x0, y0) leaving toward ``heading_deg``, turning to ``turn``
``helix``       the circle descending ``grade`` metres per metre of horizontal path
``lemniscate``  Bernoulli's figure eight, half-length ``radius``, axis along ``heading_deg``, from its crossing point
``lawnmower``   ``legs`` legs of ``length`` joined by half circles of ``radius`` (legs 2 radius apart)
``waypoints``   straight segments through ``waypoints`` ([x, y] or [x, y, z] each, at most 32), switched with the
                guidance's ``switch_radius`` (:mod:`auvtrack.guidance.waypoints`)

Pursuit guidance heads for a reference point that moves along the path at ``speed`` from its start, starting at
``start`` seconds: along north on the graph paths (as in the paper), along the horizontal arc length on the others.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field, field_validator, model_validator

from auvtrack.config import Config
from auvtrack.errors import ConfigError
from auvtrack.guidance.geometry import path_offset, path_points
from auvtrack.guidance.row import (  # noqa: F401  (the codes are re-exported: the C reference reads them here)
    GUIDE,
    MAX_WAYPOINTS,
    N_GUID,
    PATH_CODES,
    PATH_LINE,
    PATH_NONE,
    PATH_PULSE,
    PATH_SINUSOID,
    PATH_WAYPOINTS,
)

GRAPH_KINDS = ("sinusoid", "pulse")
ROUND_KINDS = ("circle", "helix", "lemniscate", "lawnmower")  # the kinds that use ``radius``
# No AUV follows a turn or a wave tighter than a metre (the REMUS 100 turns on a ~5 m radius), and the arc-length
# tables below grow as 1 / scale: a tinier radius or wavelength is a typo, refused when the scenario is read.
MIN_PATH_SCALE = 1.0  # [m]
MAX_TABLE_POINTS = 2_000_000  # arc-length table of one path (~50 MB of float64 while it is built)


@njit(cache=True)
def _offsets(kind, x0, y0, amplitude, wavelength, x, out):
    for i in range(x.shape[0]):
        out[i] = path_offset(kind, x0, y0, amplitude, wavelength, x[i])


def path_offsets(kind: int, x0: float, y0: float, amplitude: float, wavelength: float, x) -> np.ndarray:
    """Vectorised :func:`~auvtrack.guidance.geometry.path_offset` over an array of x [m] (any shape).

    Parameters
    ----------
    kind : int
        Path shape, a PATH_* code.
    x0 : float
        North position where the sinusoid or pulse train starts [m].
    y0 : float
        Lateral offset of the path [m].
    amplitude : float
        Amplitude of the sinusoid or pulse train [m].
    wavelength : float
        Wavelength [m] (> 0).
    x : array_like
        North positions [m].

    Returns
    -------
    ndarray, same shape as ``x``
        Lateral (east) positions of the path [m].
    """
    xa = np.asarray(x, dtype=float)
    flat = np.ascontiguousarray(xa.ravel())
    out = np.empty_like(flat)
    _offsets(int(kind), float(x0), float(y0), float(amplitude), float(wavelength), flat, out)
    return out.reshape(xa.shape)


class Path(Config):
    """A path of the library with a reference point moving along it (see module doc)."""

    kind: Literal["line", "sinusoid", "pulse", "circle", "helix", "lemniscate", "lawnmower", "waypoints"] = "line"
    speed: float = Field(1.0, gt=0, description="Speed of the reference point along the path [m/s].")
    x0: float = Field(0.0, description="Start of the path, north [m].")
    y0: float = Field(0.0, description="Start of the path (graph paths: lateral offset), east [m].")
    z0: float = Field(0.0, description="Depth of the path at its start [m].")
    start: float = Field(0.0, ge=0, description="Time the reference point starts moving [s].")
    amplitude: float = Field(0.0, description="Sinusoid amplitude or pulse height [m].")
    wavelength: float = Field(
        100.0, ge=MIN_PATH_SCALE, description="Period of the graph paths along x [m] (at least 1 m)."
    )
    heading_deg: float = Field(
        0.0, ge=-360, le=360, description="Initial direction (lemniscate: axis) clockwise from north [deg]."
    )
    radius: float = Field(
        50.0,
        ge=MIN_PATH_SCALE,
        description="Circle, helix and lawnmower turn radius; lemniscate half-length [m] (at least 1 m).",
    )
    length: float = Field(200.0, gt=0, description="Lawnmower leg length [m].")
    legs: int = Field(4, ge=1, le=1000, description="Lawnmower number of legs.")
    turn: Literal["starboard", "port"] = Field("starboard", description="Side of the first turn.")
    grade: float = Field(0.0, ge=-1.0, le=1.0, description="Line and helix: depth gained per metre of path [-].")
    waypoints: list[list[float]] = Field(
        default_factory=list, description="Waypoints [x, y] or [x, y, z] [m] (kind waypoints; z defaults to z0)."
    )

    @field_validator("waypoints")
    @classmethod
    def _waypoints_shape(cls, v: list[list[float]]) -> list[list[float]]:
        if len(v) > MAX_WAYPOINTS:
            raise ValueError(f"at most {MAX_WAYPOINTS} waypoints, got {len(v)}")
        for i, p in enumerate(v):
            if len(p) not in (2, 3) or not all(math.isfinite(c) for c in p):
                raise ValueError(f"waypoint {i} must be [x, y] or [x, y, z] of finite numbers, got {p}")
        return v

    @model_validator(mode="after")
    def _check_kind(self) -> Path:
        if self.kind in GRAPH_KINDS and self.heading_deg != 0.0:
            raise ConfigError("heading_deg", self.heading_deg, f"a {self.kind} path runs along north (0 deg)")
        if self.grade != 0.0 and self.kind not in ("line", "helix"):
            raise ConfigError("grade", self.grade, "only a line or a helix has a grade")
        if self.kind == "waypoints":
            if len(self.waypoints) < 2:
                raise ConfigError("waypoints", self.waypoints, "a waypoint path needs at least two waypoints")
            gaps = self.segment_lengths()
            if np.any(gaps <= 0.0):
                i = int(np.argmin(gaps))
                raise ConfigError("waypoints", self.waypoints[i + 1], f"waypoint {i + 1} repeats waypoint {i} in x, y")
        elif self.waypoints:
            raise ConfigError("waypoints", self.waypoints, f"only kind 'waypoints' takes waypoints, not {self.kind!r}")
        return self

    def waypoint_array(self) -> np.ndarray:
        """The waypoints as an (n, 3) array [m] (a missing depth is ``z0``)."""
        return np.array([[p[0], p[1], p[2] if len(p) == 3 else self.z0] for p in self.waypoints], dtype=float)

    def segment_lengths(self) -> np.ndarray:
        """Horizontal lengths [m] of the segments between consecutive waypoints, shape (n - 1,)."""
        return np.hypot(*np.diff(self.waypoint_array()[:, :2], axis=0).T)

    def pack_into(self, g: np.ndarray) -> None:
        """Write this path's fields of the kernel's guidance row ``g`` (:data:`~auvtrack.guidance.row.GUIDE`)."""
        g[GUIDE.path_kind] = PATH_CODES[self.kind]
        g[GUIDE.path_x0], g[GUIDE.path_y0], g[GUIDE.path_z0] = self.x0, self.y0, self.z0
        g[GUIDE.path_amp], g[GUIDE.path_wl] = self.amplitude, self.wavelength
        g[GUIDE.path_heading] = math.radians(self.heading_deg)
        g[GUIDE.path_radius], g[GUIDE.path_length], g[GUIDE.path_legs] = self.radius, self.length, self.legs
        g[GUIDE.path_turn] = 1.0 if self.turn == "starboard" else -1.0
        g[GUIDE.path_grade] = self.grade
        if self.kind == "waypoints":
            pts = self.waypoint_array()
            g[GUIDE.n_wp] = len(pts)
            g[GUIDE.wp : GUIDE.wp + pts.size] = pts.ravel()

    def row(self) -> np.ndarray:
        """A guidance row (N_GUID,) holding only this path (for evaluating it from Python)."""
        g = np.zeros(N_GUID)
        self.pack_into(g)
        return g

    def y_of_x(self, x) -> np.ndarray:
        """Lateral position f(x) [m] of a graph path (or a northward line) at x [m] (the kernel's compiled function)."""
        if self.kind not in (*GRAPH_KINDS, "line") or (self.kind == "line" and self.heading_deg != 0.0):
            raise ValueError(f"a {self.kind} path is not a graph y = f(x): use Path.curve")
        return path_offsets(PATH_CODES[self.kind], self.x0, self.y0, self.amplitude, self.wavelength, x)

    def at_arc_length(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points (x, y, z) [m] of the path at horizontal arc lengths ``s`` [m] from its start (s >= 0).

        Graph paths and the lemniscate are inverted from a dense table of their arc length; waypoint paths are
        the polyline (continued along its last bearing).

        Parameters
        ----------
        s : array_like
            Horizontal arc lengths [m].
        """
        s = np.asarray(s, dtype=float)
        if self.kind == "waypoints":
            pts, seg = self.waypoint_array(), self.segment_lengths()
            cum = np.concatenate([[0.0], np.cumsum(seg)])
            k = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
            frac = (s - cum[k]) / seg[k]
            p = pts[k] + (pts[k + 1] - pts[k]) * frac[..., None]
            beyond = s > cum[-1]
            p[beyond, 2] = pts[-1, 2]  # beyond the last waypoint: the last bearing at the last depth
            return p[..., 0], p[..., 1], p[..., 2]
        g = self.row()
        if self.kind in ("line", "circle", "helix", "lawnmower"):
            w = s
        else:  # invert s(w) on a table (the parameter is north or an angle)
            w0 = self.x0 if self.kind in GRAPH_KINDS else 0.0
            span = max(float(np.max(s, initial=0.0)), 1.0)
            per_w = 1.0 if self.kind in GRAPH_KINDS else 0.5 * self.radius  # at least this many m per unit w
            resolution = min(per_w, self.wavelength) if self.kind in GRAPH_KINDS else per_w  # [m per unit of w]
            n_table = max(2000, math.ceil(50 * span / resolution))
            if n_table > MAX_TABLE_POINTS:  # bounded memory: the run covers too much of a path of this scale
                raise ConfigError(
                    "simulation.duration / reference.path.speed", f"{span:g} m of path",
                    f"a {self.kind} path's arc-length table over that would hold {n_table} points (at most "
                    f"{MAX_TABLE_POINTS})" + (": enlarge reference.path.radius" if self.kind == "lemniscate" else ""),
                )  # fmt: skip
            wt = w0 + np.linspace(0.0, span / per_w, n_table)
            dp = path_points(g, wt)
            ds = np.hypot(np.diff(dp[:, 0]), np.diff(dp[:, 1]))
            st = np.concatenate([[0.0], np.cumsum(ds)])
            w = np.interp(s, st, wt)
        p = path_points(g, w)
        return p[..., 0], p[..., 1], p[..., 2]

    def curve(self, length: float, n: int = 2000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``n`` points (x, y, z) [m] of the path from its start over ``length`` metres of arc (for figures).

        Parameters
        ----------
        length : float
            Horizontal arc length to cover [m].
        n : int
            Number of points.
        """
        return self.at_arc_length(np.linspace(0.0, max(float(length), 1e-9), n))

    def point(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reference point (x_r, y_r) [m] at times t [s] (pursuit guidance)."""
        run = self.speed * np.maximum(np.asarray(t, dtype=float) - self.start, 0.0)
        if self.kind in GRAPH_KINDS or (self.kind == "line" and self.heading_deg == 0.0):
            x = self.x0 + run  # along north, as the paper's reference point moves
            return x, self.y_of_x(x)
        x, y, _ = self.at_arc_length(run)
        return x, y
