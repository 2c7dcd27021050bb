"""Two-input, one-output Mamdani fuzzy systems with rules as data.

Inference (the paper's Sections 3.2-3.3): the firing strength of rule (e is A_i and ec is B_j -> out is C_k) is
``w = min(mu_Ai(e), mu_Bj(ec))``; implication clips C_k at ``w`` (min); aggregation is the max over rules; the crisp
output is

* ``"centroid"``: ``U = int x mu(x) dx / int mu(x) dx`` over the output universe, computed with the trapezoidal rule on
  a uniform grid of ``resolution`` points (spacing ``h``). Error bound: with ``g(x) = (x - U) mu(x)``, the trapezoidal
  error of ``int g`` is at most ``h^2 / 8 * TV(g')`` (Peano kernel of the trapezoidal rule, ``g'`` of bounded variation;
  each kink of the piecewise-linear aggregate contributes its slope jump), so
  ``|U_h - U| <= h^2 TV(g') / (8 int_h mu)``: second order in ``h``. Measured for the Table-1 systems over 4000 random
  inputs against a 20001-point reference: max error 7.1e-4 (1.2e-4 of the output range) at the default
  ``resolution = 201`` (h = 0.03), 3.1e-3 at 101, 1.8e-4 at 401: about 4x smaller per halving of ``h``
  (``tests/test_fuzzy.py::test_centroid_grid_error_bound_and_order``);
* ``"height"``: ``U = sum_r w_r c_r / sum_r w_r`` over the fired rules, ``c_r`` the peak of the rule's consequent term:
  the weighted-average form of the paper's Section 3.4 gain formula.

Inputs outside a universe are clamped to its edges. Every evaluation goes through the compiled bank functions
(:mod:`auvtrack.fuzzy.compiled`): a :class:`FuzzySystem` builds a one-system bank once and calls them, so the
inference exists once, shared with the closed-loop kernel.

Coverage: a rule base that leaves part of the input box with no rule firing (strength below ``min_firing``) is rejected
when the system is built. The check is exact, not sampled: every membership function here is unimodal, so the set where
rule (i, j) fires with strength ``>= t`` is the rectangle ``cut_t(A_i) x cut_t(B_j)`` of the two alpha-cut intervals;
the union of the rectangles covers the box iff it contains every point of the grid formed by all rectangle edges, the
universe edges and the midpoints between consecutive edges (each open cell of that grid lies entirely inside or outside
each rectangle).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.fuzzy.bank import DEFAULT_TABLE_SIZE, compile_bank
from auvtrack.fuzzy.compiled import FIRING_EPS, FuzzyBank, eval_exact_many, eval_table_many
from auvtrack.fuzzy.variable import LinguisticVariable

__all__ = ["DEFAULT_MIN_FIRING", "DEFAULT_RESOLUTION", "FORMAT", "FuzzySystem"]

#: Default number of points of the uniform output grid of the centroid (see the module doc for its error).
DEFAULT_RESOLUTION = 201
#: Default coverage threshold: every input point must fire some rule with at least this strength.
DEFAULT_MIN_FIRING = 1e-3
#: ``format`` tag of :meth:`FuzzySystem.to_dict`.
FORMAT = "auvtrack.fuzzy.FuzzySystem/1"
OPERATORS = {"and": "min", "implication": "min", "aggregation": "max"}
DEFUZZIFIERS = ("centroid", "height")


def _split_row(row: Any) -> list[str | None]:
    cells = row.split() if isinstance(row, str) else list(row)
    return [None if c in (None, "", "-", ".") else c for c in cells]


class FuzzySystem:
    """A two-input (e, ec), one-output Mamdani system.

    Parameters
    ----------
    e, ec : LinguisticVariable
        The two inputs (error and error rate, normalised units for the paper's systems).
    output : LinguisticVariable
        The output variable; its universe is the output range and the centroid's integration interval.
    rules : sequence of (e_term, ec_term, out_term), optional
        The rule base as a list of triples of term names. Give exactly one of ``rules`` and ``table``.
    table : sequence of rows, optional
        The rule base as a table: row i for e-term i, column j for ec-term j (in term order); each row a
        whitespace-separated string (``"PB PB PM PM PS Z Z"``) or a sequence of names; ``None``/``"-"`` for no rule.
    defuzzifier : {"centroid", "height"}
        See the module doc.
    resolution : int
        Points of the uniform output grid (>= 3), used by the centroid (and by ``plot``/``firing`` displays).
    min_firing : float
        Coverage threshold in (0, 1]: the constructor raises ConfigError if some input point fires no rule with at least
        this strength.
    name : str
        Display name (e.g. ``"dKp"``).

    Raises
    ------
    ConfigError
        Unknown term names, duplicate or conflicting rules, a table of the wrong shape, an uncovered input region (the
        message names it), an unknown defuzzifier or a bad resolution.
    """

    def __init__(
        self,
        e: LinguisticVariable,
        ec: LinguisticVariable,
        output: LinguisticVariable,
        rules: Sequence[tuple[str, str, str]] | None = None,
        *,
        table: Sequence[Any] | None = None,
        defuzzifier: str = "centroid",
        resolution: int = DEFAULT_RESOLUTION,
        min_firing: float = DEFAULT_MIN_FIRING,
        name: str = "",
    ):
        for fname, var in (("e", e), ("ec", ec), ("output", output)):
            if not isinstance(var, LinguisticVariable):
                raise ConfigError(fname, var, "must be a LinguisticVariable")
        if defuzzifier not in DEFUZZIFIERS:
            raise ConfigError("defuzzifier", defuzzifier, f"must be one of {list(DEFUZZIFIERS)}")
        if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) or resolution < 3:
            raise ConfigError("resolution", resolution, "must be an integer >= 3")
        if not (isinstance(min_firing, (int, float)) and 0.0 < min_firing <= 1.0):
            raise ConfigError("min_firing", min_firing, "must be in (0, 1]")
        self._e, self._ec, self._out = e, ec, output
        self._defuzz = defuzzifier
        self._resolution = int(resolution)
        self._min_firing = float(min_firing)
        self._name = str(name)
        if (rules is None) == (table is None):
            raise ConfigError("rules", rules, "give exactly one of rules= (triples) or table= (rows)")
        triples = self._rules_from_table(table) if table is not None else self._rules_from_triples(rules)
        self._rules = triples
        self._rule_idx = tuple(
            (e.index(a, "rules.e_term"), ec.index(b, "rules.ec_term"), output.index(c, "rules.out_term"))
            for a, b, c in triples
        )
        self._check_output_grid()
        self._check_coverage()
        self._bank: FuzzyBank | None = None
        self._tables: dict[int, FuzzyBank] = {}

    # -- construction helpers
    # ---------------------------------------------------------------------------------
    def _rules_from_triples(self, rules: Any) -> tuple[tuple[str, str, str], ...]:
        seen: dict[tuple[str, str], str] = {}
        for n, r in enumerate(rules):
            if isinstance(r, str) or len(r) != 3:
                raise ConfigError(f"rules[{n}]", r, "must be a triple (e_term, ec_term, out_term)")
            a, b, c = (str(x) for x in r)
            self._e.index(a, f"rules[{n}].e_term")
            self._ec.index(b, f"rules[{n}].ec_term")
            self._out.index(c, f"rules[{n}].out_term")
            if (a, b) in seen:
                raise ConfigError(f"rules[{n}]", list(r), f"duplicate antecedent ({a}, {b}): already -> {seen[a, b]}")
            seen[a, b] = c
        ie = self._e.term_names
        ic = self._ec.term_names
        return tuple(sorted(((a, b, c) for (a, b), c in seen.items()), key=lambda t: (ie.index(t[0]), ic.index(t[1]))))

    def _rules_from_table(self, table: Any) -> tuple[tuple[str, str, str], ...]:
        rows = [_split_row(r) for r in table]
        ne, nc = len(self._e.terms), len(self._ec.terms)
        if len(rows) != ne or any(len(r) != nc for r in rows):
            raise ConfigError("table", table, f"must have {ne} rows (e-terms) of {nc} cells (ec-terms)")
        triples = []
        for i, row in enumerate(rows):
            for j, cell in enumerate(row):
                if cell is not None:
                    triples.append((self._e.term_names[i], self._ec.term_names[j], cell))
        return self._rules_from_triples(triples)

    def _check_output_grid(self) -> None:
        _, _, support = self.output_samples()
        for k, name in enumerate(self._out.term_names):
            if support[k, 1] <= support[k, 0]:
                raise ConfigError(
                    f"{self._out.name}.terms.{name}",
                    self._out.terms[name].to_dict(),
                    f"is zero on every point of the {self._resolution}-point output grid: raise resolution",
                )

    def _check_coverage(self) -> None:
        t = self._min_firing
        cuts = []
        for var in (self._e, self._ec):
            lo, hi = var.universe
            iv = []
            for mf in var.terms.values():
                a, b = mf.alpha_cut(t)
                iv.append((max(a, lo), min(b, hi)))
            cuts.append(iv)
        rect = [(cuts[0][i], cuts[1][j]) for i, j, _ in self._rule_idx]

        def probe(var: LinguisticVariable, ends: list[float]) -> np.ndarray:
            lo, hi = var.universe
            xs = np.unique(np.clip(np.array([lo, hi, *ends]), lo, hi))
            return np.unique(np.concatenate([xs, 0.5 * (xs[1:] + xs[:-1])]))

        pe = probe(self._e, [v for ie, _ in rect for v in ie])
        pc = probe(self._ec, [v for _, ic in rect for v in ic])
        if rect:
            ce = np.array([(pe >= a) & (pe <= b) for (a, b), _ in rect])  # (R, Pe)
            cc = np.array([(pc >= a) & (pc <= b) for _, (a, b) in rect])  # (R, Pc)
            covered = (ce.T.astype(np.int64) @ cc.astype(np.int64)) > 0
        else:
            covered = np.zeros((pe.size, pc.size), dtype=bool)
        if covered.all():
            return
        bad = np.argwhere(~covered)
        p, q = bad[0]
        # bounding box of the uncovered probes, widened to the neighbouring probe lines (the enclosing cells)
        e_lo = pe[max(bad[:, 0].min() - 1, 0)]
        e_hi = pe[min(bad[:, 0].max() + 1, pe.size - 1)]
        c_lo = pc[max(bad[:, 1].min() - 1, 0)]
        c_hi = pc[min(bad[:, 1].max() + 1, pc.size - 1)]
        raise ConfigError(
            "rules",
            f"{len(self._rules)} rules",
            f"no rule fires (strength >= {t:g}) at e = {pe[p]:.6g}, ec = {pc[q]:.6g}; "
            "the uncovered region lies "
            f"in e in [{e_lo:.6g}, {e_hi:.6g}], ec in [{c_lo:.6g}, {c_hi:.6g}]",
        )

    # -- properties
    # -------------------------------------------------------------------------------------------
    @property
    def name(self) -> str:
        """Display name (e.g. ``"dKp"``)."""
        return self._name

    @property
    def inputs(self) -> tuple[LinguisticVariable, LinguisticVariable]:
        """(e, ec) input variables."""
        return self._e, self._ec

    @property
    def output(self) -> LinguisticVariable:
        """Output variable."""
        return self._out

    @property
    def rules(self) -> tuple[tuple[str, str, str], ...]:
        """Rules as (e_term, ec_term, out_term), sorted by (e index, ec index)."""
        return self._rules

    @property
    def rule_indices(self) -> tuple[tuple[int, int, int], ...]:
        """Rules as term indices (i, j, k), same order as :attr:`rules`."""
        return self._rule_idx

    @property
    def defuzzifier(self) -> str:
        """Defuzzifier, ``"centroid"`` or ``"height"``."""
        return self._defuzz

    @property
    def resolution(self) -> int:
        """Points of the uniform output grid used by the centroid."""
        return self._resolution

    @property
    def min_firing(self) -> float:
        """Coverage threshold in (0, 1] checked when the system was built."""
        return self._min_firing

    @property
    def input_ranges(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((e_lo, e_hi), (ec_lo, ec_hi)): the input universes (inputs are clamped into them)."""
        return self._e.universe, self._ec.universe

    @property
    def output_range(self) -> tuple[float, float]:
        """(lo, hi): the output universe; every output lies in it."""
        return self._out.universe

    def rule_table(self) -> list[list[str | None]]:
        """The rules as a table: ``[i][j]`` = consequent of (e-term i, ec-term j), ``None`` if no rule."""
        tab: list[list[str | None]] = [[None] * len(self._ec.terms) for _ in self._e.terms]
        for (i, j, _), (_, _, c) in zip(self._rule_idx, self._rules, strict=True):
            tab[i][j] = c
        return tab

    def output_samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The output grid, the output terms on it and their supports.

        Returns
        -------
        grid : ndarray, shape (G,)
            Uniform grid over the output universe, ``G = resolution``.
        mu : ndarray, shape (n_out_terms, G)
            Membership degree of each output term on the grid.
        support : ndarray of int64, shape (n_out_terms, 2)
            ``[j0, j1)``: first and one-past-last grid index where the term is non-zero.
        """
        grid = np.linspace(*self._out.universe, self._resolution)
        mu = np.stack([np.asarray(mf(grid), dtype=np.float64) for mf in self._out.terms.values()])
        support = np.zeros((mu.shape[0], 2), dtype=np.int64)
        for k in range(mu.shape[0]):
            nz = np.flatnonzero(mu[k] > 0.0)
            if nz.size:
                support[k] = nz[0], nz[-1] + 1
        return grid, mu, support

    # -- evaluation
    # -------------------------------------------------------------------------------------------
    @property
    def bank(self) -> FuzzyBank:
        """The one-system compiled bank used by :meth:`evaluate` (built on first use, minimal 2x2 table)."""
        if self._bank is None:
            self._bank = compile_bank([self], table_size=2)
        return self._bank

    def compile_table(self, table_size: int = DEFAULT_TABLE_SIZE) -> FuzzyBank:
        """A one-system bank with a ``table_size x table_size`` lookup table (cached per size)."""
        if table_size not in self._tables:
            self._tables[table_size] = compile_bank([self], table_size=table_size)
        return self._tables[table_size]

    def evaluate(
        self, e: Any, ec: Any, *, use_table: bool = False, table_size: int = DEFAULT_TABLE_SIZE
    ) -> np.ndarray | float:
        """Crisp output at (e, ec).

        Parameters
        ----------
        e, ec : float or array_like
            Inputs (broadcast together), in the input variables' units; clamped into the universes.
        use_table : bool
            Use the bilinear lookup table of size ``table_size`` instead of exact inference.
        table_size : int
            Table nodes per input (only with ``use_table``).

        Returns
        -------
        float or ndarray
            Output in the output variable's units; a float if both inputs are scalars, otherwise an array of the
            broadcast shape.
        """
        ea, ca = np.broadcast_arrays(np.asarray(e, dtype=np.float64), np.asarray(ec, dtype=np.float64))
        shape = ea.shape
        ef = np.ascontiguousarray(ea).ravel()
        cf = np.ascontiguousarray(ca).ravel()
        if np.isnan(ef).any() or np.isnan(cf).any():
            raise ConfigError("inputs", "nan", "fuzzy inputs must not be NaN")
        out = np.empty(ef.size)
        if use_table:
            eval_table_many(self.compile_table(table_size), 0, ef, cf, out)
        else:
            eval_exact_many(self.bank, 0, ef, cf, out)
        if shape == ():
            return float(out[0])
        return out.reshape(shape)

    __call__ = evaluate

    def firing(self, e: float, ec: float) -> list[dict[str, Any]]:
        """Which rules fire at (e, ec) and how strongly.

        Parameters
        ----------
        e, ec : float
            Scalar inputs (clamped into the universes).

        Returns
        -------
        list of dict
            One dict per fired rule (strength > ``FIRING_EPS`` = 1e-12, the compiled path's threshold),
            sorted by decreasing strength (ties in rule order), keys:
            ``rule`` (index into :attr:`rules`), ``e_term``, ``ec_term``, ``out_term``, ``mu_e``, ``mu_ec``,
            ``strength`` (= min(mu_e, mu_ec)) and ``weight`` (strength / sum of strengths).
        """
        me = self._e.memberships(float(e))
        mc = self._ec.memberships(float(ec))
        rows = []
        for n, ((i, j, _), (a, b, c)) in enumerate(zip(self._rule_idx, self._rules, strict=True)):
            w = float(min(me[i], mc[j]))
            if w > FIRING_EPS:
                rows.append(
                    {
                        "rule": n,
                        "e_term": a,
                        "ec_term": b,
                        "out_term": c,
                        "mu_e": float(me[i]),
                        "mu_ec": float(mc[j]),
                        "strength": w,
                    }
                )
        total = math.fsum(r["strength"] for r in rows)
        for r in rows:
            r["weight"] = r["strength"] / total
        rows.sort(key=lambda r: (-r["strength"], r["rule"]))
        return rows

    # -- serialisation
    # ----------------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """A JSON-able description that round-trips exactly through :meth:`from_dict`.

        Returns
        -------
        dict
            ``format`` (``"auvtrack.fuzzy.FuzzySystem/1"``), ``name``, ``inputs`` (list of two variable dicts
            ``{"name", "universe": [lo, hi], "terms": [{"name", "type", "params": {...}}]}``), ``output``
            (a variable dict), ``rules`` (list of ``[e_term, ec_term, out_term]``), ``operators``
            (``{"and": "min", "implication": "min", "aggregation": "max"}``), ``defuzzifier``, ``resolution``,
            ``min_firing``. Floats are stored as Python floats (JSON keeps them exactly).
        """
        return {
            "format": FORMAT,
            "name": self._name,
            "inputs": [self._e.to_dict(), self._ec.to_dict()],
            "output": self._out.to_dict(),
            "rules": [list(r) for r in self._rules],
            "operators": dict(OPERATORS),
            "defuzzifier": self._defuzz,
            "resolution": self._resolution,
            "min_firing": self._min_firing,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> FuzzySystem:
        """Build a system from the form of :meth:`to_dict` (raises ConfigError naming a bad field)."""
        if not isinstance(d, dict):
            raise ConfigError("fuzzy_system", d, "must be a dict")
        if d.get("format", FORMAT) != FORMAT:
            raise ConfigError("format", d.get("format"), f"must be {FORMAT!r}")
        ops = d.get("operators", OPERATORS)
        if ops != OPERATORS:
            raise ConfigError("operators", ops, f"only {OPERATORS} is supported")
        inputs = d.get("inputs")
        if not isinstance(inputs, list) or len(inputs) != 2:
            raise ConfigError("inputs", inputs, "must be a list of two variables (e, ec)")
        e = LinguisticVariable.from_dict(inputs[0], "inputs[0]")
        ec = LinguisticVariable.from_dict(inputs[1], "inputs[1]")
        out = LinguisticVariable.from_dict(d.get("output"), "output")  # type: ignore[arg-type]
        return cls(
            e,
            ec,
            out,
            rules=[tuple(r) for r in d.get("rules", [])],
            defuzzifier=d.get("defuzzifier", "centroid"),
            resolution=d.get("resolution", DEFAULT_RESOLUTION),
            min_firing=d.get("min_firing", DEFAULT_MIN_FIRING),
            name=d.get("name", ""),
        )

    def to_json(self) -> str:
        """:meth:`to_dict` as a JSON string."""
        return json.dumps(self.to_dict())

    def __repr__(self) -> str:
        return (
            f"FuzzySystem({self._name!r}: {self._e.name}, {self._ec.name} -> {self._out.name}, "
            f"{len(self._rules)} rules, {self._defuzz}, resolution={self._resolution})"
        )
