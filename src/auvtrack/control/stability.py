"""Sound stability certificates for the (fuzzy-scheduled) PID loops of the AUV.

The paper's Theorem 1 (Fan et al. 2025, Section 3.4) is unsound (paper-notes section 5): its set ``S`` drops
the inertia factor ``m`` from the Routh condition and is not convex, so "a convex combination of stable PIDs
is stable" fails, and frozen-time stability does not make a time-varying loop stable. This module
replaces it by

1. **exact frozen-gain tests** of the linearised loops: the closed-loop characteristic polynomial and a Routh
   array evaluated in exact rational arithmetic (:func:`loop_polynomial`, :func:`pid_loop_is_stable`);
2. **gain boxes**: the FAPID of :func:`auvtrack.control.laws.scheduled_gains` can only produce gains in the
   box ``K0 + dK_scale * [out_lo, out_hi]`` (intersected with its projection box); for the single loops with
   an ideal derivative the Routh conditions are multi-affine in ``(Kp, Ki, Kd)``, so the box is stable iff its
   8 vertices are (:func:`check_vertices`);
3. **arbitrarily fast scheduling**: a common quadratic Lyapunov function (CQLF) of the closed-loop state
   matrices at all vertices, found by an LMI feasibility problem and verified numerically
   (:func:`common_lyapunov`);
4. the **depth cascade** (outer depth PID around the closed inner pitch PID and the kinematics
   ``z' = -U0 theta``), for which no closed formula exists: eigenvalues of the assembled state matrix, a
   vertex-and-grid check labelled as numeric evidence, and the CQLF (which *is* a proof, see below).

Linearised loop models (SI units; ``e = reference - y``, the reference is 0 for a stability analysis)::

    surge  G(s) = 1 / (m11 s + d11),          d11 = -X_u - 2 X_u|u| |U0|     (input tau_u [N], output u [m/s])
    pitch  G(s) = 1 / (m55 s^2 + d55 s + k),  d55 = -M_q, k = GM_L B        (tau_q [N m] -> theta [rad])
    yaw    G(s) = 1 / (s (m66 s + d66)),      d66 = -N_r                    (tau_r [N m] -> psi [rad])
    PID    C(s) = Kp + Ki / s + Kd s          (tf = 0, the paper's ideal form)
           C(s) = Kp + Ki / s + Kd s / (tf s + 1)   (tf > 0, the kernel's first-order derivative filter)

The surge damping is the derivative of ``(a + b|u|) u`` at ``U0`` (as :func:`auvtrack.model.linearize`). At
cruise (``q = r = 0``) the pitch and yaw damping are the linear terms only; the cruise couplings of pitch with
heave (Munk moment) and of yaw with sway are *not* in the single-channel models; the depth cascade can include
heave (``heave=True``).

The controller state used for the Lyapunov analysis is the kernel's: the integrator holds ``I = int(Ki e dt)``
(not ``Ki int(e dt)``), so with time-varying gains the closed loop is ``x' = A(K(t)) x`` with ``A`` affine (or
multi-affine) in the gains. The certificates are for the continuous-time linearised model; the sampled
kernel, saturations and anti-windup are outside them.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.model.linearize import linearize
from auvtrack.model.params import VehicleParams

__all__ = [
    "CHANNELS",
    "CertificateReport",
    "ChannelCertificate",
    "GainBox",
    "LyapunovReport",
    "StabilityMargin",
    "VertexReport",
    "box_vertices",
    "certify",
    "check_vertices",
    "closed_loop_poles",
    "common_lyapunov",
    "depth_cascade_is_stable",
    "depth_cascade_matrix",
    "depth_cascade_poles",
    "loop_polynomial",
    "loop_state_matrix",
    "paper_theorem1_set",
    "pid_loop_is_stable",
    "plant_coefficients",
    "project_into_box",
    "reachable_box",
    "routh_array",
    "routh_is_stable",
    "routh_slacks",
    "stability_margin",
]

CHANNELS = ("surge", "pitch", "yaw")
_ALL_CHANNELS = (*CHANNELS, "depth")


# ----------------------------------------------------------------------------------------- input checks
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


# ----------------------------------------------------------------------------- polynomial helpers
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


def _plant_raw(channel: str, params: VehicleParams, speed: float) -> dict[str, float]:
    inertia = params.inertia()
    if channel == "surge":
        return {"m": inertia["m11"], "d": -params.X_u - 2.0 * params.X_uu * abs(speed), "k": 0.0}
    if channel == "pitch":
        return {"m": inertia["m55"], "d": -params.M_q, "k": params.restoring}
    return {"m": inertia["m66"], "d": -params.N_r, "k": 0.0}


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


# ------------------------------------------------------------------------------------------- Routh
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
    """Closed-loop poles [1/s] of one PID loop: the roots of :func:`loop_polynomial` (complex ndarray)."""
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
    """Decay rate and Routh slack of one PID loop (parameters of :func:`loop_polynomial`)."""
    poles = closed_loop_poles(channel, kp, ki, kd, params, speed=speed, tf=tf)
    slacks = routh_slacks(channel, kp, ki, kd, params, speed=speed, tf=tf)
    binding = min(slacks, key=slacks.__getitem__)
    return StabilityMargin(
        stable=pid_loop_is_stable(channel, kp, ki, kd, params, speed=speed, tf=tf),
        decay_rate=float(-np.max(poles.real)) if poles.size else math.nan,
        routh_slack=float(slacks[binding]),
        binding=binding,
    )


# ------------------------------------------------------------------------------- state-space loops
class _IllPosedError(Exception):
    """The ideal-derivative loop has no proper state-space form (``1 + Kd C B <= 0``)."""


def _plant_ss(channel: str, params: VehicleParams, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    c = _plant_raw(channel, params, speed)
    m, d, k = c["m"], c["d"], c["k"]
    if channel == "surge":  # state u
        return np.array([[-d / m]]), np.array([1.0 / m]), np.array([1.0])
    # states (angle, rate)
    a = np.array([[0.0, 1.0], [-k / m, -d / m]])
    return a, np.array([0.0, 1.0 / m]), np.array([1.0, 0.0])


def _pid_closed_loop(ap, bp, cp, kp, ki, kd, tf) -> np.ndarray:
    """State matrix of plant (ap, bp, cp) under ``u = Kp e + I + Kd e_rate``, ``I' = Ki e``, ``e = -cp x``.

    States: plant, integrator I, and (tf > 0) the filter state xf with ``xf' = (e - xf)/tf``,
    ``e_rate = (e - xf)/tf``.
    """
    n = ap.shape[0]
    nx = n + 1 + (1 if tf > 0 else 0)
    pad = np.zeros(nx)
    e = pad.copy()
    e[:n] = -cp
    ix = pad.copy()
    ix[n] = 1.0
    if tf > 0:
        xf = pad.copy()
        xf[n + 1] = 1.0
        rate = (e - xf) / tf
        u = kp * e + ix + kd * rate
    else:
        rate_x = pad.copy()
        rate_x[:n] = -cp @ ap
        rate_u = -float(cp @ bp)  # direct feed-through of u into e' (surge: -1/m11)
        den = 1.0 - kd * rate_u
        if not den > 0:
            raise _IllPosedError
        u = (kp * e + ix + kd * rate_x) / den
    a = np.zeros((nx, nx))
    a[:n, :n] = ap
    a[:n] += np.outer(bp, u)
    a[n] = ki * e
    if tf > 0:
        a[n + 1] = rate
    return a


def loop_state_matrix(
    channel: str,
    kp: float,
    ki: float,
    kd: float,
    params: VehicleParams,
    *,
    speed: float = 0.0,
    tf: float = 0.0,
) -> np.ndarray:
    """Closed-loop state matrix of one PID loop, in the kernel's controller realisation.

    States: surge ``(u, I)``; pitch ``(theta, q, I)``; yaw ``(psi, r, I)``; plus the derivative-filter state
    when ``tf > 0``. ``I`` is the integral of ``Ki e`` (as in the kernel), so the matrix is affine in the
    gains for pitch and yaw and for ``tf > 0``; for the ideal-derivative surge loop it is
    ``[[-(d+Kp) c, c], [-Ki, 0]]`` with ``c = 1/(m11 + Kd)``, multi-affine in ``(c, Kp, Ki)``.

    Its eigenvalues are the roots of :func:`loop_polynomial`.

    Raises
    ------
    ConfigError
        ``kd`` if the ideal-derivative surge loop is ill-posed (``m11 + Kd <= 0``).
    """
    _check_channel(channel)
    kp, ki, kd = _gains3((kp, ki, kd), "gains")
    speed, tf = _finite("speed", speed), _check_tf(tf)
    ap, bp, cp = _plant_ss(channel, params, speed)
    try:
        return _pid_closed_loop(ap, bp, cp, kp, ki, kd, tf)
    except _IllPosedError:
        raise ConfigError("kd", kd, "ideal-derivative surge loop is ill-posed: m11 + Kd must be > 0") from None


# ---------------------------------------------------------------------------------- depth cascade
def _longitudinal(params: VehicleParams, speed: float, heave: bool):
    """Plant from tau_q: (A, b, row selecting z, row selecting theta)."""
    inertia = params.inertia()
    if heave:
        a_full, b_full = linearize(params, speed=speed)
        idx = [2, 3, 7, 8]  # z, theta, w, q: decoupled from the other states at the cruise point
        a = a_full[np.ix_(idx, idx)]
        b = b_full[idx, 1]
        n = 4
    else:
        m55, d55, k = inertia["m55"], -params.M_q, params.restoring
        a = np.array([[0.0, -speed, 0.0], [0.0, 0.0, 1.0], [0.0, -k / m55, -d55 / m55]])
        b = np.array([0.0, 0.0, 1.0 / m55])
        n = 3
    cz = np.zeros(n)
    cz[0] = 1.0
    cth = np.zeros(n)
    cth[1] = 1.0
    return a, b, cz, cth


def depth_cascade_matrix(
    outer: Sequence[float],
    inner: Sequence[float],
    params: VehicleParams,
    *,
    speed: float,
    tf: float = 0.0,
    heave: bool = False,
    inner_derivative: str = "error",
) -> np.ndarray:
    """Closed-loop state matrix of the depth cascade, linearised at cruise speed ``speed``.

    Outer loop: ``e_z = z_ref - z`` [m] (z positive down), ``theta_ref = -(Kp e_z + I_o + Kd e_z')`` [rad]:
    the minus sign makes a deeper reference pitch the nose down, which dives (``z' = -U0 theta``). Inner
    loop: ``e_theta = theta_ref - theta``, ``tau_q = Kp e_theta + I_i + Kd e_theta'`` [N m] on the pitch plant
    ``m55 q' = -d55 q - k theta + tau_q``. Integrators hold ``int(Ki e dt)`` (the kernel's form).

    Included: pitch dynamics, restoring moment and the linearised depth kinematics ``z' = -U0 theta``.
    With ``heave=True`` the heave velocity ``w`` is added from :func:`auvtrack.model.linearize` at the cruise
    point: ``z' = -U0 theta + w``, ``m33 w' = m11 U0 q - d33 w`` and the Munk moment ``(m33 - m11) U0 w``
    in the pitch equation (at cruise these four states decouple exactly from surge, sway and yaw).
    Not included: stern-plane dynamics, saturations, the sampled implementation.

    Parameters
    ----------
    outer : (kp, ki, kd)
        Depth PID, Kp [rad/m], Ki [rad/(m s)], Kd [rad s/m].
    inner : (kp, ki, kd)
        Pitch PID, Kp [N m/rad], Ki [N m/(rad s)], Kd [N m s/rad].
    params : VehicleParams
    speed : float
        Cruise speed U0 [m/s]. At U0 = 0 depth is uncontrollable (a pole at 0: not stable).
    tf : float
        Derivative filter time constant [s] of both loops (0 = ideal derivatives).
    heave : bool
        Include the heave velocity (see above).
    inner_derivative : {"error", "measurement"}
        The inner derivative acts on ``e_theta`` (default) or on ``-theta`` (derivative on measurement, the
        kernel's ``dmeas`` option); this changes the zeros of the inner loop and hence the cascade poles.

    Returns
    -------
    ndarray, shape (n, n)
        States ``(z, theta, [w,] q, I_o, I_i)`` then, for ``tf > 0``, the outer and inner filter states.
    """
    kpo, kio, kdo = _gains3(outer, "outer")
    kpi, kii, kdi = _gains3(inner, "inner")
    speed, tf = _finite("speed", speed), _check_tf(tf)
    if inner_derivative not in ("error", "measurement"):
        raise ConfigError("inner_derivative", inner_derivative, "must be 'error' or 'measurement'")
    ap, bp, cz, cth = _longitudinal(params, speed, bool(heave))
    n = ap.shape[0]
    nx = n + 2 + (2 if tf > 0 else 0)

    def emb(row):
        out = np.zeros(nx)
        out[:n] = row
        return out

    def unit(i):
        out = np.zeros(nx)
        out[i] = 1.0
        return out

    io, ii = unit(n), unit(n + 1)
    # rows (linear functionals of the state); tau_q enters neither z' nor theta', so z'' and theta'
    # are state rows too
    ez, dez, ddez = emb(-cz), emb(-cz @ ap), emb(-cz @ ap @ ap)
    th, dth = emb(cth), emb(cth @ ap)
    dio = kio * ez
    if tf > 0:
        fo, fi = unit(n + 2), unit(n + 3)
        eco = (ez - fo) / tf
        deco = (dez - eco) / tf
    else:
        eco, deco = dez, ddez
    uo = -(kpo * ez + io + kdo * eco)
    duo = -(kpo * dez + dio + kdo * deco)
    eth, deth = uo - th, duo - dth
    if inner_derivative == "error":
        sig, dsig = eth, deth
    else:
        sig, dsig = -th, -dth
    if tf > 0:
        eci = (sig - fi) / tf
    else:
        eci = dsig
    tau = kpi * eth + ii + kdi * eci
    a = np.zeros((nx, nx))
    a[:n, :n] = ap
    a[:n] += np.outer(bp, tau)
    a[n] = dio
    a[n + 1] = kii * eth
    if tf > 0:
        a[n + 2] = eco
        a[n + 3] = eci
    return a


def depth_cascade_poles(
    outer: Sequence[float],
    inner: Sequence[float],
    params: VehicleParams,
    *,
    speed: float,
    tf: float = 0.0,
    heave: bool = False,
    inner_derivative: str = "error",
) -> np.ndarray:
    """Poles [1/s] of the depth cascade: eigenvalues of :func:`depth_cascade_matrix` (complex ndarray)."""
    a = depth_cascade_matrix(outer, inner, params, speed=speed, tf=tf, heave=heave, inner_derivative=inner_derivative)
    return np.linalg.eigvals(a).astype(complex)


def depth_cascade_is_stable(
    outer: Sequence[float],
    inner: Sequence[float],
    params: VehicleParams,
    *,
    speed: float,
    tf: float = 0.0,
    heave: bool = False,
    inner_derivative: str = "error",
) -> bool:
    """Frozen-gain stability of the depth cascade: all eigenvalues of its state matrix have Re < 0.

    Numerical (floating-point eigenvalues), not an exact test; see :func:`depth_cascade_matrix`.
    """
    poles = depth_cascade_poles(
        outer, inner, params, speed=speed, tf=tf, heave=heave, inner_derivative=inner_derivative
    )
    return bool(np.all(poles.real < 0))


# ------------------------------------------------------------------------------------------ boxes
def _interval(name: str, value: Any) -> tuple[float, float]:
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise ConfigError(name, value, "must be an interval (lo, hi)") from None
    lo, hi = _finite(name, lo), _finite(name, hi)
    if lo > hi:
        raise ConfigError(name, value, "lower bound must be <= upper bound")
    return lo, hi


@dataclass(frozen=True)
class GainBox:
    """An axis-aligned box of PID gains ``[kp_lo, kp_hi] x [ki_lo, ki_hi] x [kd_lo, kd_hi]``.

    Parameters
    ----------
    kp, ki, kd : (lo, hi)
        Intervals of each gain (units of the channel, see :func:`loop_polynomial`); ``lo <= hi``.
    """

    kp: tuple[float, float]
    ki: tuple[float, float]
    kd: tuple[float, float]

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            object.__setattr__(self, name, _interval(name, getattr(self, name)))

    @classmethod
    def point(cls, gains: Sequence[float]) -> GainBox:
        """The degenerate box of one fixed gain vector ``(kp, ki, kd)``."""
        kp, ki, kd = _gains3(gains, "gains")
        return cls(kp=(kp, kp), ki=(ki, ki), kd=(kd, kd))

    @property
    def lo(self) -> np.ndarray:
        """Lower corner ``[kp_lo, ki_lo, kd_lo]``."""
        return np.array([self.kp[0], self.ki[0], self.kd[0]])

    @property
    def hi(self) -> np.ndarray:
        """Upper corner ``[kp_hi, ki_hi, kd_hi]``."""
        return np.array([self.kp[1], self.ki[1], self.kd[1]])

    def contains(self, gains: Sequence[float]) -> bool:
        """Whether ``(kp, ki, kd)`` lies in the closed box."""
        g = np.asarray(gains, dtype=float)
        return bool(np.all(g >= self.lo) and np.all(g <= self.hi))

    def intersect(self, other: GainBox) -> GainBox:
        """Intersection with another box; ConfigError if it is empty."""
        lo, hi = np.maximum(self.lo, other.lo), np.minimum(self.hi, other.hi)
        if np.any(lo > hi):
            raise ConfigError("clamp", other.to_dict(), f"does not intersect the reachable box {self.to_dict()}")
        return GainBox(kp=(lo[0], hi[0]), ki=(lo[1], hi[1]), kd=(lo[2], hi[2]))

    def to_dict(self) -> dict[str, list[float]]:
        """``{"kp": [lo, hi], "ki": [...], "kd": [...]}`` with plain floats."""
        return {k: [float(v) for v in getattr(self, k)] for k in ("kp", "ki", "kd")}


def reachable_box(
    k0: Sequence[float],
    dk_scale: Sequence[float],
    out_range: Sequence[float],
    *,
    clamp: GainBox | None = None,
) -> GainBox:
    """The set of gains a FAPID loop can produce: ``K0 + dK_scale * [out_lo, out_hi]`` per gain.

    Parameters
    ----------
    k0 : (kp0, ki0, kd0)
        Base gains.
    dk_scale : (sp, si, sd)
        Output scaling of the fuzzy increments (any sign; 0 for a fixed gain).
    out_range : (lo, hi)
        Universe of the fuzzy outputs (the centroid always lies inside it).
    clamp : GainBox, optional
        The kernel's projection box ``[K_lo, K_hi]``; the result is intersected with it.
    """
    k = np.array(_gains3(k0, "k0"))
    s = np.array(_gains3(dk_scale, "dk_scale"))
    lo, hi = _interval("out_range", out_range)
    a, b = k + s * lo, k + s * hi
    box_lo, box_hi = np.minimum(a, b), np.maximum(a, b)
    box = GainBox(kp=(box_lo[0], box_hi[0]), ki=(box_lo[1], box_hi[1]), kd=(box_lo[2], box_hi[2]))
    return box.intersect(clamp) if clamp is not None else box


def _unique_rows(rows: np.ndarray) -> np.ndarray:
    seen, out = set(), []
    for r in rows:
        key = tuple(r.tolist())
        if key not in seen:
            seen.add(key)
            out.append(r)
    return np.array(out)


def box_vertices(box: GainBox) -> np.ndarray:
    """Distinct vertices of a gain box, shape (<= 8, 3), columns ``(kp, ki, kd)``."""
    return _unique_rows(np.array(list(itertools.product(box.kp, box.ki, box.kd)), dtype=float))


def project_into_box(gains: Any, box: GainBox) -> np.ndarray:
    """Project gains into the box (component-wise clamp, as the kernel does).

    Parameters
    ----------
    gains : array_like, shape (3,) or (N, 3)
        ``(kp, ki, kd)`` rows.

    Returns
    -------
    ndarray, same shape
    """
    return np.clip(np.asarray(gains, dtype=float), box.lo, box.hi)


def _as_box(value: Any, name: str) -> GainBox:
    if isinstance(value, GainBox):
        return value
    return GainBox.point(_gains3(value, name))


def _channel_vertices(channel: Any, box: Any, inner: Any) -> tuple[np.ndarray, GainBox | None]:
    """Validate (channel, box, inner) and return the gain vectors at every vertex, with the inner box.

    Single loops: the (V, 3) vertices of ``box``. Depth cascade: every pair of an outer and an inner vertex,
    (V_outer * V_inner, 6), outer gains first.
    """
    _check_channel(channel, _ALL_CHANNELS)
    if not isinstance(box, GainBox):
        raise ConfigError("box", box, "must be a GainBox")
    if channel != "depth":
        return box_vertices(box), None
    if inner is None:
        raise ConfigError("inner", inner, "the depth cascade needs the inner pitch loop gains")
    ibox = _as_box(inner, "inner")
    return np.array([np.r_[o, i] for o in box_vertices(box) for i in box_vertices(ibox)]), ibox


@dataclass(frozen=True)
class VertexReport:
    """Frozen-gain verdicts at the vertices of a gain box (and, where needed, on a grid).

    Attributes
    ----------
    channel : str
    vertices : ndarray, shape (V, 3) or (V, 6)
        Gain vectors checked (depth: outer then inner gains).
    stable : ndarray of bool, shape (V,)
    decay_rate : ndarray, shape (V,)
        ``-max Re(poles)`` [1/s] at each vertex.
    routh_slack : ndarray, shape (V,)
        Smallest relative Routh slack (single loops; NaN for the depth cascade).
    all_stable : bool
        Every vertex (and every grid point, if a grid was checked) is stable.
    exact : bool
        True when the vertex test is a proof for the whole box (single loop, ideal derivative: multi-affine
        Routh conditions); False when it is numeric evidence only.
    grid_points : int
        Number of grid points checked in addition (0 if none).
    grid_min_decay : float
        Smallest decay rate on the grid [1/s] (NaN if no grid).
    note : str
    """

    channel: str
    vertices: np.ndarray
    stable: np.ndarray
    decay_rate: np.ndarray
    routh_slack: np.ndarray
    all_stable: bool
    exact: bool
    grid_points: int = 0
    grid_min_decay: float = math.nan
    note: str = ""

    @property
    def min_decay_rate(self) -> float:
        """Smallest decay rate over the vertices (and the grid) [1/s]."""
        vals = [float(np.min(self.decay_rate))]
        if self.grid_points:
            vals.append(self.grid_min_decay)
        return min(vals)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values."""
        return {
            "channel": self.channel,
            "vertices": [[float(v) for v in row] for row in self.vertices],
            "stable": [bool(s) for s in self.stable],
            "decay_rate": [float(v) for v in self.decay_rate],
            "routh_slack": [None if math.isnan(v) else float(v) for v in self.routh_slack],
            "all_stable": bool(self.all_stable),
            "exact": bool(self.exact),
            "grid_points": int(self.grid_points),
            "grid_min_decay": None if math.isnan(self.grid_min_decay) else float(self.grid_min_decay),
            "min_decay_rate": float(self.min_decay_rate),
            "note": self.note,
        }


def _grid_axes(lo: np.ndarray, hi: np.ndarray, n: int) -> list[np.ndarray]:
    return [np.linspace(a, b, n) if b > a else np.array([a]) for a, b in zip(lo, hi, strict=True)]


def check_vertices(
    channel: str,
    box: GainBox,
    params: VehicleParams,
    *,
    speed: float = 0.0,
    tf: float = 0.0,
    inner: GainBox | Sequence[float] | None = None,
    heave: bool = False,
    inner_derivative: str = "error",
    grid: int | None = None,
) -> VertexReport:
    """Check every vertex of a gain box (frozen gains), and a grid where vertices are not a proof.

    **Why vertices suffice (single loops, ideal derivative ``tf = 0``).** The loop is stable iff every
    Liénard–Chipart condition is > 0, and each is multi-affine (affine in each gain separately) in
    ``(Kp, Ki, Kd)``:

    * surge: ``m11 + Kd``, ``d11 + Kp``, ``Ki`` (affine);
    * pitch: ``m55``, ``d55 + Kd``, ``k + Kp``, ``Ki`` (affine) and ``(d55 + Kd)(k + Kp) - m55 Ki``
      (bilinear);
    * yaw: ``m66``, ``d66 + Kd``, ``Kp``, ``Ki`` (affine) and ``(d66 + Kd) Kp - m66 Ki`` (bilinear).

    A multi-affine function on a box is the multilinear interpolation of its vertex values, a convex
    combination of them, so its minimum over the box is attained at a vertex: all vertices stable implies
    the whole box is stable (frozen gains). This does *not* say anything about time-varying gains (use
    :func:`common_lyapunov`).

    **When it is only evidence.** With a derivative filter (``tf > 0``) the conditions contain ``tf Kp^2``
    (e.g. surge ``Delta_2 = (m + tf(d + Kp) + Kd)(d + Kp + tf Ki) - tf m Ki``), so they are not
    multi-affine; and the depth cascade (degree 5+) has no multi-affine Routh conditions. There a dense
    grid (``grid`` points per non-degenerate axis, default 9 for 3 axes and 5 for 6 axes) is checked as well
    and ``exact`` is False.

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw", "depth"}
    box : GainBox
        The gain box (for "depth": the outer loop's box).
    params : VehicleParams
    speed : float
        Surge operating speed / cruise speed U0 of the depth cascade [m/s].
    tf : float
        Derivative filter time constant [s].
    inner : GainBox or (kp, ki, kd), optional
        Inner pitch loop of the depth cascade (required for "depth").
    heave, inner_derivative
        See :func:`depth_cascade_matrix`.
    grid : int, optional
        Grid points per axis (>= 2) for the non-exact cases; ``0`` disables the grid.
    """
    verts, ibox = _channel_vertices(channel, box, inner)
    if channel == "depth":

        def evaluate(g):
            p = depth_cascade_poles(
                g[:3], g[3:], params, speed=speed, tf=tf, heave=heave, inner_derivative=inner_derivative
            )
            return bool(np.all(p.real < 0)), float(-np.max(p.real)), math.nan

        lo, hi = np.r_[box.lo, ibox.lo], np.r_[box.hi, ibox.hi]
        exact = False
        note = "depth cascade: Routh conditions not multi-affine; vertices + grid are numeric evidence"
    else:

        def evaluate(g):
            m = stability_margin(channel, *g, params, speed=speed, tf=tf)
            return m.stable, m.decay_rate, m.routh_slack

        lo, hi = box.lo, box.hi
        exact = _check_tf(tf) == 0.0
        note = (
            "exact: multi-affine Routh conditions, vertices bound them"
            if exact
            else "tf > 0: Routh conditions not multi-affine; vertices + grid are numeric evidence"
        )
    res = [evaluate(g) for g in verts]
    stable = np.array([r[0] for r in res], dtype=bool)
    decay = np.array([r[1] for r in res])
    slack = np.array([r[2] for r in res])
    grid_points, grid_min = 0, math.nan
    all_ok = bool(np.all(stable))
    if not exact:
        n_axes = int(np.sum(hi > lo))
        n = grid if grid is not None else (9 if n_axes <= 3 else 5)
        if n and n_axes:
            if n < 2:
                raise ConfigError("grid", grid, "must be >= 2 points per axis (or 0 for none)")
            pts = np.array(list(itertools.product(*_grid_axes(lo, hi, n))))
            gres = [evaluate(g) for g in pts]
            grid_points = len(pts)
            grid_min = float(min(r[1] for r in gres))
            all_ok = all_ok and all(r[0] for r in gres)
    return VertexReport(channel, verts, stable, decay, slack, all_ok, exact, grid_points, grid_min, note)


# ----------------------------------------------------------------------------------------- Lyapunov
@dataclass(frozen=True)
class LyapunovReport:
    """Result of the common-quadratic-Lyapunov-function search.

    Attributes
    ----------
    status : str
        ``"certified"`` (P found and verified), ``"infeasible"`` (the solver proved no CQLF exists, up to its
        tolerance), ``"unverified"`` (the solver returned a P that failed the numeric check),
        ``"ill_posed"`` (a vertex loop has no state-space form: ``m11 + Kd <= 0``), ``"unstable_vertex"``
        (a vertex loop is unstable, so no Lyapunov function can exist),
        ``"solver_failure"``.
    certified : bool
        ``status == "certified"``.
    P : ndarray or None, shape (n, n)
        The Lyapunov matrix ``V(x) = x' P x`` in the states of :func:`loop_state_matrix` /
        :func:`depth_cascade_matrix`, normalised so that ``min eig(P) = 1``.
    n_vertices : int
    max_lyap_eig : float
        ``max_i max eig(A_i' P + P A_i)`` (< 0 for a certificate), P normalised as above.
    decay_rate_bound : float
        Guaranteed exponential decay rate of ``V`` [1/s]: ``V' <= -2 alpha V`` with
        ``alpha = min_i -max eig(P^-1/2 (A_i' P + P A_i) P^-1/2) / 2``, valid for any switching.
    condition : float
        ``max eig(P) / min eig(P)``.
    solver : str
        Solver that produced the answer.
    message : str
    """

    status: str
    certified: bool
    P: np.ndarray | None
    n_vertices: int
    max_lyap_eig: float = math.nan
    decay_rate_bound: float = math.nan
    condition: float = math.nan
    solver: str = ""
    message: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values (P as nested lists)."""

        def f(x):
            return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)

        return {
            "status": self.status,
            "certified": bool(self.certified),
            "P": None if self.P is None else [[float(v) for v in row] for row in self.P],
            "n_vertices": int(self.n_vertices),
            "max_lyap_eig": f(self.max_lyap_eig),
            "decay_rate_bound": f(self.decay_rate_bound),
            "condition": f(self.condition),
            "solver": self.solver,
            "message": self.message,
        }


def _verify_cqlf(mats: Sequence[np.ndarray], p: np.ndarray) -> tuple[bool, float, float, float]:
    p = 0.5 * (p + p.T)
    ev_p = np.linalg.eigvalsh(p)
    if not ev_p[0] > 0:
        return False, math.nan, math.nan, math.nan
    p = p / ev_p[0]
    ev_p = ev_p / ev_p[0]
    w, v = np.linalg.eigh(p)
    p_mhalf = v @ np.diag(w**-0.5) @ v.T
    worst, alpha = -math.inf, math.inf
    for a in mats:
        q = a.T @ p + p @ a
        worst = max(worst, float(np.max(np.linalg.eigvalsh(0.5 * (q + q.T)))))
        qn = p_mhalf @ q @ p_mhalf
        alpha = min(alpha, -float(np.max(np.linalg.eigvalsh(0.5 * (qn + qn.T)))) / 2.0)
    return worst < 0, worst, alpha, float(ev_p[-1])


def _solve_cqlf(mats: Sequence[np.ndarray], solver: str) -> LyapunovReport:
    import cvxpy as cp
    import scipy.linalg

    n = mats[0].shape[0]
    # A common diagonal similarity (balancing the mean matrix) keeps CQLF existence, conditions the LMI.
    _, (scale, _) = scipy.linalg.matrix_balance(np.mean(mats, axis=0), permute=False, separate=True)
    t = np.diag(scale)
    t_inv = np.diag(1.0 / scale)
    scaled = [t_inv @ a @ t for a in mats]
    # Homogeneous strict LMI  P > 0, A'P + PA < 0  <=>  I <= P <= c I, A'P + PA <= -I  (scale P up);
    # minimising c picks a well-conditioned P; this problem is feasible iff the strict one is.
    p_var = cp.Variable((n, n), symmetric=True)
    c = cp.Variable()
    eye = np.eye(n)
    cons = [p_var >> eye, p_var << c * eye]
    cons += [a.T @ p_var + p_var @ a << -eye for a in scaled]
    prob = cp.Problem(cp.Minimize(c), cons)
    order = [solver.upper()] + [s for s in ("CLARABEL", "SCS") if s != solver.upper()]
    last_msg = ""
    for name in order:
        if name not in cp.installed_solvers():
            last_msg += f"{name} not installed; "
            continue
        try:
            prob.solve(solver=name)
        except cp.error.SolverError as exc:
            last_msg += f"{name}: {exc}; "
            continue
        status = prob.status
        if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            return LyapunovReport(
                "infeasible",
                False,
                None,
                len(mats),
                solver=name,
                message=f"{name}: {status}; no CQLF at the vertices",
            )
        if status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and p_var.value is not None:
            p = t_inv.T @ p_var.value @ t_inv  # back to the original coordinates
            ok, worst, alpha, cond = _verify_cqlf(mats, p)
            p = 0.5 * (p + p.T)
            p = p / np.linalg.eigvalsh(p)[0] if np.linalg.eigvalsh(p)[0] > 0 else p
            if ok:
                return LyapunovReport(
                    "certified", True, p, len(mats), worst, alpha, cond, name, f"{name}: {status}; P verified"
                )
            last_msg += f"{name}: {status} but P failed verification (max eig {worst:.3g}); "
            continue
        last_msg += f"{name}: {status}; "
    status = "unverified" if "verification" in last_msg else "solver_failure"
    return LyapunovReport(status, False, None, len(mats), solver=order[-1], message=last_msg.strip())


def _vertex_matrices(
    channel: str, box: GainBox, params, speed, tf, inner, heave, inner_derivative
) -> tuple[list[np.ndarray], np.ndarray]:
    verts, _ = _channel_vertices(channel, box, inner)
    if channel == "depth":
        mats = [
            depth_cascade_matrix(
                g[:3], g[3:], params, speed=speed, tf=tf, heave=heave, inner_derivative=inner_derivative
            )
            for g in verts
        ]
        return mats, verts
    ap, bp, cp_ = _plant_ss(channel, params, _finite("speed", speed))
    mats = [_pid_closed_loop(ap, bp, cp_, *g, _check_tf(tf)) for g in verts]
    return mats, verts


def common_lyapunov(
    channel: str,
    box: GainBox,
    params: VehicleParams,
    *,
    speed: float = 0.0,
    tf: float = 0.0,
    inner: GainBox | Sequence[float] | None = None,
    heave: bool = False,
    inner_derivative: str = "error",
    solver: str = "CLARABEL",
) -> LyapunovReport:
    """Search a common quadratic Lyapunov function of the loop at all vertices of a gain box (LMI).

    Finds ``P = P' > 0`` with ``A_i' P + P A_i < 0`` at every vertex matrix ``A_i`` (cvxpy; Clarabel, then SCS
    as fall-back), then verifies the returned ``P`` with numpy eigenvalues before calling it a certificate.

    **Why the vertices cover the box, for arbitrarily fast scheduling.** The closed-loop state matrix is
    multi-affine in the gains (affine for pitch/yaw and for ``tf > 0``; in ``(1/(m11+Kd), Kp, Ki)`` for the
    ideal-derivative surge loop; in the six gains of the depth cascade, where each gain appears at most to the
    first power). Hence ``A(K)`` lies in the convex hull of the vertex matrices for every ``K`` in the box,
    and ``A(K)' P + P A(K) < 0`` there too: ``V = x' P x`` decreases along ``x' = A(K(t)) x`` for *any*
    measurable gain schedule inside the box. This is the certificate the paper's Theorem 1 does not give.

    Caveat (depth, ``tf = 0``): the ideal inner derivative differentiates ``theta_ref``, which contains the
    scheduled outer gains; the realised loop then has extra ``dK/dt`` terms that ``A(K)`` omits. With a
    derivative filter (``tf > 0``) the model is exact. For the single loops ``e = -y`` does not contain gains,
    so ``tf = 0`` is exact.

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw", "depth"}
    box : GainBox
        Gain box (for "depth": the outer loop's box; ``inner`` gives the inner loop's box or fixed gains).
    params : VehicleParams
    speed, tf, inner, heave, inner_derivative
        As in :func:`check_vertices`.
    solver : str
        First cvxpy solver to try ("CLARABEL" or "SCS").

    Returns
    -------
    LyapunovReport
    """
    if not isinstance(solver, str) or solver.upper() not in ("CLARABEL", "SCS"):
        raise ConfigError("solver", solver, "must be 'CLARABEL' or 'SCS'")
    try:
        mats, _ = _vertex_matrices(channel, box, params, speed, tf, inner, heave, inner_derivative)
    except _IllPosedError:
        return LyapunovReport("ill_posed", False, None, 0, message="a vertex has m11 + Kd <= 0 (ill-posed loop)")
    unstable = [i for i, a in enumerate(mats) if not np.all(np.linalg.eigvals(a).real < 0)]
    if unstable:
        return LyapunovReport(
            "unstable_vertex",
            False,
            None,
            len(mats),
            message=f"{len(unstable)} vertex loop(s) unstable: no Lyapunov function can exist",
        )
    return _solve_cqlf(mats, solver)


# --------------------------------------------------------------------------------- paper's Theorem 1
def paper_theorem1_set(kp: float, ki: float, kd: float, d: float) -> bool:
    """Membership of the paper's Theorem 1 set ``S = {Kp > 0, Ki > 0, Kd > -d, (d + Kd) Kp > Ki}``.

    Kept only for comparison: ``S`` drops the inertia ``m`` from the Routh condition (the yaw loop needs
    ``(d + Kd) Kp > m Ki``) and is not convex. Do not use it as a certificate.

    Parameters
    ----------
    kp, ki, kd : float
        PID gains.
    d : float
        Linear damping magnitude of the channel (e.g. ``-N_r`` [N m s/rad]).
    """
    return bool(kp > 0 and ki > 0 and kd > -d and (d + kd) * kp > ki)


# --------------------------------------------------------------------------------------- certify
@dataclass(frozen=True)
class ChannelCertificate:
    """Certificate of one channel (see :func:`certify`)."""

    channel: str
    box: GainBox
    inner_box: GainBox | None
    nominal: dict[str, Any]
    vertices: VertexReport
    lyapunov: LyapunovReport
    notes: tuple[str, ...] = ()

    @property
    def frozen_stable(self) -> bool:
        """Every reachable frozen gain vector is stable (exact, or numeric evidence: ``vertices.exact``)."""
        return bool(self.vertices.all_stable)

    @property
    def verdict(self) -> str:
        """One-word verdict: ``certified``, ``frozen-only``, ``evidence`` or ``UNSTABLE``."""
        if not self.frozen_stable:
            return "UNSTABLE"
        if self.lyapunov.certified:
            return "certified"
        return "frozen-only" if self.vertices.exact else "evidence"

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values."""
        return {
            "channel": self.channel,
            "verdict": self.verdict,
            "frozen_stable": self.frozen_stable,
            "box": self.box.to_dict(),
            "inner_box": None if self.inner_box is None else self.inner_box.to_dict(),
            "nominal": self.nominal,
            "vertices": self.vertices.to_dict(),
            "lyapunov": self.lyapunov.to_dict(),
            "notes": list(self.notes),
        }


@dataclass(frozen=True)
class CertificateReport:
    """Per-channel stability certificates of a controller configuration (see :func:`certify`)."""

    channels: dict[str, ChannelCertificate]
    speed: float
    surge_speed: float
    tf: float
    vehicle: str = ""
    notes: tuple[str, ...] = field(default=())

    @property
    def ok(self) -> bool:
        """Every channel is stable for every reachable frozen gain and has a verified CQLF."""
        return all(c.verdict == "certified" for c in self.channels.values())

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values (floats, bools, strings, lists, dicts)."""
        return {
            "vehicle": self.vehicle,
            "speed": float(self.speed),
            "surge_speed": float(self.surge_speed),
            "tf": float(self.tf),
            "ok": bool(self.ok),
            "channels": {k: v.to_dict() for k, v in self.channels.items()},
            "notes": list(self.notes),
        }

    def format_text(self) -> str:
        """A readable table, one row per channel, then the notes."""

        def fmt_box(b: GainBox) -> str:
            return " ".join(
                f"{k}[{lo:g},{hi:g}]" if lo != hi else f"{k}={lo:g}"
                for k, (lo, hi) in (("Kp", b.kp), ("Ki", b.ki), ("Kd", b.kd))
            )

        head = (
            f"{'channel':<8} {'verdict':<11} {'vertices':<14} {'min decay':>10} {'slack':>7} "
            f"{'CQLF':<12} {'alpha':>8}  box"
        )
        lines = [
            f"Stability certificate  vehicle: {self.vehicle}  U0 = {self.speed:g} m/s  "
            f"surge at {self.surge_speed:g} m/s  tf = {self.tf:g} s",
            head,
            "-" * len(head),
        ]
        for name, c in self.channels.items():
            v = c.vertices
            nv = f"{int(np.sum(v.stable))}/{len(v.stable)}" + (" exact" if v.exact else f" +{v.grid_points}g")
            slack = np.nanmin(v.routh_slack) if not np.all(np.isnan(v.routh_slack)) else math.nan
            alpha = c.lyapunov.decay_rate_bound
            box = fmt_box(c.box) + (f" | inner {fmt_box(c.inner_box)}" if c.inner_box is not None else "")
            lines.append(
                f"{name:<8} {c.verdict:<11} {nv:<14} {v.min_decay_rate:>10.4g} "
                f"{'-' if math.isnan(slack) else f'{slack:.3f}':>7} {c.lyapunov.status:<12} "
                f"{'-' if math.isnan(alpha) else f'{alpha:.3g}':>8}  {box}"
            )
        lines.append("")
        lines.append(
            "min decay: -max Re(pole) over vertices/grid [1/s]; slack: smallest relative Routh slack; "
            "alpha: decay rate guaranteed by the CQLF for any switching [1/s]"
        )
        for name, c in self.channels.items():
            lines.extend(f"  {name}: {n}" for n in c.notes)
        lines.extend(f"  {n}" for n in self.notes)
        return "\n".join(lines)


_LOOP_KEYS = {"k0", "gains", "dk_scale", "out_range", "clamp", "box"}


def _box_from_desc(desc: Any, name: str) -> GainBox:
    """A gain box from a GainBox, fixed gains (kp, ki, kd) or a dict (k0/dk_scale/out_range/...)."""
    if isinstance(desc, GainBox):
        return desc
    if not isinstance(desc, Mapping):
        return GainBox.point(_gains3(desc, name))
    unknown = set(desc) - _LOOP_KEYS
    if unknown:
        raise ConfigError(f"{name}.{sorted(unknown)[0]}", desc[sorted(unknown)[0]], "unknown key")
    clamp = desc.get("clamp")
    if clamp is not None and not isinstance(clamp, GainBox):
        if not isinstance(clamp, Mapping):
            raise ConfigError(f"{name}.clamp", clamp, "must be a mapping {kp: [lo, hi], ki: ..., kd: ...}")
        clamp = GainBox(**{k: clamp[k] for k in ("kp", "ki", "kd")})
    if "box" in desc:
        b = desc["box"]
        box = b if isinstance(b, GainBox) else GainBox(**{k: b[k] for k in ("kp", "ki", "kd")})
        return box.intersect(clamp) if clamp is not None else box
    if "k0" in desc and "gains" in desc:
        raise ConfigError(f"{name}.gains", desc["gains"], "give either k0 or gains, not both")
    k0 = desc.get("k0", desc.get("gains"))
    if k0 is None:
        raise ConfigError(f"{name}.k0", None, "required value is missing")
    dk = desc.get("dk_scale", (0.0, 0.0, 0.0))
    if any(float(s) != 0 for s in dk) and "out_range" not in desc:
        raise ConfigError(f"{name}.out_range", None, "required when dk_scale is not zero")
    out_range = desc.get("out_range", (0.0, 0.0))
    return reachable_box(k0, dk, out_range, clamp=clamp)


def certify(
    loops: Mapping[str, Any],
    params: VehicleParams,
    *,
    speed: float = 1.5,
    surge_speed: float = 0.0,
    tf: float = 0.0,
    heave: bool = False,
    inner_derivative: str = "error",
    solver: str = "CLARABEL",
    grid: int | None = None,
) -> CertificateReport:
    """Certify the scheduled gains of every channel: vertex test, CQLF, margins.

    Parameters
    ----------
    loops : mapping
        Per channel ("surge", "pitch", "yaw", "depth") a description of the reachable gains:
        ``{"k0": (kp, ki, kd), "dk_scale": (sp, si, sd), "out_range": (lo, hi), "clamp": {...}}`` (a FAPID
        loop, see :func:`reachable_box`; ``clamp`` is the kernel's projection box),
        ``{"gains": (kp, ki, kd)}`` or just ``(kp, ki, kd)`` (a fixed PID), ``{"box": {"kp": (lo, hi), ...}}``
        or a :class:`GainBox`.
        "depth" is ``{"outer": <description>, "inner": <description>}``.
    params : VehicleParams
    speed : float
        Cruise speed U0 [m/s] of the depth cascade.
    surge_speed : float
        Operating speed [m/s] of the surge linearisation. Default 0 (rest): every surge Routh condition
        increases with ``d11``, and ``d11`` is smallest at rest, so rest is the conservative frozen-gain case.
    tf : float
        Derivative filter time constant [s] of all loops (0 = the paper's ideal PID).
    heave, inner_derivative
        Depth-cascade model options, see :func:`depth_cascade_matrix`.
    solver : str
        First LMI solver ("CLARABEL" or "SCS").
    grid : int, optional
        Grid points per axis for the non-exact checks (see :func:`check_vertices`).

    Returns
    -------
    CertificateReport
        ``.to_dict()`` (JSON-able) and ``.format_text()``.
    """
    if not isinstance(loops, Mapping) or not loops:
        raise ConfigError("loops", loops, "must be a non-empty mapping of channel -> description")
    speed, surge_speed, tf = _finite("speed", speed), _finite("surge_speed", surge_speed), _check_tf(tf)
    out: dict[str, ChannelCertificate] = {}
    for name, desc in loops.items():
        if name not in _ALL_CHANNELS:
            raise ConfigError(f"loops.{name}", name, f"unknown channel; must be one of {', '.join(_ALL_CHANNELS)}")
        notes: list[str] = []
        if name == "depth":
            if not isinstance(desc, Mapping) or set(desc) - {"outer", "inner"} or "outer" not in desc:
                raise ConfigError("loops.depth", desc, "must be {'outer': ..., 'inner': ...}")
            if "inner" not in desc:
                raise ConfigError("loops.depth.inner", None, "required value is missing")
            box = _box_from_desc(desc["outer"], "loops.depth.outer")
            ibox = _box_from_desc(desc["inner"], "loops.depth.inner")
            kw = dict(speed=speed, tf=tf, inner=ibox, heave=heave, inner_derivative=inner_derivative)
            nom_poles = depth_cascade_poles(
                _centre(box),
                _centre(ibox),
                params,
                speed=speed,
                tf=tf,
                heave=heave,
                inner_derivative=inner_derivative,
            )
            nominal = {
                "gains": [float(v) for v in np.r_[_centre(box), _centre(ibox)]],
                "stable": bool(np.all(nom_poles.real < 0)),
                "decay_rate": float(-np.max(nom_poles.real)),
            }
            scheduled_outer = bool(np.any(box.hi > box.lo))
            if tf == 0 and scheduled_outer:
                notes.append(
                    "tf = 0 with a scheduled outer loop: the CQLF covers the frozen-form model; the ideal "
                    "inner "
                    "derivative of theta_ref adds dK/dt terms (use tf > 0 for an exact model)"
                )
            notes.append(f"cruise U0 = {speed:g} m/s, {'with' if heave else 'without'} heave")
        else:
            box = _box_from_desc(desc, f"loops.{name}")
            ibox = None
            sp = surge_speed if name == "surge" else 0.0
            kw = dict(speed=sp, tf=tf)
            nominal = stability_margin(name, *_centre(box), params, speed=sp, tf=tf).to_dict()
            nominal["gains"] = [float(v) for v in _centre(box)]
        vert = check_vertices(name, box, params, grid=grid, **kw)
        lyap = common_lyapunov(name, box, params, solver=solver, **kw)
        notes.append(vert.note)
        out[name] = ChannelCertificate(name, box, ibox, nominal, vert, lyap, tuple(notes))
    return CertificateReport(
        out,
        speed,
        surge_speed,
        tf,
        vehicle=params.name,
        notes=("continuous-time linearised loops; saturation, anti-windup and sampling are not covered",),
    )


def _centre(box: GainBox) -> np.ndarray:
    return 0.5 * (box.lo + box.hi)
