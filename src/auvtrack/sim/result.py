"""Labelled simulation results: named arrays with units, plus the config and version that made them."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack._version import __version__
from auvtrack.io import atomic_write
from auvtrack.model.dynamics import STATE_NAMES, STATE_UNITS
from auvtrack.sim.kernel import ACC, LOOP_NAMES, SIGNAL_NAMES, SIGNAL_UNITS

# the accumulator summary key that holds the RMSE of each scenario metric (Scenario.metric, the tracked error)
TRACKED_ERROR_KEY = {
    "speed": "rms_e_speed",
    "depth": "rms_e_depth",
    "heading": "rms_e_heading",
    "cross_track": "rms_cross_track",
    "position": "rms_position_error",
    "tracking_3d": "rms_tracking_3d",
}


def summarize_accumulators(acc: np.ndarray, ts: float, tracks_path: bool = True) -> dict[str, float]:
    """Metrics from the kernel's accumulators of one run (RMS errors, IAE, effort, saturation fractions).

    ``rms_lateral_error`` is y_ref(t) - y (to the moving reference point); ``rms_cross_track`` is y - f(x) (to the
    path) and ``rms_tracking_3d`` is the RMS of sqrt((y - f(x))^2 + (z_ref - z)^2), the tracked errors of
    :mod:`auvtrack.experiments`. ``tracks_path=False`` (no reference path) reports all position errors as NaN: they
    would be distances to the origin.

    Parameters
    ----------
    acc : ndarray, shape (N_ACC,)
        The kernel's accumulators of the run.
    ts : float
        Sample time [s].
    tracks_path : bool
        The run has a reference path (else position errors are NaN).

    Returns
    -------
    dict
        Metric name -> value: RMS errors and IAE in the loops' units (m/s, m, rad; IAE times s), efforts,
        saturation fractions [-], ``diverged`` (bool), ``simulated_time`` [s], and over the last quarter of the
        samples (``auvtrack.sim.kernel.LATE_FRACTION``; NaN if the run diverged before it) ``late_rms_e_heading``
        [rad], the RMS wrapped heading error, and ``late_rms_tracked_error`` [m], the RMS of
        sqrt((y - f(x))^2 + (z_ref - z)^2) (the depth error alone without a path): what
        :mod:`auvtrack.failures` judges.
    """
    n = max(acc[ACC.steps], 1.0)
    out: dict[str, float] = {}
    for i, loop in enumerate(LOOP_NAMES):
        out[f"rms_e_{loop}"] = float(np.sqrt(acc[ACC.sse + i] / n))
        out[f"iae_{loop}"] = float(acc[ACC.iae + i])
    for i, name in enumerate(("tau_u", "tau_q", "tau_r")):
        out[f"effort_{name}"] = float(acc[ACC.effort + i])
        out[f"saturated_{name}"] = float(acc[ACC.sat + i] / n)
        out[f"total_variation_{name}"] = float(acc[ACC.tv + i])
    nan = float("nan")
    out["rms_position_error"] = float(np.sqrt(acc[ACC.pos_sse] / n)) if tracks_path else nan
    out["max_position_error"] = float(acc[ACC.pos_max]) if tracks_path else nan
    out["rms_lateral_error"] = float(np.sqrt(acc[ACC.lat_sse] / n)) if tracks_path else nan
    out["rms_cross_track"] = float(np.sqrt(acc[ACC.xt_sse] / n)) if tracks_path else nan
    out["rms_tracking_3d"] = float(np.sqrt(acc[ACC.sse_3d] / n)) if tracks_path else nan
    out["diverged"] = bool(acc[ACC.diverged])
    out["simulated_time"] = float(acc[ACC.steps] * ts)
    # the end of the run (kernel.LATE_FRACTION of the samples), which auvtrack.failures judges; NaN if the run
    # stopped (diverged) before it
    n_late = acc[ACC.late_steps]
    out["late_rms_e_heading"] = float(np.sqrt(acc[ACC.late_sse_heading] / n_late)) if n_late > 0 else nan
    out["late_rms_tracked_error"] = float(np.sqrt(acc[ACC.late_sse_track] / n_late)) if n_late > 0 else nan
    return out


@dataclass(frozen=True)
class Result:
    """One closed-loop run.

    Attributes
    ----------
    label : str
        Name of the run (usually the controller).
    time : ndarray (n,)
        Sample times [s]; row k holds the state at ``time[k]`` and the inputs applied over the next sample.
    states : ndarray (n, n_states)
        The vehicle model's state, ``state_names`` in ``state_units`` (5-DOF model: ``STATE_NAMES``).
    signals : ndarray (n, N_SIG)
        Inputs, references, errors and scheduled gains: ``SIGNAL_NAMES`` in ``SIGNAL_UNITS``.
    summary : dict
        Metrics from the kernel's accumulators over the whole run (see :func:`summarize_accumulators`).
    config : dict
        The configuration that made the run (JSON-able).
    version : str
        auvtrack version.
    state_names, state_units : tuple of str
        Names and units of the state columns (the vehicle model's layout).
    signal_units : tuple of str
        Units of the signal columns (the inputs ``tau_u, tau_q, tau_r`` in the vehicle's own units: N and N m for
        the paper's vehicle, rpm and rad for the REMUS 100's propeller and fins).
    """

    label: str
    time: np.ndarray
    states: np.ndarray
    signals: np.ndarray
    summary: dict[str, Any]
    config: dict[str, Any] = field(default_factory=dict)
    version: str = __version__
    state_names: tuple[str, ...] = STATE_NAMES
    state_units: tuple[str, ...] = STATE_UNITS
    signal_units: tuple[str, ...] = SIGNAL_UNITS

    @property
    def names(self) -> tuple[str, ...]:
        """All column names: states then signals."""
        return (*self.state_names, *SIGNAL_NAMES)

    @property
    def units(self) -> dict[str, str]:
        """Unit of every column."""
        return dict(zip(self.names, (*self.state_units, *self.signal_units), strict=True))

    @property
    def diverged(self) -> bool:
        """True if the run left the physical bounds (the rest of the record is NaN)."""
        return bool(self.summary.get("diverged", False))

    def __getitem__(self, name: str) -> np.ndarray:
        """A column by name, e.g. ``result["psi"]`` or ``result["tau_u"]``; ``"t"`` is the time."""
        if name in ("t", "time"):
            return self.time
        if name in self.state_names:
            return self.states[:, self.state_names.index(name)]
        if name in SIGNAL_NAMES:
            return self.signals[:, SIGNAL_NAMES.index(name)]
        raise KeyError(f"unknown column {name!r}; columns: {', '.join(self.names)}")

    def to_pandas(self):
        """A DataFrame indexed by time [s], one column per name; units in ``df.attrs["units"]``."""
        import pandas as pd

        df = pd.DataFrame(np.hstack([self.states, self.signals]), columns=list(self.names))
        df.insert(0, "t", self.time)
        df.attrs["units"] = {"t": "s", **self.units}
        df.attrs["label"] = self.label
        df.attrs["version"] = self.version
        return df

    def _metadata(self) -> dict[str, str]:
        return {
            "label": self.label,
            "version": self.version,
            "units": json.dumps({"t": "s", **self.units}),
            "config": json.dumps(self.config, default=str),
        }

    def to_csv(self, path: str | Path) -> Path:
        """Write the time series as CSV (a ``# `` header line carries label, version and units)."""
        df = self.to_pandas()
        meta = self._metadata()

        def write(p: Path) -> None:
            with p.open("w") as fh:
                fh.write(f"# auvtrack {meta['version']} run {meta['label']}; units {meta['units']}\n")
                df.to_csv(fh, index=False)

        return atomic_write(path, write)

    def to_parquet(self, path: str | Path) -> Path:
        """Write the time series as Parquet with label, version, units and config in the schema metadata.

        Written straight from the arrays with pyarrow (no DataFrame on the way: 27 ms instead of 80 ms for a
        40,000-sample run): the columns of :meth:`to_pandas` in its order (``t``, the states, the signals), no
        index, NaN stored as null, and the ``auvtrack.label``, ``auvtrack.version``, ``auvtrack.units`` and
        ``auvtrack.config`` schema metadata; ``pandas.read_parquet`` gives back the frame of :meth:`to_pandas`
        (without ``attrs``). Columns are stored plainly, without dictionary encoding (float samples rarely
        repeat: trying a dictionary first cost most of the write time and made the file larger).

        Parameters
        ----------
        path : str or Path
            Destination file, written atomically.

        Returns
        -------
        Path
            ``path``.
        """
        import pyarrow as pa
        import pyarrow.parquet as pq

        # one transposed copy makes every column contiguous: pyarrow then wraps each row without copying it;
        # from_pandas=True stores NaN (the record after a divergence) as null, as the pandas path did
        columns = [self.time, *np.ascontiguousarray(self.states.T), *np.ascontiguousarray(self.signals.T)]
        meta = {f"auvtrack.{k}": v for k, v in self._metadata().items()}
        arrays = [pa.array(c, from_pandas=True) for c in columns]
        table = pa.Table.from_arrays(arrays, names=["t", *self.names], metadata=meta)
        return atomic_write(path, lambda p: pq.write_table(table, p, use_dictionary=False))
