"""Sensors and the navigation filter of a scenario (``[sensors]``): seeded measurements of the autopilot view.

With ``enabled = false`` (the default) nothing is computed and the controllers see the true state. With
``enabled = true`` each channel measures its components of the view (:data:`~auvtrack.navigation.layouts.VIEW`)
at its own rate, ``measurement = truth + bias + noise * xi`` with ``xi`` a standard normal draw that is a
deterministic function of ``(seed, sample, component)`` (:mod:`auvtrack.navigation.sensors`), and the
controllers see either the latest measurements (``estimator = "none"``) or an extended Kalman filter's estimate
(``estimator = "ekf"``, :mod:`auvtrack.navigation.ekf`).

Channels and their units at this boundary (angles in degrees here, radians once packed):

========== ===================== ======================== =====================================================
channel     measures              noise, bias               note
========== ===================== ======================== =====================================================
depth       z                     m                        pressure sensor
pitch       theta                 deg                      attitude sensor
heading     psi                   deg                      compass; the measurement is wrapped to (-180, 180]
gyro        q and r               deg/s                    one noise, bias and rate for both axes
dvl         u, v and w            m/s                      one noise, bias and rate for the three axes
position    x and y               m                        fixes only while the true depth z <= ``max_depth``
========== ===================== ======================== =====================================================

``rate`` [Hz] is how often a channel measures: every ``period = max(1, round(1 / (rate * sample_time)))``
controller samples, at the samples ``k`` with ``k % period == 0`` (so every channel measures at ``k = 0``); 0
means every sample, and a rate above the controller's sample rate ``1 / sample_time`` is refused. The realised
rate is ``1 / (period * sample_time)``.

Semantics:

* A channel with ``enabled = false`` is not measured. With ``estimator = "none"`` the controllers see the TRUE
  value of its components (an ideal sensor); with the EKF it gives no update (the filter predicts them).
* Between a channel's samples, ``estimator = "none"`` holds its latest measurement (a zero-order hold).
* A position fix while the true depth is below ``max_depth`` (``z > max_depth``, e.g. 0.5 m for a surface GPS)
  is unavailable: ``estimator = "none"`` holds the last fix (initially the true initial position), the EKF gets no
  update.
* The defaults (noise 0, bias 0, rate 0 on every channel) make sensors on with defaults the true state sampled at
  every controller sample (bit for bit while the heading is in (-pi, pi]; the compass reading is wrapped). They
  make no claim about any product: set noise, bias and rate from your sensors' data sheets.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field

from auvtrack.config import Config
from auvtrack.errors import ConfigError
from auvtrack.layout import pack
from auvtrack.navigation.layouts import ESTIMATOR_EKF, ESTIMATOR_NONE, N_VIEW, NAV, VIEW

_DEG = math.pi / 180.0

# channel name -> (view components it measures, True if its noise and bias are angles given in degrees)
CHANNELS: dict[str, tuple[tuple[int, ...], bool]] = {
    "depth": ((VIEW.z,), False),
    "pitch": ((VIEW.theta,), True),
    "heading": ((VIEW.psi,), True),
    "gyro": ((VIEW.q, VIEW.r), True),
    "dvl": ((VIEW.u, VIEW.v, VIEW.w), False),
    "position": ((VIEW.x, VIEW.y), False),
}

ESTIMATORS = {"none": ESTIMATOR_NONE, "ekf": ESTIMATOR_EKF}

# EKF groups: name -> (view components, factor from the configured unit to SI/radians)
_GROUPS: dict[str, tuple[tuple[int, ...], float]] = {
    "position": ((VIEW.x, VIEW.y, VIEW.z), 1.0),
    "attitude": ((VIEW.theta, VIEW.psi), _DEG),
    "velocity": ((VIEW.u, VIEW.v, VIEW.w), 1.0),
    "rate": ((VIEW.q, VIEW.r), _DEG),
}


class SensorChannel(Config):
    """One sensor channel: noise, bias and rate of the view components it measures (units: see the module doc)."""

    enabled: bool = Field(True, description="Measure this channel (false: ideal with no estimator, no EKF update).")
    noise: float = Field(0.0, ge=0, description="Standard deviation of the measurement noise [channel unit].")
    bias: float = Field(0.0, description="Constant measurement bias [channel unit].")
    rate: float = Field(0.0, ge=0, description="Measurement rate [Hz]; 0 measures at every controller sample.")


class PositionChannel(SensorChannel):
    """The position fix (x and y, in m): a :class:`SensorChannel` available only near the surface."""

    max_depth: float = Field(
        1e9, ge=0, description="Fixes only while the true depth z <= max_depth [m] (e.g. 0.5 for a surface GPS)."
    )


class EkfSettings(Config):
    """Process noise and initial uncertainty of the navigation EKF, per group of view components.

    The filter's model (:mod:`auvtrack.navigation.ekf`) is the vehicle-independent kinematics with the velocities
    and rates as random walks, so the process noise says how fast the velocities and rates may change unseen
    (``velocity_psd``, ``rate_psd``) and how wrong the kinematics may be (``position_psd``, ``attitude_psd``: roll
    is neglected, the prediction is a forward Euler step). A group's spectral density ``q`` adds ``q * ts`` to
    each of its components' variance per sample (``sqrt(q)`` is the standard deviation accumulated over one
    second). Angles are in degrees here, radians in the packed row.

    The process-noise defaults are set by one rule on the shipped noisy scenarios (``remus100/*_noisy``: a REMUS
    100 at 1.5 m/s with their sensor suite, every compared controller): a group's density is the largest, over
    its components and those runs, of what the model does not predict per second between two measurements of a
    component, :func:`~auvtrack.navigation.consistency.model_error_psd` (the random walk's variance over a
    measurement interval equals the truth's mean square model error over it), rounded up to one significant
    figure; the rule is applied again on the closed loop with the new densities until the rounded values stop
    changing (the controllers' motion depends on what the filter shows them). The measurement noise ``R`` is not a
    setting: it is each channel's configured noise variance (the filter knows its sensors). With these defaults
    the normalised innovation squared of every channel lies between 0.53 and 1.47 on every shipped noisy run
    (``tests/test_ekf_consistency.py``); with the former ones (1e-4, 0.01, 0.01, 25) it was 0.25-0.36 for the DVL
    and 0.04 for the gyros, whose readings the filter then passed on almost unfiltered. Every group's largest
    model error is DFFL's (its inverse dynamics answer the noise most); the defaults cover the rule's values:

    * ``velocity_psd = 2e-3`` m^2/s^3 (rule: 1.2e-3, the surge u; 0.9e-3 under the other controllers): about
      0.045 m/s per sqrt(s). Sway and heave change 100 times less but share the group, so their statistic is the
      lowest, about 0.55;
    * ``rate_psd = 0.2`` deg^2/s^3 (rule: 0.16, the yaw rate; 0.05 under the other controllers): 0.45 deg/s per
      sqrt(s);
    * ``position_psd = 6e-6`` m^2/s (rule: 5.9e-6, the depth; 8e-7 otherwise) and ``attitude_psd = 9e-5`` deg^2/s
      (rule: 8.8e-5, the pitch; 7e-6 otherwise): the kinematics are exact but for roll and the Euler step;
    * initial standard deviations 1 m, 1 deg, 0.1 m/s, 1 deg/s (not part of the rule): the filter starts at the
      true initial view, so these only set how much its first measurements move it (a launch from a surveyed
      point with a settled compass).

    For another vehicle, speed or sensor suite, apply the same rule to its runs
    (:mod:`auvtrack.navigation.consistency` computes the rule and the statistic).
    """

    position_psd: float = Field(6e-6, ge=0, description="Process-noise spectral density of x, y, z [m^2/s].")
    attitude_psd: float = Field(9e-5, ge=0, description="Process-noise spectral density of theta, psi [deg^2/s].")
    velocity_psd: float = Field(2e-3, ge=0, description="Process-noise spectral density of u, v, w [m^2/s^3].")
    rate_psd: float = Field(0.2, ge=0, description="Process-noise spectral density of q, r [deg^2/s^3].")
    position_sigma: float = Field(1.0, ge=0, description="Initial standard deviation of x, y, z [m].")
    attitude_sigma: float = Field(1.0, ge=0, description="Initial standard deviation of theta, psi [deg].")
    velocity_sigma: float = Field(0.1, ge=0, description="Initial standard deviation of u, v, w [m/s].")
    rate_sigma: float = Field(1.0, ge=0, description="Initial standard deviation of q, r [deg/s].")

    def process_psd(self) -> np.ndarray:
        """Spectral densities per view component in SI units and radians, shape ``(N_VIEW,)`` [view units^2/s]."""
        out = np.zeros(N_VIEW)
        for group, (comps, f) in _GROUPS.items():
            out[list(comps)] = getattr(self, f"{group}_psd") * f * f
        return out

    def initial_variance(self) -> np.ndarray:
        """Initial variances per view component in SI units and radians, shape ``(N_VIEW,)`` [view units^2]."""
        out = np.zeros(N_VIEW)
        for group, (comps, f) in _GROUPS.items():
            out[list(comps)] = (getattr(self, f"{group}_sigma") * f) ** 2
        return out


class Sensors(Config):
    """Seeded sensors and the estimator the controllers read (``[sensors]``; semantics in the module doc)."""

    enabled: bool = Field(False, description="Sensors on; off: the controllers see the true state.")
    seed: int = Field(0, ge=0, lt=2**53, description="Seed of the sensors' noise.")
    estimator: Literal["none", "ekf"] = Field(
        "none", description="What the controllers see: the latest measurements (none) or the EKF's estimate."
    )
    depth: SensorChannel = Field(default_factory=SensorChannel, description="Depth sensor (z) [m].")
    pitch: SensorChannel = Field(default_factory=SensorChannel, description="Pitch sensor (theta) [deg].")
    heading: SensorChannel = Field(default_factory=SensorChannel, description="Compass (psi) [deg].")
    gyro: SensorChannel = Field(default_factory=SensorChannel, description="Rate gyros (q and r) [deg/s].")
    dvl: SensorChannel = Field(default_factory=SensorChannel, description="Doppler velocity log (u, v, w) [m/s].")
    position: PositionChannel = Field(default_factory=PositionChannel, description="Position fix (x and y) [m].")
    ekf: EkfSettings = Field(default_factory=EkfSettings, description="The EKF's process noise and initial spread.")

    def period(self, channel: str, sample_time: float, prefix: str = "sensors") -> int:
        """Samples between two measurements of a channel: ``max(1, round(1 / (rate * sample_time)))``, 1 for rate 0.

        Parameters
        ----------
        channel : str
            Channel name (``"depth"``, ``"pitch"``, ``"heading"``, ``"gyro"``, ``"dvl"``, ``"position"``).
        sample_time : float
            Controller sample time [s].
        prefix : str
            Field path of this section, for the error message.

        Raises
        ------
        ConfigError
            ``<prefix>.<channel>.rate`` when the rate is above the controller's sample rate ``1 / sample_time``.
        """
        rate = getattr(self, channel).rate
        if rate == 0.0:
            return 1
        if rate * sample_time > 1.0 + 1e-9:  # 1e-9: a rate written as exactly 1 / sample_time is allowed
            raise ConfigError(
                f"{prefix}.{channel}.rate",
                rate,
                f"must not exceed the controller's sample rate 1 / sample_time = {1.0 / sample_time:g} Hz",
            )
        return max(1, round(1.0 / (rate * sample_time)))

    def pack(self, sample_time: float, prefix: str = "sensors") -> np.ndarray:
        """Float64 row of length ``N_NAV`` (layout :data:`~auvtrack.navigation.layouts.NAV`), SI units and radians.

        Parameters
        ----------
        sample_time : float
            Controller sample time [s] (the channels' periods are counted in its samples).
        prefix : str
            Field path of this section, for error messages.

        Raises
        ------
        ConfigError
            A channel's rate above ``1 / sample_time`` (naming ``<prefix>.<channel>.rate``), or a sample time that
            is not a positive finite number.
        """
        ts = float(sample_time)
        if not (math.isfinite(ts) and ts > 0):
            raise ConfigError("sample_time", sample_time, "must be a positive finite number [s]")
        measured, period = np.zeros(N_VIEW), np.ones(N_VIEW)
        noise, bias = np.zeros(N_VIEW), np.zeros(N_VIEW)
        for name, (comps, angle) in CHANNELS.items():
            ch: SensorChannel = getattr(self, name)
            f = _DEG if angle else 1.0
            idx = list(comps)
            measured[idx] = 1.0 if ch.enabled else 0.0
            period[idx] = self.period(name, ts, prefix)
            noise[idx] = ch.noise * f
            bias[idx] = ch.bias * f
        return pack(
            NAV,
            {
                "active": 1.0 if self.enabled else 0.0,
                "estimator": float(ESTIMATORS[self.estimator]),
                "seed": float(self.seed),
                "max_fix_depth": self.position.max_depth,
                "measured": measured,
                "period": period,
                "noise": noise,
                "bias": bias,
                "process_psd": self.ekf.process_psd(),
                "initial_var": self.ekf.initial_variance(),
            },
            default=None,
        )
