"""Exact frozen-gain verdicts of the single PID loops: Routh array, Liénard–Chipart slacks, poles, margins."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from auvtrack.control.stability._common import _check_channel, _check_tf, _finite, _gains3
from auvtrack.control.stability.polynomial import _abs_poly, _exact_poly, loop_polynomial
from auvtrack.errors import ConfigError
from auvtrack.model.params import VehicleParams

__all__ = [
    "StabilityMargin",
    "closed_loop_poles",
    "pid_loop_is_stable",
    "routh_array",
    "routh_is_stable",
    "routh_slacks",
    "stability_margin",
]


def _routh_rows(coeffs: Sequence) -> tuple[list[list], bool]:
    """Routh rows in the arithmetic of ``coeffs``; the flag says whether a zero pivot stopped it."""
    a = list(coeffs)
    n = len(a) - 1
    rows = [a[0::2], a[1::2]]
    width = len(rows[0])
    rows[1] = rows[1] + [a[0] * 0] * (width - len(rows[1]))
    for _ in range(2, n + 1):
        prev2, prev = rows[-2], rows[-1]
        if prev[0] == 0:
            return rows, True
        new = []
        for j in range(width - 1):
            new.append((prev[0] * prev2[j + 1] - prev2[0] * prev[j + 1]) / prev[0])
        new.append(a[0] * 0)
        rows.append(new)
    return rows, False


def routh_array(coeffs: Sequence[float]) -> np.ndarray:
    """The Routh array of a polynomial (highest power first), as floats.

    Rows after a zero pivot cannot be formed and are filled with NaN.

    Parameters
    ----------
    coeffs : sequence of float, length n + 1

    Returns
    -------
    ndarray, shape (n + 1, ceil((n + 1) / 2))
    """
    fr = [Fraction(_finite("coeffs", c)) for c in coeffs]
    if len(fr) < 2:
        raise ConfigError("coeffs", coeffs, "polynomial must have degree >= 1")
    rows, _ = _routh_rows(fr)
    width = len(rows[0])
    out = np.full((len(fr), width), np.nan)
    for i, row in enumerate(rows):
        out[i] = [float(v) for v in row]
    return out


def routh_is_stable(coeffs: Sequence[float]) -> bool:
    """Strict Hurwitz test by the Routh array, in exact rational arithmetic on the given float coefficients.

    Stable iff the leading coefficient is > 0 and every first-column entry is > 0. A zero or negative entry
    anywhere in the first column (including the leading one) gives ``False``: a zero pivot means a root on the
    imaginary axis or in the right half plane (never strictly stable), a sign change means right-half-plane
    roots. Boundary cases are not stable.

    A negative leading coefficient is reported *not stable* on purpose. In these loops it is ``m11 + Kd <= 0``
    (surge with the ideal derivative): the loop is ill-posed (negative effective inertia), and with any
    derivative filter ``tf > 0`` the characteristic polynomial has a right-half-plane root near
    ``-(m11 + Kd) / (tf m11)``, so the ideal-derivative polynomial's roots are not the physical loop's.

    Parameters
    ----------
    coeffs : sequence of float
        Polynomial coefficients, highest power first, degree >= 1.
    """
    fr = [Fraction(_finite("coeffs", c)) for c in coeffs]
    if len(fr) < 2:
        raise ConfigError("coeffs", coeffs, "polynomial must have degree >= 1")
    if fr[0] <= 0:
        return False
    rows, stopped = _routh_rows(fr)
    if stopped:
        return False
    return all(row[0] > 0 for row in rows)


def _hurwitz_matrix(a: np.ndarray) -> np.ndarray:
    n = len(a) - 1
    h = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            idx = 2 * (j + 1) - (i + 1)
            if 0 <= idx <= n:
                h[i, j] = a[idx]
    return h


def _permanent(m: np.ndarray) -> float:
    n = m.shape[0]
    return float(sum(math.prod(m[i, p[i]] for i in range(n)) for p in itertools.permutations(range(n))))


def _slacks_from(a: np.ndarray, a_abs: np.ndarray) -> dict[str, float]:
    """Relative slacks of the Liénard–Chipart conditions: a_i > 0 and Delta_{n-1}, Delta_{n-3}, ... > 0."""
    n = len(a) - 1
    out: dict[str, float] = {}
    for i, (ai, si) in enumerate(zip(a, a_abs, strict=True)):
        out[f"a{i}"] = float(ai / si) if si > 0 else (0.0 if ai == 0 else math.copysign(1.0, ai))
    h = _hurwitz_matrix(a)
    for k in range(n - 1, 1, -2):
        sub = h[:k, :k]
        scale = _permanent(np.abs(sub))
        det = float(np.linalg.det(sub))
        out[f"Delta{k}"] = det / scale if scale > 0 else 0.0
    return out


def routh_slacks(
    channel: str,
    kp: float,
    ki: float,
    kd: float,
    params: VehicleParams,
    *,
    speed: float = 0.0,
    tf: float = 0.0,
) -> dict[str, float]:
    """Relative slack of each Liénard–Chipart condition of the loop (> 0 for all iff stable).

    The conditions are: every coefficient ``a_i > 0`` and the Hurwitz determinants ``Delta_{n-1}``,
    ``Delta_{n-3}``, ... > 0 (for the ideal-derivative yaw loop, ``Delta_2 = (d+Kd) Kp - m Ki``). A
    coefficient's slack is ``a_i / sum|terms of a_i|`` (e.g. ``(d+Kp) / (|d|+|Kp|)``); a determinant's slack
    is ``Delta / permanent(|H|)``. Both lie in [-1, 1] and do not depend on units.

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw"}
        The loop.
    kp, ki, kd : float
        PID gains (units of the channel: surge Kp [N s/m], Ki [N/m], Kd [kg]; pitch and yaw Kp [N m/rad],
        Ki [N m/(rad s)], Kd [N m s/rad]).
    params : VehicleParams
        The vehicle.
    speed : float
        Surge operating speed U0 [m/s] for the surge damping (default 0: rest, ``d11 = -X_u``).
    tf : float
        Derivative filter time constant [s]; 0 is the paper's ideal derivative.

    Returns
    -------
    dict
        ``{"a0": ..., "a1": ..., "Delta2": ...}``.
    """
    _check_channel(channel)
    kp, ki, kd = _gains3((kp, ki, kd), "gains")
    speed, tf = _finite("speed", speed), _check_tf(tf)
    a = np.array([float(c) for c in _exact_poly(channel, kp, ki, kd, params, speed, tf)])
    return _slacks_from(a, _abs_poly(channel, kp, ki, kd, params, speed, tf))


def pid_loop_is_stable(
    channel: str,
    kp: float,
    ki: float,
    kd: float,
    params: VehicleParams,
    *,
    speed: float = 0.0,
    tf: float = 0.0,
) -> bool:
    """Exact frozen-gain stability verdict of one PID loop (Routh–Hurwitz in rational arithmetic).

    Parameters are those of :func:`loop_polynomial`. Boundary cases (a pole on the imaginary axis) and
    ill-posed loops (``m11 + Kd <= 0`` in surge) are not stable.

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw"}
        The loop.
    kp, ki, kd : float
        PID gains (units of the channel: surge Kp [N s/m], Ki [N/m], Kd [kg]; pitch and yaw Kp [N m/rad],
        Ki [N m/(rad s)], Kd [N m s/rad]).
    params : VehicleParams
        The vehicle.
    speed : float
        Surge operating speed U0 [m/s] for the surge damping (default 0: rest, ``d11 = -X_u``).
    tf : float
        Derivative filter time constant [s]; 0 is the paper's ideal derivative.
    """
    _check_channel(channel)
    kp, ki, kd = _gains3((kp, ki, kd), "gains")
    speed, tf = _finite("speed", speed), _check_tf(tf)
    fr = _exact_poly(channel, kp, ki, kd, params, speed, tf)
    if fr[0] <= 0:
        return False
    rows, stopped = _routh_rows(fr)
    return (not stopped) and all(row[0] > 0 for row in rows)


def closed_loop_poles(
    channel: str,
    kp: float,
    ki: float,
    kd: float,
    params: VehicleParams,
    *,
    speed: float = 0.0,
    tf: float = 0.0,
) -> np.ndarray:
    """Closed-loop poles [1/s] of one PID loop: the roots of :func:`loop_polynomial` (complex ndarray).

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw"}
        The loop.
    kp, ki, kd : float
        PID gains (units of the channel: surge Kp [N s/m], Ki [N/m], Kd [kg]; pitch and yaw Kp [N m/rad],
        Ki [N m/(rad s)], Kd [N m s/rad]).
    params : VehicleParams
        The vehicle.
    speed : float
        Surge operating speed U0 [m/s] for the surge damping (default 0: rest, ``d11 = -X_u``).
    tf : float
        Derivative filter time constant [s]; 0 is the paper's ideal derivative.
    """
    return np.roots(loop_polynomial(channel, kp, ki, kd, params, speed=speed, tf=tf)).astype(complex)


@dataclass(frozen=True)
class StabilityMargin:
    """Margins of one frozen-gain loop.

    Attributes
    ----------
    stable : bool
        Exact verdict.
    decay_rate : float
        ``-max Re(poles)`` [1/s]; > 0 when stable (the slowest mode decays like ``exp(-decay_rate t)``).
    routh_slack : float
        Smallest relative slack of the Liénard–Chipart conditions (:func:`routh_slacks`), in [-1, 1].
    binding : str
        Name of the condition with the smallest slack.
    """

    stable: bool
    decay_rate: float
    routh_slack: float
    binding: str

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values."""
        return {
            "stable": bool(self.stable),
            "decay_rate": float(self.decay_rate),
            "routh_slack": float(self.routh_slack),
            "binding": self.binding,
        }


def stability_margin(
    channel: str,
    kp: float,
    ki: float,
    kd: float,
    params: VehicleParams,
    *,
    speed: float = 0.0,
    tf: float = 0.0,
) -> StabilityMargin:
    """Decay rate and Routh slack of one PID loop (parameters of :func:`loop_polynomial`).

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw"}
        The loop.
    kp, ki, kd : float
        PID gains (units of the channel: surge Kp [N s/m], Ki [N/m], Kd [kg]; pitch and yaw Kp [N m/rad],
        Ki [N m/(rad s)], Kd [N m s/rad]).
    params : VehicleParams
        The vehicle.
    speed : float
        Surge operating speed U0 [m/s] for the surge damping (default 0: rest, ``d11 = -X_u``).
    tf : float
        Derivative filter time constant [s]; 0 is the paper's ideal derivative.
    """
    poles = closed_loop_poles(channel, kp, ki, kd, params, speed=speed, tf=tf)
    slacks = routh_slacks(channel, kp, ki, kd, params, speed=speed, tf=tf)
    binding = min(slacks, key=slacks.__getitem__)
    return StabilityMargin(
        stable=pid_loop_is_stable(channel, kp, ki, kd, params, speed=speed, tf=tf),
        decay_rate=float(-np.max(poles.real)) if poles.size else math.nan,
        routh_slack=float(slacks[binding]),
        binding=binding,
    )
