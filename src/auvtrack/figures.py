"""Figure plumbing below the plots: long series decimated to pixel columns, figures written in worker processes.

Decimation. A run records tens of thousands of samples; a figure is about a thousand pixels wide. Drawing every
sample costs time in proportion to the data (path drawing, the legend's ``loc="best"`` search, layout bounding
boxes) and changes nothing a reader can see: within one pixel column a dense line covers the interval from its
minimum to its maximum. :func:`envelope_indices` keeps, for each column, the first, the last, the minimum and the
maximum sample (in order: the "M4" aggregation of Jugel et al., VLDB 2014), so the line drawn from the kept samples
covers the same pixels: peaks stay and the joins between columns are the original ones.

Writing. :class:`FigureWriter` writes figures built in this process (where the data, the compiled code and the
reference paths are) from a pool of worker processes: a figure is pickled (matplotlib supports it; the PNG of the
unpickled figure is byte for byte the same), a worker lays it out, renders and writes it atomically. Layout and
rendering are most of a figure's cost, so the figures of a command are written on every core while the command
goes on (the figures of ``auvtrack reproduce`` are drawn while it simulates the next experiment). Workers start
by ``forkserver`` where the platform has it (else ``spawn``): never by ``fork`` of a process that runs compiled
threads. With one figure, one usable core, or no pool that can start, figures are written here, one by one: the
files are the same either way.

This module is a leaf (numpy, matplotlib on first use, :mod:`auvtrack.io`): every layer that draws may use it.
"""

from __future__ import annotations

import os
import pickle
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack.io import atomic_write

__all__ = [
    "MIN_TEXT_KEY",
    "SAVE_DPI",
    "FigureWriter",
    "columns_of",
    "decimate_path",
    "decimate_series",
    "envelope_indices",
    "min_text_px",
    "save_figure",
    "usable_cpus",
]

SAVE_DPI = 110  # the resolution auvtrack saves its figures at [dots per inch]

MIN_TEXT_KEY = "auvtrack:min-text-px"  # PNG text chunk: pixel height of the figure's smallest text


def columns_of(fig, dpi: float = SAVE_DPI) -> int:
    """The pixel budget of a figure: its full width in pixels at ``dpi`` (an upper bound on any axes' width).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    dpi : float
        Resolution it is saved at [dots per inch].

    Returns
    -------
    int
        Number of pixel columns [-].
    """
    return max(1, int(np.ceil(fig.get_figwidth() * dpi)))


def envelope_indices(x: np.ndarray, ys: Sequence[np.ndarray], n_columns: int) -> np.ndarray:
    """Indices of the samples to keep: per column of ``x``, the first, last, minimum and maximum of every ``y``.

    The range of ``x`` is cut into ``n_columns`` equal columns. For each column and each series of ``ys``, the
    first and last sample of the column and (the first) sample of its minimum and of its maximum are kept; a
    column where some series is not finite (NaN after a divergence) keeps all its samples, except that a column
    where every sample is non-finite keeps its first (the line still breaks there). A series of at most
    ``4 * n_columns`` samples, or whose ``x`` is not finite and non-decreasing, is kept whole.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Abscissa, non-decreasing (time [s], or the sample index of a path).
    ys : sequence of ndarray, each shape (n,)
        Ordinates [any unit] whose extrema must stay.
    n_columns : int
        Number of pixel columns [-] over the range of ``x``.

    Returns
    -------
    ndarray of int, shape (k,)
        Sorted unique indices into ``x`` (all of ``arange(n)`` when nothing is dropped).
    """
    x = np.asarray(x)
    n = x.shape[0]
    ys = [np.asarray(y) for y in ys]
    if any(y.shape != (n,) for y in ys):
        raise ValueError(f"every series must have the shape of x {(n,)}, got {[y.shape for y in ys]}")
    n_columns = int(n_columns)
    if n_columns < 1:
        raise ValueError(f"n_columns must be >= 1, got {n_columns}")
    keep_all = np.arange(n)
    if n <= 4 * n_columns or not ys:
        return keep_all
    x0, x1 = x[0], x[-1]
    if not (np.isfinite(x0) and np.isfinite(x1) and x1 > x0) or np.any(np.diff(x) < 0):
        return keep_all
    edges = x0 + (x1 - x0) * np.arange(1, n_columns) / n_columns
    starts = np.unique(np.concatenate([[0], np.searchsorted(x, edges, side="left")]))
    starts = starts[starts < n]
    ends = np.append(starts[1:], n)  # column k is [starts[k], ends[k])
    column = np.repeat(np.arange(starts.size), ends - starts)
    kept = [starts, ends - 1]
    for y in ys:
        bad = ~np.isfinite(y)
        n_bad = np.add.reduceat(bad.astype(np.int64), starts)
        clean = n_bad == 0
        filled = np.where(bad, 0.0, y) if n_bad.any() else y  # the fill value is never compared: see `clean`
        for reduce in (np.minimum, np.maximum):
            extreme = reduce.reduceat(filled, starts)
            hit = np.flatnonzero((y == extreme[column]) & clean[column])
            # the first hit of each column: hits are sorted, so np.unique's first index per column is the first
            _, first = np.unique(column[hit], return_index=True)
            kept.append(hit[first])
        mixed = (n_bad > 0) & (n_bad < ends - starts)
        if mixed.any():
            kept.append(np.flatnonzero(mixed[column]))
    return np.unique(np.concatenate(kept))


def decimate_series(x: np.ndarray, y: np.ndarray, n_columns: int) -> tuple[np.ndarray, np.ndarray]:
    """A time series reduced to the first, last, minimum and maximum sample of each pixel column.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Time [s] (any non-decreasing abscissa).
    y : ndarray, shape (n,)
        Values [any unit].
    n_columns : int
        Pixel columns [-] over the range of ``x`` (:func:`columns_of`).

    Returns
    -------
    x, y : ndarray
        The kept samples, in order; the inputs themselves when nothing is dropped (at most ``4 * n_columns``
        samples).
    """
    keep = envelope_indices(x, [y], n_columns)
    if keep.size == np.shape(x)[0]:
        return x, y
    return np.asarray(x)[keep], np.asarray(y)[keep]


def decimate_path(coords: Sequence[np.ndarray], n_columns: int) -> list[np.ndarray]:
    """A sampled path (x-y or x-y-z) reduced by sample index, keeping each coordinate's extrema per column.

    The samples are cut into ``n_columns`` equal runs of consecutive samples; each run keeps its first and last
    sample and the samples of each coordinate's minimum and maximum. A path that crosses the figure once moves
    about a pixel per run, so the kept polyline draws the same pixels.

    Parameters
    ----------
    coords : sequence of ndarray, each shape (n,)
        The coordinates [m] of the path's samples.
    n_columns : int
        Pixel columns [-] (:func:`columns_of`).

    Returns
    -------
    list of ndarray
        The coordinates of the kept samples (the inputs themselves when nothing is dropped).
    """
    coords = [np.asarray(c) for c in coords]
    n = coords[0].shape[0]
    keep = envelope_indices(np.arange(n, dtype=float), coords, n_columns)
    if keep.size == n:
        return coords
    return [c[keep] for c in coords]


# ------------------------------------------------------------------ writing
def save_figure(fig, path: str | Path, dpi: float = SAVE_DPI) -> Path:
    """Write a figure atomically (:func:`auvtrack.io.atomic_write`), in the format of the path's suffix.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        Destination file (``.png``, ``.pdf``, ``.svg``, ...).
    dpi : float
        Resolution [dots per inch].

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    metadata = {MIN_TEXT_KEY: f"{min_text_px(fig, dpi):.2f}"} if fmt == "png" else None
    return atomic_write(path, lambda p: fig.savefig(p, format=fmt, dpi=dpi, metadata=metadata))


def min_text_px(fig, dpi: float = SAVE_DPI) -> float:
    """Height of the smallest text drawn in ``fig`` at ``dpi``: its font size [pt] times ``dpi / 72`` [px].

    The figure is laid out first (``draw_without_rendering``: tick labels exist only once the figure is drawn).
    Only visible, non-empty text counts; ``inf`` when there is none. The report (:mod:`auvtrack.report_html`)
    reads it from the PNG to never show the figure so small that this text is illegible.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    dpi : float
        Resolution it is saved at [dots per inch].

    Returns
    -------
    float
        Pixel height of the smallest font [px].
    """
    from matplotlib.text import Text

    fig.draw_without_rendering()
    sizes = [
        t.get_fontsize()
        for t in fig.findobj(Text)
        if t.get_visible() and t.get_text().strip() and (t.axes is None or t.axes.get_visible())
    ]
    return min(sizes) * dpi / 72.0 if sizes else float("inf")


# modules a worker needs to unpickle and write any figure of the package, imported once by the forkserver
_PRELOAD = ["auvtrack.figures", "matplotlib.figure", "matplotlib.backends.backend_agg", "mpl_toolkits.mplot3d"]


def _warm() -> None:
    """Worker start-up: import what writing a figure needs (already done when the forkserver preloaded it)."""
    import importlib

    for name in _PRELOAD:
        importlib.import_module(name)


class _Build:
    """A figure to build where it is written: ``build(*args, **kwargs)`` (a function importable by name)."""

    def __init__(self, build: Callable[..., Any], args: tuple, kwargs: dict) -> None:
        self.build, self.args, self.kwargs = build, args, kwargs

    def figure(self):
        """The figure (built now)."""
        return self.build(*self.args, **self.kwargs)


def _figure_of(job: Any):
    return job.figure() if isinstance(job, _Build) else job


def _write_pickled(payload: bytes, path: str, dpi: float) -> str:
    """Worker job: unpickle a figure (or build it) and write it to ``path``."""
    save_figure(_figure_of(pickle.loads(payload)), path, dpi)
    return path


def usable_cpus() -> int:
    """Number of CPUs this process may run on (its affinity mask where the platform has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _start_method() -> str:
    import multiprocessing as mp

    return "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"


class FigureWriter:
    """Write figures from a pool of worker processes (a process pool over figures), or here when there is no pool.

    Use as a context manager: :meth:`submit` each figure as soon as it is built; leaving the ``with`` block waits
    until every figure is written (and re-raises a worker's error). The pool starts in a background thread, so
    the caller goes on working while the workers import matplotlib. Figures that cannot be pickled, and every
    figure after the pool failed to start or broke (a worker killed), are written in this process instead; a
    figure whose worker died is written again here. Either way the files are the same. As with any
    multiprocessing, workers import the main module of the program: a script that makes a writer with workers
    must guard its entry point (``if __name__ == "__main__":``); the ``auvtrack`` command does.

    Parameters
    ----------
    workers : int, optional
        Worker processes; 0 writes every figure here, one by one. Default: the usable CPUs, at most
        ``expected``; 0 on a single CPU.
    expected : int, optional
        How many figures will be submitted, if known: one or none writes them here (a pool would cost more
        than it saves).
    dpi : float
        Resolution of the written figures [dots per inch].
    start_method : {"forkserver", "spawn"}, optional
        How workers start; default ``forkserver`` where the platform has it, else ``spawn`` (never ``fork``:
        the caller may run compiled threads).
    """

    def __init__(
        self,
        workers: int | None = None,
        *,
        expected: int | None = None,
        dpi: float = SAVE_DPI,
        start_method: str | None = None,
    ) -> None:
        if workers is None:
            cpus = usable_cpus()
            workers = 0 if cpus < 2 else min(cpus, expected if expected is not None else cpus)
        if expected is not None and expected <= 1:
            workers = 0
        self.dpi = dpi
        self.workers = max(int(workers), 0)
        self._jobs: list[tuple[Path, Any, bytes | None]] = []  # (path, future or None if written here, payload)
        self._pool: Any = None
        self._start_error: BaseException | None = None
        self._starter: threading.Thread | None = None
        if self.workers:
            self._starter = threading.Thread(
                target=self._start, args=(start_method or _start_method(),), name="auvtrack-figures", daemon=True
            )
            self._starter.start()

    def _start(self, method: str) -> None:
        """Create the pool and start every worker (runs in the starter thread)."""
        try:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            ctx = mp.get_context(method)
            if method == "forkserver":
                ctx.set_forkserver_preload(_PRELOAD)
            pool = ProcessPoolExecutor(self.workers, mp_context=ctx)
            for _ in range(self.workers):  # one job per worker: every worker starts now, not at the first figure
                pool.submit(_warm)
        except Exception as exc:  # no processes here (a sandbox, a daemonic process, no semaphores): write here
            self._start_error = exc
            return
        self._pool = pool

    def _ready_pool(self) -> Any:
        if self._starter is not None:
            self._starter.join()
            self._starter = None
        return self._pool

    @property
    def parallel(self) -> bool:
        """Whether figures go to worker processes (False once the pool failed to start or broke)."""
        return self._ready_pool() is not None

    def _abandon(self) -> None:
        """Stop using the pool: every later figure is written here."""
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=False, cancel_futures=True)

    def submit(self, fig, path: str | Path) -> None:
        """Write ``fig`` to ``path`` (atomically) in a worker, or here if there is no pool.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The figure; do not change it after submitting (a worker may already be drawing its copy).
        path : str or Path
            Destination file; its suffix gives the format.
        """
        self._submit(fig, Path(path))

    def submit_build(self, path: str | Path, build: Callable[..., Any], /, *args: Any, **kwargs: Any) -> None:
        """Build a figure with ``build(*args, **kwargs)`` in a worker and write it to ``path``.

        For figures that need none of this process's data: the building is off this process too. ``build``
        must be importable by name (a module-level function of a module that is not ``__main__``) and the
        arguments picklable; otherwise the figure is built and written here.

        Parameters
        ----------
        path : str or Path
            Destination file; its suffix gives the format.
        build : callable
            Returns a matplotlib Figure.
        *args, **kwargs
            Its arguments.
        """
        self._submit(_Build(build, args, kwargs), Path(path))

    def _submit(self, job: Any, path: Path) -> None:
        from concurrent.futures.process import BrokenProcessPool

        pool = self._ready_pool()
        if pool is not None and not (isinstance(job, _Build) and getattr(job.build, "__module__", "") == "__main__"):
            try:  # (a worker's __main__ is not ours: a builder defined there is called here)
                payload = pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL)
            except Exception:  # an artist (or a builder) that does not pickle: this figure is written here
                payload = None
            if payload is not None:
                try:
                    self._jobs.append((path, pool.submit(_write_pickled, payload, str(path), self.dpi), payload))
                    return
                except (BrokenProcessPool, RuntimeError):
                    self._abandon()
        save_figure(_figure_of(job), path, self.dpi)
        self._jobs.append((path, None, None))

    def wait(self) -> list[Path]:
        """Wait until every submitted figure is written; their paths, in the order submitted.

        Returns
        -------
        list of Path
            The written files. A worker's error (e.g. an unwritable directory) is re-raised here.
        """
        from concurrent.futures.process import BrokenProcessPool

        jobs, self._jobs = self._jobs, []
        for path, future, payload in jobs:
            if future is None:
                continue
            try:
                future.result()
            except BrokenProcessPool:  # its worker died: write the figure here
                self._abandon()
                save_figure(_figure_of(pickle.loads(payload)), path, self.dpi)
        return [path for path, _, _ in jobs]

    def close(self) -> None:
        """Shut the pool down (after :meth:`wait`; pending figures are cancelled)."""
        self._ready_pool()
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self) -> FigureWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                self.wait()
        finally:
            self.close()
