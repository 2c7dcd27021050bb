"""Closed-loop characteristic polynomials of the single PID loops (surge, pitch, yaw) and their plants.

Polynomials are coefficient lists, highest power first, built in any numeric type: exact ``Fraction``
for the Routh tests, floats for the public results.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from typing import Any

import numpy as np

from auvtrack.control.stability._common import _check_channel, _check_tf, _finite, _gains3, _plant_raw
from auvtrack.model.params import VehicleParams

__all__ = ["loop_polynomial", "plant_coefficients"]


def _pmul(a: Sequence, b: Sequence) -> list:
    """Product of two polynomials (coefficient lists, highest power first), any numeric type."""
    out = [a[0] * 0] * (len(a) + len(b) - 1)
    for i, ai in enumerate(a):
        for j, bj in enumerate(b):
            out[i + j] = out[i + j] + ai * bj
    return out


def _padd(a: Sequence, b: Sequence) -> list:
    n = max(len(a), len(b))
    a = [a[0] * 0] * (n - len(a)) + list(a)
    b = [b[0] * 0] * (n - len(b)) + list(b)
    return [x + y for x, y in zip(a, b, strict=True)]


def plant_coefficients(channel: str, params: VehicleParams, *, speed: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of the linearised plant ``G(s)`` of one channel.

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw"}
    params : VehicleParams
    speed : float
        Surge operating speed U0 [m/s] (only the surge damping ``d11`` depends on it).

    Returns
    -------
    num, den : ndarray
        Polynomial coefficients, highest power first. surge ``[m11, d11]`` [kg, N s/m]; pitch
        ``[m55, d55, k]`` [kg m^2, N m s, N m]; yaw ``[m66, d66, 0]``.
    """
    _check_channel(channel)
    c = _plant_raw(channel, params, _finite("speed", speed))
    if channel == "surge":
        den = [c["m"], c["d"]]
    elif channel == "pitch":
        den = [c["m"], c["d"], c["k"]]
    else:
        den = [c["m"], c["d"], 0.0]
    return np.array([1.0]), np.array(den, dtype=float)


def _loop_poly_generic(channel: str, plant: dict[str, Any], kp, ki, kd, tf, one) -> list:
    """Closed-loop polynomial den_C den_G + num_C num_G with entries of the type of ``one``."""
    zero = one * 0
    m, d, k = plant["m"], plant["d"], plant["k"]
    if channel == "surge":
        den_g = [m, d]
    elif channel == "pitch":
        den_g = [m, d, k]
    else:
        den_g = [m, d, zero]
    num_g = [one]
    if tf == 0:
        num_c, den_c = [kd, kp, ki], [one, zero]
    else:
        # C = (Kp s (tf s + 1) + Ki (tf s + 1) + Kd s^2) / (s (tf s + 1))
        num_c, den_c = [tf * kp + kd, kp + ki * tf, ki], [tf, one, zero]
    return _padd(_pmul(den_c, den_g), _pmul(num_c, num_g))


def _exact_poly(channel, kp, ki, kd, params, speed, tf) -> list[Fraction]:
    raw = _plant_raw(channel, params, speed)
    fr = {key: Fraction(v) for key, v in raw.items()}
    return _loop_poly_generic(channel, fr, Fraction(kp), Fraction(ki), Fraction(kd), Fraction(tf), Fraction(1))


def _abs_poly(channel, kp, ki, kd, params, speed, tf) -> np.ndarray:
    """The same polynomial built from absolute values: coefficient i is the sum of |terms| (a scale)."""
    raw = {key: abs(v) for key, v in _plant_raw(channel, params, speed).items()}
    return np.array(_loop_poly_generic(channel, raw, abs(kp), abs(ki), abs(kd), abs(tf), 1.0), dtype=float)


def loop_polynomial(
    channel: str,
    kp: float,
    ki: float,
    kd: float,
    params: VehicleParams,
    *,
    speed: float = 0.0,
    tf: float = 0.0,
) -> np.ndarray:
    """Closed-loop characteristic polynomial of the PID loop ``feedback(C G, 1)`` of one channel.

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw"}
    kp, ki, kd : float
        PID gains (units of the channel: surge Kp [N s/m], Ki [N/m], Kd [kg]; pitch and yaw Kp [N m/rad],
        Ki [N m/(rad s)], Kd [N m s/rad]).
    params : VehicleParams
    speed : float
        Surge operating speed U0 [m/s] for the surge damping (default 0: rest, ``d11 = -X_u``).
    tf : float
        Derivative filter time constant [s]; 0 is the paper's ideal derivative.

    Returns
    -------
    ndarray
        Coefficients, highest power first (degree 2/3/3 for surge/pitch/yaw with ``tf = 0``, one more with a
        filter). Ideal-derivative forms (paper-notes section 5): surge ``(m+Kd) s^2 + (d+Kp) s + Ki``; pitch
        ``m s^3 + (d+Kd) s^2 + (k+Kp) s + Ki``; yaw ``m s^3 + (d+Kd) s^2 + Kp s + Ki``.
    """
    _check_channel(channel)
    kp, ki, kd = _gains3((kp, ki, kd), "gains")
    speed, tf = _finite("speed", speed), _check_tf(tf)
    return np.array([float(c) for c in _exact_poly(channel, kp, ki, kd, params, speed, tf)])
