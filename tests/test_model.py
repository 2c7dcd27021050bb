"""The 5-DOF model: hand-worked derivatives, batch == single, shape handling, and the analytic linearisation.

Expected values are worked out by hand from paper-notes section 1 with the paper's numbers:
m11 = 215, m22 = m33 = 265, m55 = 160, m66 = 80, GM_L*B = 0.02*3626 = 72.52,
d11 = 70 + 100|u|, d22 = 100 + 200|v|, d33 = 100 + 200|w|, d55 = 50 + 100|q|, d66 = 50 + 50|r|.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from auvtrack.model import cruise_point, derivatives, linearize, paper_auv

K = 72.52  # GM_L * B [N m]


def test_paper_numbers():
    p = paper_auv()
    assert p.inertia() == {"m11": 215.0, "m22": 265.0, "m33": 265.0, "m55": 160.0, "m66": 80.0}
    assert p.restoring == pytest.approx(72.52, rel=1e-15)


def test_at_rest_pure_inputs():
    # At rest every velocity term vanishes: u' = 100/215, q' = 10/160, r' = 5/80, the rest 0.
    f = derivatives(np.zeros(10), [100.0, 10.0, 5.0], paper_auv())
    expected = np.zeros(10)
    expected[5] = 100.0 / 215.0
    expected[8] = 10.0 / 160.0
    expected[9] = 5.0 / 80.0
    assert_allclose(f, expected, rtol=1e-15, atol=0)


def test_surge_yaw_pitched_state():
    # u=1, theta=0.1, psi=0.5, r=0.2, v=w=q=0, tau=(100, 10, 5)
    s = np.zeros(10)
    s[3], s[4], s[5], s[9] = 0.1, 0.5, 1.0, 0.2
    f = derivatives(s, [100.0, 10.0, 5.0], paper_auv())
    expected = [
        math.cos(0.5) * math.cos(0.1),  # x' = u cos(psi) cos(theta)
        math.sin(0.5) * math.cos(0.1),  # y' = u sin(psi) cos(theta)
        -math.sin(0.1),  # z' = -u sin(theta)
        0.0,  # theta' = q
        0.2 / math.cos(0.1),  # psi' = r / cos(theta)
        (-(70 + 100 * 1) * 1 + 100) / 215,  # u' = (-d11 u + tau_u)/m11 = -70/215
        (-215 * 1 * 0.2) / 265,  # v' = -m11 u r / m22 = -43/265
        0.0,  # w' = m11 u q / m33 = 0
        (-K * math.sin(0.1) + 10) / 160,  # q' = (-GM_L B sin(theta) + tau_q)/m55
        (-(50 + 50 * 0.2) * 0.2 + 5) / 80,  # r' = (-d66 r + tau_r)/m66 = -7/80
    ]
    assert_allclose(f, expected, rtol=1e-14, atol=1e-16)
    assert f[5] == pytest.approx(-70 / 215, rel=1e-15)
    assert f[9] == pytest.approx(-7 / 80, rel=1e-15)


def test_generic_state_all_couplings():
    # u=1.2, v=-0.3, w=0.2, q=-0.1, r=0.15, theta=-0.2, psi=2.0, tau=(300, -20, 40)
    u, v, w, q, r, th, ps = 1.2, -0.3, 0.2, -0.1, 0.15, -0.2, 2.0
    s = np.array([3.0, -4.0, 5.0, th, ps, u, v, w, q, r])
    f = derivatives(s, [300.0, -20.0, 40.0], paper_auv())
    # u': (265*(-0.3)*0.15 - 265*0.2*(-0.1) - (70+120)*1.2 + 300)/215 = (-11.925 + 5.3 - 228 + 300)/215
    # v': (-215*1.2*0.15 - (100+60)*(-0.3))/265 = (-38.7 + 48)/265
    # w': (215*1.2*(-0.1) - (100+40)*0.2)/265 = (-25.8 - 28)/265
    # q': ((265-215)*1.2*0.2 - (50+10)*(-0.1) - 72.52 sin(-0.2) - 20)/160 = (12 + 6 - 20 + 72.52 sin 0.2)/160
    # r': ((215-265)*1.2*(-0.3) - (50+7.5)*0.15 + 40)/80 = (18 - 8.625 + 40)/80
    expected = [
        1.2 * math.cos(2) * math.cos(0.2) + 0.3 * math.sin(2) - 0.2 * math.cos(2) * math.sin(0.2),
        1.2 * math.sin(2) * math.cos(0.2) - 0.3 * math.cos(2) - 0.2 * math.sin(2) * math.sin(0.2),
        1.2 * math.sin(0.2) + 0.2 * math.cos(0.2),
        -0.1,
        0.15 / math.cos(0.2),
        65.375 / 215,
        9.3 / 265,
        -53.8 / 265,
        (-2 + K * math.sin(0.2)) / 160,
        49.375 / 80,
    ]
    assert_allclose(f, expected, rtol=1e-13, atol=1e-15)


def test_damping_uses_magnitude_when_reversing():
    # u = -1.5, all else 0: d11 = 70 + 100*|-1.5| = 220, u' = -d11 u / m11 = +220*1.5/215 (opposes motion)
    s = np.zeros(10)
    s[5] = -1.5
    assert derivatives(s, [0, 0, 0], paper_auv())[5] == pytest.approx(220 * 1.5 / 215, rel=1e-15)
    s = np.zeros(10)
    s[8] = -0.4  # d55 = 50 + 100*0.4 = 90; q' = -90*(-0.4)/160
    assert derivatives(s, [0, 0, 0], paper_auv())[8] == pytest.approx(36 / 160, rel=1e-15)


def _random_states(n, seed=0):
    rng = np.random.default_rng(seed)
    s = rng.uniform(-2, 2, size=(n, 10))
    s[:, 3] = rng.uniform(-1.2, 1.2, n)
    return s


def test_batch_equals_single_exactly():
    states = _random_states(64)
    rng = np.random.default_rng(1)
    taus = rng.uniform(-500, 500, size=(64, 3))
    p = paper_auv()
    batch = derivatives(states, taus, p)
    one_by_one = np.stack([derivatives(states[i], taus[i], p) for i in range(64)])
    assert batch.shape == (64, 10)
    assert np.array_equal(batch, one_by_one)


def test_shape_handling():
    p = paper_auv()
    p2 = p.with_added_mass_scale(1.2)
    states = _random_states(5)
    tau = np.array([100.0, -10.0, 20.0])
    assert derivatives(states[0], tau, p).shape == (10,)
    # (N,10) with one (3,) input: the input is used for every row
    b = derivatives(states, tau, p)
    assert np.array_equal(b, np.stack([derivatives(s, tau, p) for s in states]))
    # (N,10) with (N,3)
    taus = np.outer(np.arange(1, 6), tau)
    b = derivatives(states, taus, p)
    assert np.array_equal(b, np.stack([derivatives(s, t, p) for s, t in zip(states, taus, strict=True)]))
    # a list of VehicleParams, one per row
    vehicles = [p, p2, p, p2, p2]
    b = derivatives(states, tau, vehicles)
    assert np.array_equal(b, np.stack([derivatives(s, tau, v) for s, v in zip(states, vehicles, strict=True)]))
    assert not np.array_equal(b[1], derivatives(states[1], tau, p))  # the second vehicle really is used
    # packed arrays, (N_PARAMS,) and (N, N_PARAMS)
    assert np.array_equal(derivatives(states, tau, p.pack()), derivatives(states, tau, p))
    packed = np.stack([v.pack() for v in vehicles])
    assert np.array_equal(derivatives(states, tau, packed), derivatives(states, tau, vehicles))
    # lists are accepted as array_like
    assert np.array_equal(derivatives(list(states[0]), list(tau), p), derivatives(states[0], tau, p))


@pytest.mark.parametrize(
    ("state", "tau", "params"),
    [
        (np.zeros(9), np.zeros(3), None),
        (np.zeros((4, 11)), np.zeros(3), None),
        (np.zeros(10), np.zeros(4), None),
        (np.zeros((4, 10)), np.zeros((5, 3)), None),
        (np.zeros((4, 10)), np.zeros((4, 2)), None),
        (np.zeros((3, 10)), np.zeros(3), "two"),
        (np.zeros((3, 10)), np.zeros(3), "badpack"),
    ],
)
def test_bad_shapes_raise(state, tau, params):
    p = paper_auv()
    if params is None:
        params = p
    elif params == "two":
        params = [p, p]
    else:
        params = np.zeros(7)
    with pytest.raises(ValueError):
        derivatives(state, tau, params)


# ----------------------------------------------------------------------------- linearisation


def central_jacobian(state, tau, params, h):
    """Central differences of ``derivatives`` in the state and in the input."""
    state = np.asarray(state, dtype=float)
    tau = np.asarray(tau, dtype=float)
    A = np.empty((10, 10))
    for j in range(10):
        e = np.zeros(10)
        e[j] = h
        A[:, j] = (derivatives(state + e, tau, params) - derivatives(state - e, tau, params)) / (2 * h)
    B = np.empty((10, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = h * 100
        B[:, j] = (derivatives(state, tau + e, params) - derivatives(state, tau - e, params)) / (2 * h * 100)
    return A, B


def numeric_jacobian(state, tau, params, h=1e-5):
    """Central differences with one Richardson step, 2 D(h/2) - D(h).

    At a velocity of exactly zero the quadratic damping (a + b|x|) x has a kink in its second derivative
    and the central difference is a + b h (first-order error b h, not h^2); the extrapolation removes that
    term exactly and keeps the O(h^2) error elsewhere.
    """
    A1, B1 = central_jacobian(state, tau, params, h)
    A2, B2 = central_jacobian(state, tau, params, h / 2)
    return 2 * A2 - A1, 2 * B2 - B1


def _check_lin(state, tau, A, B):
    An, Bn = numeric_jacobian(state, tau, paper_auv())
    # central difference error ~ h^2 f''' plus roundoff eps*|f|/h ~ 1e-10: 1e-7 is far below any entry
    assert_allclose(A, An, rtol=1e-7, atol=1e-7)
    assert_allclose(B, Bn, rtol=1e-7, atol=1e-9)


def test_linearize_at_rest():
    A, B = linearize(paper_auv())
    _check_lin(np.zeros(10), np.zeros(3), A, B)
    # by hand: u' = -70/215 u, q' = (-50 q - 72.52 theta)/160, r' = -50/80 r
    assert A[5, 5] == pytest.approx(-70 / 215)
    assert A[8, 3] == pytest.approx(-K / 160)
    assert A[8, 8] == pytest.approx(-50 / 160)
    assert A[9, 9] == pytest.approx(-50 / 80)
    assert B[5, 0] == pytest.approx(1 / 215) and B[8, 1] == pytest.approx(1 / 160)


def test_linearize_at_cruise():
    p = paper_auv()
    x0, tau0 = cruise_point(p, 1.5)
    assert tau0[0] == pytest.approx((70 + 150) * 1.5)
    assert_allclose(derivatives(x0, tau0, p)[3:], 0.0, atol=1e-13)  # an equilibrium (except x' = U)
    A, B = linearize(p, speed=1.5)
    _check_lin(x0, tau0, A, B)
    assert A[5, 5] == pytest.approx(-(70 + 2 * 100 * 1.5) / 215)  # d(d11 u)/du = a + 2 b |u|
    assert A[6, 9] == pytest.approx(-215 * 1.5 / 265)


def test_linearize_generic_state():
    # all velocities well away from zero, so that the |.| kinks are not straddled by the difference
    s = np.array([3.0, -4.0, 5.0, -0.2, 2.0, 1.2, -0.3, 0.2, -0.1, 0.15])
    tau = np.array([300.0, -20.0, 40.0])
    A, B = linearize(paper_auv(), s, tau)
    _check_lin(s, tau, A, B)
    s2 = np.array([-1.0, 2.0, 0.5, 0.4, -1.0, -0.8, 0.5, -0.6, 0.3, -0.4])
    A2, B2 = linearize(paper_auv(), s2)
    _check_lin(s2, tau, A2, B2)
    with pytest.raises(ValueError):
        linearize(paper_auv(), np.zeros(9))
