"""The paper's rule tables (Table 1) and the standard Mamdani FLC table, as data, and their systems.

Table 1 of Fan et al. (2025): consequents of dKp, dKi, dKd over E (rows, NB..PB) x EC (columns, NB..PB).

Standard FLC (:func:`standard_flc`): the MacVicar-Whelan "PD-like" table, consequent index
``k = clamp(i + j - 3, 0, 6)`` for e-term i and ec-term j (indices 0..6 = NB..PB), i.e. the output term follows the sign
and size of ``e + ec`` along the anti-diagonals and saturates at NB / PB:

======  ====  ====  ====  ====  ====  ====  ====
E \\ EC  NB    NM    NS    Z     PS    PM    PB
======  ====  ====  ====  ====  ====  ====  ====
NB      NB    NB    NB    NB    NM    NS    Z
NM      NB    NB    NB    NM    NS    Z     PS
NS      NB    NB    NM    NS    Z     PS    PM
Z       NB    NM    NS    Z     PS    PM    PB
PS      NM    NS    Z     PS    PM    PB    PB
PM      NS    Z     PS    PM    PB    PB    PB
PB      Z     PS    PM    PB    PB    PB    PB
======  ====  ====  ====  ====  ====  ====  ====
"""

from __future__ import annotations

from auvtrack.errors import ConfigError
from auvtrack.fuzzy.system import DEFAULT_RESOLUTION, FuzzySystem
from auvtrack.fuzzy.variable import END_SIGMA_FACTOR, SEVEN_TERM_NAMES, seven_terms

__all__ = ["FLC_TABLE", "TABLE1_DKD", "TABLE1_DKI", "TABLE1_DKP", "flc_table", "standard_flc", "table1"]

# Rows: E = NB, NM, NS, Z, PS, PM, PB; columns: EC = NB, NM, NS, Z, PS, PM, PB (paper, Table 1 (a)-(c)).
TABLE1_DKP: tuple[str, ...] = (
    "PB PB PM PM PS Z  Z",
    "PB PB PM PS PS Z  NS",
    "PM PM PM PS Z  NS NS",
    "PM PM PS Z  NS NM NM",
    "PS PS Z  NS NS NM NM",
    "PS Z  NS NM NM NM NB",
    "Z  Z  NM NM NM NB NB",
)
TABLE1_DKI: tuple[str, ...] = (
    "NB NB NM NM NS Z  Z",
    "NB NB NM NS NS Z  Z",
    "NB NM NS NS Z  PS PS",
    "NM NM NS Z  PS PM PM",
    "NM NS Z  PS PS PM PB",
    "Z  Z  PS PS PM PB PB",
    "Z  Z  PS PM PM PB PB",
)
TABLE1_DKD: tuple[str, ...] = (
    "PS NS NB NB NB NM PS",
    "PS NS NB NM NM NS Z",
    "Z  NS NM NM NS NS Z",
    "Z  NS NS NS NS NS Z",
    "Z  Z  Z  Z  Z  Z  Z",
    "PB NS PS PS PS PS PB",
    "PB PM PM PM PS PS PM",
)


def flc_table(names: tuple[str, ...] = SEVEN_TERM_NAMES) -> tuple[str, ...]:
    """The MacVicar-Whelan table as row strings: cell (i, j) = ``names[clamp(i + j - 3, 0, 6)]``."""
    n = len(names)
    mid = n // 2
    return tuple(" ".join(names[min(max(i + j - mid, 0), n - 1)] for j in range(n)) for i in range(n))


FLC_TABLE: tuple[str, ...] = flc_table()


def scaled_widths(universe: tuple[float, float], scale: float) -> list[float] | None:
    """Term widths of a 7-term variable ``scale`` times the defaults of :func:`seven_terms` (None for 1).

    Inner triangles get the half-width ``scale * h`` (h the spacing of the centres; the default feet at the
    neighbouring centres are ``scale = 1``), the end Gaussians ``scale`` times their default sigma. Wider terms
    (scale > 1) overlap more and give a smoother, flatter surface; narrower ones (0.5 < scale < 1) a steeper one.
    Below 0.5 the triangles no longer cover the universe.

    Parameters
    ----------
    universe : tuple of float (lo, hi)
        Universe of the variable (normalised units).
    scale : float
        Width relative to the default, > 0.5.

    Returns
    -------
    list of 7 float, or None
        The ``widths`` argument of :func:`~auvtrack.fuzzy.variable.seven_terms` (None: the defaults).
    """
    if scale == 1.0:
        return None
    if not scale > 0.5:
        raise ConfigError("input_width", scale, "must be > 0.5 (narrower terms leave gaps between the triangles)")
    h = (universe[1] - universe[0]) / 6.0
    return [scale * h * END_SIGMA_FACTOR, *([scale * h] * 5), scale * h * END_SIGMA_FACTOR]


def table1(
    e_universe: tuple[float, float] = (-3.0, 3.0),
    ec_universe: tuple[float, float] = (-3.0, 3.0),
    out_universe: tuple[float, float] = (-3.0, 3.0),
    defuzzifier: str = "centroid",
    resolution: int = DEFAULT_RESOLUTION,
    input_width: float = 1.0,
) -> tuple[FuzzySystem, FuzzySystem, FuzzySystem]:
    """The three Table-1 systems (dKp, dKi, dKd) of the paper.

    Inputs e, ec and each output are :func:`~auvtrack.fuzzy.variable.seven_terms` variables (Gaussian ends, triangles
    inside, evenly spaced centres) on the given universes; min AND, min implication, max aggregation.

    Parameters
    ----------
    e_universe, ec_universe : tuple of float
        Input universes (normalised units: the loop scales e and ec by Ke, Kec before the fuzzy system).
    out_universe : tuple of float
        Universe of each output (normalised: the loop multiplies by the dK scale).
    defuzzifier : {"centroid", "height"}
        Centroid is the paper's (Section 3.3).
    resolution : int
        Output grid points of the centroid.
    input_width : float
        Width of the input terms relative to the default (:func:`scaled_widths`; 1: neighbours cross at 0.5).

    Returns
    -------
    tuple of FuzzySystem
        (dKp, dKi, dKd), named ``"dKp"``, ``"dKi"``, ``"dKd"``.
    """
    e = seven_terms("e", e_universe, widths=scaled_widths(e_universe, input_width))
    ec = seven_terms("ec", ec_universe, widths=scaled_widths(ec_universe, input_width))
    out = []
    for name, tab in (("dKp", TABLE1_DKP), ("dKi", TABLE1_DKI), ("dKd", TABLE1_DKD)):
        out.append(
            FuzzySystem(
                e,
                ec,
                seven_terms(name, out_universe),
                table=tab,
                defuzzifier=defuzzifier,
                resolution=resolution,
                name=name,
            )
        )
    return out[0], out[1], out[2]


def standard_flc(
    e_universe: tuple[float, float] = (-3.0, 3.0),
    ec_universe: tuple[float, float] = (-3.0, 3.0),
    out_universe: tuple[float, float] = (-1.0, 1.0),
    defuzzifier: str = "centroid",
    resolution: int = DEFAULT_RESOLUTION,
    input_width: float = 1.0,
) -> FuzzySystem:
    """The standard direct Mamdani FLC: e, ec -> normalised command ``u`` (MacVicar-Whelan table).

    Rule (e-term i, ec-term j) -> output term ``clamp(i + j - 3, 0, 6)`` (0..6 = NB..PB): the command grows with
    ``e + ec`` along the anti-diagonals and saturates at NB/PB (table in the module doc). Same membership types and
    inference as :func:`table1`; the table is odd, so with the symmetric default universes ``f(-e, -ec) = -f(e, ec)``.

    Parameters
    ----------
    e_universe, ec_universe : tuple of float
        Input universes (normalised units).
    out_universe : tuple of float
        Output universe; default (-1, 1), a normalised command scaled by the loop's ``Ku``.
    defuzzifier : {"centroid", "height"}
    resolution : int
        Output grid points of the centroid.
    input_width : float
        Width of the input terms relative to the default (:func:`scaled_widths`).

    Returns
    -------
    FuzzySystem
        Named ``"u"``.
    """
    return FuzzySystem(
        seven_terms("e", e_universe, widths=scaled_widths(e_universe, input_width)),
        seven_terms("ec", ec_universe, widths=scaled_widths(ec_universe, input_width)),
        seven_terms("u", out_universe),
        table=FLC_TABLE,
        defuzzifier=defuzzifier,
        resolution=resolution,
        name="u",
    )
