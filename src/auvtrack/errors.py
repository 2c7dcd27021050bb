"""The one error type a user's mistake raises.

A :class:`ConfigError` names the offending field and value. The CLI turns it into one line on stderr and
exit code 2; library code never calls ``sys.exit``.
"""

from __future__ import annotations

from typing import Any


class ConfigError(ValueError):
    """A user's input (file, name, value) is invalid.

    Parameters
    ----------
    field : str
        Dotted path of the offending field, e.g. ``"vehicle.m"``.
    value : Any
        The value that was given.
    reason : str
        What is wrong with it, e.g. ``"must be > 0"``.
    """

    def __init__(self, field: str, value: Any, reason: str):
        self.field = field
        self.value = value
        self.reason = reason
        shown = repr(value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        super().__init__(f"{field}: {reason} (got {shown})" if value is not None else f"{field}: {reason}")


def from_pydantic(exc: Exception, prefix: str = "") -> ConfigError:
    """Turn a pydantic ``ValidationError`` into a :class:`ConfigError` naming the first bad field."""
    errors = exc.errors()  # type: ignore[attr-defined]
    first = errors[0]
    loc = ".".join(str(p) for p in first.get("loc", ()))
    inner = (first.get("ctx") or {}).get("error")
    if isinstance(inner, ConfigError):  # raised by a nested config or validator that named its own field
        outer = ".".join(p for p in (prefix, loc) if p)
        last = outer.rsplit(".", 1)[-1]
        field = inner.field if (not outer or inner.field.startswith(f"{last}.")) else f"{outer}.{inner.field}"
        if outer and inner.field.startswith(f"{last}.") and outer != last:
            field = f"{outer.rsplit('.', 1)[0]}.{inner.field}"
        return ConfigError(field, inner.value, inner.reason)
    field = f"{prefix}.{loc}" if prefix and loc else (prefix or loc or "scenario")
    msg = first.get("msg", "invalid value")
    msg = msg.removeprefix("Value error, ")
    if first.get("type") == "extra_forbidden":
        msg = "unknown key"
    if first.get("type") == "missing":
        msg = "required value is missing"
    extra = f" ({len(errors) - 1} more problem(s))" if len(errors) > 1 else ""
    value = None if not loc or first.get("type") == "missing" else first.get("input")
    err = ConfigError(field, value, msg + extra)
    return err
