"""Ocean currents: a constant or slowly varying (first-order Gauss-Markov) current in NED, for every vehicle model.

The current enters through the relative velocity, not as a force (Fossen 2021, Section 10.3): the model's
hydrodynamics see ``nu_r = nu - nu_c`` with ``nu_c = R(Theta)^T v_c`` the current in the body frame, the
positions move with the absolute velocity, and an irrotational current that is constant in NED changes in the
body frame as the vehicle turns, ``nu_c' = -omega x nu_c``. So a vehicle drifting with the water (nu_r = 0) feels
no hydrodynamic force, and two vehicles with the same relative flow have the same accelerations (tested for every
model). With no current the models see the state itself and trajectories are bit-identical to a run without this
section.

``v_c = [V cos beta, V sin beta, w_c]``: speed ``V`` [m/s] toward direction ``beta`` (clockwise from north, as
MSS's ``betaVc``), vertical component ``w_c`` [m/s, positive down]. With ``time_constant > 0``, V and beta are
first-order Gauss-Markov processes about their means, sampled exactly at the controller's sample time,
``x_{k+1} = mean + a (x_k - mean) + sigma sqrt(1 - a^2) xi_k`` with ``a = exp(-Ts / T)``, so ``sigma`` is the
stationary standard deviation; ``xi`` comes from a seeded counter-based generator (splitmix64 + Box-Muller) inside
the kernel, so a run is reproducible from its seed and independent of the batch it runs in. The speed is kept in
``[0, speed_max]``. The current is held over a sample (its rate between samples is neglected: it changes on the
time constant, hundreds of seconds).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from pydantic import Field, model_validator

from auvtrack.config import Config
from auvtrack.errors import ConfigError
from auvtrack.layout import layout, pack, size

CURRENT = layout(
    "CurrentRow",
    [
        ("speed", "m/s", "mean horizontal speed V"),
        ("direction", "rad", "mean direction beta the water flows toward (clockwise from north)"),
        ("vertical", "m/s", "vertical component w_c (positive down)"),
        ("time_constant", "s", "Gauss-Markov time constant (0: constant current)"),
        ("speed_sigma", "m/s", "stationary standard deviation of V"),
        ("direction_sigma", "rad", "stationary standard deviation of beta"),
        ("speed_max", "m/s", "upper bound of V"),
        ("seed", "-", "seed of the current's random sequence"),
    ],
    "Packed ocean current of one run.",
)
N_CURRENT = size(CURRENT)


class Current(Config):
    """A constant or Gauss-Markov ocean current (see the module docstring); the default is still water."""

    speed: float = Field(0.0, ge=0, le=5.0, description="Mean horizontal current speed V [m/s].")
    direction_deg: float = Field(
        0.0, ge=-360.0, le=360.0, description="Direction the water flows toward, clockwise from north [deg]."
    )
    vertical: float = Field(0.0, ge=-1.0, le=1.0, description="Vertical current w_c [m/s], positive down.")
    time_constant: float = Field(0.0, ge=0, description="Gauss-Markov time constant [s]; 0 keeps the current constant.")
    speed_sigma: float = Field(0.0, ge=0, le=2.0, description="Stationary standard deviation of the speed [m/s].")
    direction_sigma_deg: float = Field(
        0.0, ge=0, le=180.0, description="Stationary standard deviation of the direction [deg]."
    )
    speed_max: float = Field(5.0, gt=0, le=10.0, description="Upper bound of the varying speed [m/s].")
    seed: int = Field(0, ge=0, lt=2**53, description="Seed of the current's random sequence.")

    @model_validator(mode="after")
    def _mean_within_bound(self) -> Current:
        if self.speed > self.speed_max:
            raise ConfigError("speed", self.speed, f"the mean speed must not exceed speed_max = {self.speed_max:g}")
        return self

    def pack(self) -> np.ndarray:
        """Float64 row of length ``N_CURRENT`` read by the kernel."""
        varying = self.time_constant > 0
        return pack(
            CURRENT,
            {
                "speed": self.speed,
                "direction": math.radians(self.direction_deg),
                "vertical": self.vertical,
                "time_constant": self.time_constant,
                "speed_sigma": self.speed_sigma if varying else 0.0,
                "direction_sigma": math.radians(self.direction_sigma_deg) if varying else 0.0,
                "speed_max": self.speed_max,
                "seed": float(self.seed),
            },
            default=None,
        )

    def ned(self) -> np.ndarray:
        """The mean current ``[v_n, v_e, v_d]`` in NED [m/s]."""
        beta = math.radians(self.direction_deg)
        return np.array([self.speed * math.cos(beta), self.speed * math.sin(beta), self.vertical])


_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)


@njit(cache=True, inline="always")
def splitmix64(state):
    """One step of splitmix64: ``(new state, 64 random bits)`` (both uint64)."""
    state = state + _GOLDEN
    z = state
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return state, z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def standard_normal(state):
    """A standard normal draw (Box-Muller from two splitmix64 uniforms): ``(new state, value)``."""
    state, a = splitmix64(state)
    state, b = splitmix64(state)
    u1 = (float(a >> np.uint64(11)) + 1.0) * (1.0 / 9007199254740992.0)  # (0, 1]
    u2 = float(b >> np.uint64(11)) * (1.0 / 9007199254740992.0)  # [0, 1)
    return state, math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True, _nrt=False)
def current_ned(c, speed, direction):
    """The current ``(v_n, v_e, v_d)`` in NED [m/s].

    Parameters
    ----------
    c : ndarray, shape (N_CURRENT,)
        Packed current (its vertical component).
    speed : float
        Horizontal speed [m/s].
    direction : float
        Direction the water flows toward [rad].
    """
    return speed * math.cos(direction), speed * math.sin(direction), c[CURRENT.vertical]


@njit(cache=True, inline="always")
def current_start(c):
    """Initial (speed [m/s], direction [rad], generator state) of a packed current ``c``."""
    return c[CURRENT.speed], c[CURRENT.direction], np.uint64(int(c[CURRENT.seed])) * _MIX2 + _GOLDEN


@njit(cache=True, _nrt=False)
def current_step(c, speed, direction, rng, ts):
    """Advance the Gauss-Markov speed and direction one sample: ``(speed, direction, rng)``.

    Parameters
    ----------
    c : ndarray, shape (N_CURRENT,)
        Packed current (:class:`Current`).
    speed : float
        Current speed at this sample [m/s].
    direction : float
        Current direction at this sample [rad].
    rng : uint64
        Generator state (:func:`current_start`).
    ts : float
        Sample time [s].
    """
    tc = c[CURRENT.time_constant]
    if tc <= 0.0:
        return speed, direction, rng
    a = math.exp(-ts / tc)
    k = math.sqrt(1.0 - a * a)
    rng, xi = standard_normal(rng)
    speed = c[CURRENT.speed] + a * (speed - c[CURRENT.speed]) + c[CURRENT.speed_sigma] * k * xi
    speed = min(max(speed, 0.0), c[CURRENT.speed_max])
    rng, xi = standard_normal(rng)
    direction = c[CURRENT.direction] + a * (direction - c[CURRENT.direction]) + c[CURRENT.direction_sigma] * k * xi
    return speed, direction, rng


@njit(cache=True, _nrt=False)
def body_current(vn, ve, vd, phi, theta, psi):
    """``R(Theta)^T v_c``: the NED current in the body frame (zyx Euler angles), ``(u_c, v_c, w_c)`` [m/s].

    Parameters
    ----------
    vn, ve, vd : float
        Current in NED [m/s].
    phi, theta, psi : float
        Roll, pitch and heading [rad].
    """
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    uc = cpsi * cth * vn + spsi * cth * ve - sth * vd
    vc = (-spsi * cphi + cpsi * sth * sphi) * vn + (cpsi * cphi + sphi * sth * spsi) * ve + cth * sphi * vd
    wc = (spsi * sphi + cpsi * cphi * sth) * vn + (-cpsi * sphi + sth * spsi * cphi) * ve + cth * cphi * vd
    return uc, vc, wc
