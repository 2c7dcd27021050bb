"""One controller sample of navigation: sensors, then the estimator, then what the controllers see.

The kernel calls :func:`navigation_init` once per run and :func:`navigation_sample` at every controller sample
``k`` (time ``k * ts``), before guidance and the controllers, with the vehicle's true autopilot view; the
controllers and guidance then read ``seen`` instead of the truth. Both functions work on rows the caller owns
(``nav``: :data:`~auvtrack.navigation.layouts.NAV`, ``ns``: :data:`~auvtrack.navigation.layouts.NAVSTATE`) and
allocate nothing.

Choices:

* The filter starts from the TRUE initial view with the configured initial covariance, and the held
  measurements start at the true initial view: a run begins where the vehicle is (a launch from a known point),
  so the start adds no error of its own that would differ between controllers; the initial covariance says how
  much the first measurements may move the estimate. Every channel measures at ``k = 0``.
* Sample ``k``: (1) with the EKF and ``k > 0``, predict from ``k - 1`` to ``k``; (2) every enabled channel whose
  period divides ``k`` measures each of its components (a position fix only while the true ``z <=
  max_fix_depth``); (3) with no estimator the controllers see the latest measurement of each enabled channel and
  the truth of each disabled one; with the EKF each new measurement is a scalar update (in the view's order
  x, y, z, theta, psi, u, v, w, q, r) and the controllers see the estimate.
* With sensors off (``NAV.active == 0``) ``seen`` is a copy of the truth and nothing else is computed.
"""

from __future__ import annotations

from numba import njit

from auvtrack.navigation.ekf import R_FLOOR, ekf_predict, ekf_update
from auvtrack.navigation.layouts import ESTIMATOR_EKF, N_VIEW, NAV, NAVSTATE
from auvtrack.navigation.sensors import is_measured, measurement, noise_base


@njit(cache=True, _nrt=False)
def navigation_init(nav, ns, truth):
    """Reset a navigation state at the start of a run: held measurements and estimate = the true initial view.

    Parameters
    ----------
    nav : ndarray, shape (N_NAV,)
        Packed sensors (:meth:`auvtrack.navigation.Sensors.pack`); ``initial_var`` gives the covariance.
    ns : ndarray, shape (N_NAVSTATE,)
        Navigation state, overwritten.
    truth : ndarray, shape (N_VIEW,)
        The true initial view ``(x, y, z, theta, psi, u, v, w, q, r)`` [m, m, m, rad, rad, m/s, m/s, m/s, rad/s,
        rad/s].
    """
    for j in range(N_VIEW):
        ns[NAVSTATE.held + j] = truth[j]
        ns[NAVSTATE.fresh + j] = 0.0
        ns[NAVSTATE.x_hat + j] = truth[j]
    for e in range(N_VIEW * N_VIEW):
        ns[NAVSTATE.cov + e] = 0.0
    for j in range(N_VIEW):
        ns[NAVSTATE.cov + j * (N_VIEW + 1)] = nav[NAV.initial_var + j]


@njit(cache=True, _nrt=False)
def navigation_sample(nav, ns, truth, k, ts, seen):
    """One controller sample of navigation: measure, estimate, and write what the controllers see.

    Parameters
    ----------
    nav : ndarray, shape (N_NAV,)
        Packed sensors.
    ns : ndarray, shape (N_NAVSTATE,)
        Navigation state of the run (:func:`navigation_init` at ``k = 0``), advanced in place.
    truth : ndarray, shape (N_VIEW,)
        The true view at sample ``k`` [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s].
    k : int
        Controller sample (0, 1, 2, ... in order: the EKF predicts from ``k - 1``).
    ts : float
        Controller sample time [s].
    seen : ndarray, shape (N_VIEW,)
        Output: the view the controllers and guidance get (same units). With no estimator a compass reading is
        in (-pi, pi]; the EKF's heading is continuous.
    """
    if nav[NAV.active] == 0.0:
        for j in range(N_VIEW):
            seen[j] = truth[j]
        return
    ekf = nav[NAV.estimator] == ESTIMATOR_EKF
    if ekf and k > 0:
        ekf_predict(nav, ns, ts)
    base = noise_base(int(nav[NAV.seed]))
    for j in range(N_VIEW):
        if is_measured(nav, truth, k, j):
            z = measurement(nav, truth, base, k, j)
            ns[NAVSTATE.held + j] = z
            ns[NAVSTATE.fresh + j] = 1.0
            if ekf:
                sigma = nav[NAV.noise + j]
                ekf_update(ns, j, z, max(sigma * sigma, R_FLOOR))
        else:
            ns[NAVSTATE.fresh + j] = 0.0
    for j in range(N_VIEW):
        if ekf:
            seen[j] = ns[NAVSTATE.x_hat + j]
        elif nav[NAV.measured + j] != 0.0:
            seen[j] = ns[NAVSTATE.held + j]
        else:
            seen[j] = truth[j]
