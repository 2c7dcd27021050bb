"""The packed rows of navigation: the autopilot view, the sensor/filter settings and the per-run navigation state.

Three rows, each declared once (:func:`auvtrack.layout.layout`):

* ``VIEW`` -- the 10 floats every controller and guidance law reads, ``(x, y, z, theta, psi, u, v, w, q, r)``
  [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s]: NED position (z positive down), pitch, heading, body
  velocities and the pitch and yaw rates. The true view is the vehicle's; navigation turns it into the seen view.
* ``NAV`` -- the packed :class:`~auvtrack.navigation.config.Sensors` of one run. Per-channel settings are
  expanded to one entry per view component (the gyro's noise is in ``noise[VIEW.q]`` and ``noise[VIEW.r]``, the
  position fix's in ``noise[VIEW.x]`` and ``noise[VIEW.y]``), in SI units and radians, so the compiled code is one
  loop over the view's components.
* ``NAVSTATE`` -- what navigation carries from one controller sample to the next: the latest measurement of each
  component, which components were measured at the last sample, the estimate and its covariance.
"""

from __future__ import annotations

from auvtrack.layout import layout, size

VIEW = layout(
    "ViewRow",
    [
        ("x", "m", "north position"),
        ("y", "m", "east position"),
        ("z", "m", "depth (positive down)"),
        ("theta", "rad", "pitch"),
        ("psi", "rad", "heading (clockwise from north)"),
        ("u", "m/s", "surge velocity"),
        ("v", "m/s", "sway velocity"),
        ("w", "m/s", "heave velocity"),
        ("q", "rad/s", "pitch rate"),
        ("r", "rad/s", "yaw rate"),
    ],
    "The autopilot view of a vehicle: what controllers and guidance read.",
)
N_VIEW = size(VIEW)

ESTIMATOR_NONE = 0
"""``NAV.estimator`` code: controllers see the latest measurements (held between a channel's samples)."""
ESTIMATOR_EKF = 1
"""``NAV.estimator`` code: controllers see the extended Kalman filter's estimate."""

NAV = layout(
    "NavRow",
    [
        ("active", "-", "1: sensors on (navigation computes the seen view); 0: controllers see the true view"),
        ("estimator", "-", "ESTIMATOR_NONE (0) or ESTIMATOR_EKF (1)"),
        ("seed", "-", "seed of the sensors' noise (an integer < 2**53, exact in a float64)"),
        ("max_fix_depth", "m", "position fixes are available only while the true depth z <= max_fix_depth"),
        ("measured", N_VIEW, "-", "per view component: 1 if its channel is enabled, else 0"),
        ("period", N_VIEW, "samples", "per view component: its channel measures at samples k with k % period == 0"),
        ("noise", N_VIEW, "view units", "per view component: standard deviation of the measurement noise"),
        ("bias", N_VIEW, "view units", "per view component: constant measurement bias"),
        ("process_psd", N_VIEW, "view units^2/s", "per view component: EKF process-noise spectral density"),
        ("initial_var", N_VIEW, "view units^2", "per view component: EKF initial variance"),
    ],
    "Packed sensors and navigation filter of one run (auvtrack.navigation.Sensors.pack).",
)
N_NAV = size(NAV)

NAVSTATE = layout(
    "NavStateRow",
    [
        ("held", N_VIEW, "view units", "latest measurement of each component (the true initial view until then)"),
        ("fresh", N_VIEW, "-", "1 for each component measured at the last sample, else 0"),
        ("x_hat", N_VIEW, "view units", "EKF estimate (heading not wrapped: it stays continuous across +-pi)"),
        ("cov", N_VIEW * N_VIEW, "view units^2", "EKF covariance P, row-major (P[i, j] at cov + N_VIEW * i + j)"),
    ],
    "Navigation state of one run, carried from one controller sample to the next.",
)
N_NAVSTATE = size(NAVSTATE)
