"""Stability figures: the surge time constant of the paper's Figure 9 and stable regions of the PID loops.

Every ``plot_*`` returns a matplotlib Figure and never calls ``show()``.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from auvtrack.control.stability import pid_loop_is_stable
from auvtrack.errors import ConfigError
from auvtrack.model.paper5dof import STATE
from auvtrack.model.params import VehicleParams
from auvtrack.model.registry import PAPER_5DOF


def _axes(ax):
    if ax is None:
        fig = Figure(figsize=(6.4, 4.8), constrained_layout=True)
        return fig, fig.add_subplot(1, 1, 1)
    return ax.figure, ax


def _range(name: str, value) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(name, value, "must be an interval (lo, hi)") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ConfigError(name, value, "must be finite with lo < hi")
    return lo, hi


def surge_time_constant(params: VehicleParams, kp, kd, *, speed: float = 0.0) -> np.ndarray:
    """First-order surge time constant ``tau_d = (m11 + Kd) / (d11 + Kp)`` [s] (paper Section 3.4, Figure 9).

    Parameters
    ----------
    params : VehicleParams
    kp, kd : array_like
        Proportional gain [N s/m] and derivative gain [kg] (broadcast together).
    speed : float
        Operating speed U0 [m/s] of the linearised damping ``d11 = -X_u - 2 X_u|u| |U0|``.

    Returns
    -------
    ndarray
        ``tau_d`` [s]; NaN where ``d11 + Kp <= 0`` (no decaying first-order response).
    """
    state = np.zeros(PAPER_5DOF.n_states)
    state[STATE.u] = float(speed)
    surge = PAPER_5DOF.channel_plant(params.pack(), state, 0)  # m11 and d11 = -X_u - 2 X_u|u| |U0|
    m11, d11 = surge["m"], surge["d"]
    kp, kd = np.broadcast_arrays(np.asarray(kp, dtype=float), np.asarray(kd, dtype=float))
    den = d11 + kp
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, (m11 + kd) / den, np.nan)


def plot_surge_time_constant(
    params: VehicleParams,
    kp_range=(0.0, 500.0),
    kd_range=(0.0, 500.0),
    ax=None,
    *,
    speed: float = 0.0,
    n: int = 101,
) -> Figure:
    """Map of the surge time constant ``tau_d(Kp, Kd) = (m11 + Kd) / (d11 + Kp)`` (paper Figure 9).

    Parameters
    ----------
    params : VehicleParams
    kp_range : (lo, hi)
        Proportional gain range [N s/m].
    kd_range : (lo, hi)
        Derivative gain range [kg].
    ax : matplotlib Axes, optional
        Draw into this axes; default a new figure.
    speed : float
        Operating speed U0 [m/s] of the damping.
    n : int
        Grid points per axis (>= 2).

    Returns
    -------
    Figure
        The first collection of the axes is the ``pcolormesh`` whose array holds ``tau_d`` on the
        ``n x n`` grid (rows: Kd, columns: Kp, both ``linspace`` over their ranges).
    """
    kp_lo, kp_hi = _range("kp_range", kp_range)
    kd_lo, kd_hi = _range("kd_range", kd_range)
    if int(n) < 2:
        raise ConfigError("n", n, "must be >= 2")
    kp = np.linspace(kp_lo, kp_hi, int(n))
    kd = np.linspace(kd_lo, kd_hi, int(n))
    kp_g, kd_g = np.meshgrid(kp, kd)
    tau = surge_time_constant(params, kp_g, kd_g, speed=speed)
    fig, ax = _axes(ax)
    mesh = ax.pcolormesh(kp_g, kd_g, tau, shading="nearest", cmap="viridis")
    finite = tau[np.isfinite(tau)]
    if finite.size and finite.max() > finite.min():
        cs = ax.contour(kp_g, kd_g, tau, levels=8, colors="white", linewidths=0.7)
        ax.clabel(cs, fmt="%.2g s", fontsize=9)  # 9 pt: legible when the figure is shown on a phone
    fig.colorbar(mesh, ax=ax, label=r"$\tau_d = (m_{11} + K_d)/(d_{11} + K_p)$ [s]")
    ax.set_xlabel(r"$K_p$ [N s/m]")
    ax.set_ylabel(r"$K_d$ [kg]")
    ax.set_title(f"Surge time constant (U0 = {float(speed):g} m/s)")
    return fig


def plot_stable_region(
    channel: str,
    params: VehicleParams,
    *,
    kp_range=(0.0, 200.0),
    ki_range=(0.0, 200.0),
    kd: float = 0.0,
    speed: float = 0.0,
    tf: float = 0.0,
    n: int = 121,
    ax=None,
) -> Figure:
    """Exact frozen-gain stable region of one loop in the (Kp, Ki) plane at fixed Kd.

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw"}
    params : VehicleParams
    kp_range, ki_range : (lo, hi)
        Gain ranges (units of the channel, see :func:`auvtrack.control.stability.loop_polynomial`).
    kd : float
        Fixed derivative gain.
    speed, tf : float
        Surge operating speed [m/s] and derivative filter time constant [s].
    n : int
        Grid points per axis.
    ax : matplotlib Axes, optional

    Returns
    -------
    Figure
        The first collection is a ``pcolormesh`` whose array is 1 where stable, 0 where not.
    """
    kp_lo, kp_hi = _range("kp_range", kp_range)
    ki_lo, ki_hi = _range("ki_range", ki_range)
    kp = np.linspace(kp_lo, kp_hi, int(n))
    ki = np.linspace(ki_lo, ki_hi, int(n))
    stable = np.array(
        [[pid_loop_is_stable(channel, p, i, kd, params, speed=speed, tf=tf) for p in kp] for i in ki],
        dtype=float,
    )
    fig, ax = _axes(ax)
    kp_g, ki_g = np.meshgrid(kp, ki)
    ax.pcolormesh(kp_g, ki_g, stable, shading="nearest", cmap="RdYlGn", vmin=0.0, vmax=1.0)
    ax.set_xlabel(r"$K_p$")
    ax.set_ylabel(r"$K_i$")
    ax.set_title(f"{channel}: stable (green) for Kd = {kd:g}, tf = {tf:g} s")
    return fig
