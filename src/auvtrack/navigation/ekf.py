"""The navigation EKF: vehicle-independent kinematics with random-walk velocities, scalar sequential updates.

State: the autopilot view ``x = (x, y, z, theta, psi, u, v, w, q, r)`` (:data:`~auvtrack.navigation.layouts.VIEW`,
SI units, radians), estimate and covariance kept in a navigation state row
(:data:`~auvtrack.navigation.layouts.NAVSTATE`). The process model is the kinematics of the 5-DOF frame without
roll, which every vehicle model shares, so the filter needs no vehicle parameters:

    x'     = u cos(psi) cos(theta) - v sin(psi) + w cos(psi) sin(theta)
    y'     = u sin(psi) cos(theta) + v cos(psi) + w sin(psi) sin(theta)
    z'     = -u sin(theta) + w cos(theta)
    theta' = q
    psi'   = r / cos(theta)
    u, v, w, q, r: random walks (derivative 0 plus white noise)

discretised by forward Euler over the sample time ``ts``: ``x_{k+1} = x_k + ts f(x_k)``,
``F = I + ts df/dx`` (the analytic Jacobian at ``x_k``), ``P_{k+1} = F P_k F^T + Q ts`` with ``Q`` the diagonal of
process-noise spectral densities (``NAV.process_psd``). ``psi' = r / cos(theta)`` is singular at theta = +-90
deg, which no vehicle here reaches (the kernel stops a run beyond 85 deg).

Every measurement is one view component, so ``H`` is a unit row and the update is a scalar one per measurement,
applied in sequence: with independent measurement noises this equals the vector update with all of a sample's
measurements (tested against filterpy, whose update is Joseph's form with ``inv(S)``). The covariance update is
``P - K H P``, written so that ``P`` stays exactly symmetric and the measured component's variance cannot
cancel to a negative number (:func:`ekf_update`): about 100 multiply-adds per measurement; the Joseph form
differs from it only by rounding. ``R`` is the noise variance with a floor :data:`R_FLOOR`, so that a noiseless
channel (noise 0) does not make ``S = P_ii + R`` zero when ``P_ii`` is 0. The heading innovation is wrapped to
(-pi, pi]; the estimate's heading is not wrapped (it stays continuous across +-pi, as the vehicle's own heading).

Nothing here allocates: the prediction is done in place on the covariance, using the sparsity of ``F`` (only the
rows of x, y, z, theta, psi differ from the identity), and the update in place too.
"""

from __future__ import annotations

import math

from numba import njit

from auvtrack.control.laws import wrap_angle
from auvtrack.model import paper5dof
from auvtrack.navigation.layouts import N_VIEW, NAV, NAVSTATE, VIEW

R_FLOOR = 1e-12
"""Floor of a measurement's noise variance [view units^2]: a standard deviation of 1e-6 (1 um, 1 urad, 1 um/s,
1 urad/s), far below any real sensor's, so it changes no realistic filter; it keeps ``S >= 1e-12 > 0``."""

_X, _P = NAVSTATE.x_hat, NAVSTATE.cov
_N = N_VIEW


@njit(cache=True, _nrt=False)
def ekf_predict(nav, ns, ts):
    """Predict the estimate and covariance of a navigation state one sample ahead, in place.

    ``x <- x + ts f(x)``, ``P <- F P F^T + Q ts`` with ``F = I + ts df/dx`` at the prior ``x``. ``F - I`` has
    non-zeros only in the rows of x, y, z, theta, psi (16 entries), so ``F P`` changes only those five rows and
    ``(F P) F^T`` only those five columns (each step reads the old entries it needs before writing); rows 5..9
    of the result and the 5 x 5 block's lower triangle are mirrored, so ``P`` stays exactly symmetric. About 250
    multiply-adds instead of the 2000 of two dense 10 x 10 products.

    Parameters
    ----------
    nav : ndarray, shape (N_NAV,)
        Packed sensors (``process_psd``, view units^2/s).
    ns : ndarray, shape (N_NAVSTATE,)
        Navigation state; ``x_hat`` and ``cov`` are advanced.
    ts : float
        Sample time [s].
    """
    th, ps = ns[_X + VIEW.theta], ns[_X + VIEW.psi]
    u, w = ns[_X + VIEW.u], ns[_X + VIEW.w]
    cth, sth = math.cos(th), math.sin(th)
    cps, sps = math.cos(ps), math.sin(ps)
    # f of the view: the view is laid out as the 5-DOF model's state, so its kinematics J(eta) nu are that model's
    xd, yd, zd, thd, psd = paper5dof.kinematics(ns[_X : _X + _N])
    sec = 1.0 / cth

    # G = F - I = ts df/dx, its 16 non-zeros (row, column of the view)
    g03, g04, g05, g06, g07 = ts * (-u * cps * sth + w * cps * cth), -ts * yd, ts * cps * cth, -ts * sps, ts * cps * sth
    g13, g14, g15, g16, g17 = ts * (-u * sps * sth + w * sps * cth), ts * xd, ts * sps * cth, ts * cps, ts * sps * sth
    g23, g25, g27 = ts * (-u * cth - w * sth), -ts * sth, ts * cth
    g38 = ts
    g43, g49 = ts * psd * sth * sec, ts * sec

    ns[_X + VIEW.x] += ts * xd
    ns[_X + VIEW.y] += ts * yd
    ns[_X + VIEW.z] += ts * zd
    ns[_X + VIEW.theta] = th + ts * thd
    ns[_X + VIEW.psi] = ps + ts * psd

    # A = F P: rows 0..4 change; each column's old entries of rows 3..9 are read before rows 3 and 4 are written
    for c in range(_N):
        col = _P + c
        p3, p4, p5 = ns[col + 3 * _N], ns[col + 4 * _N], ns[col + 5 * _N]
        p6, p7, p8, p9 = ns[col + 6 * _N], ns[col + 7 * _N], ns[col + 8 * _N], ns[col + 9 * _N]
        ns[_P + c] += g03 * p3 + g04 * p4 + g05 * p5 + g06 * p6 + g07 * p7
        ns[_P + _N + c] += g13 * p3 + g14 * p4 + g15 * p5 + g16 * p6 + g17 * p7
        ns[_P + 2 * _N + c] += g23 * p3 + g25 * p5 + g27 * p7
        ns[_P + 4 * _N + c] += g43 * p3 + g49 * p9
        ns[_P + 3 * _N + c] += g38 * p8
    # P = A F^T: columns 0..4 change. Rows 5..9 of A are rows of the old (symmetric) P, so their new columns 0..4
    # equal the new rows 0..4 in columns 5..9 (A's, untouched by this step): mirrored below, not computed.
    for i in range(5):
        row = _P + i * _N
        a3, a4, a5, a6, a7 = ns[row + 3], ns[row + 4], ns[row + 5], ns[row + 6], ns[row + 7]
        a8, a9 = ns[row + 8], ns[row + 9]
        ns[row] += g03 * a3 + g04 * a4 + g05 * a5 + g06 * a6 + g07 * a7
        ns[row + 1] += g13 * a3 + g14 * a4 + g15 * a5 + g16 * a6 + g17 * a7
        ns[row + 2] += g23 * a3 + g25 * a5 + g27 * a7
        ns[row + 4] += g43 * a3 + g49 * a9
        ns[row + 3] += g38 * a8
    for i in range(5):
        for c in range(i + 1, _N):  # lower triangle of the 5 x 5 block and rows 5..9 of columns 0..4
            ns[_P + c * _N + i] = ns[_P + i * _N + c]
    for i in range(_N):
        ns[_P + i * (_N + 1)] += nav[NAV.process_psd + i] * ts


@njit(cache=True, _nrt=False)
def ekf_update(ns, i, z, r):
    """Update a navigation state with one measurement ``z`` of view component ``i`` (``H = e_i``), in place.

    ``S = P_ii + r``, ``K = P e_i / S``, ``x += K y`` with the innovation ``y = z - x_i`` (wrapped to (-pi, pi]
    for the heading), ``P -= K e_i^T P``: entry ``(j, l)`` becomes ``P_jl - (P_ji P_il) / S``, computed with the
    product ``P_ji P_il`` first so that it is the same number for ``(l, j)`` and ``P`` stays exactly symmetric.
    The row and column of ``i`` are ``P_il r / S`` instead (the same value without the cancellation of
    ``P_il - P_ii P_il / S``): a precise sensor collapsing a large variance leaves it ``P_ii r / S > 0``, not a
    rounding residue that may be negative. Row ``i`` is read until it is updated last.

    Parameters
    ----------
    ns : ndarray, shape (N_NAVSTATE,)
        Navigation state; ``x_hat`` and ``cov`` are updated.
    i : int
        View component measured.
    z : float
        The measurement, in the component's unit (m, rad, m/s, rad/s).
    r : float
        Its noise variance (> 0; the caller applies :data:`R_FLOOR`) [unit^2].
    """
    ri = _P + i * _N  # row i of P (= column i: P is symmetric)
    inv_s = 1.0 / (ns[ri + i] + r)
    y = z - ns[_X + i]
    if i == VIEW.psi:
        y = wrap_angle(y)
    ky = inv_s * y
    for j in range(_N):
        ns[_X + j] += ns[ri + j] * ky
    for j in range(_N):  # rows other than i, every column (column i is overwritten below)
        if j == i:
            continue
        rj, pij = _P + j * _N, ns[ri + j]
        for m in range(_N):
            ns[rj + m] -= (pij * ns[ri + m]) * inv_s
    g = r * inv_s  # 1 - K_i without cancellation
    for j in range(_N):
        if j != i:
            ns[_P + j * _N + i] = ns[ri + j] * g
    for m in range(_N):
        ns[ri + m] *= g
