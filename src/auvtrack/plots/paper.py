"""The figures of ``auvtrack reproduce`` that depend on no run: membership functions (the paper's Figure 3), the
control surfaces of Table 1 and the surge time constant (Figure 9).

:func:`static_figure` builds one by name, so a worker process can build it (:meth:`FigureWriter.submit_build
<auvtrack.figures.FigureWriter.submit_build>`) while the experiments run.
"""

from __future__ import annotations

from matplotlib.figure import Figure

__all__ = ["STATIC_FIGURES", "static_figure"]

STATIC_FIGURES = ("membership_functions", "control_surfaces", "surge_time_constant")


def static_figure(name: str) -> Figure:
    """One of :data:`STATIC_FIGURES`, built from the shipped fuzzy systems (Table 1) and the paper's vehicle."""
    if name == "membership_functions":
        from auvtrack.fuzzy import table1
        from auvtrack.plots.fuzzy import plot_membership

        return plot_membership(table1()[0])
    if name == "control_surfaces":
        from auvtrack.fuzzy import table1
        from auvtrack.plots.fuzzy import plot_control_surfaces

        return plot_control_surfaces(table1())
    if name == "surge_time_constant":
        from auvtrack.model import paper_auv
        from auvtrack.plots.stability import plot_surge_time_constant

        return plot_surge_time_constant(paper_auv())
    raise ValueError(f"unknown figure {name!r}; choose from {', '.join(STATIC_FIGURES)}")
