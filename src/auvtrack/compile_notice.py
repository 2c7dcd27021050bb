"""Say so when numba compiles, so a first run that compiles for minutes is not a silent one.

numba compiles a ``cache=True`` function once per machine and loads it from its cache afterwards. Its event API
fires ``"numba:compile"`` only when a dispatcher actually compiles (after the on-disk cache missed, see
``numba.core.dispatcher.Dispatcher.compile``), so a listener on that event tells a cold start from a warm one
without guessing from timings.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from numba.core import event

__all__ = ["MESSAGE", "announce_compilation", "print_notice"]

MESSAGE = "compiling the simulation kernel (first run only; cached afterwards)"


def print_notice() -> None:
    """Print :data:`MESSAGE` to standard error (the default callback of :func:`announce_compilation`)."""
    print(MESSAGE, file=sys.stderr, flush=True)


class _FirstCompile(event.Listener):
    """Calls ``callback`` at the start of the first compilation it hears, and never again."""

    def __init__(self, callback: Callable[[], None]):
        self.callback = callback
        self.fired = False

    def on_start(self, ev: event.Event) -> None:
        if not self.fired:
            # set first: the callback may itself trigger a compilation (or raise); it is still said once
            self.fired = True
            self.callback()

    def on_end(self, ev: event.Event) -> None:
        pass


@contextmanager
def announce_compilation(callback: Callable[[], None] = print_notice) -> Iterator[None]:
    """Call ``callback()`` once, at the first numba compilation inside the ``with`` block.

    A block that compiles nothing (every function already compiled in this process, or loaded from numba's
    on-disk cache) calls nothing. Nested functions compiled with the first one are part of the same compilation:
    the callback runs once per block however many functions compile.

    Parameters
    ----------
    callback : callable, optional
        Called with no arguments before the compilation starts (default :func:`print_notice`: :data:`MESSAGE`
        on standard error).

    Examples
    --------
    >>> from auvtrack.compile_notice import announce_compilation
    >>> with announce_compilation(lambda: print("compiling")):
    ...     pass  # nothing compiles here, so nothing is printed
    """
    listener = _FirstCompile(callback)
    with event.install_listener("numba:compile", listener):
        yield
