"""Time settings of a simulation (``[simulation]`` of a scenario): duration, sample time, RK4 substeps, recording."""

from __future__ import annotations

from pydantic import Field, model_validator

from auvtrack.config import Config
from auvtrack.errors import ConfigError


class Simulation(Config):
    """Time settings. Defaults: 20 Hz control, 2 RK4 substeps (h = 25 ms).

    The fastest closed-loop mode of the paper's loops is about 2 rad/s (DFFL omega_n), so h * |lambda| <= 0.05 and
    RK4's local error is negligible (see tests/test_integrator.py); 20 Hz is a common AUV autopilot rate.
    """

    duration: float = Field(100.0, gt=0, description="Simulated time [s].")
    sample_time: float = Field(0.05, gt=0, le=1.0, description="Controller sample time Ts [s].")
    substeps: int = Field(2, ge=1, le=100, description="RK4 steps per controller sample.")
    record_every: int = Field(1, ge=1, description="Record one sample in this many.")

    @model_validator(mode="after")
    def _one_sample(self) -> Simulation:
        if self.duration < self.sample_time:  # a run needs at least one controller sample
            raise ConfigError(
                "duration", self.duration, f"must be >= simulation.sample_time = {self.sample_time:g} s (one sample)"
            )
        return self

    @property
    def n_steps(self) -> int:
        """Number of controller samples."""
        return round(self.duration / self.sample_time)
