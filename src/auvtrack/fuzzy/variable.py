"""Linguistic variables: a universe and an ordered set of named terms.

The paper (Section 3.1) uses seven terms NB, NM, NS, Z, PS, PM, PB with Gaussian membership functions at the two ends of
each universe and triangles inside; it does not print their parameters. :func:`seven_terms` builds that shape with
documented, configurable defaults.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.fuzzy.compiled import MAX_TERMS
from auvtrack.fuzzy.membership import Gaussian, MembershipFunction, Triangle, mf_from_dict

__all__ = ["SEVEN_TERM_NAMES", "LinguisticVariable", "seven_terms"]

SEVEN_TERM_NAMES: tuple[str, ...] = ("NB", "NM", "NS", "Z", "PS", "PM", "PB")

#: sigma / spacing of the end Gaussians of :func:`seven_terms`: the half maximum sits at the midpoint between the end
#: centre and its neighbour, so neighbouring terms cross at degree 0.5 everywhere, as the triangles do.
END_SIGMA_FACTOR = 1.0 / (2.0 * math.sqrt(2.0 * math.log(2.0)))


@dataclass(frozen=True)
class LinguisticVariable:
    """A named variable with a universe of discourse and ordered terms.

    Parameters
    ----------
    name : str
        Variable name (``"e"``, ``"ec"``, ``"dKp"``, ...).
    universe : tuple of float (lo, hi)
        Universe of discourse, ``lo < hi``, in the variable's units (normalised units for the paper's systems). Inputs
        outside it are clamped to its edges by the inference.
    terms : mapping of str to MembershipFunction
        Term name -> membership function, in order (the order defines term indices 0..n-1, e.g. NB..PB).
        At most ``MAX_TERMS`` (9) terms.
    """

    name: str
    universe: tuple[float, float]
    terms: Mapping[str, MembershipFunction] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError("variable.name", self.name, "must be a non-empty string")
        try:
            lo, hi = (float(v) for v in self.universe)
        except (TypeError, ValueError):
            raise ConfigError(f"{self.name}.universe", self.universe, "must be a pair (lo, hi)") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"{self.name}.universe", self.universe, "must be finite with lo < hi")
        object.__setattr__(self, "universe", (lo, hi))
        terms = dict(self.terms)
        if not 1 <= len(terms) <= MAX_TERMS:
            raise ConfigError(f"{self.name}.terms", list(terms), f"must have 1 to {MAX_TERMS} terms")
        for tname, mf in terms.items():
            if not isinstance(tname, str) or not tname:
                raise ConfigError(f"{self.name}.terms", tname, "term names must be non-empty strings")
            if not isinstance(mf, MembershipFunction):
                raise ConfigError(f"{self.name}.terms.{tname}", mf, "must be a membership function")
        object.__setattr__(self, "terms", _FrozenDict(terms))

    # -- access ---------------------------------------------------------------------------------------------
    @property
    def term_names(self) -> tuple[str, ...]:
        """Term names in index order."""
        return tuple(self.terms)

    def index(self, term: str, field: str = "term") -> int:
        """Index of term ``term``; raises ConfigError naming ``field`` if unknown.

        Parameters
        ----------
        term : str
            Term name.
        field : str
            Config field named in the error message.

        Returns
        -------
        int
            Position of the term in :attr:`term_names`.
        """
        try:
            return self.term_names.index(term)
        except ValueError:
            raise ConfigError(field, term, f"unknown term of {self.name!r} (terms: {list(self.term_names)})") from None

    def memberships(self, x: Any) -> np.ndarray:
        """Degrees of every term at ``x`` (clamped into the universe).

        Parameters
        ----------
        x : float or array_like, shape (...)
            Value(s) in the variable's units.

        Returns
        -------
        ndarray, shape (n_terms, ...)
        """
        xc = np.clip(np.asarray(x, dtype=np.float64), *self.universe)
        return np.stack([np.asarray(mf(xc), dtype=np.float64) for mf in self.terms.values()])

    # -- serialisation
    # ----------------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """``{"name", "universe": [lo, hi], "terms": [{"name", "type", "params"}, ...]}`` (JSON-able)."""
        return {
            "name": self.name,
            "universe": [self.universe[0], self.universe[1]],
            "terms": [{"name": n, **mf.to_dict()} for n, mf in self.terms.items()],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any], field: str = "variable") -> LinguisticVariable:
        """Inverse of :meth:`to_dict`.

        Parameters
        ----------
        d : dict
            ``{"name", "universe": [lo, hi], "terms": [{"name", "type", "params"}, ...]}``.
        field : str
            Config field named in error messages.

        Raises
        ------
        ConfigError
            If ``d`` is not a dict with keys ``name``, ``universe`` and ``terms``, or a term is malformed.
        """
        if not isinstance(d, dict) or "name" not in d or "universe" not in d or "terms" not in d:
            raise ConfigError(field, d, "must be a dict with keys name, universe, terms")
        terms: dict[str, MembershipFunction] = {}
        for k, t in enumerate(d["terms"]):
            if not isinstance(t, dict) or "name" not in t:
                raise ConfigError(f"{field}.terms[{k}]", t, "must be a dict with a name")
            terms[t["name"]] = mf_from_dict(t, field=f"{field}.terms.{t['name']}")
        return cls(name=d["name"], universe=tuple(d["universe"]), terms=terms)


class _FrozenDict(dict):
    """A read-only dict (keeps the variable hashable-free but immutable in practice)."""

    def _ro(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError("LinguisticVariable.terms is read-only")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _ro  # type: ignore[assignment]


def seven_terms(
    name: str,
    universe: tuple[float, float] = (-3.0, 3.0),
    centres: Sequence[float] | None = None,
    widths: Sequence[float] | None = None,
    names: Sequence[str] = SEVEN_TERM_NAMES,
) -> LinguisticVariable:
    """Seven-term variable NB..PB: Gaussians centred on the two edges, triangles inside (paper, Section 3.1).

    Defaults (the paper prints no parameters; these are the usual choice and are documented here):

    * centres evenly spaced over the universe, spacing ``h = (hi - lo) / 6``: for (-3, 3) the integers -3..3;
    * inner terms NM..PM: triangles with feet at the neighbouring centres, ``Triangle(c[k-1], c[k], c[k+1])``,
      so the inner terms form a partition of unity and neighbours cross at degree 0.5;
    * end terms NB, PB: Gaussians centred on the universe edges with ``sigma = h / (2 sqrt(2 ln 2)) ~= 0.4247 h``: full
      width at half maximum equal to one spacing, so NB and NM also cross at 0.5 at the midpoint (the same crossing as
      between triangles), and the Gaussian is smooth at the edge (the paper's reason for Gaussians there). At the
      neighbouring centre the end Gaussian is down to 1/16.

    Parameters
    ----------
    name : str
        Variable name.
    universe : tuple of float (lo, hi)
        Universe of discourse (normalised units by default).
    centres : sequence of 7 floats, optional
        Term centres (peaks), strictly increasing; default evenly spaced, ``centres[0] = lo``, ``centres[6] = hi``.
    widths : sequence of 7 floats, optional
        Per term: for the two end Gaussians their sigma; for the inner triangles the half-widths
        ``(left, right)`` are taken from the neighbouring centres unless a width is given, in which case the
        triangle is symmetric, ``Triangle(c - w, c, c + w)``. ``None`` entries keep the default.
    names : sequence of 7 str
        Term names, default NB, NM, NS, Z, PS, PM, PB.

    Returns
    -------
    LinguisticVariable
    """
    lo, hi = (float(v) for v in universe)
    if not lo < hi:
        raise ConfigError(f"{name}.universe", universe, "must have lo < hi")
    if len(names) != 7:
        raise ConfigError(f"{name}.names", list(names), "seven_terms needs exactly 7 names")
    c = np.linspace(lo, hi, 7) if centres is None else np.asarray(centres, dtype=np.float64)
    if c.shape != (7,) or not np.all(np.diff(c) > 0):
        raise ConfigError(f"{name}.centres", centres, "must be 7 strictly increasing values")
    w: list[float | None] = [None] * 7 if widths is None else list(widths)
    if len(w) != 7:
        raise ConfigError(f"{name}.widths", widths, "must have 7 entries (None keeps the default)")
    terms: dict[str, MembershipFunction] = {}
    for k in range(7):
        if k in (0, 6):
            h = c[1] - c[0] if k == 0 else c[6] - c[5]
            sigma = float(h * END_SIGMA_FACTOR) if w[k] is None else float(w[k])  # type: ignore[arg-type]
            terms[names[k]] = Gaussian(float(c[k]), sigma)
        elif w[k] is None:
            terms[names[k]] = Triangle(float(c[k - 1]), float(c[k]), float(c[k + 1]))
        else:
            wk = float(w[k])  # type: ignore[arg-type]
            terms[names[k]] = Triangle(float(c[k]) - wk, float(c[k]), float(c[k]) + wk)
    return LinguisticVariable(name=name, universe=(lo, hi), terms=terms)
