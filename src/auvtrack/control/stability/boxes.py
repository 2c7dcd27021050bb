"""Gain boxes a scheduled (FAPID) loop can reach, their vertices, and the frozen-gain vertex (and grid) check.

:class:`GainBox` itself is :class:`auvtrack.control.gains.GainBox` (the one gain-box type, re-exported here).

The private ``_channel_vertices`` also gives :mod:`auvtrack.control.stability.lyapunov` its vertices.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvtrack.control.gains import GainBox
from auvtrack.control.stability._common import _ALL_CHANNELS, _check_channel, _check_tf, _finite, _gains3
from auvtrack.control.stability.depth import depth_cascade_poles
from auvtrack.control.stability.routh import stability_margin
from auvtrack.errors import ConfigError
from auvtrack.model.params import VehicleParams

__all__ = ["GainBox", "VertexReport", "box_vertices", "check_vertices", "project_into_box", "reachable_box"]


def _interval(name: str, value: Any) -> tuple[float, float]:
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise ConfigError(name, value, "must be an interval (lo, hi)") from None
    lo, hi = _finite(name, lo), _finite(name, hi)
    if lo > hi:
        raise ConfigError(name, value, "lower bound must be <= upper bound")
    return lo, hi


def reachable_box(
    k0: Sequence[float],
    dk_scale: Sequence[float],
    out_range: Sequence[float],
    *,
    clamp: GainBox | None = None,
) -> GainBox:
    """The set of gains a FAPID loop can produce: ``K0 + dK_scale * [out_lo, out_hi]`` per gain.

    Parameters
    ----------
    k0 : (kp0, ki0, kd0)
        Base gains.
    dk_scale : (sp, si, sd)
        Output scaling of the fuzzy increments (any sign; 0 for a fixed gain).
    out_range : (lo, hi)
        Universe of the fuzzy outputs (the centroid always lies inside it).
    clamp : GainBox, optional
        The kernel's projection box ``[K_lo, K_hi]``; the result is intersected with it.
    """
    k = np.array(_gains3(k0, "k0"))
    s = np.array(_gains3(dk_scale, "dk_scale"))
    lo, hi = _interval("out_range", out_range)
    a, b = k + s * lo, k + s * hi
    box_lo, box_hi = np.minimum(a, b), np.maximum(a, b)
    box = GainBox(kp=(box_lo[0], box_hi[0]), ki=(box_lo[1], box_hi[1]), kd=(box_lo[2], box_hi[2]))
    return box.intersect(clamp) if clamp is not None else box


def _unique_rows(rows: np.ndarray) -> np.ndarray:
    seen, out = set(), []
    for r in rows:
        key = tuple(r.tolist())
        if key not in seen:
            seen.add(key)
            out.append(r)
    return np.array(out)


def box_vertices(box: GainBox) -> np.ndarray:
    """Distinct vertices of a gain box, shape (<= 8, 3), columns ``(kp, ki, kd)``."""
    return _unique_rows(np.array(list(itertools.product(box.kp, box.ki, box.kd)), dtype=float))


def project_into_box(gains: Any, box: GainBox) -> np.ndarray:
    """Project gains into the box (component-wise clamp, as the kernel does).

    Parameters
    ----------
    gains : array_like, shape (3,) or (N, 3)
        ``(kp, ki, kd)`` rows.

    Returns
    -------
    ndarray, same shape
    """
    return np.clip(np.asarray(gains, dtype=float), box.lo, box.hi)


def _as_box(value: Any, name: str) -> GainBox:
    if isinstance(value, GainBox):
        return value
    return GainBox.point(_gains3(value, name))


def _channel_vertices(channel: Any, box: Any, inner: Any) -> tuple[np.ndarray, GainBox | None]:
    """Validate (channel, box, inner) and return the gain vectors at every vertex, with the inner box.

    Single loops: the (V, 3) vertices of ``box``. Depth cascade: every pair of an outer and an inner vertex,
    (V_outer * V_inner, 6), outer gains first.
    """
    _check_channel(channel, _ALL_CHANNELS)
    if not isinstance(box, GainBox):
        raise ConfigError("box", box, "must be a GainBox")
    box.bounded("box")
    if channel != "depth":
        return box_vertices(box), None
    if inner is None:
        raise ConfigError("inner", inner, "the depth cascade needs the inner pitch loop gains")
    ibox = _as_box(inner, "inner").bounded("inner")
    return np.array([np.r_[o, i] for o in box_vertices(box) for i in box_vertices(ibox)]), ibox


@dataclass(frozen=True)
class VertexReport:
    """Frozen-gain verdicts at the vertices of a gain box (and, where needed, on a grid).

    Attributes
    ----------
    channel : str
    vertices : ndarray, shape (V, 3) or (V, 6)
        Gain vectors checked (depth: outer then inner gains).
    stable : ndarray of bool, shape (V,)
    decay_rate : ndarray, shape (V,)
        ``-max Re(poles)`` [1/s] at each vertex.
    routh_slack : ndarray, shape (V,)
        Smallest relative Routh slack (single loops; NaN for the depth cascade).
    all_stable : bool
        Every vertex (and every grid point, if a grid was checked) is stable.
    exact : bool
        True when the vertex test is a proof for the whole box (single loop, ideal derivative: multi-affine
        Routh conditions); False when it is numeric evidence only.
    grid_points : int
        Number of grid points checked in addition (0 if none).
    grid_min_decay : float
        Smallest decay rate on the grid [1/s] (NaN if no grid).
    note : str
    """

    channel: str
    vertices: np.ndarray
    stable: np.ndarray
    decay_rate: np.ndarray
    routh_slack: np.ndarray
    all_stable: bool
    exact: bool
    grid_points: int = 0
    grid_min_decay: float = math.nan
    note: str = ""

    @property
    def min_decay_rate(self) -> float:
        """Smallest decay rate over the vertices (and the grid) [1/s]."""
        vals = [float(np.min(self.decay_rate))]
        if self.grid_points:
            vals.append(self.grid_min_decay)
        return min(vals)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values."""
        return {
            "channel": self.channel,
            "vertices": [[float(v) for v in row] for row in self.vertices],
            "stable": [bool(s) for s in self.stable],
            "decay_rate": [float(v) for v in self.decay_rate],
            "routh_slack": [None if math.isnan(v) else float(v) for v in self.routh_slack],
            "all_stable": bool(self.all_stable),
            "exact": bool(self.exact),
            "grid_points": int(self.grid_points),
            "grid_min_decay": None if math.isnan(self.grid_min_decay) else float(self.grid_min_decay),
            "min_decay_rate": float(self.min_decay_rate),
            "note": self.note,
        }


def _grid_axes(lo: np.ndarray, hi: np.ndarray, n: int) -> list[np.ndarray]:
    return [np.linspace(a, b, n) if b > a else np.array([a]) for a, b in zip(lo, hi, strict=True)]


def check_vertices(
    channel: str,
    box: GainBox,
    params: VehicleParams,
    *,
    speed: float = 0.0,
    tf: float = 0.0,
    inner: GainBox | Sequence[float] | None = None,
    heave: bool = False,
    inner_derivative: str = "error",
    grid: int | None = None,
) -> VertexReport:
    """Check every vertex of a gain box (frozen gains), and a grid where vertices are not a proof.

    **Why vertices suffice (single loops, ideal derivative ``tf = 0``).** The loop is stable iff every
    Liénard–Chipart condition is > 0, and each is multi-affine (affine in each gain separately) in
    ``(Kp, Ki, Kd)``:

    * surge: ``m11 + Kd``, ``d11 + Kp``, ``Ki`` (affine);
    * pitch: ``m55``, ``d55 + Kd``, ``k + Kp``, ``Ki`` (affine) and ``(d55 + Kd)(k + Kp) - m55 Ki``
      (bilinear);
    * yaw: ``m66``, ``d66 + Kd``, ``Kp``, ``Ki`` (affine) and ``(d66 + Kd) Kp - m66 Ki`` (bilinear).

    A multi-affine function on a box is the multilinear interpolation of its vertex values, a convex
    combination of them, so its minimum over the box is attained at a vertex: all vertices stable implies
    the whole box is stable (frozen gains). This does *not* say anything about time-varying gains (use
    :func:`common_lyapunov`).

    **When it is only evidence.** With a derivative filter (``tf > 0``) the conditions contain ``tf Kp^2``
    (e.g. surge ``Delta_2 = (m + tf(d + Kp) + Kd)(d + Kp + tf Ki) - tf m Ki``), so they are not
    multi-affine; and the depth cascade (degree 5+) has no multi-affine Routh conditions. There a dense
    grid (``grid`` points per non-degenerate axis, default 9 for 3 axes and 5 for 6 axes) is checked as well
    and ``exact`` is False.

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw", "depth"}
    box : GainBox
        The gain box (for "depth": the outer loop's box).
    params : VehicleParams
    speed : float
        Surge operating speed / cruise speed U0 of the depth cascade [m/s].
    tf : float
        Derivative filter time constant [s].
    inner : GainBox or (kp, ki, kd), optional
        Inner pitch loop of the depth cascade (required for "depth").
    heave, inner_derivative
        See :func:`depth_cascade_matrix`.
    grid : int, optional
        Grid points per axis (>= 2) for the non-exact cases; ``0`` disables the grid.
    """
    verts, ibox = _channel_vertices(channel, box, inner)
    if channel == "depth":

        def evaluate(g):
            p = depth_cascade_poles(
                g[:3], g[3:], params, speed=speed, tf=tf, heave=heave, inner_derivative=inner_derivative
            )
            return bool(np.all(p.real < 0)), float(-np.max(p.real)), math.nan

        lo, hi = np.r_[box.lo, ibox.lo], np.r_[box.hi, ibox.hi]
        exact = False
        note = "depth cascade: Routh conditions not multi-affine; vertices + grid are numeric evidence"
    else:

        def evaluate(g):
            m = stability_margin(channel, *g, params, speed=speed, tf=tf)
            return m.stable, m.decay_rate, m.routh_slack

        lo, hi = box.lo, box.hi
        exact = _check_tf(tf) == 0.0
        note = (
            "exact: multi-affine Routh conditions, vertices bound them"
            if exact
            else "tf > 0: Routh conditions not multi-affine; vertices + grid are numeric evidence"
        )
    res = [evaluate(g) for g in verts]
    stable = np.array([r[0] for r in res], dtype=bool)
    decay = np.array([r[1] for r in res])
    slack = np.array([r[2] for r in res])
    grid_points, grid_min = 0, math.nan
    all_ok = bool(np.all(stable))
    if not exact:
        n_axes = int(np.sum(hi > lo))
        n = grid if grid is not None else (9 if n_axes <= 3 else 5)
        if n and n_axes:
            if n < 2:
                raise ConfigError("grid", grid, "must be >= 2 points per axis (or 0 for none)")
            pts = np.array(list(itertools.product(*_grid_axes(lo, hi, n))))
            gres = [evaluate(g) for g in pts]
            grid_points = len(pts)
            grid_min = float(min(r[1] for r in gres))
            all_ok = all_ok and all(r[0] for r in gres)
    return VertexReport(channel, verts, stable, decay, slack, all_ok, exact, grid_points, grid_min, note)
