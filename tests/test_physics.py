"""Physical laws of the 5-DOF model, checked along trajectories of the kernel's RK4 step.

Energy. With nu = (u, v, w, q, r), M = diag(m11, m22, m33, m55, m66) and tau = 0,

    d/dt (1/2 nu^T M nu) = nu^T (C(nu) nu) - nu^T D(nu) nu - GM_L B sin(theta) q,

and the Coriolis part vanishes identically: u (m22 v r - m33 w q) - v m11 u r + w m11 u q
+ q (m33 - m11) u w + r (m11 - m22) u v = 0. The restoring moment is potential
(V = GM_L B (1 - cos theta), dV/dt = GM_L B sin(theta) q),
so what never increases is the total mechanical energy E = 1/2 nu^T M nu + V, with dE/dt = -nu^T D nu <= 0.
The kinetic energy alone can increase (a pitched vehicle at rest starts to swing back), which is checked too;
with the restoring term removed (GM_L B = 0 in the packed vector) the kinetic energy alone never increases.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvtrack.model import paper_auv
from auvtrack.model.paper5dof import STATE
from auvtrack.model.params import VP
from conftest import rk4_integrate

M_DIAG = np.array([215.0, 265.0, 265.0, 160.0, 80.0])
K = 72.52
H = 0.025  # the kernel's default RK4 step
# RK4 is not exactly dissipative; allow only floating-point rounding of the energy itself
ROUND = 1e-13


def kinetic(traj):
    nu = traj[:, 5:]
    return 0.5 * np.sum(M_DIAG * nu * nu, axis=1)


def total_energy(traj, k=K):
    return kinetic(traj) + k * (1.0 - np.cos(traj[:, 3]))


velocity = st.floats(-2.0, 2.0, allow_nan=False)
rate = st.floats(-1.0, 1.0, allow_nan=False)
moving_state = st.tuples(
    st.floats(-0.8, 0.8), st.floats(-math.pi, math.pi), velocity, velocity, velocity, rate, rate
).filter(lambda s: sum(abs(x) for x in s[2:]) > 0.05)


def _state(t):
    th, ps, u, v, w, q, r = t
    return np.array([0.0, 0.0, 0.0, th, ps, u, v, w, q, r])


@settings(max_examples=25, deadline=None)
@given(moving_state)
def test_mechanical_energy_never_increases(t):
    p = paper_auv().pack()
    traj = rk4_integrate(_state(t), (0.0, 0.0, 0.0), p, H, 600, record=True)
    E = total_energy(traj)
    assert np.all(np.diff(E) <= ROUND * E[0])
    assert E[-1] < E[0]  # and damping really dissipates


@settings(max_examples=25, deadline=None)
@given(moving_state)
def test_kinetic_energy_never_increases_without_restoring(t):
    p = paper_auv().pack()
    p[VP.gmlb] = 0.0
    traj = rk4_integrate(_state(t), (0.0, 0.0, 0.0), p, H, 600, record=True)
    T = kinetic(traj)
    assert np.all(np.diff(T) <= ROUND * T[0])
    assert T[-1] < T[0]


def test_kinetic_energy_can_increase_with_restoring():
    # pitched 0.3 rad, at rest: the restoring moment accelerates q, kinetic energy grows from 0
    s0 = np.zeros(10)
    s0[3] = 0.3
    traj = rk4_integrate(s0, (0.0, 0.0, 0.0), paper_auv().pack(), H, 100, record=True)
    assert kinetic(traj)[-1] > 0.1
    assert total_energy(traj)[-1] < total_energy(traj)[0]


@pytest.mark.parametrize("tau_u", [300.0, -300.0, 650.0])
def test_constant_thrust_settles_at_closed_form_speed(tau_u):
    # (70 + 100 |u*|) u* = tau_u  ->  100 u*^2 + 70 u* - |tau_u| = 0 for the sign of tau_u
    u_star = math.copysign((-70 + math.sqrt(70**2 + 4 * 100 * abs(tau_u))) / 200, tau_u)
    # slowest time constant m11 / (70 + 200 |u*|) < 1 s: 60 s is > 60 time constants
    s = rk4_integrate(np.zeros(10), (tau_u, 0.0, 0.0), paper_auv().pack(), H, 2400)
    assert s[STATE.u] == pytest.approx(u_star, abs=1e-10)
    assert np.all(s[[2, 3, 4, 6, 7, 8, 9]] == 0.0)  # pure surge stays pure


@pytest.mark.parametrize("tau_q", [20.0, -50.0])
def test_constant_pitch_moment_settles_at_closed_form_angle(tau_q):
    # u = 0: 160 q' = -(50 + 100|q|) q - 72.52 sin(theta) + tau_q, equilibrium 72.52 sin(theta*) = tau_q.
    # Linearised: 160 s^2 + 50 s + 72.52 cos(theta*), decay rate 50/320 = 0.156 1/s:
    # 250 s is 39 time constants
    theta_star = math.asin(tau_q / K)
    s = rk4_integrate(np.zeros(10), (0.0, tau_q, 0.0), paper_auv().pack(), 0.05, 5000)
    assert s[STATE.theta] == pytest.approx(theta_star, abs=1e-9)
    assert s[STATE.q] == pytest.approx(0.0, abs=1e-9)


def test_constant_yaw_moment_settles_at_closed_form_rate():
    # u = 0: 80 r' = -(50 + 50 |r|) r + tau_r -> 50 r*^2 + 50 r* - tau_r = 0
    tau_r = 40.0
    r_star = (-50 + math.sqrt(50**2 + 4 * 50 * tau_r)) / 100
    s = rk4_integrate(np.zeros(10), (0.0, 0.0, tau_r), paper_auv().pack(), H, 2400)
    assert s[STATE.r] == pytest.approx(r_star, abs=1e-10)
