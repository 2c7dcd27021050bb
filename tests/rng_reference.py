"""An independent splitmix64 + Box-Muller on Python ints, the reference the kernel's generators are checked against.

Steele, Lea & Flood (2014) and Vigna's reference ``splitmix64.c``; Box-Muller's cosine branch on two 53-bit
uniforms, u1 in (0, 1] (so log(u1) is finite) and u2 in [0, 1). Used by tests/test_current.py (the current's
Gauss-Markov draws) and tests/test_navigation_sensors.py (the sensors' counter-based noise).
"""

from __future__ import annotations

import math

MASK64 = (1 << 64) - 1


def splitmix64_ref(state: int) -> tuple[int, int]:
    """One splitmix64 step: the state advances by the golden gamma, the output is its mix."""
    state = (state + 0x9E3779B97F4A7C15) & MASK64
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK64
    return state, z ^ (z >> 31)


def standard_normal_ref(state: int) -> tuple[int, float]:
    """One standard normal draw from two splitmix64 outputs: ``(new state, value)``."""
    state, a = splitmix64_ref(state)
    state, b = splitmix64_ref(state)
    u1 = ((a >> 11) + 1) / 2.0**53
    u2 = (b >> 11) / 2.0**53
    return state, math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
