"""The variables of an FMU: one table per unit, from which the modelDescription.xml and the C glue are both made.

Every variable is a ``Real`` (FMI 2.0, section 2.2.7); its value reference is its index in the glue's one array of
reals, so the XML and the C cannot disagree about where a value lives. Units are named in FMI's plain form (``N.m``
for the export's ``N m``) and declared with their SI base-unit exponents (:data:`UNITS`).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["UNITS", "Variable", "fmi_unit", "numbered"]

#: FMI unit name -> (SI base-unit exponents {kg, m, s, rad}, factor to the base unit).
UNITS: dict[str, tuple[dict[str, int], float]] = {
    "m": ({"m": 1}, 1.0),
    "m/s": ({"m": 1, "s": -1}, 1.0),
    "rad": ({"rad": 1}, 1.0),
    "rad/s": ({"rad": 1, "s": -1}, 1.0),
    "N": ({"kg": 1, "m": 1, "s": -2}, 1.0),
    "N.m": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "N/s": ({"kg": 1, "m": 1, "s": -3}, 1.0),
    "N.m/s": ({"kg": 1, "m": 2, "s": -3}, 1.0),
    "N.m/rad": ({"kg": 1, "m": 2, "s": -2, "rad": -1}, 1.0),
    "N.s/m": ({"kg": 1, "s": -1}, 1.0),
    "N.s2/m2": ({"kg": 1, "m": -1}, 1.0),
    "N.m.s/rad": ({"kg": 1, "m": 2, "s": -1, "rad": -1}, 1.0),
    "N.m.s2/rad2": ({"kg": 1, "m": 2, "rad": -2}, 1.0),
    "kg": ({"kg": 1}, 1.0),
    "kg.m2": ({"kg": 1, "m": 2}, 1.0),
    "s": ({"s": 1}, 1.0),
    "rpm": ({"rad": 1, "s": -1}, 0.10471975511965977),  # 2 pi / 60
}

_ALIASES = {"N m": "N.m", "N m/s": "N.m/s", "N m/rad": "N.m/rad", "kg m^2": "kg.m2", "kg m2": "kg.m2",
            "N s/m": "N.s/m", "N s^2/m^2": "N.s2/m2", "N m s/rad": "N.m.s/rad", "N m s^2/rad^2": "N.m.s2/rad2",
            "rad/s": "rad/s", "1/s": None, "-": None, "": None}  # fmt: skip


def fmi_unit(unit: str) -> str | None:
    """The FMI unit name of a unit as the package writes it (``"N m"`` -> ``"N.m"``), or None (dimensionless).

    Parameters
    ----------
    unit : str
        A unit of the package's layouts or the export's fields.

    Returns
    -------
    str or None
        A key of :data:`UNITS`, or None when the unit is not one FMI needs declared (no ``unit`` attribute).
    """
    name = _ALIASES.get(unit, unit)
    return name if name in UNITS else None


@dataclass(frozen=True)
class Variable:
    """One scalar ``Real`` variable of an FMU.

    Attributes
    ----------
    name : str
        Name in the modelDescription.xml.
    causality : {"input", "output", "parameter"}
        FMI causality.
    variability : {"continuous", "discrete", "fixed"}
        FMI variability (``fixed`` for parameters: set before initialization only).
    start : float
        Start value (the value before the first step; a parameter's default).
    unit : str or None
        FMI unit name (:data:`UNITS`) or None.
    description : str
        What the variable is, with its sign convention.
    vr : int
        Value reference: the index of the value in the glue's array of reals.
    """

    name: str
    causality: str
    variability: str
    start: float
    unit: str | None
    description: str
    vr: int = -1

    @property
    def initial(self) -> str | None:
        """FMI ``initial`` attribute: ``exact`` for parameters and for outputs (their start is their value at t0)."""
        return "exact" if self.causality in ("parameter", "output") else None

    @property
    def writable(self) -> bool:
        """The master may set it (inputs always, parameters before the end of initialization)."""
        return self.causality in ("input", "parameter")


def numbered(variables: list[Variable]) -> tuple[Variable, ...]:
    """The variables with value references 0, 1, ... in order (the glue's array layout).

    Parameters
    ----------
    variables : list of Variable
        Without value references.

    Returns
    -------
    tuple of Variable
    """
    names = [v.name for v in variables]
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate FMU variable names in {names}")
    return tuple(Variable(**{**v.__dict__, "vr": i}) for i, v in enumerate(variables))
