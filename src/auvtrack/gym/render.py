"""The ``rgb_array`` frame of :class:`auvtrack.gym.AuvTrackEnv`: the track in the north-east plane."""

from __future__ import annotations

import numpy as np

from auvtrack.sim.kernel import REF

__all__ = ["FRAME_SIZE", "track_frame"]

FRAME_SIZE = (400, 400)  # height, width [pixels]
_DPI = 100


def track_frame(ref: np.ndarray, track: np.ndarray, psi: float) -> np.ndarray:
    """Draw a frame of an episode into an RGB array (matplotlib's Agg canvas; no window, no pyplot state).

    Parameters
    ----------
    ref : ndarray, shape (n, N_REF)
        The episode's sampled references (:data:`auvtrack.sim.kernel.REF`); its ``x``, ``y`` columns are the
        reference point's track [m] (drawn dashed when it moves).
    track : ndarray, shape (k, 2)
        The vehicle's (x, y) at each sample so far [m] (north, east); the last row is its position.
    psi : float
        The vehicle's heading [rad] (from north, clockwise), drawn as an arrow at its position.

    Returns
    -------
    ndarray, shape (400, 400, 3), uint8
        East to the right, north up, equal scales.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    h, w = FRAME_SIZE
    fig = Figure(figsize=(w / _DPI, h / _DPI), dpi=_DPI)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.14, 0.1, 0.82, 0.85))
    rx, ry = ref[:, REF.x], ref[:, REF.y]
    if np.ptp(rx) > 0.0 or np.ptp(ry) > 0.0:
        ax.plot(ry, rx, "--", color="0.5", lw=1.0, label="reference")
    if len(track):
        ax.plot(track[:, 1], track[:, 0], color="tab:blue", lw=1.5, label="vehicle")
        x, y = track[-1]
        span = max(np.ptp(track[:, 0]), np.ptp(track[:, 1]), np.ptp(rx), np.ptp(ry), 1.0)
        arrow = 0.06 * span  # heading arrow length [m]: a fixed share of the drawn extent
        ax.annotate("", xy=(y + arrow * np.sin(psi), x + arrow * np.cos(psi)), xytext=(y, x),
                    arrowprops={"arrowstyle": "->", "color": "tab:red", "lw": 2.0})  # fmt: skip
        ax.plot([y], [x], "o", color="tab:red", ms=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
