"""Membership functions: small frozen, validated, vectorised classes.

Each class evaluates with numpy (``mf(x)`` for a scalar or an array of any shape, same shape back) and packs
itself for the compiled inference as ``[code, p1, p2, p3, p4]`` (see :mod:`auvtrack.fuzzy.compiled` for the
codes). The numpy formulas below are the same piecewise expressions as ``compiled.mf_value``; a test checks
that the two agree bit for bit on the breakpoints and on random points (the Gaussian to one ulp: numpy's
vectorised ``exp`` and libm's may round differently).

=================  =====================  ==============================================================
class              parameters             value
=================  =====================  ==============================================================
``Triangle``       a <= b <= c            0 outside (a, c), linear up to 1 at b, linear down to 0 at c
``Gaussian``       c, sigma > 0           exp(-(x - c)^2 / (2 sigma^2)) (paper, Section 2.3)
``Trapezoid``      a <= b <= c <= d       0 outside (a, d), 1 on [b, c], linear in between
``LeftShoulder``   a < b                  1 for x <= a, linear down to 0 at b
``RightShoulder``  a < b                  0 for x <= a, linear up to 1 at b
=================  =====================  ==============================================================

A degenerate triangle (a == b or b == c) is a vertical edge: the value at x == b is 1.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.fuzzy.compiled import (
    MF_GAUSSIAN,
    MF_LEFT_SHOULDER,
    MF_RIGHT_SHOULDER,
    MF_TRAPEZOID,
    MF_TRIANGLE,
)

__all__ = [
    "Gaussian",
    "LeftShoulder",
    "MembershipFunction",
    "RightShoulder",
    "Trapezoid",
    "Triangle",
    "mf_from_dict",
]


def _finite(owner: str, **values: float) -> None:
    for key, val in values.items():
        if not isinstance(val, (int, float, np.floating, np.integer)) or not math.isfinite(float(val)):
            raise ConfigError(f"{owner}.{key}", val, "must be a finite number")


def _ordered(owner: str, names: tuple[str, ...], values: tuple[float, ...], strict: bool = False) -> None:
    pairs = list(zip(names, values, strict=True))
    for (n0, v0), (n1, v1) in itertools.pairwise(pairs):
        if (v1 <= v0) if strict else (v1 < v0):
            op = "<" if strict else "<="
            raise ConfigError(f"{owner}.{n1}", v1, f"must satisfy {n0} {op} {n1} ({n0} = {v0!r})")


class MembershipFunction:
    """Base class of the membership functions (not instantiated directly).

    Subclasses are frozen dataclasses with float fields. Common interface:

    * ``mf(x)`` -> membership degree(s) in [0, 1], same shape as ``x`` (float64);
    * ``code`` (int) and ``params`` (tuple of 4 floats): the packing ``[code, *params]`` read by the compiled code;
    * ``peak`` (float): representative value (used by the height defuzzifier and for plots);
    * ``support`` (tuple lo, hi): the closed interval outside which the value is 0 (``-inf``/``inf`` if unbounded);
    * ``alpha_cut(t)`` -> (lo, hi): the interval where the value is ``>= t`` (0 < t <= 1), for coverage checks.
    """

    code: ClassVar[int]
    kind: ClassVar[str]

    def __call__(self, x: Any) -> np.ndarray | float:  # pragma: no cover - overridden
        raise NotImplementedError

    @property
    def params(self) -> tuple[float, float, float, float]:
        """The four packed parameters read by the compiled code (fields in order, zero-padded)."""
        vals = [float(getattr(self, f.name)) for f in fields(self)]  # type: ignore[arg-type]
        return tuple(vals + [0.0] * (4 - len(vals)))  # type: ignore[return-value]

    def packed(self) -> np.ndarray:
        """``[code, p1, p2, p3, p4]`` as a float64 array of shape (5,)."""
        return np.array([float(self.code), *self.params])

    def to_dict(self) -> dict[str, Any]:
        """``{"type": kind, "params": {name: value}}`` (JSON-able; inverse: :func:`mf_from_dict`)."""
        return {"type": self.kind, "params": {f.name: float(getattr(self, f.name)) for f in fields(self)}}  # type: ignore[arg-type]

    def breakpoints(self) -> tuple[float, ...]:
        """Abscissae where the function changes formula (feet, shoulders, peak)."""
        return tuple(float(getattr(self, f.name)) for f in fields(self))  # type: ignore[arg-type]


def _as_float_array(x: Any) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def _ret(x: Any, y: np.ndarray) -> np.ndarray | float:
    return float(y) if np.ndim(x) == 0 else y


@dataclass(frozen=True)
class Triangle(MembershipFunction):
    """Triangular membership function (paper, Section 2.3).

    Parameters
    ----------
    a, b, c : float
        Left foot, peak and right foot, in the units of the variable; ``a <= b <= c`` and ``a < c``.
    """

    a: float
    b: float
    c: float
    code: ClassVar[int] = MF_TRIANGLE
    kind: ClassVar[str] = "triangle"

    def __post_init__(self) -> None:
        _finite("triangle", a=self.a, b=self.b, c=self.c)
        _ordered("triangle", ("a", "b", "c"), (self.a, self.b, self.c))
        if not self.a < self.c:
            raise ConfigError("triangle.c", self.c, f"must be > a ({self.a!r}): zero-width triangle")

    def __call__(self, x: Any) -> np.ndarray | float:
        xa = _as_float_array(x)
        a, b, c = float(self.a), float(self.b), float(self.c)
        with np.errstate(divide="ignore", invalid="ignore"):
            up = (xa - a) / (b - a) if b > a else np.ones_like(xa)
            down = (c - xa) / (c - b) if c > b else np.ones_like(xa)
        y = np.where(xa <= b, up, down)
        outside = (xa <= a) | (xa >= c)
        y = np.where(outside, np.where(xa == b, 1.0, 0.0), y)
        return _ret(x, y)

    @property
    def peak(self) -> float:
        """Representative value (used by the height defuzzifier and for plots)."""
        return float(self.b)

    @property
    def support(self) -> tuple[float, float]:
        """Closed interval (lo, hi) outside which the membership is 0."""
        return float(self.a), float(self.c)

    def alpha_cut(self, t: float) -> tuple[float, float]:
        """Interval (lo, hi) where the membership is ``>= t`` (0 < t <= 1)."""
        return self.a + t * (self.b - self.a), self.c - t * (self.c - self.b)


@dataclass(frozen=True)
class Gaussian(MembershipFunction):
    """Gaussian membership function ``exp(-(x - c)^2 / (2 sigma^2))`` (paper, Section 2.3).

    Parameters
    ----------
    c : float
        Centre, in the units of the variable.
    sigma : float
        Width (standard deviation), ``> 0``, same units.
    """

    c: float
    sigma: float
    code: ClassVar[int] = MF_GAUSSIAN
    kind: ClassVar[str] = "gaussian"

    def __post_init__(self) -> None:
        _finite("gaussian", c=self.c, sigma=self.sigma)
        if not self.sigma > 0:
            raise ConfigError("gaussian.sigma", self.sigma, "must be > 0")

    def __call__(self, x: Any) -> np.ndarray | float:
        z = (_as_float_array(x) - float(self.c)) / float(self.sigma)
        return _ret(x, np.exp(-0.5 * z * z))

    @property
    def peak(self) -> float:
        """Representative value (used by the height defuzzifier and for plots)."""
        return float(self.c)

    @property
    def support(self) -> tuple[float, float]:
        """Closed interval (lo, hi) outside which the membership is 0."""
        return -math.inf, math.inf

    def breakpoints(self) -> tuple[float, ...]:
        """Abscissae where the function changes formula (the centre)."""
        return (float(self.c),)

    def alpha_cut(self, t: float) -> tuple[float, float]:
        """Interval (lo, hi) where the membership is ``>= t`` (0 < t <= 1)."""
        r = self.sigma * math.sqrt(-2.0 * math.log(t))
        return self.c - r, self.c + r


@dataclass(frozen=True)
class Trapezoid(MembershipFunction):
    """Trapezoidal membership function.

    Parameters
    ----------
    a, b, c, d : float
        Feet ``a``, ``d`` and shoulders ``b``, ``c`` (value 1 on [b, c]); ``a <= b <= c <= d``, ``a < d``.
    """

    a: float
    b: float
    c: float
    d: float
    code: ClassVar[int] = MF_TRAPEZOID
    kind: ClassVar[str] = "trapezoid"

    def __post_init__(self) -> None:
        _finite("trapezoid", a=self.a, b=self.b, c=self.c, d=self.d)
        _ordered("trapezoid", ("a", "b", "c", "d"), (self.a, self.b, self.c, self.d))
        if not self.a < self.d:
            raise ConfigError("trapezoid.d", self.d, f"must be > a ({self.a!r}): zero-width trapezoid")

    def __call__(self, x: Any) -> np.ndarray | float:
        xa = _as_float_array(x)
        a, b, c, d = (float(v) for v in (self.a, self.b, self.c, self.d))
        with np.errstate(divide="ignore", invalid="ignore"):
            up = (xa - a) / (b - a) if b > a else np.ones_like(xa)
            down = (d - xa) / (d - c) if d > c else np.ones_like(xa)
        y = np.where(xa < b, up, np.where(xa <= c, 1.0, down))
        y = np.where((xa < a) | (xa > d), 0.0, y)
        return _ret(x, y)

    @property
    def peak(self) -> float:
        """Representative value (used by the height defuzzifier and for plots)."""
        return 0.5 * (float(self.b) + float(self.c))

    @property
    def support(self) -> tuple[float, float]:
        """Closed interval (lo, hi) outside which the membership is 0."""
        return float(self.a), float(self.d)

    def alpha_cut(self, t: float) -> tuple[float, float]:
        """Interval (lo, hi) where the membership is ``>= t`` (0 < t <= 1)."""
        return self.a + t * (self.b - self.a), self.d - t * (self.d - self.c)


@dataclass(frozen=True)
class _Shoulder(MembershipFunction):
    """A ramp between ``a`` and ``b`` (``a < b``), flat at 1 beyond it on one side: the two shoulders below."""

    a: float
    b: float
    rising: ClassVar[bool]

    def __post_init__(self) -> None:
        _finite(self.kind, a=self.a, b=self.b)
        _ordered(self.kind, ("a", "b"), (self.a, self.b), strict=True)

    def __call__(self, x: Any) -> np.ndarray | float:
        xa = _as_float_array(x)
        a, b = float(self.a), float(self.b)
        # the same arithmetic as the compiled mf_value, so both give identical degrees
        ramp = (xa - a) if self.rising else (b - xa)
        return _ret(x, np.clip(ramp / (b - a), 0.0, 1.0))

    @property
    def peak(self) -> float:
        """Representative value (used by the height defuzzifier and for plots)."""
        return float(self.b if self.rising else self.a)

    @property
    def support(self) -> tuple[float, float]:
        """Closed interval (lo, hi) outside which the membership is 0."""
        return (float(self.a), math.inf) if self.rising else (-math.inf, float(self.b))

    def alpha_cut(self, t: float) -> tuple[float, float]:
        """Interval (lo, hi) where the membership is ``>= t`` (0 < t <= 1)."""
        if self.rising:
            return self.a + t * (self.b - self.a), math.inf
        return -math.inf, self.b - t * (self.b - self.a)


@dataclass(frozen=True)
class LeftShoulder(_Shoulder):
    """Left shoulder: 1 for ``x <= a``, linear down to 0 at ``b``.

    Parameters
    ----------
    a, b : float
        End of the plateau and foot, ``a < b``, in the units of the variable.
    """

    code: ClassVar[int] = MF_LEFT_SHOULDER
    kind: ClassVar[str] = "left_shoulder"
    rising: ClassVar[bool] = False


@dataclass(frozen=True)
class RightShoulder(_Shoulder):
    """Right shoulder: 0 for ``x <= a``, linear up to 1 at ``b``, 1 beyond.

    Parameters
    ----------
    a, b : float
        Foot and start of the plateau, ``a < b``, in the units of the variable.
    """

    code: ClassVar[int] = MF_RIGHT_SHOULDER
    kind: ClassVar[str] = "right_shoulder"
    rising: ClassVar[bool] = True


_KINDS: dict[str, type[MembershipFunction]] = {
    cls.kind: cls for cls in (Triangle, Gaussian, Trapezoid, LeftShoulder, RightShoulder)
}


def mf_from_dict(d: dict[str, Any], field: str = "mf") -> MembershipFunction:
    """Build a membership function from ``{"type": kind, "params": {...}}`` (the form of ``to_dict()``).

    Parameters
    ----------
    d : dict
        ``type`` is one of ``triangle``, ``gaussian``, ``trapezoid``, ``left_shoulder``, ``right_shoulder``.
    field : str
        Dotted name used in error messages.

    Raises
    ------
    ConfigError
        Unknown type, missing/extra parameters or invalid values.
    """
    kind = d.get("type") if isinstance(d, dict) else None
    if kind not in _KINDS:
        raise ConfigError(f"{field}.type", kind, f"must be one of {sorted(_KINDS)}")
    cls = _KINDS[kind]
    params = d.get("params", {})
    names = [f.name for f in fields(cls)]  # type: ignore[arg-type]
    if not isinstance(params, dict) or sorted(params) != sorted(names):
        raise ConfigError(f"{field}.params", params, f"a {kind} takes exactly the parameters {names}")
    try:
        return cls(**{k: params[k] for k in names})
    except ConfigError as exc:
        raise ConfigError(f"{field}.{exc.field}", exc.value, exc.reason) from None
