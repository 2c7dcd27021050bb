"""Compile FuzzySystems into a :class:`~auvtrack.fuzzy.compiled.FuzzyBank` and measure the lookup-table error.

The bank is the only thing the closed-loop kernel sees. ``compile_bank`` packs S systems (padding terms to
``MAX_TERMS``), samples the output membership functions on each system's uniform output grid and records each output
term's non-zero index range (``out_support``), then fills the lookup ``tables`` by *exact* evaluation of the bank itself
on a uniform ``table_size x table_size`` grid over each system's input universes. The table path (bilinear
interpolation) is therefore exact at the table nodes; :func:`table_error` measures it in between.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.fuzzy.compiled import (
    DEFUZZ_CENTROID,
    DEFUZZ_HEIGHT,
    MAX_TERMS,
    FuzzyBank,
    eval_exact_many,
    eval_table_many,
)

if TYPE_CHECKING:
    from auvtrack.fuzzy.system import FuzzySystem

__all__ = ["DEFAULT_TABLE_SIZE", "compile_bank", "table_error"]

#: Default lookup-table size per input (nodes). 121 = 6 * 20 + 1 puts a node on every term centre of the default
#: seven-term universes (the kinks of the triangles); measured max error (fraction of the output range) of the Table-1
#: systems: dKp 0.49 %, dKi 0.49 %, dKd 2.8 % (101 nodes: 0.96 %, 1.1 %, 3.3 %).
DEFAULT_TABLE_SIZE = 121

_DEFUZZ_CODES = {"centroid": DEFUZZ_CENTROID, "height": DEFUZZ_HEIGHT}


def _pack(systems: Sequence[FuzzySystem], n_table: int) -> FuzzyBank:
    s_count = len(systems)
    if s_count == 0:
        raise ConfigError("systems", [], "need at least one fuzzy system")
    res = {sys.resolution for sys in systems}
    if len(res) != 1:
        raise ConfigError("systems.resolution", sorted(res), "all systems of a bank must share one resolution")
    g = res.pop()
    in_mf = np.zeros((s_count, 2, MAX_TERMS, 5))
    n_terms = np.zeros((s_count, 2), dtype=np.int64)
    rules = -np.ones((s_count, MAX_TERMS, MAX_TERMS), dtype=np.int64)
    out_grid = np.zeros((s_count, g))
    out_mu = np.zeros((s_count, MAX_TERMS, g))
    out_support = np.zeros((s_count, MAX_TERMS, 2), dtype=np.int64)
    out_centre = np.zeros((s_count, MAX_TERMS))
    defuzz = np.zeros(s_count, dtype=np.int64)
    in_range = np.zeros((s_count, 2, 2))
    for s, sys in enumerate(systems):
        for v, var in enumerate(sys.inputs):
            n_terms[s, v] = len(var.terms)
            in_range[s, v] = var.universe
            for k, mf in enumerate(var.terms.values()):
                in_mf[s, v, k] = mf.packed()
        for i, j, k in sys.rule_indices:
            rules[s, i, j] = k
        grid, mu, support = sys.output_samples()
        out_grid[s] = grid
        out_mu[s, : mu.shape[0]] = mu
        out_support[s, : mu.shape[0]] = support
        out_centre[s, : mu.shape[0]] = [mf.peak for mf in sys.output.terms.values()]
        defuzz[s] = _DEFUZZ_CODES[sys.defuzzifier]
    return FuzzyBank(
        in_mf=in_mf,
        n_terms=n_terms,
        rules=rules,
        out_grid=out_grid,
        out_mu=out_mu,
        out_support=out_support,
        out_centre=out_centre,
        defuzz=defuzz,
        in_range=in_range,
        tables=np.zeros((s_count, n_table, n_table)),
    )


def table_nodes(bank: FuzzyBank, s: int, table_size: int) -> tuple[np.ndarray, np.ndarray]:
    """Node coordinates (e_nodes, ec_nodes), each shape (table_size,), of system ``s``'s lookup table.

    Parameters
    ----------
    bank : FuzzyBank
        The compiled systems.
    s : int
        Index of the system in the bank, ``0 <= s < S``.
    table_size : int
        Number of nodes per input axis (GT).

    Returns
    -------
    e_nodes, ec_nodes : ndarray, shape (table_size,)
        Evenly spaced nodes over ``bank.in_range[s]``, in the input variables' units.
    """
    (e0, e1), (c0, c1) = bank.in_range[s]
    return np.linspace(e0, e1, table_size), np.linspace(c0, c1, table_size)


def compile_bank(systems: Sequence[FuzzySystem], table_size: int = DEFAULT_TABLE_SIZE) -> FuzzyBank:
    """Stack S fuzzy systems into one compiled bank, with lookup tables.

    Parameters
    ----------
    systems : sequence of FuzzySystem, length S
        The systems, in bank order (system ``s`` of the bank is ``systems[s]``). They must share one output
        ``resolution`` (the bank's output grids are one (S, G) array).
    table_size : int
        Nodes per input of the lookup tables (>= 2): ``tables`` has shape (S, table_size, table_size), the exact output
        on the uniform grid over each system's input universes.

    Returns
    -------
    FuzzyBank
        See :class:`~auvtrack.fuzzy.compiled.FuzzyBank` for the fields and shapes.
    """
    table_size = int(table_size)
    if table_size < 2:
        raise ConfigError("table_size", table_size, "must be >= 2")
    bank = _pack(list(systems), table_size)
    for s in range(len(systems)):
        en, cn = table_nodes(bank, s, table_size)
        ee, cc = np.meshgrid(en, cn, indexing="ij")
        out = np.empty(ee.size)
        eval_exact_many(bank, s, ee.ravel(), cc.ravel(), out)
        bank.tables[s] = out.reshape(table_size, table_size)
    return bank


def table_error(
    system: FuzzySystem, table_size: int = DEFAULT_TABLE_SIZE, n_probe: int = 20000, seed: int = 0
) -> dict[str, Any]:
    """Measure the lookup-table error of ``system``: max |table - exact| over a probe set.

    The probe set is ``n_probe`` uniform random points over the input box plus the centres of all table cells
    (where bilinear interpolation is farthest from the nodes) and the midpoints of the cell edges.

    Parameters
    ----------
    system : FuzzySystem
    table_size : int
        Nodes per input of the table.
    n_probe : int
        Number of random probe points.
    seed : int
        Seed of the random probe points (numpy ``default_rng``).

    Returns
    -------
    dict
        ``max_abs`` (output units), ``max_rel`` (fraction of the output universe width), ``rms`` (output units),
        ``argmax`` ((e, ec) of the largest error), ``n_probe`` (points used), ``table_size``.
    """
    bank = compile_bank([system], table_size)
    en, cn = table_nodes(bank, 0, table_size)
    rng = np.random.default_rng(seed)
    (e0, e1), (c0, c1) = bank.in_range[0]
    em = 0.5 * (en[1:] + en[:-1])
    cm = 0.5 * (cn[1:] + cn[:-1])
    parts_e = [rng.uniform(e0, e1, n_probe)]
    parts_c = [rng.uniform(c0, c1, n_probe)]
    for a, b in ((em, cm), (em, cn), (en, cm)):
        aa, bb = np.meshgrid(a, b, indexing="ij")
        parts_e.append(aa.ravel())
        parts_c.append(bb.ravel())
    pe = np.concatenate(parts_e)
    pc = np.concatenate(parts_c)
    exact = np.empty(pe.size)
    tab = np.empty(pe.size)
    eval_exact_many(bank, 0, pe, pc, exact)
    eval_table_many(bank, 0, pe, pc, tab)
    err = np.abs(tab - exact)
    k = int(np.argmax(err))
    lo, hi = system.output_range
    return {
        "max_abs": float(err[k]),
        "max_rel": float(err[k] / (hi - lo)),
        "rms": float(np.sqrt(np.mean(err**2))),
        "argmax": (float(pe[k]), float(pc[k])),
        "n_probe": int(pe.size),
        "table_size": int(table_size),
    }
