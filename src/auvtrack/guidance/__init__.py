"""Guidance laws: pursuit (the paper's atan2)."""

from auvtrack.guidance.pursuit import pursuit_heading

__all__ = ["pursuit_heading"]
