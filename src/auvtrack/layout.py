"""Named layouts of the compiled kernel's packed arrays: each block declared once, by field.

The compiled kernel works on flat float64 rows (controller parameters, vehicle parameters, actuators, ...). A
:func:`layout` declares such a row once, as a list of fields with a unit and a description, and gives back a
:class:`~typing.NamedTuple` *instance* whose attributes are the indices: ``CP.kp == 1``. Numba reads a global
named tuple of integers as a compile-time constant, so ``cp[CP.kp]`` inside ``njit`` code compiles to the same
constant offset as ``cp[1]`` (checked on the kernel's generated code: identical ``getelementptr`` offsets).

A field may span several entries (``("sse", 4, ...)``: the index is the first one); the layout's length is the
row length. Adding a field is one line here; :func:`pack` and :func:`unpack` build and read rows by name, and
:func:`c_enums` writes the same layout for the C reference in ``benchmarks/``.
"""

from __future__ import annotations

from collections import namedtuple
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np


class FieldDoc(NamedTuple):
    """One field of a layout: name, number of entries, unit and description."""

    name: str
    size: int
    unit: str
    doc: str


def layout(typename: str, fields: Sequence[tuple], doc: str = "") -> Any:
    """Declare a packed row: a named tuple instance mapping each field name to its (first) index.

    Parameters
    ----------
    typename : str
        Name of the generated named-tuple type (shown in reprs and numba types).
    fields : sequence of tuple
        ``(name, unit, doc)`` for a one-entry field or ``(name, size, unit, doc)`` for a span of ``size`` entries.
    doc : str
        What the row holds.

    Returns
    -------
    NamedTuple instance
        ``layout.name`` is the index of the field; ``len(layout)`` is the number of *fields*, and
        :func:`size` the row length. The type carries ``FIELDS`` (the :class:`FieldDoc` list) and ``SIZE``.
    """
    docs: list[FieldDoc] = []
    for f in fields:
        docs.append(FieldDoc(f[0], 1, f[1], f[2]) if len(f) == 3 else FieldDoc(f[0], int(f[1]), f[2], f[3]))
    names = [d.name for d in docs]
    if len(set(names)) != len(names):
        raise ValueError(f"{typename}: duplicate field names")
    starts = np.cumsum([0] + [d.size for d in docs[:-1]]).tolist()
    cls = namedtuple(typename, names)
    cls.FIELDS = tuple(docs)
    cls.SIZE = int(sum(d.size for d in docs))
    cls.__doc__ = doc or typename
    return cls(*[int(s) for s in starts])


def size(lay: Any) -> int:
    """Row length of a layout (the sum of its field sizes).

    Parameters
    ----------
    lay : layout
        A layout made by :func:`layout`.
    """
    return type(lay).SIZE


def fields(lay: Any) -> tuple[FieldDoc, ...]:
    """The declared fields of a layout, in order.

    Parameters
    ----------
    lay : layout
        A layout made by :func:`layout`.
    """
    return type(lay).FIELDS


def pack(lay: Any, values: Mapping[str, Any], default: float | None = 0.0) -> np.ndarray:
    """A float64 row of the layout with the named fields set.

    Parameters
    ----------
    lay : layout
        A layout made by :func:`layout`.
    values : mapping
        Field name -> value (a scalar, or a sequence of the field's size), in the field's unit.
    default : float or None
        Value of fields not given; ``None`` makes every field required.

    Returns
    -------
    ndarray, shape (size(lay),)
    """
    row = np.full(size(lay), np.nan if default is None else float(default))
    known = {f.name: f for f in fields(lay)}
    unknown = set(values) - set(known)
    if unknown:
        raise KeyError(f"{type(lay).__name__} has no field {sorted(unknown)[0]!r}")
    if default is None:
        missing = [n for n in known if n not in values]
        if missing:
            raise KeyError(f"{type(lay).__name__}: field {missing[0]!r} is required")
    for name, value in values.items():
        i, n = getattr(lay, name), known[name].size
        row[i : i + n] = value
    return row


def unpack(lay: Any, row: np.ndarray) -> dict[str, Any]:
    """The fields of a row by name (a float, or an array for a span).

    Parameters
    ----------
    lay : layout
        A layout made by :func:`layout`.
    row : ndarray, shape (size(lay),)
        A packed row.
    """
    out: dict[str, Any] = {}
    for f in fields(lay):
        i = getattr(lay, f.name)
        out[f.name] = float(row[i]) if f.size == 1 else np.array(row[i : i + f.size])
    return out


def entry_names(lay: Any) -> tuple[str, ...]:
    """One name per entry of the row (a span ``sse`` of 4 gives ``sse[0]`` ... ``sse[3]``).

    Parameters
    ----------
    lay : layout
        A layout made by :func:`layout`.
    """
    names: list[str] = []
    for f in fields(lay):
        names.extend([f.name] if f.size == 1 else [f"{f.name}[{k}]" for k in range(f.size)])
    return tuple(names)


def c_enums(lay: Any, prefix: str, count: str) -> str:
    """The layout as a C enum: ``PREFIX_FIELD = index`` for every field, and ``count`` = the row length.

    Parameters
    ----------
    lay : layout
        A layout made by :func:`layout`.
    prefix : str
        Prefix of the C names (``"C_"`` gives ``C_KP``).
    count : str
        Name of the row-length constant (``"N_CP"``).
    """
    items = [f"{prefix}{f.name.upper()} = {getattr(lay, f.name)}" for f in fields(lay)]
    return "enum { " + ", ".join([*items, f"{count} = {size(lay)}"]) + " };\n"
