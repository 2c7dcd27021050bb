"""auvtrack: trajectory-tracking control of underactuated autonomous underwater vehicles.

Public entry points: :func:`simulate`, :mod:`auvtrack.model`, :mod:`auvtrack.fuzzy`, :mod:`auvtrack.control`,
:mod:`auvtrack.metrics`, and the ``auvtrack`` command. Heavy modules load on first use so that
``import auvtrack`` and ``auvtrack --help`` stay fast.
"""

from __future__ import annotations

from typing import Any

from auvtrack._version import __version__

__all__ = ["Result", "__version__", "simulate", "simulate_all"]


def __getattr__(name: str) -> Any:
    if name in ("simulate", "simulate_all", "Result"):
        import importlib

        return getattr(importlib.import_module("auvtrack.api"), name)
    raise AttributeError(f"module 'auvtrack' has no attribute {name!r}")
