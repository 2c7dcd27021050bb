"""How much the command line says: stdlib :mod:`logging` for the ``auvtrack`` loggers, and the progress bars.

Library modules log through ``logging.getLogger(__name__)`` (children of ``auvtrack``) and never configure
logging themselves, so a program that embeds auvtrack keeps its own handlers. The ``auvtrack`` command calls
:func:`configure` once from its ``-v`` / ``-q`` options: warnings by default, ``-v`` info (what runs, what is
written, when the kernel compiles), ``-vv`` debug, ``-q`` errors only and no progress bars.
"""

from __future__ import annotations

import logging
import sys

ROOT = "auvtrack"
_state = {"quiet": False}


class _StderrHandler(logging.StreamHandler):
    """A handler on whatever ``sys.stderr`` is when a record is emitted (a redirected stderr is followed)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value) -> None:  # StreamHandler.__init__ assigns it; the property always reads sys.stderr
        pass


def configure(verbose: int = 0, quiet: bool = False) -> int:
    """Set the level of the ``auvtrack`` loggers and whether progress bars are shown; returns the level.

    Parameters
    ----------
    verbose : int
        Number of ``-v``: 0 warnings, 1 info, 2 or more debug.
    quiet : bool
        Errors only, and no progress bars (wins over ``verbose``).
    """
    level = logging.ERROR if quiet else {0: logging.WARNING, 1: logging.INFO}.get(verbose, logging.DEBUG)
    logger = logging.getLogger(ROOT)
    logger.setLevel(level)
    if not any(isinstance(h, _StderrHandler) for h in logger.handlers):  # one, however often it is configured
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
        logger.addHandler(handler)
    logger.propagate = False
    _state["quiet"] = quiet
    return level


def quiet() -> bool:
    """Whether ``-q`` was given: progress bars are not drawn."""
    return _state["quiet"]
