"""The FLC as the gate sees it: its local linearisation at the origin and the slope box over its universe.

:func:`flc_linearisation` gives the slopes ``(fe, fec)`` a loop is linearised with; :func:`flc_slope_box` the
ranges of the partial derivatives (a :class:`FlcSlopeBox`), whose vertices the gate checks as evidence.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from auvtrack.control.laws import CP

__all__ = ["FlcSlopeBox", "flc_linearisation", "flc_slope_box"]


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
        Every vertex has spectral radius < 1 (evidence: the discrete conditions are not multi-affine).
    """

    loop: str
    fe: float
    fec: float
    fe_range: tuple[float, float]
    fec_range: tuple[float, float]
    vertex_radii: tuple[float, ...] = ()
    stable: bool | None = None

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
        }


def flc_slope_box(cp_row: np.ndarray, bank, use_table: bool | None = None, *, loop: str = "") -> FlcSlopeBox:
    """Ranges of df/den and df/decn of an FLC's fuzzy system over its whole input universe.

    By the mean-value theorem ``f(en, ecn) = f(0, 0) + grad f(xi) . (en, ecn)`` for a point xi on the segment,
    so the FLC's equivalent gains lie in this box. Table path: the bilinear interpolant's slopes are the table's
    first differences (extremes on the grid lines), so the range is exact. Exact path: first differences of the
    exact inference on a 241 x 241 grid (each a true slope somewhere, by the mean-value theorem): an inner
    estimate of the range.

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
        de = np.diff(t, axis=0) / ((e1 - e0) / (n - 1))
        dc = np.diff(t, axis=1) / ((c1 - c0) / (n - 1))
    else:
        n = 241
        ge, gc = np.meshgrid(np.linspace(e0, e1, n), np.linspace(c0, c1, n), indexing="ij")
        out = np.empty(n * n)
        eval_exact_many(bank, s, ge.ravel().copy(), gc.ravel().copy(), out)
        t = out.reshape(n, n)
        de = np.diff(t, axis=0) / ((e1 - e0) / (n - 1))
        dc = np.diff(t, axis=1) / ((c1 - c0) / (n - 1))
    fe, fec = flc_linearisation(cp_row, bank, use_table)
    return FlcSlopeBox(
        loop=loop,
        fe=fe,
        fec=fec,
        fe_range=(float(min(de.min(), fe)), float(max(de.max(), fe))),
        fec_range=(float(min(dc.min(), fec)), float(max(dc.max(), fec))),
    )
