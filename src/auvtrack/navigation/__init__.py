"""Navigation: seeded sensors and an extended Kalman filter between the vehicle and its controllers.

:class:`Sensors` (``[sensors]`` of a scenario) is packed into a row ``NAV``; the compiled
:func:`navigation_sample` turns the vehicle's true autopilot view (``VIEW``) into the view the controllers see,
carrying a row ``NAVSTATE`` from sample to sample. :mod:`auvtrack.navigation.consistency` replays the filter on a
recorded run for its innovations and the normalised innovation statistic.
"""

from auvtrack.navigation.config import EkfSettings, PositionChannel, SensorChannel, Sensors
from auvtrack.navigation.consistency import innovations, mean_nis, model_error_psd, true_views
from auvtrack.navigation.ekf import R_FLOOR, ekf_predict, ekf_update
from auvtrack.navigation.layouts import (
    ESTIMATOR_EKF,
    ESTIMATOR_NONE,
    N_NAV,
    N_NAVSTATE,
    N_VIEW,
    NAV,
    NAVSTATE,
    VIEW,
)
from auvtrack.navigation.sensors import is_measured, measurement, noise_base, sensor_noise
from auvtrack.navigation.step import navigation_init, navigation_sample

__all__ = [
    "ESTIMATOR_EKF",
    "ESTIMATOR_NONE",
    "NAV",
    "NAVSTATE",
    "N_NAV",
    "N_NAVSTATE",
    "N_VIEW",
    "R_FLOOR",
    "VIEW",
    "EkfSettings",
    "PositionChannel",
    "SensorChannel",
    "Sensors",
    "ekf_predict",
    "ekf_update",
    "innovations",
    "is_measured",
    "mean_nis",
    "measurement",
    "model_error_psd",
    "navigation_init",
    "navigation_sample",
    "noise_base",
    "sensor_noise",
    "true_views",
]
