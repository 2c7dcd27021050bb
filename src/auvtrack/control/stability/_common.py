"""Input checks and the plant coefficients that every module of the certificates shares.

``CHANNELS`` names the single loops; the private helpers validate channels, numbers, the filter time
constant and gain triples (raising :class:`~auvtrack.errors.ConfigError`), and ``_plant_raw`` gives the
linearised plant ``(m, d, k)`` of one channel, the one source of the polynomial and state-space models.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.model.paper5dof import STATE
from auvtrack.model.params import VehicleParams
from auvtrack.model.registry import PAPER_5DOF

__all__ = ["CHANNELS"]


CHANNELS = ("surge", "pitch", "yaw")
_ALL_CHANNELS = (*CHANNELS, "depth")


def _check_channel(channel: Any, allowed: Sequence[str] = CHANNELS) -> str:
    if channel not in allowed:
        raise ConfigError("channel", channel, f"must be one of {', '.join(allowed)}")
    return channel


def _finite(name: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, value, "must be a number") from None
    if not math.isfinite(v):
        raise ConfigError(name, value, "must be a finite number")
    return v


def _check_tf(tf: Any) -> float:
    v = _finite("tf", tf)
    if v < 0:
        raise ConfigError("tf", tf, "derivative filter time constant must be >= 0 [s]")
    return v


def _gains3(gains: Any, name: str) -> tuple[float, float, float]:
    try:
        kp, ki, kd = gains
    except (TypeError, ValueError):
        raise ConfigError(name, gains, "must be three gains (kp, ki, kd)") from None
    return _finite(f"{name}.kp", kp), _finite(f"{name}.ki", ki), _finite(f"{name}.kd", kd)


def _plant_raw(channel: str, params: VehicleParams, speed: float) -> dict[str, float]:
    """m, d, k of a channel at straight, level cruise at ``speed``, derived from the vehicle model's terms."""
    return dict(_channel_plant(channel, params, float(speed)))


@functools.lru_cache(maxsize=4096)
def _channel_plant(channel: str, params: VehicleParams, speed: float) -> tuple[tuple[str, float], ...]:
    # Cached: the certificates ask for the same plant at every vertex and grid point (85,000 times in the
    # stability tests), and the derivation by dual numbers costs ~0.2 ms each.
    state = np.zeros(PAPER_5DOF.n_states)
    state[STATE.u] = speed
    return tuple(PAPER_5DOF.channel_plant(params.pack(), state, {"surge": 0, "pitch": 1, "yaw": 2}[channel]).items())
