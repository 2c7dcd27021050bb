"""The FLC as the gate sees it: its local linearisation at the origin and the slope box over its universe.

:func:`flc_linearisation` gives the slopes ``(fe, fec)`` a loop is linearised with; :func:`flc_slope_box` the
ranges of the partial derivatives over the operating envelope (a :class:`FlcSlopeBox`), whose vertices the gate
checks; :func:`flc_command_reach` the largest command an absolute FLC can give.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvtrack.control.laws import CP

__all__ = ["FlcSlopeBox", "flc_command_reach", "flc_linearisation", "flc_slope_box"]


def _flc_system(cp_row: np.ndarray, use_table: bool | None) -> tuple[int, bool]:
    return int(cp_row[CP.fz0]), (cp_row[CP.table] != 0.0) if use_table is None else bool(use_table)


def _flc_step(bank, s: int, tab: bool) -> float:
    """Finite-difference step in normalised units: a quarter table cell (the table is bilinear inside a cell,
    so the difference is exact there), or 1e-6 of the universe for the exact path."""
    width = float(bank.in_range[s, 0, 1] - bank.in_range[s, 0, 0])
    if tab:
        return 0.25 * width / (bank.tables.shape[1] - 1)
    return 1e-6 * width


def flc_linearisation(cp_row: np.ndarray, bank, use_table: bool | None = None) -> tuple[float, float]:
    """Slopes ``(fe, fec)`` of the FLC's fuzzy system at the origin, in normalised units.

    Central differences of :func:`auvtrack.fuzzy.compiled.fuzzy_eval` on the path the loop uses (``CP.table``)
    unless ``use_table`` says otherwise. The loop's local law is then ``v = Ku (fe Ke e + fec Kec ec)``
    (absolute) or ``v_k = v_{k-1} + Ts Ku (fe Ke e + fec Kec ec)`` (incremental), with ``Ku = cp_row[CP.ku]``.

    The table path is bilinear, hence differentiable at the origin. The exact path with min-AND and triangular
    ZE terms is not (it has a cone at the origin): the slopes are then those along the axes, and the directional
    gain along ``e = ec`` differs; the slope box (:func:`flc_slope_box`) covers it.

    Parameters
    ----------
    cp_row : ndarray (N_CP,)
        Packed row of an FLC loop.
    bank : FuzzyBank
    use_table : bool, optional
        Override the loop's inference path.
    """
    from auvtrack.fuzzy.compiled import fuzzy_eval

    s, tab = _flc_system(cp_row, use_table)
    h = _flc_step(bank, s, tab)
    fe = (fuzzy_eval(bank, s, h, 0.0, tab) - fuzzy_eval(bank, s, -h, 0.0, tab)) / (2.0 * h)
    fec = (fuzzy_eval(bank, s, 0.0, h, tab) - fuzzy_eval(bank, s, 0.0, -h, tab)) / (2.0 * h)
    return float(fe), float(fec)


@dataclass(frozen=True)
class FlcSlopeBox:
    """Ranges of the partial derivatives of an FLC's fuzzy system over its input universe, and their check.

    Attributes
    ----------
    loop : str
    fe, fec : float
        Slopes at the origin (the local linearisation).
    fe_range, fec_range : (float, float)
        ``[min, max]`` of df/den and df/decn over the universe (table path: exact, from the table's differences;
        exact path: sampled on a 241 x 241 grid, an inner estimate).
    vertex_radii : tuple of float
        Spectral radius of the closed loop with the FLC's gains at each vertex of the box (the other loops at
        their nominal linear laws), in the order (fe_lo, fec_lo), (fe_lo, fec_hi), (fe_hi, fec_lo), (fe_hi, fec_hi).
    stable : bool
        Every vertex has spectral radius < 1.
    en_max, ecn_max : float
        The region of the universe the ranges cover, ``|en| <= en_max``, ``|ecn| <= ecn_max`` (normalised).
    """

    loop: str
    fe: float
    fec: float
    fe_range: tuple[float, float]
    fec_range: tuple[float, float]
    vertex_radii: tuple[float, ...] = ()
    stable: bool | None = None
    en_max: float = 3.0
    ecn_max: float = 3.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return {
            "loop": self.loop,
            "fe": self.fe,
            "fec": self.fec,
            "fe_range": list(self.fe_range),
            "fec_range": list(self.fec_range),
            "vertex_radii": list(self.vertex_radii),
            "stable": self.stable,
            "en_max": self.en_max,
            "ecn_max": self.ecn_max,
        }


def _cells(grid: np.ndarray, radius: float) -> np.ndarray:
    """Mask of the grid cells ``[grid[i], grid[i + 1]]`` that meet ``[-radius, radius]``."""
    return (grid[:-1] < radius) & (grid[1:] > -radius)


def flc_slope_box(
    cp_row: np.ndarray,
    bank,
    use_table: bool | None = None,
    *,
    loop: str = "",
    en_max: float = math.inf,
    ecn_max: float = math.inf,
) -> FlcSlopeBox:
    """Ranges of df/den and df/decn of an FLC's fuzzy system over its input universe, or the part of it in use.

    By the mean-value theorem ``f(en, ecn) = f(0, 0) + grad f(xi) . (en, ecn)`` for a point xi on the segment,
    so on a convex region around the origin the FLC's equivalent gains lie in the box of the slopes over that
    region. Table path: the bilinear interpolant's slopes are the table's first differences (extremes on the grid
    lines), so the range over the table cells that meet the region is exact (and covers the region). Exact path:
    first differences of the exact inference on a 241 x 241 grid (each a true slope somewhere, by the mean-value
    theorem): an inner estimate of the range.

    Parameters
    ----------
    cp_row : ndarray, shape (N_CP,)
        Packed row of an FLC loop.
    bank : FuzzyBank
        The compiled fuzzy systems.
    use_table : bool, optional
        Override the loop's inference path (``cp_row[CP.table]``).
    loop : str
        Name of the loop, recorded in the result.
    en_max, ecn_max : float
        The region ``|en| <= en_max``, ``|ecn| <= ecn_max`` in normalised units (default: the whole universe;
        :mod:`auvtrack.control.gate.envelope` gives the operating one).

    Returns
    -------
    FlcSlopeBox
        The slope ranges, in normalised (fuzzy-input) units, with the slopes at the origin.
    """
    from auvtrack.fuzzy.compiled import eval_exact_many

    s, tab = _flc_system(cp_row, use_table)
    (e0, e1), (c0, c1) = bank.in_range[s]
    if tab:
        t = bank.tables[s]
        n = t.shape[0]
    else:
        n = 241
        ge, gc = np.meshgrid(np.linspace(e0, e1, n), np.linspace(c0, c1, n), indexing="ij")
        out = np.empty(n * n)
        eval_exact_many(bank, s, ge.ravel().copy(), gc.ravel().copy(), out)
        t = out.reshape(n, n)
    de = np.diff(t, axis=0) / ((e1 - e0) / (n - 1))  # (cell along e, node along ec)
    dc = np.diff(t, axis=1) / ((c1 - c0) / (n - 1))  # (node along e, cell along ec)
    cells_e, cells_c = _cells(np.linspace(e0, e1, n), en_max), _cells(np.linspace(c0, c1, n), ecn_max)
    nodes_e = np.zeros(n, bool)
    nodes_e[:-1] |= cells_e
    nodes_e[1:] |= cells_e
    nodes_c = np.zeros(n, bool)
    nodes_c[:-1] |= cells_c
    nodes_c[1:] |= cells_c
    de, dc = de[np.ix_(cells_e, nodes_c)], dc[np.ix_(nodes_e, cells_c)]
    fe, fec = flc_linearisation(cp_row, bank, use_table)
    return FlcSlopeBox(
        loop=loop,
        fe=fe,
        fec=fec,
        fe_range=(float(min(de.min(), fe)), float(max(de.max(), fe))),
        fec_range=(float(min(dc.min(), fec)), float(max(dc.max(), fec))),
        en_max=float(min(en_max, e1)),
        ecn_max=float(min(ecn_max, c1)),
    )


def flc_command_reach(cp_row: np.ndarray, bank) -> float:
    """The largest command magnitude an absolute FLC can give: ``|ku| max |f|`` over its universe.

    An incremental FLC integrates its output and reaches any command; it returns ``inf``.

    Parameters
    ----------
    cp_row : ndarray, shape (N_CP,)
        Packed row of an FLC loop.
    bank : FuzzyBank
        The compiled fuzzy systems.

    Returns
    -------
    float
        In the loop's command units (N, rad or N m).
    """
    if cp_row[CP.flc_inc] != 0.0:
        return math.inf
    return float(abs(cp_row[CP.ku]) * np.abs(bank.tables[int(cp_row[CP.fz0])]).max())
