"""Convergence order of the kernel's RK4 step (``auvtrack.sim.kernel.rk4_step``).

Two references: scipy's DOP853 at rtol = atol = 1e-12 on ``derivatives`` (a generic coupled case), and the
closed-form solution of pure surge with linear damping only.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auvtrack.model import derivatives, make_vehicle, paper_auv
from auvtrack.model.paper5dof import STATE
from conftest import rk4_integrate

STEPS = (10, 20, 40, 80, 160)


def _slope(hs, errs):
    return np.polyfit(np.log(hs), np.log(errs), 1)[0]


def test_rk4_order_coupled_motion():
    # A moving, turning, pitching, heaving case. Over [0, 4] s the velocities keep their signs
    # (u in [0.97, 1.5], v in [-0.69, -0.3], w in [0.29, 0.41], q in [0.11, 0.34], r in [0.2, 0.71]),
    # so |u|, |v|, ... never pass their kink at zero and the right-hand side is smooth (C-infinity) there:
    # a kink would drop the observed order.
    p = paper_auv()
    s0 = np.array([0.0, 0.0, 0.0, 0.1, 0.3, 1.5, -0.3, 0.3, 0.15, 0.2])
    tau = np.array([300.0, 40.0, 30.0])
    T = 4.0
    sol = solve_ivp(
        lambda t, s: derivatives(s, tau, p),
        (0, T),
        s0,
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        dense_output=True,
    )
    grid = sol.sol(np.linspace(0, T, 401))
    assert np.all(np.sign(grid[5:]).T == np.sign(s0[5:]))  # the premise: no sign change of a velocity
    ref = sol.y[:, -1]
    hs, errs = [], []
    for n in STEPS:
        h = T / n
        s = rk4_integrate(s0, tau, p.pack(), h, n)
        hs.append(h)
        errs.append(np.max(np.abs(s - ref)))
    assert errs[-1] < 1e-7 and errs[-1] > 1e-11  # still far above the reference's own error
    assert _slope(hs, errs) == pytest.approx(4.0, abs=0.3)
    assert np.all(np.diff(errs) < 0)


def test_rk4_order_closed_form_surge():
    # Linear damping only (quadratic coefficients 0): m11 u' = -a u + tau, a = 70, m11 = 215, and v=w=q=r=0
    # stay 0. Closed form, with U = tau/a and lam = a/m11:
    # u(t) = U + (u0 - U) e^{-lam t},  x(t) = U t + (u0 - U) (1 - e^{-lam t}) / lam.
    base = paper_auv().model_dump()
    p = make_vehicle({**base, "X_uu": 0.0, "Y_vv": 0.0, "Z_ww": 0.0, "M_qq": 0.0, "N_rr": 0.0})
    a, m11, tau_u, u0, T = 70.0, 215.0, 350.0, 0.5, 10.0
    U = tau_u / a
    lam = a / m11
    u_exact = U + (u0 - U) * math.exp(-lam * T)
    x_exact = U * T + (u0 - U) / lam * (1 - math.exp(-lam * T))
    s0 = np.zeros(10)
    s0[5] = u0
    hs, errs = [], []
    for n in (5, 10, 20, 40, 80):
        h = T / n
        s = rk4_integrate(s0, (tau_u, 0.0, 0.0), p.pack(), h, n)
        assert np.all(s[[1, 2, 3, 4, 6, 7, 8, 9]] == 0.0)
        hs.append(h)
        errs.append(max(abs(s[STATE.u] - u_exact), abs(s[STATE.x] - x_exact)))
    assert _slope(hs, errs) == pytest.approx(4.0, abs=0.3)
    # the RK4 amplification of a linear ODE is the degree-4 Taylor polynomial of e^{-lam h}: check it exactly
    h = T / 20
    z = -lam * h
    R = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    s = rk4_integrate(s0, (tau_u, 0.0, 0.0), p.pack(), h, 20)
    assert s[STATE.u] == pytest.approx(U + (u0 - U) * R**20, rel=1e-13)
