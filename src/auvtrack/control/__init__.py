"""Controllers and their stability certificates.

* :data:`LoopSpec` (:class:`OffSpec`, :class:`PIDSpec`, :class:`FAPIDSpec`, :class:`FLCSpec`, :class:`DFFLSpec`,
  told apart by ``type``) / :class:`Autopilot`: validated descriptions of the PID, FAPID (fuzzy adaptive PID), FLC
  and DFFL loops, each packing its own row for the compiled kernel (:mod:`auvtrack.control.laws`,
  :mod:`auvtrack.control.dffl`); :class:`GainBox` (alias ``GainBounds``): the one gain-box type;
* :mod:`auvtrack.control.stability`: exact Routh-Hurwitz tests, gain-box vertex checks, common Lyapunov
  functions, the paper's Theorem-1 set for comparison (loaded on first use: it imports cvxpy);
* :func:`certify_autopilot` / :func:`require_stable`: certificates of a whole autopilot; :mod:`auvtrack.control.gate`:
  the discrete-time gate on the simulated plant for every family;
* :class:`LoopController`: one loop's compiled law stepped by hand, ``init()`` / ``step(state, ...)``.
"""

from __future__ import annotations

from typing import Any

from auvtrack.control.gains import GainBox
from auvtrack.control.spec import (
    LOOPS,
    Autopilot,
    DFFLSpec,
    FAPIDSpec,
    FLCSpec,
    GainBounds,
    LoopSpec,
    OffSpec,
    PIDSpec,
)

__all__ = [
    "LOOPS",
    "Autopilot",
    "DFFLSpec",
    "FAPIDSpec",
    "FLCSpec",
    "GainBounds",
    "GainBox",
    "LoopController",
    "LoopSpec",
    "OffSpec",
    "PIDSpec",
    "certify_autopilot",
    "require_stable",
    "stability",
]


def __getattr__(name: str) -> Any:
    import importlib

    if name == "stability":
        return importlib.import_module("auvtrack.control.stability")
    if name == "LoopController":  # loads the fuzzy bank and numba: not on `import auvtrack.control`
        return importlib.import_module("auvtrack.control.stepper").LoopController
    if name in ("certify_autopilot", "require_stable"):
        return getattr(importlib.import_module("auvtrack.control.certification"), name)
    raise AttributeError(f"module 'auvtrack.control' has no attribute {name!r}")
