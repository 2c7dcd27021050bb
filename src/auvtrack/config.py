"""Base class of every validated, frozen configuration object.

Building one with a bad value raises :class:`auvtrack.errors.ConfigError` naming the field (not a raw pydantic
error), whether it is built from Python or from a scenario file.
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError

from auvtrack.errors import from_pydantic


class Config(BaseModel):
    """Frozen pydantic model: unknown keys and non-finite numbers are rejected; errors are ConfigError."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise from_pydantic(exc, whole=type(self).__name__.lower()) from None
