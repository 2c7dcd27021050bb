"""Base class of every validated, frozen configuration object.

Building one with a bad value raises :class:`auvtrack.errors.ConfigError` naming the field (not a raw pydantic
error), whether it is built from Python or from a scenario file.

Types are strict where a careless file would otherwise be silently coerced: a boolean or a string is not a number
(``duration = true`` or ``duration = "5.0"`` is refused, ``duration = 5`` is fine), a float is not an integer
(``runs = 1e3``), and a number or a string is not a boolean. A value typed on the command line
(``--set key=value``) arrives as :class:`CliText` and is converted by the type of the field it lands in: read as
TOML for a number, boolean or array, kept as text for a string field (so ``--set name=abc``,
``--set paper_section=5.1`` and ``--set simulation.duration=5`` all do what they say).
"""

from __future__ import annotations

import tomllib
import types
from collections.abc import Mapping
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel, ConfigDict, ValidationError, model_validator

from auvtrack.errors import ConfigError, from_pydantic


class CliText(str):
    """A value typed on the command line: its text, converted by the type of the field it is assigned to.

    ``parsed`` is the text read as a TOML value (number, boolean, array, quoted string), or the text itself when it
    is not valid TOML.
    """

    def __new__(cls, text: str) -> CliText:
        self = super().__new__(cls, text)
        try:
            parsed = tomllib.loads(f"v = {text}")["v"]
        except (tomllib.TOMLDecodeError, RecursionError):
            parsed = str(text)
        self.parsed = parsed
        return self

    def __deepcopy__(self, memo: dict) -> CliText:  # immutable: copies of override data share it
        return self

    def __reduce__(self):
        return (CliText, (str(self),))


def plain(value: Any) -> Any:
    """``value`` with every :class:`CliText` in it replaced by its parsed value (for data that skips a Config)."""
    if isinstance(value, CliText):
        return value.parsed
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(plain(v) for v in value)
    return value


def _strip(ann: Any) -> Any:
    while get_origin(ann) is Annotated:
        ann = get_args(ann)[0]
    return ann


def _is_union(ann: Any) -> bool:
    return get_origin(ann) in (Union, types.UnionType)


def _accepts_str(ann: Any) -> bool:
    ann = _strip(ann)
    if ann is str or ann is Any:
        return True
    if get_origin(ann) is Literal:
        return any(isinstance(a, str) for a in get_args(ann))
    return _is_union(ann) and any(_accepts_str(a) for a in get_args(ann))


def _check(ann: Any, value: Any, field: str) -> Any:
    """``value`` for a field annotated ``ann``: command-line text converted, a bool/str given for a number refused."""
    ann = _strip(ann)
    if isinstance(value, CliText):
        value = str(value) if _accepts_str(ann) and not isinstance(value.parsed, str) else value.parsed
    if ann is Any or (isinstance(ann, type) and issubclass(ann, BaseModel)):
        return plain(value) if ann is Any else value  # a nested Config checks its own fields
    if _is_union(ann):
        members = [_strip(a) for a in get_args(ann) if a is not type(None)]
        if value is None:
            return value
        if len(members) == 1:
            return _check(members[0], value, field)
        return value if not all(m in (int, float) for m in members) else _check(float, value, field)
    if ann in (int, float):
        if isinstance(value, bool):
            raise ConfigError(field, value, "must be a number, not a boolean")
        if isinstance(value, str):
            raise ConfigError(field, value, "must be a number, not a string (write it without quotes)")
        if ann is int and isinstance(value, float):
            raise ConfigError(field, value, "must be an integer (write it without a decimal point)")
        return value
    if ann is bool:
        if isinstance(value, str | int | float) and not isinstance(value, bool):
            raise ConfigError(field, value, "must be true or false (a TOML boolean, without quotes)")
        return value
    origin, args = get_origin(ann), get_args(ann)
    if origin in (list, tuple, set, frozenset) and isinstance(value, list | tuple):
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(args) != len(value):
                return value  # pydantic reports the wrong length
            return [_check(a, v, f"{field}[{i}]") for i, (a, v) in enumerate(zip(args, value, strict=True))]
        elem = args[0] if args else Any
        return [_check(elem, v, f"{field}[{i}]") for i, v in enumerate(value)]
    if origin in (dict, Mapping) and isinstance(value, Mapping):
        elem = args[1] if len(args) == 2 else Any
        return {k: _check(elem, v, f"{field}.{k}") for k, v in value.items()}
    return plain(value)


class StrictTypes(BaseModel):
    """Pydantic model whose fields refuse wrong types (see the module doc).

    The base of every config, and of :class:`auvtrack.model.VehicleParams`.
    """

    @model_validator(mode="before")
    @classmethod
    def _strict_types(cls, data: Any) -> Any:
        if not isinstance(data, Mapping):
            return data
        fields = cls.model_fields
        return {k: _check(fields[k].annotation, v, k) if k in fields else plain(v) for k, v in data.items()}


class Config(StrictTypes):
    """Frozen pydantic model: unknown keys, non-finite numbers and wrong types are rejected; errors are ConfigError.

    See the module doc for what "wrong types" means (booleans and strings are not numbers) and how command-line
    text is converted.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise from_pydantic(exc, whole=type(self).__name__.lower()) from None
