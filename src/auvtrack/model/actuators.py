"""Actuators: thruster, stern plane and rudder, with saturation, optional rate limits and first-order lag.

The paper limits tau_u to +-700 N, tau_r to +-1000 N m and the stern-plane angle to +-30 degrees but gives no map
from plane angle to pitch moment (paper-notes section 3). We offer two maps:

``"constant"`` (default)
    tau_q = M_delta * delta with ``M_delta = 1000 / (30 deg)`` = 1909.86 N m/rad, so that the full plane gives the
    same +-1000 N m authority as the rudder. This keeps the pitch channel's authority independent of speed, like
    the paper's model, whose tau_q enters the pitch equation directly.
``"speed_squared"``
    tau_q = M_delta_uu * u|u| * delta: a lift moment that vanishes at rest (more realistic, harder to control).

Each actuator is processed once per controller sample, in this order: saturate the command, then move the actual
value toward it through a first-order lag (exact discretisation, ``1 - exp(-Ts/T)``) and a rate limit. The
result is held over the sample (zero-order hold): the value the lag reaches at the end of the sample is applied
over the whole sample, which leads the continuous lag by up to one sample (keep Ts well below the lag).
Defaults: no lag and no rate limit, because the paper neglects actuator dynamics (Section 4.1).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numba import njit
from pydantic import ConfigDict, Field

from auvtrack.config import Config
from auvtrack.layout import layout, pack, size

# the packed actuator row, declared once: ``ACT.<name>`` is the index of a field
ACT = layout(
    "ActuatorRow",
    [
        ("tauu_max", "N", "thrust limit"),
        ("taur_max", "N m", "yaw moment limit"),
        ("delta_max", "rad", "stern-plane angle limit"),
        ("plane_map", "-", "plane moment map code (PLANE_CONSTANT, PLANE_SPEED_SQUARED)"),
        ("plane_k", "N m/rad", "plane moment gain (speed-squared map: N m s^2/(m^2 rad))"),
        ("rate_u", "N/s", "thrust rate limit (0: none)"),
        ("rate_d", "rad/s", "plane rate limit (0: none)"),
        ("rate_r", "N m/s", "yaw moment rate limit (0: none)"),
        ("lag_u", "s", "thruster time constant (0: none)"),
        ("lag_d", "s", "plane servo time constant (0: none)"),
        ("lag_r", "s", "rudder time constant (0: none)"),
        ("init_u", "N", "thrust at t = 0 (the trim, or zero for a cold start)"),
        ("init_d", "rad", "plane angle at t = 0"),
        ("init_r", "N m", "yaw moment at t = 0"),
    ],
    "Packed actuator settings and initial states.",
)
N_ACT = size(ACT)
PLANE_CONSTANT, PLANE_SPEED_SQUARED, PLANE_DIRECT = 0, 1, 2

_DEFAULT_PLANE_GAIN = 1000.0 / math.radians(30.0)


class ActuatorConfig(Config):
    """Limits and dynamics of the three actuators (SI units; the plane angle in degrees at this boundary)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=True)  # inf: no rate limit

    tau_u_max: float = Field(700.0, gt=0, description="Thrust saturation |tau_u| <= tau_u_max [N].")
    tau_r_max: float = Field(1000.0, gt=0, description="Rudder moment saturation |tau_r| <= tau_r_max [N m].")
    plane_max_deg: float = Field(30.0, gt=0, le=90, description="Stern-plane angle limit [deg].")
    plane_map: Literal["constant", "speed_squared"] = Field(
        "constant", description="Plane-angle to pitch-moment map (see module doc)."
    )
    plane_moment_per_rad: float = Field(
        _DEFAULT_PLANE_GAIN, gt=0, description="M_delta of the constant map [N m/rad] (default: 30 deg -> 1000 N m)."
    )
    plane_moment_per_rad_u2: float = Field(
        500.0, gt=0, description="M_delta_uu of the speed-squared map [N m s^2/(rad m^2)]."
    )
    tau_u_rate: float = Field(math.inf, gt=0, description="Thrust rate limit [N/s] (inf: none).")
    plane_rate_deg: float = Field(math.inf, gt=0, description="Plane rate limit [deg/s] (inf: none).")
    tau_r_rate: float = Field(math.inf, gt=0, description="Rudder moment rate limit [N m/s] (inf: none).")
    tau_u_lag: float = Field(0.0, ge=0, description="Thruster first-order lag time constant [s] (0: none).")
    plane_lag: float = Field(0.0, ge=0, description="Plane servo first-order lag time constant [s] (0: none).")
    tau_r_lag: float = Field(0.0, ge=0, description="Rudder first-order lag time constant [s] (0: none).")

    def pack(self, initial: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """Float64 vector of length ``N_ACT`` read by the compiled kernel.

        Parameters
        ----------
        initial : (tau_u [N], delta [rad], tau_r [N m])
            Actuator states at t = 0 (the trim of a trimmed start).
        """
        constant = self.plane_map == "constant"
        return pack(
            ACT,
            {
                "tauu_max": self.tau_u_max,
                "taur_max": self.tau_r_max,
                "delta_max": math.radians(self.plane_max_deg),
                "plane_map": PLANE_CONSTANT if constant else PLANE_SPEED_SQUARED,
                "plane_k": self.plane_moment_per_rad if constant else self.plane_moment_per_rad_u2,
                "rate_u": self.tau_u_rate,
                "rate_d": math.radians(self.plane_rate_deg),
                "rate_r": self.tau_r_rate,
                "lag_u": self.tau_u_lag,
                "lag_d": self.plane_lag,
                "lag_r": self.tau_r_lag,
                "init_u": initial[0],
                "init_d": initial[1],
                "init_r": initial[2],
            },
            default=None,
        )

    def limits(self, speed: float) -> dict[str, float]:
        """The largest force and moments the actuators can apply at surge speed ``speed`` [m/s].

        Parameters
        ----------
        speed : float
            Surge speed [m/s] (the stern plane's authority depends on it with the speed-squared map).

        Returns
        -------
        dict
            ``{"tau_u": N, "tau_q": N m, "tau_r": N m}``.
        """
        return {"tau_u": self.tau_u_max, "tau_q": self.pitch_moment_limit(speed), "tau_r": self.tau_r_max}

    def pitch_moment_limit(self, speed: float) -> float:
        """Largest pitch moment the plane can give at surge speed ``speed`` [m/s], in N m."""
        a = self.pack()
        return abs(plane_gain(a, speed)) * a[ACT.delta_max]

    def loop_limits(self) -> dict[str, float]:
        """Output limit of the speed, pitch and heading loops in command units (inf: none)."""
        pitch = self.pitch_moment_limit(1.0) if self.plane_map == "constant" else math.inf
        return {"speed": self.tau_u_max, "pitch": pitch, "heading": self.tau_r_max}


class FinActuatorConfig(Config):
    """Propeller, stern plane and rudder of a finned vehicle (REMUS 100), commanded in rpm and radians.

    Defaults are those of Fossen's REMUS 100 (PythonVehicleSimulator ``vehicles/remus100.py``, commit
    ``c717e073d7a839dcb5956cf20c595132f1fa249a``): 1525 rpm and +-15 deg, first-order lags of 1 s (propeller)
    and 0.1 s (fins). The loops command the actuators directly: the speed loop gives rpm, the pitch loop the
    stern-plane angle and the heading loop the rudder angle. The kernel packs this into the same actuator row
    as :class:`ActuatorConfig` (the "direct" plane map).
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=True)  # inf: no rate limit

    plane_map: Literal["direct"] = Field("direct", description="The plane is commanded by angle (fixed).")
    rpm_max: float = Field(1525.0, gt=0, description="Propeller speed limit |n| <= rpm_max [rpm].")
    rudder_max_deg: float = Field(15.0, gt=0, le=45, description="Rudder angle limit [deg].")
    stern_max_deg: float = Field(15.0, gt=0, le=45, description="Stern-plane angle limit [deg].")
    rpm_lag: float = Field(1.0, ge=0, description="Propeller first-order lag time constant [s] (0: none).")
    fin_lag: float = Field(0.1, ge=0, description="Fin servo first-order lag time constant [s] (0: none).")
    rpm_rate: float = Field(math.inf, gt=0, description="Propeller rate limit [rpm/s] (inf: none).")
    fin_rate_deg: float = Field(math.inf, gt=0, description="Fin rate limit [deg/s] (inf: none).")

    def pack(self, initial: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """Float64 vector of length ``N_ACT`` read by the compiled kernel.

        Parameters
        ----------
        initial : (n [rpm], delta_s [rad], delta_r [rad])
            Actuator states at t = 0 (the trim of a trimmed start).
        """
        fin_rate = math.radians(self.fin_rate_deg)
        return pack(
            ACT,
            {
                "tauu_max": self.rpm_max,
                "taur_max": math.radians(self.rudder_max_deg),
                "delta_max": math.radians(self.stern_max_deg),
                "plane_map": PLANE_DIRECT,
                "plane_k": 1.0,
                "rate_u": self.rpm_rate,
                "rate_d": fin_rate,
                "rate_r": fin_rate,
                "lag_u": self.rpm_lag,
                "lag_d": self.fin_lag,
                "lag_r": self.fin_lag,
                "init_u": initial[0],
                "init_d": initial[1],
                "init_r": initial[2],
            },
            default=None,
        )

    def limits(self, speed: float) -> dict[str, float]:
        """The largest commands: ``{"tau_u": rpm, "tau_q": stern plane rad, "tau_r": rudder rad}`` (any speed).

        Parameters
        ----------
        speed : float
            Surge speed [m/s] (unused: the fins are commanded by angle).
        """
        return {
            "tau_u": self.rpm_max,
            "tau_q": self.pitch_moment_limit(speed),
            "tau_r": math.radians(self.rudder_max_deg),
        }

    def pitch_moment_limit(self, speed: float) -> float:
        """The stern-plane angle limit [rad] (the pitch loop's command is the angle)."""
        return math.radians(self.stern_max_deg)

    def loop_limits(self) -> dict[str, float]:
        """Output limit of the speed, pitch and heading loops [rpm, rad, rad]."""
        return {"speed": self.rpm_max, "pitch": math.radians(self.stern_max_deg),
                "heading": math.radians(self.rudder_max_deg)}  # fmt: skip


Actuators = ActuatorConfig | FinActuatorConfig


@njit(cache=True, _nrt=False)
def plane_gain(a, u):
    """Pitch moment per radian of plane angle at surge speed ``u`` [N m/rad].

    Parameters
    ----------
    a : ndarray, shape (N_ACT,)
        Packed actuator configuration.
    u : float
        Surge speed [m/s] (used by the speed-squared plane map).

    Returns
    -------
    float
        Plane moment gain [N m/rad]: ``a[ACT.plane_k]`` (constant map) or ``a[ACT.plane_k] u |u|``.
    """
    if a[ACT.plane_map] == PLANE_SPEED_SQUARED:
        return a[ACT.plane_k] * u * abs(u)
    return a[ACT.plane_k]  # constant map; direct (fins): the command is the angle, plane_k = 1


@njit(cache=True, _nrt=False)
def _clamp(x, lo, hi):
    return min(max(x, lo), hi)


@njit(cache=True, _nrt=False)
def _move(actual, target, lag, rate, ts):
    """One sample of lag + rate limit from ``actual`` toward ``target``."""
    step = target - actual
    if lag > 0.0:
        step *= 1.0 - math.exp(-ts / lag)
    lim = rate * ts
    return actual + _clamp(step, -lim, lim)


@njit(cache=True, inline="always")  # inlined into the kernel: see the note at sim.kernel.rk4_step
def actuator_step(a, cmd_u, cmd_q, cmd_r, u, act, ts, achievable):
    """Advance the actuator states one sample and return the applied (tau_u, tau_q, tau_r).

    Parameters
    ----------
    a : ndarray (N_ACT,)
        Packed :class:`ActuatorConfig`.
    cmd_u, cmd_q, cmd_r : float
        Commanded thrust [N], pitch moment [N m], yaw moment [N m].
    u : float
        Current surge speed [m/s] (for the speed-squared plane map).
    act : ndarray (3,)
        Actuator states ``[tau_u, delta, tau_r]`` (N, rad, N m); updated in place.
    ts : float
        Sample time [s].
    achievable : ndarray (3,)
        Receives the saturated command in command units (for anti-windup).
    """
    tu = _clamp(cmd_u, -a[ACT.tauu_max], a[ACT.tauu_max])
    tr = _clamp(cmd_r, -a[ACT.taur_max], a[ACT.taur_max])
    g = plane_gain(a, u)
    dmax = a[ACT.delta_max]
    if abs(g) > 1e-9:
        d_target = _clamp(cmd_q / g, -dmax, dmax)
    else:  # no authority at rest with the speed-squared map: hold the plane at its limit toward the command
        d_target = dmax if cmd_q > 0 else (-dmax if cmd_q < 0 else 0.0)
    achievable[0], achievable[1], achievable[2] = tu, g * d_target, tr
    act[0] = _move(act[0], tu, a[ACT.lag_u], a[ACT.rate_u], ts)
    act[1] = _move(act[1], d_target, a[ACT.lag_d], a[ACT.rate_d], ts)
    act[2] = _move(act[2], tr, a[ACT.lag_r], a[ACT.rate_r], ts)
    return act[0], g * act[1], act[2]
