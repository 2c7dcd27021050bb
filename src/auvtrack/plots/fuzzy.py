"""Figures of fuzzy systems: membership functions (the paper's Figure 3) and control surfaces.

Both functions return a :class:`matplotlib.figure.Figure` built without pyplot (no global state, safe on the Agg
backend) and never call ``show()``; save with ``fig.savefig(path)``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from auvtrack.fuzzy.system import FuzzySystem
from auvtrack.fuzzy.variable import LinguisticVariable

__all__ = ["plot_control_surfaces", "plot_membership"]


def _plot_variable(ax: Any, var: LinguisticVariable, n: int) -> None:
    xs = np.linspace(*var.universe, n)
    for name, mf in var.terms.items():
        ax.plot(xs, mf(xs), label=name)
    ax.set_xlim(*var.universe)
    ax.set_ylim(0.0, 1.05)
    ax.set_xlabel(var.name)
    ax.set_ylabel("membership degree")
    ax.legend(loc="upper center", ncol=min(len(var.terms), 7), fontsize="small", frameon=False)


def plot_membership(variable_or_system: LinguisticVariable | FuzzySystem, ax: Any = None, n: int = 601) -> Figure:
    """Membership functions of a variable, or of a system's inputs and output (the paper's Figure 3).

    Parameters
    ----------
    variable_or_system : LinguisticVariable or FuzzySystem
        A variable gives one panel; a system gives three (e, ec, output), in that order.
    ax : matplotlib Axes or sequence of Axes, optional
        Where to draw (one Axes for a variable, three for a system); a new Figure is made if omitted.
    n : int
        Points per curve, uniform over the universe.

    Returns
    -------
    matplotlib.figure.Figure
        One line per term (``label`` = term name), x = universe grid, y = membership degree.
    """
    if isinstance(variable_or_system, FuzzySystem):
        variables = [*variable_or_system.inputs, variable_or_system.output]
    elif isinstance(variable_or_system, LinguisticVariable):
        variables = [variable_or_system]
    else:
        raise TypeError(f"expected a LinguisticVariable or FuzzySystem, got {type(variable_or_system).__name__}")
    if ax is None:
        fig = Figure(figsize=(6.0, 2.4 * len(variables)), layout="constrained")
        axes = [fig.add_subplot(len(variables), 1, k + 1) for k in range(len(variables))]
    else:
        axes = list(ax) if isinstance(ax, Sequence) or isinstance(ax, np.ndarray) else [ax]
        if len(axes) != len(variables):
            raise ValueError(f"need {len(variables)} axes, got {len(axes)}")
        fig = axes[0].figure
    for a, var in zip(axes, variables, strict=True):
        _plot_variable(a, var, n)
    return fig


def plot_control_surfaces(
    systems: Sequence[FuzzySystem], n: int = 61, kind: str = "contour", titles: Sequence[str] | None = None
) -> Figure:
    """Output surfaces f(e, ec) of fuzzy systems (e.g. the three Table-1 systems), one panel each.

    Parameters
    ----------
    systems : sequence of FuzzySystem
        Panels, left to right.
    n : int
        Grid points per input (uniform over each system's input universes).
    kind : {"contour", "surface"}
        Filled contours (2-D, with a colour bar) or 3-D surfaces.
    titles : sequence of str, optional
        Panel titles; default the systems' names.

    Returns
    -------
    matplotlib.figure.Figure
        Panel k shows ``systems[k].evaluate`` on the n x n grid (exact inference).
    """
    if kind not in ("contour", "surface"):
        raise ValueError(f"kind must be 'contour' or 'surface', got {kind!r}")
    systems = list(systems)
    titles = [s.name for s in systems] if titles is None else list(titles)
    fig = Figure(figsize=(4.2 * len(systems), 3.8), layout="constrained")
    for k, sysm in enumerate(systems):
        (e0, e1), (c0, c1) = sysm.input_ranges
        ee, cc = np.meshgrid(np.linspace(e0, e1, n), np.linspace(c0, c1, n), indexing="ij")
        zz = sysm.evaluate(ee, cc)
        if kind == "surface":
            ax = fig.add_subplot(1, len(systems), k + 1, projection="3d")
            ax.plot_surface(ee, cc, zz, cmap="viridis", linewidth=0, antialiased=True)
            ax.set_zlabel(sysm.output.name)
        else:
            ax = fig.add_subplot(1, len(systems), k + 1)
            cs = ax.contourf(ee, cc, zz, levels=21, cmap="viridis")
            fig.colorbar(cs, ax=ax, label=sysm.output.name)
        ax.set_xlabel(sysm.inputs[0].name)
        ax.set_ylabel(sysm.inputs[1].name)
        ax.set_title(titles[k])
    return fig
