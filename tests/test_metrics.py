"""Tests of auvtrack.metrics, each on a signal whose answer is known in closed form.

Tolerances are derived from the sampling (interpolation and trapezoidal-rule error bounds), not chosen to
pass.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvtrack import metrics as M
from auvtrack.errors import ConfigError

# (T, dt) pairs with dt <= 0.35 T, so that exp(2 dt / T) <= 2 in the tau63 interpolation bound below.
FIRST_ORDER_CASES = [(0.5, 0.01), (0.5, 0.1), (3.7, 0.05), (3.7, 1.0), (10.0, 0.25), (10.0, 2.0)]
STEPS = [(0.0, 1.0), (2.0, 5.0), (5.0, 2.0), (-1.0, -3.0), (0.3, -0.7)]


def first_order(t, t_step, y0, y1, T, delay=0.0):
    """Exact first-order step response with time constant T [s] and dead time ``delay`` [s]."""
    tau = np.maximum(t - t_step - delay, 0.0)
    return y0 + (y1 - y0) * (1.0 - np.exp(-tau / T))


def second_order(t, t_step, y0, y1, zeta, wn):
    """Exact step response of wn² / (s² + 2 zeta wn s + wn²), 0 < zeta < 1."""
    tau = np.maximum(t - t_step, 0.0)
    wd = wn * math.sqrt(1.0 - zeta**2)
    s = 1.0 - np.exp(-zeta * wn * tau) / math.sqrt(1.0 - zeta**2) * np.sin(wd * tau + math.acos(zeta))
    return y0 + (y1 - y0) * s


def grid(dt, duration):
    return dt * np.arange(round(duration / dt) + 1)


# ---------------------------------------------------------------------------------------------------------
# tau63


@pytest.mark.parametrize("T, dt", FIRST_ORDER_CASES)
@pytest.mark.parametrize("y0, y1", STEPS)
def test_tau63_first_order_on_grid(T, dt, y0, y1):
    t = grid(dt, 3 * dt + 8 * T)
    t_step = t[3]
    tau = M.tau63(t, first_order(t, t_step, y0, y1, T), t_step, y0, y1)
    assert abs(tau - T) <= dt  # within one sample
    # The interpolant of the concave normalised response lies below it, so the crossing is late by at most
    # dt² exp(2 dt/T) / (8 T) <= dt² / (4 T); a nearest-sample answer would not meet this.
    assert T - 1e-12 * T <= tau <= T + dt**2 / (4 * T)


@pytest.mark.parametrize("T, dt", FIRST_ORDER_CASES)
@pytest.mark.parametrize("y0, y1", [(0.0, 1.0), (5.0, 2.0)])
def test_tau63_first_order_step_between_samples(T, dt, y0, y1):
    t = grid(dt, 10 * dt + 8 * T)
    t_step = t[4] + 0.37 * dt
    tau = M.tau63(t, first_order(t, t_step, y0, y1, T), t_step, y0, y1)
    assert abs(tau - T) <= dt


def test_tau63_not_reached_is_nan_and_immediate_is_zero():
    t = grid(0.1, 10.0)
    y = first_order(t, 0.0, 0.0, 1.0, 5.0)
    assert math.isnan(M.tau63(t, y, 0.0, 0.0, 1.0, t_end=4.0))  # 1 - exp(-4/5) = 0.55 < 0.632
    assert M.tau63(t, np.ones_like(t), 2.0, 0.0, 1.0) == 0.0


# ---------------------------------------------------------------------------------------------------------
# effective time constant


@pytest.mark.parametrize("T, dt", FIRST_ORDER_CASES)
@pytest.mark.parametrize("y0, y1", STEPS)
def test_effective_time_constant_first_order(T, dt, y0, y1):
    L = 20 * T
    t = grid(dt, 2 * dt + L)
    t_step = t[2]
    teff = M.effective_time_constant(t, first_order(t, t_step, y0, y1, T), t_step, y0, y1)
    # Trapezoidal rule on exp(-t/T) over [0, L]: T (1 - e^{-L/T}) (h/2) coth(h/2), h = dt/T, and
    # 1 <= x coth x <= 1 + x²/3; so -T e^{-L/T} <= teff - T <= dt² / (12 T).
    exact_trapz = (1 - math.exp(-L / T)) * (dt / 2) / math.tanh(dt / (2 * T))
    assert teff == pytest.approx(exact_trapz, rel=1e-9)
    assert -T * math.exp(-L / T) - 1e-12 * T <= teff - T <= dt**2 / (12 * T) + 1e-12 * T


def test_effective_time_constant_adds_dead_time():
    T, D, dt = 2.0, 1.5, 0.05
    t = grid(dt, 60.0)
    y = first_order(t, 1.0, 0.0, 1.0, T, delay=D)
    teff = M.effective_time_constant(t, y, 1.0, 0.0, 1.0)
    assert -T * math.exp(-(t[-1] - 1.0 - D) / T) - 1e-9 <= teff - (T + D) <= dt**2 / (12 * T) + 1e-9


# ---------------------------------------------------------------------------------------------------------
# overshoot and settling time


@pytest.mark.parametrize("zeta", [0.1, 0.3, 0.5, 0.7])
@pytest.mark.parametrize("wn, dt", [(0.5, 0.05), (2.0, 0.01), (2.0, 0.05)])
@pytest.mark.parametrize("y0, y1", [(0.0, 1.0), (3.0, -1.0)])
def test_overshoot_second_order(zeta, wn, dt, y0, y1):
    tp = math.pi / (wn * math.sqrt(1 - zeta**2))
    t = grid(dt, 1.0 + 3 * tp)
    y = second_order(t, t[round(1.0 / dt)], y0, y1, zeta, wn)
    os_ = M.overshoot(t, y, t[round(1.0 / dt)], y0, y1)
    mp = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    # A sample lies within dt/2 of the peak; |s''| <= wn² / sqrt(1 - zeta²), so the sampled peak is low by at
    # most wn² dt² / (8 sqrt(1 - zeta²)), and never high.
    tol = wn**2 * dt**2 / (8 * math.sqrt(1 - zeta**2))
    assert mp - tol - 1e-12 <= os_ <= mp + 1e-12


def test_overshoot_none_is_zero():
    t = grid(0.1, 30.0)
    assert M.overshoot(t, first_order(t, 0.0, 2.0, -1.0, 3.0), 0.0, 2.0, -1.0) == 0.0


@pytest.mark.parametrize("T, dt", FIRST_ORDER_CASES)
@pytest.mark.parametrize("y0, y1", STEPS)
@pytest.mark.parametrize("band", [0.02, 0.05])
def test_settling_time_first_order(T, dt, y0, y1, band):
    t = grid(dt, 3 * dt + 8 * T)
    t_step = t[3]
    ts = M.settling_time(t, first_order(t, t_step, y0, y1, T), t_step, y0, y1, band=band)
    assert abs(ts - T * math.log(1 / band)) <= dt  # T ln 50 for the 2 % band


def test_settling_time_hand_value_and_edge_cases():
    t = np.arange(6.0)
    y = np.array([0.0, 1.5, 0.9, 1.01, 1.0, 1.0])
    # Last outside the 2 % band at t=2 (error -0.1); crosses -0.02 toward +0.01 at t = 2 + 0.08/0.11.
    assert M.settling_time(t, y, 0.0, 0.0, 1.0) == pytest.approx(2 + 8 / 11, rel=1e-12)
    assert math.isnan(M.settling_time(t, y, 0.0, 0.0, 1.0, t_end=2.0))
    assert M.settling_time(t, y, 3.0, 0.0, 1.0) == 0.0  # inside the band over the whole window
    tt = grid(0.1, 15.0)  # 2 % settling needs 5 ln 50 = 19.6 s
    assert math.isnan(M.settling_time(tt, first_order(tt, 0.0, 0.0, 1.0, 5.0), 0.0, 0.0, 1.0))


# ---------------------------------------------------------------------------------------------------------
# integrals, RMSE


@pytest.mark.parametrize("omega, n", [(1.0, 40), (2.5, 100), (0.3, 16)])
def test_iae_of_sine_over_a_period(omega, n):
    dt = 2 * math.pi / omega / n
    t = dt * np.arange(n + 1)  # zero crossings on samples
    val = M.iae(np.sin(omega * t), t)
    # Trapezoidal rule on each half-wave: (4/omega) x cot x with x = omega dt / 2, and
    # x²/3 <= 1 - x cot x <= x²/3 (1 + x²/5) for small x.
    x = omega * dt / 2
    assert val == pytest.approx(2 * dt / math.tan(x), rel=1e-12)
    deficit = 4 / omega - val
    assert (4 / omega) * x**2 / 3 * (1 - 1e-9) <= deficit <= (4 / omega) * x**2 / 3 * (1 + x**2 / 5)


def test_iae_integrates_the_interpolant_across_a_sign_change():
    # Two triangles of area 0.5; the trapezoidal rule on |e| would give 2.
    assert M.iae([1.0, -1.0], [0.0, 2.0]) == pytest.approx(1.0, rel=1e-15)
    # an input is held from each sample to the next (zero-order hold, as the kernel applies it), the last sample
    # for one more interval: 3 x 0.5 + 3 x 1.5 + 3 x 1.5
    assert M.control_effort([-3.0, -3.0, -3.0], [0.0, 0.5, 2.0]) == pytest.approx(10.5, rel=1e-15)
    assert M.control_effort([2.0, -1.0], [0.0, 1.0]) == pytest.approx(3.0, rel=1e-15)


def test_ise_and_rmse_of_sine():
    omega, n = 1.7, 50
    t = (2 * math.pi / omega / n) * np.arange(n + 1)
    e = 2.0 * np.sin(omega * t)
    # The trapezoidal rule is exact for trigonometric polynomials of degree < n over a period.
    assert M.ise(e, t) == pytest.approx(4 * math.pi / omega, rel=1e-12)
    assert M.rmse(e, t) == pytest.approx(2 / math.sqrt(2), rel=1e-12)
    assert M.rmse(e[:-1]) == pytest.approx(2 / math.sqrt(2), rel=1e-12)  # sample mean over one period


def test_rmse_hand_values_sample_vs_time_weighted():
    assert M.rmse([3.0, 4.0]) == pytest.approx(math.sqrt(12.5), rel=1e-15)
    e, t = [0.0, 2.0, 2.0], [0.0, 1.0, 3.0]
    assert M.rmse(e) == pytest.approx(math.sqrt(8 / 3), rel=1e-15)
    assert M.rmse(e, t) == pytest.approx(math.sqrt(10 / 3), rel=1e-15)  # (0.5*4*1 + 4*2) / 3
    assert M.control_rms(e, t) == M.rmse(e, t)


def test_batched_metrics_reduce_the_last_axis():
    t = np.array([0.0, 1.0, 3.0])
    e = np.array([[0.0, 2.0, 2.0], [1.0, -1.0, 1.0]])
    for fn in (M.rmse, M.ise, M.iae, M.control_effort):
        batch = fn(e, t)
        assert batch.shape == (2,)
        assert batch == pytest.approx([fn(row, t) for row in e], rel=1e-15)


# ---------------------------------------------------------------------------------------------------------
# normalized RMSE


def test_normalized_rmse_reproduces_the_paper_speed_row():
    k = 0.0731  # any common unit/scale
    out = M.normalized_rmse({"PID": 0.375 * k, "FLC": 0.343 * k, "FAPID": 0.282 * k})
    assert list(out) == ["PID", "FLC", "FAPID"]
    assert [out["PID"], out["FLC"], out["FAPID"]] == pytest.approx([0.375, 0.343, 0.282], rel=1e-12)
    assert math.fsum(out.values()) == pytest.approx(1.0, abs=1e-15)


def test_normalized_rmse_hand_values():
    assert M.normalized_rmse({"a": 1.0, "b": 3.0}) == pytest.approx({"a": 0.25, "b": 0.75}, rel=1e-15)
    assert M.normalized_rmse({"only": 2.0}) == {"only": 1.0}
    assert M.normalized_rmse({"a": 0.0, "b": 5.0}) == {"a": 0.0, "b": 1.0}


@given(
    st.dictionaries(
        st.text(min_size=1, max_size=5),
        st.floats(min_value=0.0, max_value=1e300),
        min_size=1,
        max_size=6,
    ).filter(lambda d: any(v > 0 for v in d.values())),
    st.floats(min_value=1e-6, max_value=1e6),
)
def test_normalized_rmse_sums_to_one_and_is_scale_invariant(rmses, k):
    out = M.normalized_rmse(rmses)
    assert set(out) == set(rmses)
    assert math.fsum(out.values()) == pytest.approx(1.0, abs=1e-12)
    assert all(0.0 <= v <= 1.0 for v in out.values())
    scaled = M.normalized_rmse({name: v * k for name, v in rmses.items() if math.isfinite(v * k)})
    if len(scaled) == len(out) and any(v > 0 for v in scaled.values()):
        for name in out:
            assert scaled[name] == pytest.approx(out[name], abs=1e-12)


# ---------------------------------------------------------------------------------------------------------
# properties of RMSE and IAE

_values = st.floats(min_value=-1e6, max_value=1e6).filter(lambda v: v == 0 or abs(v) > 1e-100)
_signals = st.lists(_values, min_size=2, max_size=30)
_scales = st.floats(min_value=-1e3, max_value=1e3).filter(lambda c: c == 0 or abs(c) > 1e-3)


@given(_signals, _scales, st.randoms(use_true_random=False))
@settings(max_examples=200)
def test_rmse_is_nonnegative_and_absolutely_homogeneous(e, c, rnd):
    e = np.asarray(e)
    t = np.cumsum([rnd.uniform(0.01, 2.0) for _ in e])
    for tt in (None, t):
        r = M.rmse(e, tt)
        assert 0.0 <= r <= np.max(np.abs(e)) * (1 + 1e-12)
        assert M.rmse(c * e, tt) == pytest.approx(abs(c) * r, rel=1e-12, abs=0.0)


@given(_signals, st.randoms(use_true_random=False))
def test_iae_bounds_the_integral_of_the_error(e, rnd):
    e = np.asarray(e)
    t = np.cumsum([rnd.uniform(0.01, 2.0) for _ in e])
    integral = float(np.sum(0.5 * (e[1:] + e[:-1]) * np.diff(t)))  # exact integral of the interpolant
    scale = float(np.sum(0.5 * (np.abs(e[1:]) + np.abs(e[:-1])) * np.diff(t)))  # trapezoid on |e|
    val = M.iae(e, t)
    assert abs(integral) - 1e-12 * scale <= val <= scale * (1 + 1e-12)


# ---------------------------------------------------------------------------------------------------------
# saturation


def test_saturation_fraction_of_a_clipped_sine():
    n = 601
    t = (2 * math.pi / n) * np.arange(n)  # one period, endpoint excluded
    u = np.clip(2 * np.sin(t), -1.0, 1.0)
    # |2 sin| >= 1 on 2/3 of the period; each of the two saturated arcs holds its length in samples +- 1.
    assert abs(M.saturation_fraction(u, 1.0) - 2 / 3) <= 2 / n


def test_saturation_fraction_hand_values():
    u = [0.0, 1.0, -1.0, 0.0]
    t = [0.0, 1.0, 2.0, 4.0]
    assert M.saturation_fraction(u, 1.0) == 0.5
    assert M.saturation_fraction(u, 1.0, t) == pytest.approx((0.5 + 1.0 + 1.0) / 4, rel=1e-15)
    assert M.saturation_fraction([0.9999999999, 0.999], 1.0) == 0.5  # rtol 1e-9 absorbs rounding only
    assert M.saturation_fraction([5.0, 5.0], np.inf) == 0.0


# ---------------------------------------------------------------------------------------------------------
# path errors


def test_cross_track_and_position_error():
    x = np.linspace(0.0, 100.0, 11)
    path = lambda xx: 2.0 * np.sin(0.1 * xx)  # noqa: E731
    assert M.cross_track_error(x, path(x) + 0.5, path) == pytest.approx(np.full(11, 0.5), abs=1e-14)
    assert M.cross_track_error(x, np.full(11, -1.0), lambda xx: 0.0) == pytest.approx(np.full(11, -1.0))
    assert M.position_error([3.0, 0.0], [4.0, 0.0], 0.0, 0.0) == pytest.approx([5.0, 0.0])
    assert M.position_error([1.0], [2.0], [0.0], [0.0], z=[7.0], z_ref=[5.0]) == pytest.approx([3.0])


# ---------------------------------------------------------------------------------------------------------
# step segments and per-step figures


def test_step_segments_on_a_built_reference():
    t = np.arange(0.0, 100.0, 0.5)
    r = np.select([t < 10, t < 40, t < 70], [0.0, 2.0, -1.0], -1.5)
    assert M.step_segments(t, r) == [
        M.Step(10.0, 40.0, 0.0, 2.0),
        M.Step(40.0, 70.0, 2.0, -1.0),
        M.Step(70.0, 99.5, -1.0, -1.5),
    ]
    assert M.step_segments(t, np.full_like(t, 3.0)) == []


def test_step_segments_merging_and_threshold():
    t = np.arange(8.0)
    # A step over two samples merges; a following opposite jump is its own step.
    r = [0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 0.0, 0.0]
    assert M.step_segments(t, r) == [M.Step(3.0, 6.0, 0.0, 1.0), M.Step(6.0, 7.0, 1.0, 0.0)]
    pulse = [M.Step(1.0, 2.0, 0.0, 1.0), M.Step(2.0, 3.0, 1.0, 0.0)]
    assert M.step_segments(t[:4], [0.0, 1.0, 0.0, 0.0]) == pulse
    assert M.step_segments(t[:5], [0.0, 1e-3, 1e-3, 1.0, 1.0], min_step=0.01) == [M.Step(3.0, 4.0, 1e-3, 1.0)]


@given(
    st.lists(st.integers(min_value=-50, max_value=50), min_size=2, max_size=8).filter(
        lambda v: all(a != b for a, b in itertools.pairwise(v))
    ),
    st.data(),
)
def test_step_segments_finds_every_change_point(levels, data):
    lengths = [data.draw(st.integers(min_value=2, max_value=6)) for _ in levels]
    r = np.repeat(np.asarray(levels, dtype=float) / 10, lengths)
    t = 0.1 * np.arange(r.size)
    starts = np.cumsum(lengths)[:-1]
    expected = [
        M.Step(t[s], t[starts[i + 1]] if i + 1 < len(starts) else t[-1], levels[i] / 10, levels[i + 1] / 10)
        for i, s in enumerate(starts)
    ]
    assert M.step_segments(t, r) == expected


def piecewise_first_order(t, change_idx, levels, T):
    """Exact first-order response to a piecewise-constant reference, starting settled at levels[0]."""
    r = np.full_like(t, levels[0])
    y = np.full_like(t, levels[0])
    bounds = [*change_idx, t.size]
    for k, (i0, i1) in enumerate(itertools.pairwise(bounds)):
        target = levels[k + 1]
        seg = slice(i0, i1 + 1 if i1 < t.size else i1)  # include the next start: y is continuous
        r[i0:i1] = target
        y[seg] = target + (y[i0] - target) * np.exp(-(t[seg] - t[i0]) / T)
    return r, y


def test_tau63_steps_and_step_metrics_on_settled_first_order_steps():
    T, dt = 2.0, 0.05
    t = grid(dt, 4 * 15 * T)
    change = [round(k * 15 * T / dt) for k in (1, 2, 3)]
    levels = [0.0, 2.0, -1.0, -0.5]
    r, y = piecewise_first_order(t, change, levels, T)
    vals = M.tau63_steps(t, y, r)
    assert vals.per_step.shape == (3,)
    assert np.all(np.abs(vals.per_step - T) <= dt)
    assert vals.mean == pytest.approx(np.mean(vals.per_step))
    out = M.step_metrics(t, y, r)
    assert out["n_steps"] == 3
    assert out["tau63"] == pytest.approx(vals.per_step.tolist())
    # Window 15 T; the previous step's residual is at most e^{-15} of a step 3x larger.
    tol = dt**2 / (12 * T) + T * math.exp(-15) * (1 + 3)
    assert np.all(np.abs(np.asarray(out["effective_time_constant"]) - T) <= tol)
    assert out["overshoot_max"] == 0.0
    assert np.all(np.abs(np.asarray(out["settling_time"]) - T * math.log(50)) <= dt)
    assert out["settling_time_mean"] == pytest.approx(np.mean(out["settling_time"]))


def test_tau63_steps_unsettled_baselines():
    # Steps every 2 T: the response has not reached the previous set-point when the next step comes.
    T, dt = 1.0, 0.01
    t = grid(dt, 8.0)
    change = [200, 400, 600]
    levels = [0.0, 1.0, 3.0, 2.0]
    r, y = piecewise_first_order(t, change, levels, T)
    resp = M.tau63_steps(t, y, r, baseline="response")
    assert np.all(np.abs(resp.per_step - T) <= dt**2 / (4 * T) + 1e-12)
    ref = M.tau63_steps(t, y, r)
    # From y(t_k) toward r: y - r = (y_k - r) e^{-tau/T}; reaching r_prev + c (r - r_prev) gives
    # tau = T (1 + ln((y_k - r) / (r_prev - r))).
    for k, i0 in enumerate(change):
        r_prev, target = levels[k], levels[k + 1]
        expected = T * (1 + math.log((y[i0] - target) / (r_prev - target)))
        assert abs(ref.per_step[k] - expected) <= dt**2 / (4 * T) + 1e-12
    assert ref.per_step[0] == pytest.approx(T, abs=1e-3)  # first step starts settled
    # At the second step the response still lags below the previous set-point: farther to go, slower.
    assert ref.per_step[1] > T + 0.05


def test_step_metrics_overshoot_max_on_second_order_steps():
    zeta, wn, dt = 0.4, 1.0, 0.01
    t = grid(dt, 80.0)
    r = np.where(t < 40.0, 0.0, 1.0)
    r[0 : round(1.0 / dt)] = -1.0
    i1, i2 = round(1.0 / dt), round(40.0 / dt)
    y = np.where(t < 40.0, second_order(t, t[i1], -1.0, 0.0, zeta, wn), 0.0)
    y = np.where(t >= 40.0, second_order(t, t[i2], 0.0, 1.0, zeta, wn), y)
    out = M.step_metrics(t, y, r)
    mp = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    tol = wn**2 * dt**2 / (8 * math.sqrt(1 - zeta**2))
    assert out["n_steps"] == 2
    assert mp - tol - 1e-9 <= out["overshoot_max"] <= mp + 1e-9
    assert out["overshoot"] == pytest.approx([mp, mp], abs=tol + 1e-9)


# ---------------------------------------------------------------------------------------------------------
# bad input


_t = [0.0, 1.0, 2.0]
_y = [0.0, 0.5, 1.0]

BAD = [
    ("error", lambda: M.rmse([1.0, math.nan])),
    ("error", lambda: M.rmse([1.0, 2.0], t=_t)),
    ("error", lambda: M.rmse(["a", "b"])),
    ("error", lambda: M.rmse([])),
    ("t", lambda: M.iae([1.0, 2.0, 3.0], [0.0, 1.0, 1.0])),
    ("t", lambda: M.ise([1.0], [0.0])),
    ("t", lambda: M.ise([1.0, 2.0], [0.0, math.inf])),
    ("y", lambda: M.tau63(_t, [0.0, math.inf, 1.0], 0.0, 0.0, 1.0)),
    ("y", lambda: M.tau63(_t, [[0.0, 0.5, 1.0]], 0.0, 0.0, 1.0)),
    ("y", lambda: M.overshoot(_t, [0.0, 1.0], 0.0, 0.0, 1.0)),
    ("y1", lambda: M.tau63(_t, _y, 0.0, 1.0, 1.0)),
    ("y0", lambda: M.tau63(_t, _y, 0.0, math.nan, 1.0)),
    ("t_step", lambda: M.tau63(_t, _y, 2.0, 0.0, 1.0)),
    ("t_step", lambda: M.effective_time_constant(_t, _y, -1.0, 0.0, 1.0)),
    ("t_end", lambda: M.overshoot(_t, _y, 1.0, 0.0, 1.0, t_end=1.0)),
    ("t_end", lambda: M.overshoot(_t, _y, 1.0, 0.0, 1.0, t_end=3.0)),
    ("band", lambda: M.settling_time(_t, _y, 0.0, 0.0, 1.0, band=0.0)),
    ("u", lambda: M.control_effort([1.0, 2.0], _t)),
    ("u", lambda: M.saturation_fraction([1.0, math.nan], 1.0)),
    ("limit", lambda: M.saturation_fraction([1.0, 2.0], 0.0)),
    ("limit", lambda: M.saturation_fraction([1.0, 2.0], [1.0, 1.0, 1.0])),
    ("rtol", lambda: M.saturation_fraction([1.0, 2.0], 1.0, rtol=1.0)),
    ("reference", lambda: M.step_segments(_t, [0.0, 1.0])),
    ("min_step", lambda: M.step_segments(_t, _y, min_step=-1.0)),
    ("baseline", lambda: M.tau63_steps(_t, _y, [0.0, 1.0, 1.0], baseline="bogus")),
    ("reference", lambda: M.tau63_steps(_t, _y, [1.0, 1.0, 1.0])),
    ("baseline", lambda: M.step_metrics(_t, _y, [0.0, 1.0, 1.0], baseline="initial")),
    ("y", lambda: M.cross_track_error([0.0, 1.0], [0.0], lambda x: x)),
    ("path_y", lambda: M.cross_track_error([0.0, 1.0], [0.0, 1.0], 3.0)),
    ("path_y", lambda: M.cross_track_error([0.0, 1.0], [0.0, 1.0], lambda x: x / 0.0)),
    ("z_ref", lambda: M.position_error([0.0], [0.0], 0.0, 0.0, z=[1.0])),
    ("x_ref", lambda: M.position_error([0.0, 1.0], [0.0, 1.0], [0.0, 1.0, 2.0], 0.0)),
    ("y_ref", lambda: M.position_error([0.0], [0.0], 0.0, math.nan)),
    ("rmses", lambda: M.normalized_rmse({})),
    ("rmses['FLC']", lambda: M.normalized_rmse({"PID": 1.0, "FLC": math.nan})),
    ("rmses['FLC']", lambda: M.normalized_rmse({"PID": 1.0, "FLC": math.inf})),
    ("rmses['PID']", lambda: M.normalized_rmse({"PID": -1.0})),
    ("rmses", lambda: M.normalized_rmse({"PID": 0.0, "FLC": 0.0})),
]


@pytest.mark.parametrize("field, call", BAD, ids=[f"{i}-{f}" for i, (f, _) in enumerate(BAD)])
def test_bad_input_raises_config_error_naming_the_field(field, call):
    with np.errstate(divide="ignore", invalid="ignore"), pytest.raises(ConfigError) as info:
        call()
    assert info.value.field == field
    assert info.value.field in str(info.value)
