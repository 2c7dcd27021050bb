"""The navigation EKF (:mod:`auvtrack.navigation.ekf`) against filterpy's ``ExtendedKalmanFilter``, and its sanity.

filterpy is given the process model and its Jacobian as written here from their definitions (the 5-DOF kinematics
without roll, forward Euler; the Jacobian is checked against central differences), the same measurements (read
from our run), ``R`` with the same floor and a wrapped heading residual. filterpy updates with the vector of a
sample's measurements at once (Joseph form, ``inv(S)``); ours is a sequence of scalar updates. With ``H`` selecting
state components and a diagonal ``R`` the two are mathematically equal; the test shows they agree to rounding on a
turning, diving vehicle whose heading crosses +-pi, with channels at different rates and position fixes only near
the surface.

Then: without position fixes the position variance grows; with them it stays bounded (at or below the fix's
variance at each fix); the estimated heading crosses +-pi without a 2 pi jump.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from filterpy.kalman import ExtendedKalmanFilter

from auvtrack.navigation import (
    N_NAVSTATE,
    N_VIEW,
    NAV,
    NAVSTATE,
    R_FLOOR,
    VIEW,
    Sensors,
    navigation_init,
    navigation_sample,
)

TS = 0.1
N = 400
EPS = np.finfo(float).eps
COV = slice(NAVSTATE.cov, NAVSTATE.cov + N_VIEW * N_VIEW)
XHAT = slice(NAVSTATE.x_hat, NAVSTATE.x_hat + N_VIEW)


def wrap(a: float) -> float:
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


# --- the process model, from its definition --------------------------------------------------------------------------
def f(x: np.ndarray) -> np.ndarray:
    """Kinematics of the 5-DOF frame without roll; velocities and rates are random walks (derivative 0)."""
    _, _, _, th, ps, u, v, w, q, r = x
    return np.array([
        u * math.cos(ps) * math.cos(th) - v * math.sin(ps) + w * math.cos(ps) * math.sin(th),
        u * math.sin(ps) * math.cos(th) + v * math.cos(ps) + w * math.sin(ps) * math.sin(th),
        -u * math.sin(th) + w * math.cos(th),
        q,
        r / math.cos(th),
        0.0, 0.0, 0.0, 0.0, 0.0,
    ])  # fmt: skip


def jacobian(x: np.ndarray) -> np.ndarray:
    """df/dx, differentiated by hand."""
    _, _, _, th, ps, u, v, w, _, r = x
    c, s, cp, sp = math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    a = np.zeros((N_VIEW, N_VIEW))
    a[0, 3:8] = [-u * cp * s + w * cp * c, -u * sp * c - v * cp - w * sp * s, cp * c, -sp, cp * s]
    a[1, 3:8] = [-u * sp * s + w * sp * c, u * cp * c - v * sp + w * cp * s, sp * c, cp, sp * s]
    a[2, 3:8] = [-u * c - w * s, 0.0, -s, 0.0, c]
    a[3, 8] = 1.0
    a[4, 3], a[4, 9] = r * s / c**2, 1.0 / c
    return a


def test_the_reference_jacobian_is_the_derivative_of_the_reference_model():
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = rng.uniform(-1.0, 1.0, N_VIEW)
        h = 1e-6
        numeric = np.column_stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(N_VIEW)])
        # central difference: truncation h^2 |f'''| / 6 ~ 1e-12, rounding eps |f| / h ~ 1e-10
        np.testing.assert_allclose(jacobian(x), numeric, rtol=0, atol=1e-8)


# --- a turning, diving vehicle --------------------------------------------------------------------------------------
def _velocities(t: float) -> tuple[float, ...]:
    """(u, v, w, q, r) at time t [s]: surge and sway that vary, a dive and return, a pitch oscillation, a turn."""
    return (
        1.5 + 0.2 * math.sin(0.1 * t),
        0.05 * math.sin(0.3 * t),
        0.3 * math.sin(2 * math.pi * t / 40),
        0.02 * math.cos(0.2 * t),
        0.1,
    )


def trajectory(n: int = N, psi0: float = 2.5) -> np.ndarray:
    """True views (n, N_VIEW): surge 1.3-1.7 m/s, turning at 0.1 rad/s (the heading crosses pi near 6 s, kept
    continuous), pitching +-6 deg, diving to 2.7 m and back (RK4 with 10 substeps per sample)."""
    x = np.array([0.0, 0.0, 0.2, 0.0, psi0, *_velocities(0.0)])
    out = [x.copy()]
    h = TS / 10

    def d(y, t):
        y = y.copy()
        y[5:] = _velocities(t)
        return f(y)[:5]

    for k in range(n - 1):
        for s in range(10):
            t = (10 * k + s) * h
            k1 = d(x, t)
            y = x.copy()
            y[:5] += h / 2 * k1
            k2 = d(y, t + h / 2)
            y = x.copy()
            y[:5] += h / 2 * k2
            k3 = d(y, t + h / 2)
            y = x.copy()
            y[:5] += h * k3
            k4 = d(y, t + h)
            x[:5] += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            x[5:] = _velocities(t + h)
        out.append(x.copy())
    return np.array(out)


SENSORS = {
    "enabled": True,
    "seed": 11,
    "estimator": "ekf",
    "depth": {"noise": 0.05, "bias": 0.02, "rate": 5.0},
    "pitch": {"noise": 0.5},
    "heading": {"noise": 2.0, "rate": 5.0},
    "gyro": {"noise": 0.3},
    "dvl": {"noise": 0.02, "rate": 2.0},
    "position": {"noise": 1.5, "rate": 1.0, "max_depth": 0.5},
}


def run_ekf(sensors: Sensors, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Navigation states (n, N_NAVSTATE) and seen views (n, N_VIEW) of our filter over the true views."""
    nav = sensors.pack(TS)
    ns, out = np.zeros(N_NAVSTATE), np.empty(N_VIEW)
    navigation_init(nav, ns, truth[0])
    states, seen = np.empty((len(truth), N_NAVSTATE)), np.empty((len(truth), N_VIEW))
    for k in range(len(truth)):
        navigation_sample(nav, ns, truth[k], k, TS, out)
        states[k], seen[k] = ns, out
    return states, seen


class KinematicEKF(ExtendedKalmanFilter):
    """filterpy's EKF with the forward-Euler prediction of the state (F and Q are set before each predict)."""

    def predict_x(self, u=0):
        self.x = self.x + TS * f(self.x)


@pytest.fixture(scope="module")
def compared():
    truth = trajectory()
    sensors = Sensors(**SENSORS)
    nav = sensors.pack(TS)
    states, seen = run_ekf(sensors, truth)
    noise = nav[NAV.noise : NAV.noise + N_VIEW]
    period = nav[NAV.period : NAV.period + N_VIEW].astype(int)
    r_diag = np.maximum(noise**2, R_FLOOR)
    ref = KinematicEKF(dim_x=N_VIEW, dim_z=1)
    ref.x = truth[0].copy()
    ref.P = np.diag(nav[NAV.initial_var : NAV.initial_var + N_VIEW])
    ref.Q = np.diag(nav[NAV.process_psd : NAV.process_psd + N_VIEW]) * TS
    xs, ps, kappa, counts = [], [], [], []
    for k in range(N):
        if k > 0:
            ref.F = np.eye(N_VIEW) + TS * jacobian(ref.x)
            ref.predict()
        surfaced = truth[k, VIEW.z] <= 0.5
        ids = [j for j in range(N_VIEW) if k % period[j] == 0 and (j not in (VIEW.x, VIEW.y) or surfaced)]
        assert list(np.flatnonzero(states[k, NAVSTATE.fresh : NAVSTATE.fresh + N_VIEW])) == ids
        z = states[k, NAVSTATE.held + np.array(ids)]
        h = np.eye(N_VIEW)[ids]
        psi_rows = [m for m, j in enumerate(ids) if j == VIEW.psi]

        def residual(a, b, psi_rows=psi_rows):
            d = a - b
            for m in psi_rows:
                d[m] = wrap(d[m])
            return d

        ref.update(z, lambda x, h=h: h, lambda x, h=h: h @ x, R=np.diag(r_diag[ids]), residual=residual)
        d = np.sqrt(np.diag(ref.S))
        kappa.append(np.linalg.cond(ref.S / np.outer(d, d)))
        xs.append(ref.x.copy())
        ps.append(ref.P.copy())
        counts.append(len(ids))
    return truth, states, seen, np.array(xs), np.array(ps), max(kappa), counts


def test_the_comparison_covers_what_it_claims(compared):
    truth, states, _, _, _, _, counts = compared
    fixes = [k for k in range(N) if k % 10 == 0 and truth[k, VIEW.z] <= 0.5]
    assert 4 <= len(fixes) <= N // 10 - 4  # position fixes part of the time only
    assert min(counts) >= 3 and max(counts) == N_VIEW  # between 3 and all 10 measurements in one sample
    assert truth[0, VIEW.psi] < math.pi < truth[-1, VIEW.psi]  # the heading crosses +-pi (wrapped readings jump)
    psi_read = states[:, NAVSTATE.held + VIEW.psi]
    assert np.max(np.abs(np.diff(psi_read))) > math.pi


def test_estimates_and_covariances_agree_with_filterpy_to_rounding(compared):
    _, states, seen, xs, ps, kappa, _ = compared
    x_ours, p_ours = states[:, XHAT], states[:, COV].reshape(N, N_VIEW, N_VIEW)
    assert np.array_equal(seen, x_ours)  # the controllers see the estimate
    sd = np.sqrt(np.einsum("kii->ki", ps))
    # Tolerance, from the sizes of the computation: both filters do the same arithmetic in a different order, each
    # result a sum of at most n = 10 products, so one sample differs by at most ~ n eps relative (Higham's gamma_n),
    # times the condition of the innovation covariance filterpy inverts (kappa, after scaling S to a unit diagonal:
    # a diagonal scaling costs no accuracy). Summed over the N samples without any of the decay a stable filter
    # gives: N n eps kappa (1.5e-12 here). Errors are relative to each entry's scale: max(|x_i|, sigma_i) for the
    # state, sigma_i sigma_j for the covariance.
    tol = N * N_VIEW * EPS * kappa
    assert tol < 1e-11
    x_scale = np.maximum(np.abs(xs), sd)
    assert np.max(np.abs(x_ours - xs) / x_scale) <= tol
    p_scale = np.einsum("ki,kj->kij", sd, sd)
    assert np.max(np.abs(p_ours - ps) / p_scale) <= tol
    assert np.array_equal(p_ours, np.transpose(p_ours, (0, 2, 1)))  # ours is exactly symmetric


def test_the_filter_tracks_the_vehicle(compared):
    truth, states, _, _, ps, _, _ = compared
    err = states[:, XHAT] - truth
    sd = np.sqrt(np.einsum("kii->ki", ps))
    # the estimate is consistent: the normalised errors of the second half have a mean square of about 1 or less
    # (the vehicle's smooth velocities are tamer than the filter's random walks; the depth sensor's 2 cm bias is
    # within its 5 cm noise); 9 is an error of 3 standard deviations on average, while a 2 pi heading slip or a
    # diverged filter gives orders of magnitude more
    nees = np.mean((err[N // 2 :] / sd[N // 2 :]) ** 2, axis=0)
    assert np.all(nees < 9.0), nees


# --- sanity ---------------------------------------------------------------------------------------------------------
def _pos_var(states: np.ndarray) -> np.ndarray:
    return states[:, NAVSTATE.cov + VIEW.x * (N_VIEW + 1)] + states[:, NAVSTATE.cov + VIEW.y * (N_VIEW + 1)]


def test_without_fixes_the_position_variance_grows_and_with_them_it_is_bounded():
    truth = trajectory(psi0=0.3)
    truth[:, VIEW.z] = 0.0  # at the surface all the time: fixes always available
    no_fix, _ = run_ekf(Sensors(**{**SENSORS, "position": {"enabled": False}}), truth)
    fix, _ = run_ekf(Sensors(**SENSORS), truth)
    grow, held = _pos_var(no_fix), _pos_var(fix)
    # dead reckoning: the variance increases over every second (updates of the other channels may lower it a
    # little through correlations within a second, never over one). It is at least the initial variance plus the
    # process noise on x and y, (P0 + q t) per axis: x0 and that noise affect nothing that is measured, so no
    # update can remove them (rel 1e-12 for rounding)
    assert np.all(grow[10::10] > grow[:-10:10])
    q = Sensors().ekf.position_psd
    k = np.arange(N)
    assert np.all(grow >= (grow[0] + 2.0 * q * TS * k) * (1.0 - 1e-12))
    assert grow[-1] - grow[0] > 5.0 * 2.0 * q * TS * (N - 1)  # and the velocity and heading errors add more
    # with a fix every second (R = 1.5^2 m^2 on x and on y): after each fix each variance is at most R (the
    # posterior of a direct measurement), it never again reaches its early peak, and ends below the initial
    # variance that dead reckoning can only exceed
    pxx = fix[:, NAVSTATE.cov + VIEW.x * (N_VIEW + 1)]
    pyy = fix[:, NAVSTATE.cov + VIEW.y * (N_VIEW + 1)]
    assert np.all(pxx[::10] <= 1.5**2) and np.all(pyy[::10] <= 1.5**2)
    assert np.max(held[N // 2 :]) <= np.max(held[: N // 2])
    assert held[-1] < grow[0] < grow[-1]


def test_the_estimated_heading_crosses_pi_without_a_jump():
    truth = trajectory(psi0=3.0)  # crosses pi after about 1.4 s
    states, seen = run_ekf(Sensors(**SENSORS), truth)
    psi_hat = seen[:, VIEW.psi]
    assert psi_hat[0] < math.pi < psi_hat[-1]  # continuous, not wrapped
    # one sample moves the heading by r ts (0.01 rad) plus an update; a wrap slip would be 2 pi
    assert np.max(np.abs(np.diff(psi_hat))) < 0.1
    assert np.max(np.abs(psi_hat - truth[:, VIEW.psi])) < 0.1
    # while the wrapped compass readings do jump
    assert np.max(np.abs(np.diff(states[:, NAVSTATE.held + VIEW.psi]))) > math.pi


def test_a_noiseless_channel_neither_divides_by_zero_nor_leaves_a_negative_variance():
    truth = trajectory(n=200, psi0=0.3)
    truth[:, VIEW.z] = np.where(np.arange(200) < 150, 2.0, 0.0)  # dead reckoning, then exact fixes from k = 150
    exact = {c: {"noise": 0.0} for c in ("depth", "pitch", "heading", "gyro", "dvl")}
    fix = {"noise": 0.0, "rate": 1.0, "max_depth": 0.5}
    # no initial uncertainty and no process noise: P stays 0, S = R_FLOOR, the measurements are ignored, no NaN
    zero = {f"{g}_{s}": 0.0 for g in ("position", "attitude", "velocity", "rate") for s in ("psd", "sigma")}
    states, seen = run_ekf(Sensors(**{**SENSORS, **exact, "position": fix, "ekf": zero}), truth)
    assert np.all(np.isfinite(states)) and np.all(states[:, COV] == 0.0)
    # a large position variance (100 m) collapsed by an exact fix: P R / (P + R) with R = R_FLOOR, positive, and
    # the estimate moves onto the fix (to within the fix's own 1e-6 m)
    states, seen = run_ekf(Sensors(**{**SENSORS, **exact, "position": fix, "ekf": {"position_sigma": 100.0}}), truth)
    pxx = states[:, NAVSTATE.cov + VIEW.x * (N_VIEW + 1)]
    assert pxx[149] > 1e3
    assert 0.0 < pxx[150] <= R_FLOOR
    assert np.all(np.einsum("kii->ki", states[:, COV].reshape(-1, N_VIEW, N_VIEW)) >= 0.0)
    assert abs(seen[150, VIEW.x] - truth[150, VIEW.x]) < 1e-5
