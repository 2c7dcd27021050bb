"""Environmental disturbances: sinusoidal wave accelerations."""

from auvtrack.disturbance.waves import wave_accelerations

__all__ = ["wave_accelerations"]
