"""The one error type a user's mistake raises.

A :class:`ConfigError` names the offending field and value. The CLI turns it into one line on stderr and
exit code 2; library code never calls ``sys.exit``.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable
from typing import Any


class ConfigError(ValueError):
    """A user's input (file, name, value) is invalid.

    Parameters
    ----------
    field : str
        Dotted path of the offending field, e.g. ``"vehicle.m"``.
    value : Any
        The value that was given (None: not shown).
    reason : str
        What is wrong with it, e.g. ``"must be > 0"``.
    whole : bool
        True when the problem is with a whole object (``field`` then names the object, not one of its fields).
    """

    def __init__(self, field: str, value: Any, reason: str, *, whole: bool = False):
        self.field = field
        self.value = value
        self.reason = reason
        self.whole = whole
        shown = repr(value)
        if len(shown) > 100:  # keep both ends: the tail of a path names the file
            shown = shown[:45] + "..." + shown[-52:]
        super().__init__(f"{field}: {reason} (got {shown})" if value is not None else f"{field}: {reason}")


def join_field(outer: str, inner: str) -> str:
    """The full dotted path of field ``inner`` of the object at ``outer``.

    A nested object that already names itself (``vehicle.z_g`` raised while validating ``vehicle``) is not
    prefixed twice.

    Parameters
    ----------
    outer : str
        Path of the enclosing object ("" at the top).
    inner : str
        Path the nested error gave.
    """
    if not outer or inner == outer or inner.startswith(outer + "."):
        return inner or outer
    return f"{outer}.{inner}"


def from_pydantic(exc: Exception, prefix: str = "", whole: str = "input") -> ConfigError:
    """Turn a pydantic ``ValidationError`` into a :class:`ConfigError` naming the first bad field.

    ``prefix`` is prepended to the field path; ``whole`` names the object when the problem is not with one field.

    Parameters
    ----------
    exc : pydantic.ValidationError
        The validation error.
    prefix : str
        Field path prepended to the error's location (e.g. ``"vehicle"``).
    whole : str
        Name of the object when the problem is not with one field.

    Returns
    -------
    ConfigError
        The error for the first problem; the count of further problems is appended to the reason.
    """
    errors = exc.errors()  # type: ignore[attr-defined]
    first = errors[0]
    loc = ".".join(str(p) for p in first.get("loc", ()))
    outer = ".".join(p for p in (prefix, loc) if p)
    inner = (first.get("ctx") or {}).get("error")
    if isinstance(inner, ConfigError):  # raised by a nested config or a validator that named its own field
        if inner.whole:
            return ConfigError(outer or inner.field, inner.value, inner.reason, whole=not outer)
        return ConfigError(join_field(outer, inner.field), inner.value, inner.reason)
    msg = first.get("msg", "invalid value").removeprefix("Value error, ")
    if first.get("type") == "extra_forbidden":
        msg = "unknown key"
    if first.get("type") == "missing":
        msg = "required value is missing"
    extra = f" ({len(errors) - 1} more problem(s))" if len(errors) > 1 else ""
    value = None if not loc or first.get("type") == "missing" else first.get("input")
    return ConfigError(outer or whole, value, msg + extra, whole=not outer)


def unknown_name(field: str, name: Any, known: Iterable[str], noun: str = "name") -> ConfigError:
    """The error for a name that is not one of ``known``: the close matches first (difflib), else the known ones.

    The one "did you mean" of the package: every unknown scenario, campaign, controller, experiment or preset is
    reported through it, so the suggestion and the wording are the same everywhere.

    Parameters
    ----------
    field : str
        The field or option that holds the name (``"--controller"``, ``"vehicle.preset"``).
    name : Any
        What the user wrote.
    known : iterable of str
        The valid names.
    noun : str
        What a name is, for the message (``"controller"``).

    Returns
    -------
    ConfigError
        To be raised by the caller.
    """
    known = sorted(known)
    close = difflib.get_close_matches(str(name), known, n=3, cutoff=0.6)
    if not close and isinstance(name, str):  # a case slip (REMUS100) is the commonest typo
        close = [k for k in known if k.lower() == name.lower()]
    families = [k for k in known if not re.search(r"_r\d+$", str(k))]  # tuning replicates F_r<k> of a family F
    if close:
        hint = f"did you mean {' or '.join(repr(c) for c in close)}?"
    elif len(known) <= 12:
        hint = f"known: {', '.join(known)}"
    elif len(families) <= 12:
        hint = f"known: {', '.join(families)}, <family>_r<k> (tuning replicates)"
    else:  # a long list on one line helps nobody: say where to look
        hint = f"{len(known)} are known (`auvtrack list` shows the shipped scenarios and campaigns)"
    return ConfigError(field, name, f"unknown {noun}; {hint}")
