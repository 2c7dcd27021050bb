"""The compiled PID law (``loop_command`` + ``loop_update``): closed forms, anti-windup, and the kernel.

Plant: m y' + d y = u, integrated exactly over each sample with the command held (ZOH):
y_{k+1} = a y_k + (1 - a) u_k / d, a = exp(-d Ts / m).

The compiled PID, with e_k = r_k - y_k, is v_k = Kp e_k + I_k + Kd ec_k, I_{k+1} = I_k + Ts Ki e_k and
ec_k = (Tf ec_{k-1} + e_k - e_{k-1}) / (Tf + Ts), i.e. in z:

    C(z) = Kp + Ki Ts / (z - 1) + Kd (z - 1) / ((Tf + Ts) z - Tf).

The independent reference is python-control: ``c2d(P, Ts, "zoh")``, ``feedback(C P, 1)``, ``forced_response``.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

import auvtrack
from auvtrack.control.laws import N_CS, loop_command, loop_update
from auvtrack.control.spec import Autopilot, PIDSpec
from auvtrack.fuzzy.compiled import empty_bank
from auvtrack.model.actuators import ActuatorConfig

BANK = empty_bank()


def pid_row(**kw):
    return Autopilot(speed=PIDSpec(**kw)).pack(ActuatorConfig(), {})[0]


def run_loop(cp, m, d, ts, ref, limit=math.inf):
    """Closed loop of the compiled PID and the exact ZOH plant; returns (y_k, u_k)."""
    cs = np.zeros(N_CS)
    a = math.exp(-d * ts / m)
    y = 0.0
    ys, us = np.empty(len(ref)), np.empty(len(ref))
    for k, r in enumerate(ref):
        u = loop_command(cp, cs, BANK, r - y, y, ts)
        u_sat = min(max(u, -limit), limit)
        loop_update(cp, cs, u_sat, ts)
        ys[k], us[k] = y, u_sat
        y = a * y + (1 - a) * u_sat / d
    return ys, us


def discrete_reference(m, d, ts, kp, ki, kd, tf, ref):
    P = control.c2d(control.tf([1.0], [m, d]), ts, method="zoh")
    z = control.tf([1.0, 0.0], [1.0], ts)
    C = kp + ki * ts / (z - 1)
    if kd:
        C = C + kd * (z - 1) / ((tf + ts) * z - tf)
    T = control.feedback(C * P, 1)
    resp = control.forced_response(T, T=np.arange(len(ref)) * ts, U=ref)
    return np.asarray(resp.outputs).ravel()


def test_pi_step_matches_discrete_closed_loop():
    # speed loop of the paper: m11 = 215, d = 70 (linear surge damping), Kp = 100, Ki = 20, Ts = 0.05
    m, d, ts, kp, ki = 215.0, 70.0, 0.05, 100.0, 20.0
    cp = pid_row(kp=kp, ki=ki, kd=0.0, derivative_filter=0.0, output_limit=1e12)
    ref = np.ones(1200)
    y, _ = run_loop(cp, m, d, ts, ref)
    y_ref = discrete_reference(m, d, ts, kp, ki, 0.0, 0.0, ref)
    np.testing.assert_allclose(y, y_ref, atol=1e-9, rtol=0)
    assert y[-1] == pytest.approx(1.0, abs=1e-3)  # integral action removes the offset


def test_pi_step_matches_continuous_closed_form():
    # Small Ts: the loop tends to the continuous PI loop m y'' + (d + Kp) y' + Ki y = Kp r' + Ki r.
    # With r = step: poles s1,2 of m s^2 + (d+Kp) s + Ki, y(t) = 1 + c1 e^{s1 t} + c2 e^{s2 t}, y(0)=0,
    # y'(0+) = Kp/m (the P kick).  The discrete loop's error is O(Ts).
    m, d, kp, ki, ts = 215.0, 70.0, 100.0, 20.0, 1e-3
    cp = pid_row(kp=kp, ki=ki, kd=0.0, derivative_filter=0.0, output_limit=1e12)
    n = 20000
    y, _ = run_loop(cp, m, d, ts, np.ones(n))
    t = np.arange(n) * ts
    s1, s2 = np.roots([m, d + kp, ki])
    # c1 + c2 = -1, c1 s1 + c2 s2 = kp/m
    c1 = (kp / m + s2) / (s1 - s2)
    c2 = -1.0 - c1
    y_c = 1 + c1 * np.exp(s1 * t) + c2 * np.exp(s2 * t)
    err = np.max(np.abs(y - y_c.real))
    assert err < 2 * ts  # first order in Ts (measured 0.5 Ts)
    y2, _ = run_loop(cp, m, d, ts / 2, np.ones(2 * n))
    err2 = np.max(np.abs(y2[::2] - y_c.real))
    assert err2 == pytest.approx(err / 2, rel=0.05)  # and the error halves with Ts: O(Ts), as it must


def test_pid_with_filtered_derivative_matches_discrete_closed_loop():
    # The set-point steps at sample 10 (not 0): the compiled front end starts with e_{-1} = e_0 (no kick at
    # start-up), and with r = y = 0 before the step both descriptions start from rest.
    m, d, ts, kp, ki, kd, tf = 160.0, 50.0, 0.05, 200.0, 1.0, 100.0, 0.1
    cp = pid_row(kp=kp, ki=ki, kd=kd, derivative_filter=tf, output_limit=1e12)
    ref = np.zeros(1000)
    ref[10:] = 0.2
    y, _ = run_loop(cp, m, d, ts, ref)
    y_ref = discrete_reference(m, d, ts, kp, ki, kd, tf, ref)
    np.testing.assert_allclose(y, y_ref, atol=1e-9, rtol=0)


def _overshoot(y, r):
    return (np.max(y) - r) / r


def test_anti_windup_cuts_overshoot():
    # PI on the speed plant (m = 215, d = 70) with Kp = 100, Ki = 50 (unsaturated: 215 s^2 + 170 s + 50,
    # zeta = 0.82, about 1 % overshoot), a big step and a thrust limited to +-500 N: the steady thrust
    # 70*6 = 420 N is reachable, but the transient saturates for seconds and the plain integrator winds up
    # (measured: 11.6 % overshoot without anti-windup, 1.6 % conditional, 3.0 % back-calculation).
    m, d, ts, r = 215.0, 70.0, 0.05, 6.0
    ref = np.full(4000, r)
    over = {}
    for aw in ("none", "conditional", "back_calculation"):
        cp = pid_row(kp=100.0, ki=50.0, kd=0.0, derivative_filter=0.0, anti_windup=aw, output_limit=500.0)
        y, u = run_loop(cp, m, d, ts, ref)
        assert np.max(np.abs(u)) <= 500.0
        assert np.any(u == 500.0)  # the premise: it saturates
        assert y[-1] == pytest.approx(r, abs=1e-3)
        over[aw] = _overshoot(y, r)
    assert over["none"] > 0.05
    assert over["conditional"] < over["none"]
    assert over["back_calculation"] < over["none"]


def test_kernel_speed_loop_integral_action_and_thrust_limit():
    # The shipped plateaus (50 s) are shorter than the PI loop's slow mode needs for 1e-3 (linearised at
    # u = 2: 215 s^2 + 570 s + 20, slow pole -0.036 1/s, 28 s): stretch them to 300 s for the steady state.
    times = [0.0, 300.0, 600.0, 900.0]
    values = [1.0, 2.0, 1.5, 0.5]
    res = auvtrack.simulate(
        "paper/speed", "PID", overrides={"simulation.duration": 1200.0, "reference.speed.times": times}
    )
    t, u, tau_u = res["t"], res["u"], res["tau_u"]
    for t0, v in zip(times, values, strict=True):
        k = np.searchsorted(t, t0 + 299.0)
        assert u[k] == pytest.approx(v, abs=1e-3)
        assert res["u_ref"][k] == v
    assert np.max(np.abs(tau_u)) <= 700.0
    # the shipped scenario also never exceeds the thrust limit
    shipped = auvtrack.simulate("paper/speed", "PID")
    assert np.max(np.abs(shipped["tau_u"])) <= 700.0
    assert np.max(np.abs(shipped["tau_u"])) > 100.0
