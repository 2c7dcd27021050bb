"""Figures of the paper's experiments in the manner of its Figures 8 and 10-14.

Each figure shows the reference and every controller, the tracked error over time, and (for the 3-D cases) the
3-D trajectory with depth drawn downward. Axes carry units; every function returns the Figure.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from auvtrack.experiments import UNITS, ExperimentOutcome
from auvtrack.figures import columns_of, decimate_path, decimate_series

_COLORS = {"PIDpaper": "tab:gray", "PID": "tab:blue", "FLC": "tab:green", "FAPID": "tab:red", "DFFL": "tab:purple"}
_REF = dict(color="k", ls="--", lw=1.2, label="reference")


def _color(name: str) -> str:
    return _COLORS.get(name, "tab:gray")


def _series(ax, t: np.ndarray, y: np.ndarray, **style) -> None:
    """Plot a time series decimated to the figure's pixel columns (:mod:`auvtrack.figures`)."""
    ax.plot(*decimate_series(t, y, columns_of(ax.figure)), **style)


def _path(ax, *coords: np.ndarray, **style) -> None:
    """Plot an x-y (or x-y-z) path decimated to the figure's pixel columns."""
    ax.plot(*decimate_path(coords, columns_of(ax.figure)), **style)


def _error_axis(ax, outcome: ExperimentOutcome, ylabel: str) -> None:
    for name, err in outcome.errors.items():
        r = outcome.results[name]
        rmse = outcome.table[name]["rmse"]
        _series(ax, r.time, err, color=_color(name), lw=1.0, label=f"{name} (RMSE {rmse:.3g})")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)


def _time_axis(ax, outcome: ExperimentOutcome, column: str, ref: str | None, ylabel: str, scale=1.0) -> None:
    first = next(iter(outcome.results.values()))
    if ref is not None:
        _series(ax, first.time, scale * first[ref], **_REF)
    for name, r in outcome.results.items():
        _series(ax, r.time, scale * r[column], color=_color(name), lw=1.2, label=name)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def _path_curve(outcome: ExperimentOutcome, n: int = 2000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points (x, y, z) [m] of the reference path over the stretch the runs covered (z: the path's depth, or the
    first run's depth reference when the depth follows a profile)."""
    path = outcome.scenario.reference.path
    first = next(iter(outcome.results.values()))
    if path.kind in ("sinusoid", "pulse") or (path.kind == "line" and path.heading_deg == 0.0):
        xs = np.concatenate([r["x"] for r in outcome.results.values()])
        xs = xs[np.isfinite(xs)]
        xp = np.linspace(xs.min(), xs.max(), n)
        yp, zp = path.y_of_x(xp), np.full(n, path.z0)
    else:
        along = np.concatenate([r["along_track"] for r in outcome.results.values()])
        xp, yp, zp = path.curve(float(np.nanmax(along, initial=0.0)) + 10.0, n)
    if outcome.scenario.guidance.vertical == "profile":
        zp = np.interp(xp, first["x"], first["z_ref"]) if np.isfinite(first["x"]).all() else np.zeros_like(xp)
    return xp, yp, zp


def plot_speed(outcome: ExperimentOutcome) -> Figure:
    """Figure 8 style: surge speed against its steps, the error, and the thrust."""
    fig = Figure(figsize=(9, 8), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    _time_axis(ax[0], outcome, "u", "u_ref", "surge speed u [m/s]")
    _error_axis(ax[1], outcome, "speed error [m/s]")
    _time_axis(ax[2], outcome, "tau_u", None, "thrust tau_u [N]")
    ax[2].set_xlabel("time [s]")
    fig.suptitle(f"{outcome.scenario.description}")
    return fig


def plot_depth(outcome: ExperimentOutcome) -> Figure:
    """Figure 10 style: depth (down) against its steps, pitch, and the depth error."""
    fig = Figure(figsize=(9, 8), layout="constrained")
    ax = fig.subplots(3, 1, sharex=True)
    _time_axis(ax[0], outcome, "z", "z_ref", "depth z [m]")
    ax[0].invert_yaxis()
    _time_axis(ax[1], outcome, "theta", None, "pitch theta [deg]", scale=180 / np.pi)
    _error_axis(ax[2], outcome, "depth error [m]")
    fig.suptitle(f"{outcome.scenario.description}")
    return fig


def plot_horizontal(outcome: ExperimentOutcome) -> Figure:
    """Figure 11 style: the path in the x-y plane and the cross-track error."""
    fig = Figure(figsize=(9, 7), layout="constrained")
    ax = fig.subplots(2, 1)
    xp, yp, _ = _path_curve(outcome)
    ax[0].plot(xp, yp, **_REF)
    for name, r in outcome.results.items():
        _path(ax[0], r["x"], r["y"], color=_color(name), lw=1.2, label=name)
    ax[0].set_xlabel("x (north) [m]")
    ax[0].set_ylabel("y (east) [m]")
    if outcome.scenario.reference.path.kind not in ("sinusoid", "pulse", "line"):
        ax[0].set_aspect("equal", adjustable="datalim")
    ax[0].legend(fontsize=8)
    ax[0].grid(alpha=0.3)
    _error_axis(ax[1], outcome, "tracked error [m]")
    fig.suptitle(f"{outcome.scenario.description}")
    return fig


def plot_3d(outcome: ExperimentOutcome) -> Figure:
    """Figures 12-14 style: 3-D trajectory (depth down), y against x, depth against time, and the error."""
    fig = Figure(figsize=(11, 9), layout="constrained")
    grid = fig.add_gridspec(3, 2)
    ax3 = fig.add_subplot(grid[0:2, 0], projection="3d")
    axy = fig.add_subplot(grid[0, 1])
    axz = fig.add_subplot(grid[1, 1])
    axe = fig.add_subplot(grid[2, :])
    first = next(iter(outcome.results.values()))
    xp, yp, zp = _path_curve(outcome)
    ax3.plot(xp, yp, zp, **_REF)
    axy.plot(xp, yp, **_REF)
    _series(axz, first.time, first["z_ref"], **_REF)
    for name, r in outcome.results.items():
        c = _color(name)
        _path(ax3, r["x"], r["y"], r["z"], color=c, lw=1.0, label=name)
        _path(axy, r["x"], r["y"], color=c, lw=1.0, label=name)
        _series(axz, r.time, r["z"], color=c, lw=1.0, label=name)
    ax3.invert_zaxis()
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("depth z [m]")
    ax3.legend(fontsize=8)
    axy.set_xlabel("x [m]")
    axy.set_ylabel("y [m]")
    axy.grid(alpha=0.3)
    if outcome.scenario.reference.path.kind not in ("sinusoid", "pulse", "line"):
        axy.set_aspect("equal", adjustable="datalim")  # circles look round; the paper's graph paths stay stretched
    axz.invert_yaxis()
    axz.set_xlabel("time [s]")
    axz.set_ylabel("depth z [m]")
    axz.grid(alpha=0.3)
    sc = outcome.scenario
    if sc.disturbance.waves.enabled:
        w = sc.disturbance.waves
        axy.axvspan(w.x_min, w.x_max, color="tab:cyan", alpha=0.15, label="waves")
        axy.legend(fontsize=8)
    _error_axis(axe, outcome, "3-D tracking error [m]")
    fig.suptitle(sc.description)
    return fig


def plot_manoeuvre(outcome: ExperimentOutcome) -> Figure:
    """Track, heading, fins and depth of runs without a path (open-loop manoeuvres, heading steps).

    The inputs are drawn in the vehicle's own units: the third input (rudder angle or yaw moment) and the stern
    plane angle, in degrees where they are angles (REMUS).
    """
    fig = Figure(figsize=(10, 8), layout="constrained")
    axes = fig.subplots(2, 2)
    first = next(iter(outcome.results.values()))
    fins = first.config.get("vehicle_model") == "remus100"
    for name, r in outcome.results.items():
        style = dict(color=_color(name), lw=1.2, label=name)
        _path(axes[0, 0], r["y"], r["x"], **style)
        _series(axes[0, 1], r.time, np.degrees(r["psi"]), **style)
        _series(axes[1, 0], r.time, np.degrees(r["tau_r"]) if fins else r["tau_r"], **style)
        _series(axes[1, 0], r.time, np.degrees(r["delta"]), color=_color(name), lw=1.0, ls=":")
        if "z" in r.state_names:
            _series(axes[1, 1], r.time, r["z"], **style)
    _series(axes[0, 1], first.time, np.degrees(first["psi_ref"]), **_REF)
    axes[0, 0].set(xlabel="east y [m]", ylabel="north x [m]")
    axes[0, 0].set_aspect("equal", adjustable="datalim")
    axes[0, 1].set(xlabel="time [s]", ylabel="heading psi [deg]")
    axes[1, 0].set(xlabel="time [s]", ylabel="rudder (solid), stern plane (dotted) [deg]" if fins else
                   "yaw moment [N m] (solid), plane [deg] (dotted)")  # fmt: skip
    axes[1, 1].set(xlabel="time [s]", ylabel="depth z [m]")
    axes[1, 1].invert_yaxis()
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    axes[0, 1].legend(loc="best", fontsize=8)
    fig.suptitle(outcome.scenario.description)
    return fig


def plot_experiment(outcome: ExperimentOutcome) -> Figure:
    """The figure of an experiment, chosen by its metric (runs without a path: :func:`plot_manoeuvre`)."""
    kind = outcome.scenario.metric
    if outcome.scenario.reference.path is None and kind == "heading":
        return plot_manoeuvre(outcome)
    if kind == "speed":
        return plot_speed(outcome)
    if kind in ("depth",):
        return plot_depth(outcome)
    if kind in ("cross_track", "position", "heading"):
        return plot_horizontal(outcome)
    return plot_3d(outcome)


def plot_pareto(outcomes: list[ExperimentOutcome]) -> Figure:
    """RMSE against actuator use, per experiment (a controller that wins by using more actuator is not better).

    One panel per experiment with draws: each controller's mean RMSE over the draws with its 95 % interval
    (vertical bar) against its mean actuator activity (:func:`auvtrack.comparison.normalised_activity`: full-scale
    swings of the active actuators per second; the steady cruise thrust does not count). Lower left is better on
    both counts.
    """
    shown = [o for o in outcomes if o.draws is not None]
    n = max(len(shown), 1)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(4.2 * cols, 3.4 * rows), layout="constrained")
    for k, o in enumerate(shown):
        ax = fig.add_subplot(rows, cols, k + 1)
        unit = UNITS.get(o.scenario.metric, "m")
        for name, (mean, lo, hi) in o.draws.intervals.items():
            activity = float(np.mean(o.draws.activity[name]))
            ax.errorbar([activity], [mean], yerr=[[mean - lo], [hi - mean]], fmt="o", color=_color(name), capsize=3,
                        label=name)  # fmt: skip
        ax.set_title(f"{o.scenario.name} ({o.scenario.paper_section})", fontsize=10)
        ax.set_xlabel("actuator activity [full-scale swings / s]")
        ax.set_ylabel(f"RMSE [{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")  # 8 pt: legible when the figure is shown 390 px wide
    return fig
