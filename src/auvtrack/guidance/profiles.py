"""Set-point profiles in time: the speed, depth, heading and pitch references of a scenario.

Profiles (speed [m/s], depth [m], heading and pitch [deg at this boundary]) are functions of time:

``constant``  value
``steps``     piecewise constant: ``values[i]`` from ``times[i]`` on (``times[0]`` must be 0)
``ramp``      piecewise linear through (times[i], values[i]), constant after the last point
``sinusoid``  mean + amplitude sin(2 pi t / period + phase)

An optional first-order ``prefilter`` [s] smooths a profile (exact discretisation at the sample rate). The
horizontal path is :class:`auvtrack.guidance.paths.Path`.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from auvtrack.config import Config
from auvtrack.errors import ConfigError


class Profile(Config):
    """A set-point profile in time (see module doc)."""

    kind: Literal["constant", "steps", "ramp", "sinusoid"] = "constant"
    value: float = 0.0
    times: list[float] = Field(default_factory=list, description="Break times [s] (steps, ramp).")
    values: list[float] = Field(default_factory=list, description="Values at the break times.")
    mean: float = 0.0
    amplitude: float = 0.0
    period: float = Field(1.0, gt=0, description="Sinusoid period [s].")
    phase_deg: float = 0.0
    prefilter: float = Field(0.0, ge=0, description="First-order smoothing time constant [s] (0: none).")

    @model_validator(mode="after")
    def _check(self) -> Profile:
        if self.kind in ("steps", "ramp"):
            if not self.times or len(self.times) != len(self.values):
                raise ConfigError("values", self.values, "times and values must be non-empty lists of the same length")
            if any(b <= a for a, b in zip(self.times, self.times[1:], strict=False)):
                raise ConfigError("times", self.times, "must increase strictly")
            if self.kind == "steps" and self.times[0] != 0.0:
                raise ConfigError("times", self.times, "steps: times[0] must be 0")
        return self

    def sample(self, t: np.ndarray, ts: float) -> np.ndarray:
        """Values of the profile at the sample times.

        Parameters
        ----------
        t : (n,) array
            Sample times [s], ``k * ts``.
        ts : float
            Sample time [s] (the prefilter's discretisation step).

        Returns
        -------
        (n,) array
            The profile in its own unit (degrees for heading and pitch).
        """
        if self.kind == "constant":
            y = np.full_like(t, self.value)
        elif self.kind == "steps":
            idx = np.searchsorted(np.asarray(self.times), t, side="right") - 1
            y = np.asarray(self.values)[np.clip(idx, 0, None)]
        elif self.kind == "ramp":
            y = np.interp(t, self.times, self.values)
        else:
            y = self.mean + self.amplitude * np.sin(2 * np.pi * t / self.period + math.radians(self.phase_deg))
        if self.prefilter > 0:
            # exact discretisation of 1/(T s + 1) for an input held over each sample: the sample k value
            # depends on the inputs up to k - 1
            a = math.exp(-ts / self.prefilter)
            out = np.empty_like(y)
            out[0] = y[0]
            for i in range(1, len(y)):
                out[i] = a * out[i - 1] + (1 - a) * y[i - 1]
            y = out
        return y.astype(float)
