"""The fuzzy bank shared by every run: the paper's Table-1 gain systems and the standard FLC.

Bank indices are fixed (``FZ_DKP``, ``FZ_DKI``, ``FZ_DKD``, ``FZ_FLC`` in :mod:`auvtrack.control.spec`).
"""

from __future__ import annotations

from functools import lru_cache

from auvtrack.control.spec import FZ_DKD, FZ_DKI, FZ_DKP, FZ_FLC
from auvtrack.fuzzy.bank import DEFAULT_TABLE_SIZE


@lru_cache(maxsize=8)
def default_bank(table_size: int = DEFAULT_TABLE_SIZE, input_width: float = 1.0):
    """(bank, out_edges): the compiled systems and the half-width of each one's output universe.

    Parameters
    ----------
    table_size : int
        Lookup-table points per input axis.
    input_width : float
        Width of the input membership functions relative to the default (``auvtrack.fuzzy.table1.scaled_widths``).
    """
    from auvtrack.fuzzy import compile_bank, standard_flc, table1

    systems = [*table1(input_width=input_width), standard_flc(input_width=input_width)]
    bank = compile_bank(systems, table_size=table_size)
    edges = {}
    for idx, system in zip((FZ_DKP, FZ_DKI, FZ_DKD, FZ_FLC), systems, strict=True):
        lo, hi = system.output_range
        edges[idx] = max(abs(lo), abs(hi))
    return bank, edges
