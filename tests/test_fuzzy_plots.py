"""Figures of auvtrack.plots.fuzzy: the plotted data is the membership / output data."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.figure import Figure

from auvtrack.fuzzy import seven_terms, table1
from auvtrack.plots.fuzzy import plot_control_surfaces, plot_membership


def test_plot_membership_variable_lines_are_the_mfs():
    var = seven_terms("e")
    fig = plot_membership(var, n=301)
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    assert [ln.get_label() for ln in ax.lines] == list(var.term_names)
    for ln, mf in zip(ax.lines, var.terms.values(), strict=True):
        x = ln.get_xdata()
        assert x[0] == -3.0 and x[-1] == 3.0 and x.size == 301
        np.testing.assert_array_equal(ln.get_ydata(), mf(x))


def test_plot_membership_system_has_three_panels_and_uses_given_axes():
    kp = table1()[0]
    fig = plot_membership(kp)
    assert [a.get_xlabel() for a in fig.axes] == ["e", "ec", "dKp"]
    out_lines = fig.axes[2].lines
    np.testing.assert_array_equal(out_lines[3].get_ydata(), kp.output.terms["Z"](out_lines[3].get_xdata()))
    f2 = Figure()
    axes = [f2.add_subplot(3, 1, k + 1) for k in range(3)]
    assert plot_membership(kp, ax=axes) is f2
    with pytest.raises(ValueError):
        plot_membership(kp, ax=axes[0])


@pytest.mark.parametrize("kind", ["contour", "surface"])
def test_plot_control_surfaces(kind, tmp_path):
    systems = table1()
    fig = plot_control_surfaces(systems, n=21, kind=kind)
    panels = [a for a in fig.axes if a.get_title()]
    assert [a.get_title() for a in panels] == ["dKp", "dKi", "dKd"]
    if kind == "contour":
        # the contour levels span the evaluated surface
        ee, cc = np.meshgrid(np.linspace(-3, 3, 21), np.linspace(-3, 3, 21), indexing="ij")
        z = systems[1].evaluate(ee, cc)
        cs = next(c for c in panels[1].get_children() if hasattr(c, "levels"))
        assert cs.levels[0] <= z.min() and cs.levels[-1] >= z.max()
        assert cs.levels[-1] - cs.levels[0] < 1.2 * (z.max() - z.min())
    fig.savefig(tmp_path / "s.png")
    assert (tmp_path / "s.png").stat().st_size > 1000
    with pytest.raises(ValueError):
        plot_control_surfaces(systems, kind="wire")
