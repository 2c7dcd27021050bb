"""Guidance: pursuit (the paper's atan2), reference paths and set-point profiles, and their configs."""

from auvtrack.guidance.config import Guidance
from auvtrack.guidance.paths import Path
from auvtrack.guidance.profiles import Profile
from auvtrack.guidance.pursuit import pursuit_heading

__all__ = ["Guidance", "Path", "Profile", "pursuit_heading"]
