"""Performance metrics of sampled signals: tracking error, step-response figures, control effort.

Conventions shared by every function here:

- A signal is sampled at times ``t`` [s], strictly increasing but not necessarily uniform. Between samples it
  is taken to be the piecewise-linear interpolant of its samples.
- Integrals use the trapezoidal rule on the samples (``iae`` and ``control_effort`` integrate the absolute
  value of the interpolant exactly, which the trapezoidal rule on ``|e|`` would not where ``e`` changes sign).
- Step-response figures (``tau63``, ``effective_time_constant``, ``overshoot``, ``settling_time``) are
  measured on the window ``[t_step, t_end]``; a window end that falls between samples is interpolated.
- Signal-wide metrics (``rmse``, ``ise``, ``iae``, ``control_effort``, ``control_rms``,
  ``saturation_fraction``) accept a batch of shape ``(..., n)`` and reduce the last axis; they return a
  ``float`` for a 1-D signal.
- A user's bad input (mismatched lengths, too few samples, NaN/inf, unknown option, non-physical value)
  raises :class:`auvtrack.errors.ConfigError` naming the offending parameter.

Units: every time-like result is in seconds; every other result is in the units of the signal (or is a
dimensionless fraction, as stated per function).

Modules (every public name is re-exported here, so ``auvtrack.metrics.rmse`` and
``from auvtrack.metrics import ...`` are the API):

* :mod:`~auvtrack.metrics.tracking`: RMSE and its sum-to-one shares, ISE, IAE, cross-track and position errors;
* :mod:`~auvtrack.metrics.effort`: control effort, control RMS and the saturated fraction of a run;
* :mod:`~auvtrack.metrics.steps`: the steps of a reference and the step-response figures;
* ``_common``: the input checks (raising :class:`~auvtrack.errors.ConfigError`) and the trapezoidal rule.
"""

from __future__ import annotations

from auvtrack.metrics.effort import control_effort, control_rms, saturation_fraction
from auvtrack.metrics.steps import (
    TAU63_LEVEL,
    Step,
    StepValues,
    effective_time_constant,
    overshoot,
    settling_time,
    step_metrics,
    step_segments,
    tau63,
    tau63_steps,
)
from auvtrack.metrics.tracking import cross_track_error, iae, ise, normalized_rmse, position_error, rmse

__all__ = [
    "TAU63_LEVEL",
    "Step",
    "StepValues",
    "control_effort",
    "control_rms",
    "cross_track_error",
    "effective_time_constant",
    "iae",
    "ise",
    "normalized_rmse",
    "overshoot",
    "position_error",
    "rmse",
    "saturation_fraction",
    "settling_time",
    "step_metrics",
    "step_segments",
    "tau63",
    "tau63_steps",
]
