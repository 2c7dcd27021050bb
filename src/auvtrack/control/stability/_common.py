"""Input checks and the plant coefficients that every module of the certificates shares.

``CHANNELS`` names the single loops; the private helpers validate channels, numbers, the filter time
constant and gain triples (raising :class:`~auvtrack.errors.ConfigError`), and ``_plant_raw`` gives the
linearised plant ``(m, d, k)`` of one channel, the one source of the polynomial and state-space models.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from auvtrack.errors import ConfigError
from auvtrack.model.params import VehicleParams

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
    inertia = params.inertia()
    if channel == "surge":
        return {"m": inertia["m11"], "d": -params.X_u - 2.0 * params.X_uu * abs(speed), "k": 0.0}
    if channel == "pitch":
        return {"m": inertia["m55"], "d": -params.M_q, "k": params.restoring}
    return {"m": inertia["m66"], "d": -params.N_r, "k": 0.0}
