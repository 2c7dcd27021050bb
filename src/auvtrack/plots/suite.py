"""Suite-level figures: performance profiles of normalised scores (:mod:`auvtrack.suite_stats`).

Every ``plot_*`` returns a matplotlib Figure and never calls ``show()``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from auvtrack.errors import ConfigError
from auvtrack.suite_stats import PerformanceProfile


def plot_performance_profiles(profiles: Mapping[str, PerformanceProfile], ax=None) -> Figure:
    """Performance profiles: fraction of runs with a normalised score above tau, one curve and band per controller.

    Parameters
    ----------
    profiles : mapping
        ``{controller: PerformanceProfile}`` (:func:`auvtrack.suite_stats.performance_profile`).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure if not given.

    Returns
    -------
    matplotlib.figure.Figure
        The figure: x the score tau (reference mean RMSE / RMSE, 1 = the baseline's mean), y the fraction of runs
        scoring above it; a curve further right is better.
    """
    if not profiles:
        raise ConfigError("profiles", profiles, "needs at least one controller's profile")
    if ax is None:
        fig = Figure(figsize=(6.4, 4.2), constrained_layout=True)
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    for name, p in profiles.items():
        (line,) = ax.plot(p.taus, p.fraction, label=name)
        ax.fill_between(p.taus, p.low, p.high, color=line.get_color(), alpha=0.2, linewidth=0)
    ax.axvline(1.0, color="0.5", linewidth=0.8, linestyle="--")  # the baseline's mean
    ax.set_xlabel(r"normalised score $\tau$ (reference mean RMSE / RMSE)")
    ax.set_ylabel(r"fraction of runs with score $> \tau$")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(True, alpha=0.3)
    ax.legend(title="95 % bootstrap band (stratified by task)", fontsize="small")
    return fig


def plot_suite_profiles(suite: Mapping[str, Any]) -> Figure:
    """:func:`plot_performance_profiles` of the suite block of ``auvtrack reproduce``'s summary.

    Parameters
    ----------
    suite : mapping
        ``summary["suite"]`` (:func:`auvtrack.suite_report.suite_summary`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    profiles = {
        c: PerformanceProfile(*(np.asarray(p[k], dtype=float) for k in ("taus", "fraction", "low", "high")))
        for c, p in suite["profiles"].items()
    }
    fig = plot_performance_profiles(profiles)
    n, ref = len(suite["tasks"]), suite["reference"]
    fig.axes[0].set_title(f"performance profiles over {n} experiments (reference {ref})")
    return fig
