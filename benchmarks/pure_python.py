"""A straightforward pure-Python closed loop: the 5-DOF model + RK4 + a PID, with plain floats and ``math``.

This is how Fossen's Python Vehicle Simulator runs a simulation: one Python function call per step, no arrays.
It repeats the SAME equations as the compiled kernel for the speed-loop case (the ``paper/speed`` scenario:
speed PID active, other loops off, no waves), in the same order of operations, so that its trajectory matches
the kernel's to rounding and the timing comparison is like for like:

* controller sample ``ts``, command held over the sample (ZOH), ``n_sub`` RK4 steps of ``ts / n_sub``;
* PID: filtered error rate ``ec_k = a ec_{k-1} + (e_k - e_{k-1}) / (Tf + Ts)``, ``v = Kp e + I + Kd ec``,
  command clamped to the thrust limit, conditional-integration anti-windup ``I += Ts Ki e`` unless saturated
  and pushing further;
* thruster: saturation only (no lag, no rate limit: the defaults).
"""

from __future__ import annotations

import math


def model(s, tau_u, tau_q, tau_r, c):
    """d(state)/dt of the 5-DOF model (paper-notes section 1).

    ``c`` holds m11..m66, the damping magnitudes and GM_L*B (see :func:`coefficients`).
    """
    _x, _y, _z, theta, psi, u, v, w, q, r = s
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    m11, m22, m33, m55, m66 = c["m11"], c["m22"], c["m33"], c["m55"], c["m66"]
    d11 = c["Xu"] + c["Xuu"] * abs(u)
    d22 = c["Yv"] + c["Yvv"] * abs(v)
    d33 = c["Zw"] + c["Zww"] * abs(w)
    d55 = c["Mq"] + c["Mqq"] * abs(q)
    d66 = c["Nr"] + c["Nrr"] * abs(r)
    return [
        u * cp * ct - v * sp + w * cp * st,
        u * sp * ct + v * cp + w * sp * st,
        -u * st + w * ct,
        q,
        r / ct,
        (m22 * v * r - m33 * w * q - d11 * u + tau_u) / m11,
        (-m11 * u * r - d22 * v) / m22,
        (m11 * u * q - d33 * w) / m33,
        ((m33 - m11) * u * w - d55 * q - c["GMLB"] * st + tau_q) / m55,
        ((m11 - m22) * u * v - d66 * r + tau_r) / m66,
    ]


def rk4(s, h, tau_u, tau_q, tau_r, c):
    """One classical RK4 step of size h [s] with the inputs held."""
    k1 = model(s, tau_u, tau_q, tau_r, c)
    k2 = model([si + 0.5 * h * ki for si, ki in zip(s, k1, strict=True)], tau_u, tau_q, tau_r, c)
    k3 = model([si + 0.5 * h * ki for si, ki in zip(s, k2, strict=True)], tau_u, tau_q, tau_r, c)
    k4 = model([si + h * ki for si, ki in zip(s, k3, strict=True)], tau_u, tau_q, tau_r, c)
    return [si + h / 6.0 * (a + 2.0 * b + 2.0 * cc + d) for si, a, b, cc, d in zip(s, k1, k2, k3, k4, strict=True)]


class PID:
    """Parallel PID with a first-order filtered error rate and conditional-integration anti-windup."""

    def __init__(self, kp, ki, kd, tf, limit, i0=0.0):
        self.kp, self.ki, self.kd, self.tf, self.limit = kp, ki, kd, tf, limit
        self.i = i0  # the trim thrust of a trimmed start
        self.e_prev = None
        self.ec = 0.0
        self.v = 0.0
        self.e = 0.0

    def command(self, e, ts):
        if self.e_prev is None:
            self.e_prev = e
        a = self.tf / (self.tf + ts)
        b = 1.0 / (self.tf + ts)
        self.ec = a * self.ec + b * (e - self.e_prev)
        self.e_prev = e
        self.e = e
        self.v = self.kp * e + self.i + self.kd * self.ec
        return min(max(self.v, -self.limit), self.limit)

    def update(self, u_sat, ts):
        inc = self.ki * self.e
        if (self.v > u_sat and inc > 0.0) or (self.v < u_sat and inc < 0.0):
            inc = 0.0
        self.i += ts * inc


def coefficients(vehicle):
    """The model coefficients of a :class:`auvtrack.model.VehicleParams` as plain floats (magnitudes)."""
    m = vehicle.inertia()
    return {
        **m,
        "Xu": -vehicle.X_u, "Xuu": -vehicle.X_uu, "Yv": -vehicle.Y_v, "Yvv": -vehicle.Y_vv,
        "Zw": -vehicle.Z_w, "Zww": -vehicle.Z_ww, "Mq": -vehicle.M_q, "Mqq": -vehicle.M_qq,
        "Nr": -vehicle.N_r, "Nrr": -vehicle.N_rr, "GMLB": vehicle.GM_L * vehicle.B,
    }  # fmt: skip


def simulate_speed_pid(c, x0, u_ref, ts, n_sub, kp, ki, kd, tf, tau_u_max, lag=0.0, rate=math.inf, trim=0.0):
    """Closed loop of the speed PID; returns the list of states at the sample instants (before each step).

    ``lag`` [s] and ``rate`` [N/s]: the thruster's first-order lag and rate limit; ``trim`` [N]: the thrust of a
    trimmed start (integrator and thruster start there).
    """
    s = [float(x) for x in x0]
    pid = PID(kp, ki, kd, tf, tau_u_max, i0=trim)
    act_u = trim
    h = ts / n_sub
    out = []
    for ref in u_ref:
        out.append(s)
        cmd = pid.command(ref - s[5], ts)
        tu = min(max(cmd, -tau_u_max), tau_u_max)
        step = tu - act_u
        if lag > 0.0:
            step *= 1.0 - math.exp(-ts / lag)
        act_u = act_u + min(max(step, -rate * ts), rate * ts)  # lag, then rate limit (the kernel's order)
        pid.update(tu, ts)
        for _ in range(n_sub):
            s = rk4(s, h, act_u, 0.0, 0.0, c)
    return out
