"""Environmental disturbances: sinusoidal wave accelerations, and their configs."""

from auvtrack.disturbance.config import Disturbance
from auvtrack.disturbance.waves import Waves, wave_accelerations

__all__ = ["Disturbance", "Waves", "wave_accelerations"]
