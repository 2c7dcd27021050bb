"""Consistency of the navigation EKF: its innovations replayed on a recorded truth, and the model error per second.

The kernel does not record the filter's innovations (it records what the controllers see). They are a function of
the true view at every controller sample alone: the sensors' noise is a function of ``(seed, sample, component)``
(:mod:`auvtrack.navigation.sensors`), and the filter sees nothing else. So :func:`innovations` replays the
package's own :func:`~auvtrack.navigation.step.navigation_sample` on a recorded true view and reproduces the
in-loop filter bit for bit (its estimate equals the recorded ``nav_x, nav_y, nav_z, nav_psi``), reading each
measurement from the navigation state and the prediction from :func:`~auvtrack.navigation.ekf.ekf_predict` on a
copy. A run recorded with ``simulation.record_every = 1`` gives that view (:func:`true_views`).

The statistic (:func:`mean_nis`): per scalar channel (view component) ``j``, the normalised innovation squared

    NIS_k = nu_k^2 / S_k,   nu_k = z_k - x_hat_{k|k-1, j},   S_k = P_{k|k-1, jj} + R_j,

at every sample ``k`` where ``j`` is measured, averaged over the samples after a transient. ``nu_k`` and ``S_k``
are the ``j``-th entries of the innovation and the diagonal of its covariance ``H P H^T + R`` of the vector of
sample ``k``'s measurements against the prediction (the sequence of scalar updates the filter applies is equal to
that vector update). For a consistent filter (its ``Q`` and ``R`` those of the truth) ``nu_k ~ N(0, S_k)``, so
the mean is 1; a mean below 1 says the filter thinks itself worse than it is (it trusts its measurements too
much and passes their noise on), above 1 better than it is (it lags the truth).

:func:`model_error_psd` measures, on a recorded truth, what the filter's model does not predict, per second: the
rule by which the defaults of :class:`~auvtrack.navigation.config.EkfSettings` are set.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from numba import njit

from auvtrack.control.laws import wrap_angle
from auvtrack.model import paper5dof
from auvtrack.navigation.config import Sensors
from auvtrack.navigation.ekf import R_FLOOR, ekf_predict
from auvtrack.navigation.layouts import N_NAVSTATE, N_VIEW, NAV, NAVSTATE, VIEW
from auvtrack.navigation.step import navigation_init, navigation_sample

VIEW_NAMES: tuple[str, ...] = tuple(VIEW._fields)
"""Names of the view's components, in its order: the scalar channels of the statistic."""


@njit(cache=True)
def _replay(nav, truths, ts):
    """Innovations, their variances and the estimate of the filter replayed on ``truths`` (see :func:`innovations`)."""
    n = truths.shape[0]
    nu = np.full((n, N_VIEW), np.nan)
    s = np.full((n, N_VIEW), np.nan)
    x_hat = np.empty((n, N_VIEW))
    ns = np.zeros(N_NAVSTATE)
    prior = np.zeros(N_NAVSTATE)
    seen = np.zeros(N_VIEW)
    navigation_init(nav, ns, truths[0])
    for k in range(n):
        prior[:] = ns
        if k > 0:  # the prediction navigation_sample makes, on a copy: the same arithmetic, so the same bits
            ekf_predict(nav, prior, ts)
        navigation_sample(nav, ns, truths[k], k, ts, seen)
        for j in range(N_VIEW):
            if ns[NAVSTATE.fresh + j] != 0.0:
                d = ns[NAVSTATE.held + j] - prior[NAVSTATE.x_hat + j]
                nu[k, j] = wrap_angle(d) if j == VIEW.psi else d  # the filter wraps the heading innovation too
                sigma = nav[NAV.noise + j]
                s[k, j] = prior[NAVSTATE.cov + j * (N_VIEW + 1)] + max(sigma * sigma, R_FLOOR)  # step.py's R
            x_hat[k, j] = seen[j]
    return nu, s, x_hat


def innovations(sensors: Sensors, truths: np.ndarray, sample_time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Replay the navigation EKF on a recorded true view: its innovations, their variances and its estimate.

    Parameters
    ----------
    sensors : Sensors
        The run's sensors, with ``enabled = true`` and ``estimator = "ekf"``.
    truths : ndarray, shape (n, N_VIEW)
        The true view ``(x, y, z, theta, psi, u, v, w, q, r)`` at every controller sample ``k = 0 .. n - 1``
        [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s] (:func:`true_views`).
    sample_time : float
        Controller sample time [s].

    Returns
    -------
    nu : ndarray, shape (n, N_VIEW)
        Innovation ``z - x_hat_{k|k-1}`` of each component measured at sample ``k`` (heading wrapped to
        (-pi, pi]), NaN where it is not measured [view units].
    s : ndarray, shape (n, N_VIEW)
        Its variance ``P_{k|k-1, jj} + R_j`` as the filter computes it, NaN where not measured [view units^2].
    x_hat : ndarray, shape (n, N_VIEW)
        The filter's estimate after sample ``k``'s updates: what the controllers saw [view units].

    Raises
    ------
    ValueError
        Sensors off or no EKF (there are no innovations), or ``truths`` not of shape (n, N_VIEW) with n >= 1.
    """
    if not (sensors.enabled and sensors.estimator == "ekf"):
        raise ValueError("innovations need sensors.enabled = true and sensors.estimator = 'ekf'")
    truths = np.ascontiguousarray(truths, dtype=float)
    if truths.ndim != 2 or truths.shape[1] != N_VIEW or truths.shape[0] < 1:
        raise ValueError(f"truths must have shape (n, {N_VIEW}), got {truths.shape}")
    return _replay(sensors.pack(sample_time), truths, float(sample_time))


def true_views(result) -> np.ndarray:
    """The true autopilot view of a recorded run, shape (n, N_VIEW) [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s].

    Parameters
    ----------
    result : auvtrack.sim.result.Result
        A run whose model's state has the view's components by name (every shipped model does), recorded at
        every controller sample (``simulation.record_every = 1``) for :func:`innovations`.
    """
    return np.column_stack([result[name] for name in VIEW_NAMES])


def mean_nis(nu: np.ndarray, s: np.ndarray, sample_time: float, transient: float) -> dict[str, float]:
    """Time average of the normalised innovation squared ``nu^2 / S`` per measured view component.

    Parameters
    ----------
    nu, s : ndarray, shape (n, N_VIEW)
        Innovations and their variances (:func:`innovations`), NaN where not measured.
    sample_time : float
        Controller sample time [s]; row ``k`` is time ``k * sample_time``.
    transient : float
        Samples before this time are left out [s]: the filter starts at the true view with the configured initial
        covariance, so its first innovations are smaller than its ``S`` says, whatever ``Q`` is.

    Returns
    -------
    dict
        Component name (``"x"``, ..., ``"r"``) -> mean NIS (1 for a consistent filter), for each component with
        at least one measurement after the transient.
    """
    keep = np.arange(nu.shape[0]) * sample_time >= transient
    out = {}
    for j, name in enumerate(VIEW_NAMES):
        m = keep & ~np.isnan(nu[:, j])
        if m.any():
            out[name] = float(np.mean(nu[m, j] ** 2 / s[m, j]))
    return out


def model_error_psd(truths: np.ndarray, sample_time: float, periods: Mapping[str, int] | Sequence[int]) -> np.ndarray:
    """What the filter's model does not predict, per second, per view component, measured on a recorded truth.

    The filter's process model (:mod:`auvtrack.navigation.ekf`) predicts ``x_{k+1} = x_k + ts f(x_k)``: the
    kinematics without roll for ``x, y, z, theta, psi`` and no change for ``u, v, w, q, r``. Its error over one
    sample, with the true state at ``k``, is ``e_k = x_{k+1} - x_k - ts f(x_k)`` (the heading's wrapped). Between
    two measurements of a component, ``period`` samples apart, the filter's prediction accumulates ``sum e_k``;
    a random walk of spectral density ``q`` accumulates ``q * period * ts`` of variance. So

        psd_j = mean((sum of e_{k, j} over period_j consecutive samples)^2) / (period_j * ts)

    is the density at which the random walk's variance over a measurement interval equals the truth's mean square
    model error over it (for the velocities and rates, ``e`` is their change: Bar-Shalom, Li and Kirubarajan,
    *Estimation with Applications to Tracking and Navigation*, 2001, section 6.2.2, "the changes in the velocity
    over a sampling period T are of the order of sqrt(q T)").

    Parameters
    ----------
    truths : ndarray, shape (n, N_VIEW)
        True view at every controller sample [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s], n > max period.
    sample_time : float
        Controller sample time [s].
    periods : mapping or sequence of int
        Samples between two measurements of each component (by name, or in the view's order; a component
        missing from a mapping uses 1).

    Returns
    -------
    ndarray, shape (N_VIEW,)
        The density per component in SI units and radians [view units^2/s] (``NAV.process_psd``'s units).
    """
    x = np.asarray(truths, dtype=float)
    ts = float(sample_time)
    if isinstance(periods, Mapping):
        per = [int(periods.get(name, 1)) for name in VIEW_NAMES]
    else:
        per = [int(p) for p in periods]
    f = np.array([paper5dof.kinematics(row) for row in x[:-1]])  # (n - 1, 5): x', y', z', theta', psi'
    e = np.diff(x, axis=0)
    e[:, :5] -= ts * f
    e[:, VIEW.psi] = np.mod(e[:, VIEW.psi] + math.pi, 2.0 * math.pi) - math.pi  # a heading crossing +-pi
    out = np.empty(N_VIEW)
    for j in range(N_VIEW):
        c = np.concatenate(([0.0], np.cumsum(e[:, j])))
        acc = c[per[j] :] - c[: -per[j]]  # sums over every window of per[j] consecutive samples
        out[j] = float(np.mean(acc**2)) / (per[j] * ts)
    return out
