"""Compiled fuzzy inference over plain arrays: the form the closed-loop kernel runs.

A *bank* holds S two-input, one-output Mamdani systems as arrays (see :class:`FuzzyBank`). Two paths:

* ``exact``: membership degrees of both inputs, min for AND (rule firing), min implication, max aggregation,
  centroid on the output grid (trapezoidal rule on ``out_grid``) or weighted-average (height) defuzzification;
  rule strengths <= ``FIRING_EPS`` (1e-12) count as not fired, which lets it skip Gaussian tails;
* ``table``: bilinear interpolation in a table of the exact path sampled on a uniform grid over the input
  universes (``tables``), with its maximum error measured when the table is built.

Membership-function type codes (parameters in ``p[1:5]``):

====  ==============  ==========================================================
code  type            parameters
====  ==============  ==========================================================
0     triangle        a (left foot), b (peak), c (right foot)
1     gaussian        c (centre), sigma (width)
2     trapezoid       a, b, c, d (feet a, d; shoulders b, c)
3     left shoulder   a, b: 1 for x <= a, linear down to 0 at b
4     right shoulder  a, b: 0 for x <= a, linear up to 1 at b
====  ==============  ==========================================================
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

MF_TRIANGLE, MF_GAUSSIAN, MF_TRAPEZOID, MF_LEFT_SHOULDER, MF_RIGHT_SHOULDER = 0, 1, 2, 3, 4
DEFUZZ_CENTROID, DEFUZZ_HEIGHT = 0, 1
MAX_TERMS = 9
#: Rule strengths at or below this are treated as zero by the exact path. Only Gaussian tails reach them; the
#: effect on a Table-1 output is < 1e-11 (measured), eight orders below the centroid's grid error.
FIRING_EPS = 1e-12


class FuzzyBank(NamedTuple):
    """S compiled two-input systems (arrays only, so that numba can take the tuple as an argument).

    Attributes
    ----------
    in_mf : float64 (S, 2, MAX_TERMS, 5)
        Per input and term: ``[type_code, p1, p2, p3, p4]``.
    n_terms : int64 (S, 2)
        Number of terms of each input.
    rules : int64 (S, MAX_TERMS, MAX_TERMS)
        Output-term index of the rule (e-term i, ec-term j); -1 where there is no rule.
    out_grid : float64 (S, G)
        Uniform grid over the output universe for the centroid.
    out_mu : float64 (S, MAX_TERMS, G)
        Output membership degrees on the grid.
    out_support : int64 (S, MAX_TERMS, 2)
        ``[j0, j1)``: the grid indices where an output term is non-zero (speeds up aggregation).
    out_centre : float64 (S, MAX_TERMS)
        Representative value of each output term (peak), for height defuzzification.
    defuzz : int64 (S,)
        DEFUZZ_CENTROID or DEFUZZ_HEIGHT.
    in_range : float64 (S, 2, 2)
        ``[[e_lo, e_hi], [ec_lo, ec_hi]]``: inputs are clamped into these universes.
    tables : float64 (S, GT, GT)
        Exact output sampled on the uniform GT x GT grid over ``in_range``.
    """

    in_mf: np.ndarray
    n_terms: np.ndarray
    rules: np.ndarray
    out_grid: np.ndarray
    out_mu: np.ndarray
    out_support: np.ndarray
    out_centre: np.ndarray
    defuzz: np.ndarray
    in_range: np.ndarray
    tables: np.ndarray


@njit(cache=True, inline="always")
def mf_value(p, x):
    """Membership degree of ``x`` for the packed function ``p = [code, p1, p2, p3, p4]``.

    Parameters
    ----------
    p : ndarray, shape (5,)
        Packed membership function ``[type_code, p1, p2, p3, p4]`` (codes in the module doc), float64.
    x : float
        Value, in the variable's units.

    Returns
    -------
    float
        Membership degree in [0, 1] (dimensionless).
    """
    code = int(p[0])
    if code == MF_TRIANGLE:
        a, b, c = p[1], p[2], p[3]
        if x <= a or x >= c:
            return 1.0 if x == b else 0.0
        if x <= b:
            return (x - a) / (b - a)
        return (c - x) / (c - b)
    if code == MF_GAUSSIAN:
        z = (x - p[1]) / p[2]
        return math.exp(-0.5 * z * z)
    if code == MF_TRAPEZOID:
        a, b, c, d = p[1], p[2], p[3], p[4]
        if x < a or x > d:
            return 0.0
        if x < b:
            return (x - a) / (b - a)
        if x <= c:
            return 1.0
        return (d - x) / (d - c)
    if code == MF_LEFT_SHOULDER:
        a, b = p[1], p[2]
        if x <= a:
            return 1.0
        if x >= b:
            return 0.0
        return (b - x) / (b - a)
    # right shoulder
    a, b = p[1], p[2]
    if x <= a:
        return 0.0
    if x >= b:
        return 1.0
    return (x - a) / (b - a)


@njit(cache=True, inline="always")
def _clamp(x, lo, hi):
    return min(max(x, lo), hi)


@njit(cache=True)
def _eval_exact_core(bank, s, e, ec, work):
    """Exact output of system ``s`` at (e, ec), with ``work`` (float64, >= 3 * MAX_TERMS + G) as scratch.

    Rule strengths ``<= FIRING_EPS`` are treated as zero (only Gaussian tails reach them). Centroid: the aggregate is
    built only over the union of the fired terms' supports (``out_support``), in the scratch, with no allocation.
    """
    in_mf, n_terms, rules = bank.in_mf, bank.n_terms, bank.rules
    e = _clamp(e, bank.in_range[s, 0, 0], bank.in_range[s, 0, 1])
    ec = _clamp(ec, bank.in_range[s, 1, 0], bank.in_range[s, 1, 1])
    ne, nc = n_terms[s, 0], n_terms[s, 1]
    mu_e = work[0:MAX_TERMS]
    mu_c = work[MAX_TERMS : 2 * MAX_TERMS]
    strength = work[2 * MAX_TERMS : 3 * MAX_TERMS]
    for i in range(ne):
        mu_e[i] = mf_value(in_mf[s, 0, i], e)
    for j in range(nc):
        mu_c[j] = mf_value(in_mf[s, 1, j], ec)
    if bank.defuzz[s] == DEFUZZ_HEIGHT:
        num = 0.0
        den = 0.0
        for i in range(ne):
            if mu_e[i] <= FIRING_EPS:
                continue
            for j in range(nc):
                k = rules[s, i, j]
                if k >= 0:
                    w = min(mu_e[i], mu_c[j])
                    if w > FIRING_EPS:
                        num += w * bank.out_centre[s, k]
                        den += w
        return num / den if den > 0.0 else 0.5 * (bank.out_grid[s, 0] + bank.out_grid[s, -1])
    # strength of each output term: max over the rules that conclude it (max aggregation of min implication)
    for k in range(MAX_TERMS):
        strength[k] = 0.0
    for i in range(ne):
        if mu_e[i] <= FIRING_EPS:
            continue
        for j in range(nc):
            k = rules[s, i, j]
            if k >= 0:
                w = min(mu_e[i], mu_c[j])
                if w > strength[k]:
                    strength[k] = w
    grid = bank.out_grid[s]
    g = grid.shape[0]
    agg = work[3 * MAX_TERMS : 3 * MAX_TERMS + g]
    j0 = g
    j1 = 0
    for k in range(MAX_TERMS):
        if strength[k] > FIRING_EPS:
            j0 = min(j0, bank.out_support[s, k, 0])
            j1 = max(j1, bank.out_support[s, k, 1])
    for jj in range(j0, j1):
        agg[jj] = 0.0
    for k in range(MAX_TERMS):
        w = strength[k]
        if w <= FIRING_EPS:
            continue
        mu = bank.out_mu[s, k]
        for jj in range(bank.out_support[s, k, 0], bank.out_support[s, k, 1]):
            v = mu[jj] if mu[jj] < w else w
            agg[jj] = v if v > agg[jj] else agg[jj]
    # trapezoidal rule on a uniform grid: the spacing cancels between numerator and denominator
    num = 0.0
    den = 0.0
    for jj in range(j0, j1):
        num += grid[jj] * agg[jj]
        den += agg[jj]
    if j0 == 0 and j1 > 0:
        num -= 0.5 * grid[0] * agg[0]
        den -= 0.5 * agg[0]
    if j1 == g and j0 < g:
        num -= 0.5 * grid[g - 1] * agg[g - 1]
        den -= 0.5 * agg[g - 1]
    return num / den if den > 0.0 else 0.5 * (grid[0] + grid[g - 1])


@njit(cache=True, inline="always")
def exact_work_size(bank):
    """Length of the float64 scratch :func:`_eval_exact_core` needs for this bank."""
    return 3 * MAX_TERMS + bank.out_grid.shape[1]


@njit(cache=True)
def eval_exact(bank, s, e, ec):
    """Exact Mamdani output of system ``s`` of the bank at inputs (e, ec) (clamped into the universes).

    Parameters
    ----------
    bank : FuzzyBank
        The compiled systems.
    s : int
        Index of the system in the bank, ``0 <= s < S``.
    e, ec : float
        Inputs (error and error rate), in the input variables' units; clamped into ``bank.in_range[s]``.

    Returns
    -------
    float
        Crisp output in the output variable's units.
    """
    work = np.empty(3 * MAX_TERMS + bank.out_grid.shape[1])
    return _eval_exact_core(bank, s, e, ec, work)


@njit(cache=True, inline="always")
def eval_table(bank, s, e, ec):
    """Bilinear interpolation of system ``s`` in its lookup table (inputs clamped into the universes).

    Parameters
    ----------
    bank : FuzzyBank
        The compiled systems.
    s : int
        Index of the system in the bank, ``0 <= s < S``.
    e, ec : float
        Inputs (error and error rate), in the input variables' units; clamped into ``bank.in_range[s]``.

    Returns
    -------
    float
        Crisp output in the output variable's units.
    """
    s = max(s, 0)  # a system index is never negative: without the wraparound the bank's shapes are not reloaded
    tab = bank.tables
    n = tab.shape[1]
    e0, e1 = bank.in_range[s, 0, 0], bank.in_range[s, 0, 1]
    c0, c1 = bank.in_range[s, 1, 0], bank.in_range[s, 1, 1]
    fe = (_clamp(e, e0, e1) - e0) / (e1 - e0) * (n - 1)
    fc = (_clamp(ec, c0, c1) - c0) / (c1 - c0) * (n - 1)
    # fe, fc >= 0 already: the max tells LLVM, which then drops the negative-index wraparound of the reads below
    i = max(min(int(fe), n - 2), 0)
    j = max(min(int(fc), n - 2), 0)
    te = fe - i
    tc = fc - j
    return (1.0 - te) * ((1.0 - tc) * tab[s, i, j] + tc * tab[s, i, j + 1]) + te * (
        (1.0 - tc) * tab[s, i + 1, j] + tc * tab[s, i + 1, j + 1]
    )


@njit(cache=True, inline="always")
def fuzzy_eval(bank, s, e, ec, use_table):
    """Output of system ``s``: the table path if ``use_table`` else the exact path.

    Parameters
    ----------
    bank : FuzzyBank
        The compiled systems.
    s : int
        Index of the system in the bank, ``0 <= s < S``.
    e, ec : float
        Inputs (error and error rate), in the input variables' units; clamped into ``bank.in_range[s]``.
    use_table : bool
        Interpolate in the lookup table (``bank.tables``) instead of the exact inference.

    Returns
    -------
    float
        Crisp output in the output variable's units.
    """
    if use_table:
        return eval_table(bank, s, e, ec)
    return eval_exact(bank, s, e, ec)


@njit(cache=True, inline="always")
def fuzzy_eval_into(bank, s, e, ec, use_table, work):
    """:func:`fuzzy_eval` with ``work`` (float64, >= ``exact_work_size(bank)``) as the exact path's scratch.

    Parameters
    ----------
    bank : FuzzyBank
        The compiled systems.
    s : int
        Index of the system in the bank, ``0 <= s < S``.
    e, ec : float
        Inputs (error and error rate), in the input variables' units; clamped into ``bank.in_range[s]``.
    use_table : bool
        Interpolate in the lookup table (``bank.tables``) instead of the exact inference.
    work : ndarray, shape (>= exact_work_size(bank),)
        Float64 scratch for the exact path (contents overwritten); unused by the table path.

    Returns
    -------
    float
        Crisp output in the output variable's units.
    """
    if use_table:
        return eval_table(bank, s, e, ec)
    return _eval_exact_core(bank, s, e, ec, work)


@njit(cache=True)
def eval_exact_many(bank, s, e, ec, out):
    """Exact outputs of system ``s`` for arrays of inputs (1-D, same length), written into ``out``.

    Parameters
    ----------
    bank : FuzzyBank
        The compiled systems.
    s : int
        Index of the system in the bank, ``0 <= s < S``.
    e, ec : ndarray, shape (n,)
        Inputs (error and error rate), in the input variables' units; clamped into ``bank.in_range[s]``.
    out : ndarray, shape (n,)
        Output array, overwritten with the outputs in the output variable's units.
    """
    work = np.empty(3 * MAX_TERMS + bank.out_grid.shape[1])
    for n in range(e.shape[0]):
        out[n] = _eval_exact_core(bank, s, e[n], ec[n], work)


@njit(cache=True)
def eval_table_many(bank, s, e, ec, out):
    """Table outputs of system ``s`` for arrays of inputs (1-D, same length), written into ``out``.

    Parameters
    ----------
    bank : FuzzyBank
        The compiled systems.
    s : int
        Index of the system in the bank, ``0 <= s < S``.
    e, ec : ndarray, shape (n,)
        Inputs (error and error rate), in the input variables' units; clamped into ``bank.in_range[s]``.
    out : ndarray, shape (n,)
        Output array, overwritten with the outputs in the output variable's units.
    """
    for n in range(e.shape[0]):
        out[n] = eval_table(bank, s, e[n], ec[n])


def empty_bank() -> FuzzyBank:
    """A bank with one inert system (for runs without fuzzy controllers; the kernel never reads it)."""
    in_mf = np.zeros((1, 2, MAX_TERMS, 5))
    in_mf[0, :, 0] = [MF_TRAPEZOID, -2.0, -1.0, 1.0, 2.0]
    rules = -np.ones((1, MAX_TERMS, MAX_TERMS), dtype=np.int64)
    rules[0, 0, 0] = 0
    out_grid = np.linspace(-1.0, 1.0, 3)[None, :]
    out_mu = np.zeros((1, MAX_TERMS, 3))
    out_mu[0, 0] = 1.0
    support = np.zeros((1, MAX_TERMS, 2), dtype=np.int64)
    support[0, 0] = [0, 3]
    return FuzzyBank(
        in_mf=in_mf,
        n_terms=np.array([[1, 1]], dtype=np.int64),
        rules=rules,
        out_grid=out_grid,
        out_mu=out_mu,
        out_support=support,
        out_centre=np.zeros((1, MAX_TERMS)),
        defuzz=np.zeros(1, dtype=np.int64),
        in_range=np.array([[[-1.0, 1.0], [-1.0, 1.0]]]),
        tables=np.zeros((1, 2, 2)),
    )
