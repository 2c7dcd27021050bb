"""The pieces every page is made of: escaping, JSON Pointers, formatted numbers tagged with where they came from.

Every fragment returned here is a :class:`markupsafe.Markup` (jinja2's safe-string type), so the templates, which
autoescape everything else, insert it as is and escape every plain string.
"""

from __future__ import annotations

import json
import math
from html import escape
from typing import Any

from markupsafe import Markup

__all__ = [
    "attr",
    "command_row",
    "format_value",
    "hash_span",
    "json_pointer",
    "json_text",
    "number",
    "resolve_pointer",
    "text",
]


def text(value: Any) -> Markup:
    """``value`` as HTML text (``&``, ``<``, ``>`` and quotes escaped).

    Parameters
    ----------
    value : object
        Anything; ``str(value)`` is escaped.

    Returns
    -------
    markupsafe.Markup
        Safe to place between tags.
    """
    return Markup(escape(str(value), quote=True))


def attr(name: str, value: Any) -> Markup:
    """One HTML attribute ``name="value"`` with the value escaped (quotes included).

    Parameters
    ----------
    name : str
        Attribute name (a fixed identifier, never user data).
    value : object
        Its value; ``str(value)`` is escaped.

    Returns
    -------
    markupsafe.Markup
        `` name="..."`` with a leading space.
    """
    return Markup(f' {name}="{escape(str(value), quote=True)}"')


def json_pointer(*keys: str | int) -> str:
    """The JSON Pointer (RFC 6901) of a value reached by ``keys`` from the document root.

    Parameters
    ----------
    *keys : str or int
        Object keys and array indices, outermost first.

    Returns
    -------
    str
        ``"/k1/k2/..."`` with ``~`` written ``~0`` and ``/`` written ``~1``.
    """
    return "".join("/" + str(k).replace("~", "~0").replace("/", "~1") for k in keys)


def resolve_pointer(document: Any, pointer: str) -> Any:
    """The value at JSON Pointer ``pointer`` of ``document`` (the inverse of :func:`json_pointer`).

    Parameters
    ----------
    document : dict or list
        A parsed JSON document.
    pointer : str
        ``""`` (the whole document) or ``"/k1/k2/..."``.

    Returns
    -------
    object
        The value there; ``KeyError`` / ``IndexError`` if there is none.
    """
    value = document
    if not pointer:
        return value
    for raw in pointer.split("/")[1:]:
        key = raw.replace("~1", "/").replace("~0", "~")
        value = value[int(key)] if isinstance(value, list) else value[key]
    return value


def format_value(value: Any, spec: str) -> str:
    """How the page writes ``value`` with format ``spec``: ``format(value, spec)``, "-" for None, "nan" for NaN.

    Parameters
    ----------
    value : float, int, str or None
        A value of a JSON summary.
    spec : str
        A format specification (``".4g"``, ``"+.3g"``, ``""`` for text).

    Returns
    -------
    str
        The text shown.
    """
    if value is None:
        return "-"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)  # "nan", "inf", "-inf": no sign or digits from the spec
    return format(value, spec)


def number(document: Any, *keys: str | int, fmt: str = ".4g") -> Markup:
    """A ``<span>`` showing the value at ``keys`` of ``document``, tagged with its JSON Pointer and format.

    Parameters
    ----------
    document : dict
        The JSON summary the page is built from.
    *keys : str or int
        Path of the value in ``document``.
    fmt : str
        Format specification of the shown text.

    Returns
    -------
    markupsafe.Markup
        ``<span class="v" data-json="..." data-fmt="...">text</span>``.
    """
    pointer = json_pointer(*keys)
    shown = format_value(resolve_pointer(document, pointer), fmt)
    return Markup(f'<span class="v"{attr("data-json", pointer)}{attr("data-fmt", fmt)}>{text(shown)}</span>')


def hash_span(fragment: Markup | str) -> Markup:
    """``fragment`` (escaped unless it is markup already) in a monospace span that wraps anywhere."""
    return Markup('<span class="hash">') + fragment + Markup("</span>")


def json_text(data: Any) -> str:
    """``data`` as indented JSON (for a ``<details>`` of the page; escaped by the template)."""
    return json.dumps(data, indent=2, sort_keys=False, default=str)


def command_row(command: str | None) -> list[tuple[str, Markup]]:
    """The provenance row of the command line (none without one)."""
    return [("command", Markup("<code>") + text(command) + Markup("</code>"))] if command else []
