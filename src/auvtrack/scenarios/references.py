"""Reference signals of a scenario: set-point profiles in time and horizontal paths.

Profiles (speed [m/s], depth [m], heading and pitch [deg at this boundary]) are functions of time:

``constant``  value
``steps``     piecewise constant: ``values[i]`` from ``times[i]`` on (``times[0]`` must be 0)
``ramp``      piecewise linear through (times[i], values[i]), constant after the last point
``sinusoid``  mean + amplitude sin(2 pi t / period + phase)

An optional first-order ``prefilter`` [s] smooths a profile (exact discretisation at the sample rate).

Paths give the reference point (x_r(t), y_r(t)) that pursuit guidance heads for: it moves along x at ``speed``
from ``x0`` (starting at ``start`` seconds) and its lateral position is y = f(x) (for x < x0, f(x) = f(x0) = y0):

``line``      y = y0
``sinusoid``  y = y0 + amplitude sin(2 pi (x - x0) / wavelength)
``pulse``     a square wave: y = y0 for the first half of every ``wavelength`` of x, y0 + amplitude for the second
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from auvtrack.config import Config
from auvtrack.errors import ConfigError
from auvtrack.guidance.paths import PATH_CODES, path_offsets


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
        """Values at the sample times ``t`` [s] (``ts`` is the sample time, for the prefilter)."""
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


class Path(Config):
    """A horizontal path y = f(x) with a reference point moving along x (see module doc)."""

    kind: Literal["line", "sinusoid", "pulse"] = "line"
    speed: float = Field(1.0, gt=0, description="Speed of the reference point along x [m/s].")
    x0: float = Field(0.0, description="x of the reference point at the start [m].")
    y0: float = Field(0.0, description="Lateral offset of the path [m].")
    start: float = Field(0.0, ge=0, description="Time the reference point starts moving [s].")
    amplitude: float = Field(0.0, description="Sinusoid amplitude or pulse height [m].")
    wavelength: float = Field(100.0, gt=0, description="Period of the path along x [m].")

    def y_of_x(self, x) -> np.ndarray:
        """Lateral position f(x) [m] of the path at x [m] (the kernel computes the same compiled function)."""
        return path_offsets(*self.pack(), x)

    def pack(self) -> tuple[int, float, float, float, float]:
        """``(kind code, x0, y0, amplitude, wavelength)`` as the kernel reads them."""
        return PATH_CODES[self.kind], self.x0, self.y0, self.amplitude, self.wavelength

    def point(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reference point (x_r, y_r) [m] at times t [s]."""
        x = self.x0 + self.speed * np.maximum(np.asarray(t, dtype=float) - self.start, 0.0)
        return x, self.y_of_x(x)
