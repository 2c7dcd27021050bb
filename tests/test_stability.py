"""Tests of the stability certificates (auvtrack.control.stability) and the stability plots."""

from __future__ import annotations

import json
import warnings

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from auvtrack.control.stability import (
    GainBox,
    box_vertices,
    certify,
    check_vertices,
    closed_loop_poles,
    common_lyapunov,
    depth_cascade_is_stable,
    depth_cascade_matrix,
    depth_cascade_poles,
    loop_polynomial,
    loop_state_matrix,
    paper_theorem1_set,
    pid_loop_is_stable,
    project_into_box,
    reachable_box,
    routh_array,
    routh_is_stable,
    routh_slacks,
    stability_margin,
)
from auvtrack.errors import ConfigError
from auvtrack.model import linearize, paper_auv

P = paper_auv()
M11, D11 = 215.0, 70.0
M55, D55, K55 = 160.0, 50.0, 0.02 * 3626.0
M66, D66 = 80.0, 50.0


def _closed_form(channel, kp, ki, kd, d11=D11):
    """Paper-notes section 5 closed forms."""
    if channel == "surge":
        return M11 + kd > 0 and d11 + kp > 0 and ki > 0
    if channel == "yaw":
        return D66 + kd > 0 and kp > 0 and ki > 0 and (D66 + kd) * kp > M66 * ki
    return D55 + kd > 0 and K55 + kp > 0 and ki > 0 and (D55 + kd) * (K55 + kp) > M55 * ki


def _plant_tf(channel, d11=D11):
    return {
        "surge": ct.tf([1.0], [M11, d11]),
        "pitch": ct.tf([1.0], [M55, D55, K55]),
        "yaw": ct.tf([1.0], [M66, D66, 0.0]),
    }[channel]


def _random_gains(rng, n):
    # wide enough to produce unstable loops of every kind (negative gains, Kd < -m, Routh product violated)
    kp = rng.uniform(-150.0, 300.0, n)
    ki = rng.uniform(-20.0, 400.0, n)
    kd = rng.uniform(-300.0, 300.0, n)
    return np.column_stack([kp, ki, kd])


# ------------------------------------------------------------------------------ plant parameters
def test_plant_constants_match_the_paper_vehicle():
    inertia = P.inertia()
    assert (inertia["m11"], inertia["m55"], inertia["m66"]) == (M11, M55, M66)
    assert P.restoring == pytest.approx(K55)
    np.testing.assert_allclose(loop_polynomial("surge", 100, 20, 0, P), [215.0, 170.0, 20.0])
    np.testing.assert_allclose(loop_polynomial("pitch", 200, 1, 100, P), [160.0, 150.0, 272.52, 1.0])
    np.testing.assert_allclose(loop_polynomial("yaw", 100, 20, 100, P), [80.0, 150.0, 100.0, 20.0])
    # surge damping linearised at U0: d11 = -X_u - 2 X_uu |U0| = 70 + 200 * 1.5
    np.testing.assert_allclose(loop_polynomial("surge", 100, 20, 0, P, speed=1.5), [215.0, 470.0, 20.0])


# ------------------------------------------------------------------------ exact frozen-gain tests
@pytest.mark.parametrize("channel", ["surge", "pitch", "yaw"])
def test_verdict_matches_roots_python_control_and_closed_form(channel):
    rng = np.random.default_rng({"surge": 1, "pitch": 2, "yaw": 3}[channel])
    gains = _random_gains(rng, 240)
    n_stable = n_compared = 0
    for kp, ki, kd in gains:
        verdict = pid_loop_is_stable(channel, kp, ki, kd, P)
        assert verdict == _closed_form(channel, kp, ki, kd)
        poly = loop_polynomial(channel, kp, ki, kd, P)
        roots = np.roots(poly)
        if poly[0] <= 0:
            # only surge: m11 + Kd <= 0, an ill-posed loop (see the next test); never stable
            assert channel == "surge" and not verdict
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cl = ct.feedback(ct.tf([kd, kp, ki], [1.0, 0.0]) * _plant_tf(channel), 1)
        ct_poles = ct.poles(cl)
        assert verdict == bool(np.all(roots.real < 0))
        assert verdict == bool(np.all(ct_poles.real < 0))
        np.testing.assert_allclose(np.sort_complex(ct_poles), np.sort_complex(roots), rtol=1e-7, atol=1e-9)
        # the state-space realisation used by the LMI has the same poles
        eig = np.linalg.eigvals(loop_state_matrix(channel, kp, ki, kd, P))
        np.testing.assert_allclose(np.sort_complex(eig), np.sort_complex(roots), rtol=1e-6, atol=1e-8)
        # the Routh slack is positive iff stable
        assert (stability_margin(channel, kp, ki, kd, P).routh_slack > 0) == verdict
        n_stable += verdict
        n_compared += 1
    assert n_compared >= 200
    assert 30 < n_stable < n_compared - 30  # both verdicts are exercised


def test_surge_negative_effective_inertia_is_unstable_with_any_filter():
    # all coefficients negative: the ideal-derivative polynomial has LHP roots, but the loop is ill-posed
    kp, ki, kd = -2 * D11 - 10, -5.0, -2 * M11
    poly = loop_polynomial("surge", kp, ki, kd, P)
    assert np.all(poly < 0) and np.all(np.roots(poly).real < 0)
    assert not pid_loop_is_stable("surge", kp, ki, kd, P)
    for tf in (1e-4, 1e-2):
        assert np.max(closed_loop_poles("surge", kp, ki, kd, P, tf=tf).real) > 0
    with pytest.raises(ConfigError) as err:
        loop_state_matrix("surge", kp, ki, kd, P)
    assert err.value.field == "kd"


@pytest.mark.parametrize("channel", ["surge", "pitch", "yaw"])
def test_filtered_pid_matches_python_control(channel):
    rng = np.random.default_rng(11)
    tf = 0.1
    for kp, ki, kd in _random_gains(rng, 60):
        c = ct.tf([kp], [1]) + ct.tf([ki], [1, 0]) + ct.tf([kd, 0], [tf, 1])
        ct_poles = ct.poles(ct.feedback(c * _plant_tf(channel), 1))
        verdict = pid_loop_is_stable(channel, kp, ki, kd, P, tf=tf)
        assert verdict == bool(np.all(ct_poles.real < 0))
        eig = np.linalg.eigvals(loop_state_matrix(channel, kp, ki, kd, P, tf=tf))
        assert verdict == bool(np.all(eig.real < 0))


def test_boundary_and_degenerate_cases_are_not_stable():
    # yaw: (d + Kd) Kp == m Ki exactly -> poles on the imaginary axis
    assert (D66 + 30.0) * 10.0 == M66 * 10.0
    assert not pid_loop_is_stable("yaw", 10.0, 10.0, 30.0, P)
    assert pid_loop_is_stable("yaw", 10.0, 9.99, 30.0, P)
    # Ki = 0: a pole at the origin
    assert not pid_loop_is_stable("yaw", 100.0, 0.0, 100.0, P)
    assert not pid_loop_is_stable("surge", 100.0, 0.0, 0.0, P)
    # generic Routh test
    assert routh_is_stable([1, 3, 3, 1])  # (s + 1)^3
    assert not routh_is_stable([1, 1, 1, 1])  # roots -1, +-j
    assert not routh_is_stable([1, 1, 2, 2, 3])  # zero pivot, RHP roots
    assert np.max(np.roots([1, 1, 2, 2, 3]).real) > 0
    assert not routh_is_stable([1, -1, 2])
    assert not routh_is_stable([0, 1, 2])
    arr = routh_array([1, 3, 3, 1])
    np.testing.assert_allclose(arr[:, 0], [1, 3, 8 / 3, 1])
    # Routh slack names the binding condition of the baseline yaw loop: (d + Kd) Kp - m Ki
    slacks = routh_slacks("yaw", 100, 20, 100, P)
    assert slacks["Delta2"] == pytest.approx((150 * 100 - 80 * 20) / (150 * 100 + 80 * 20))


def test_unknown_channel_and_bad_inputs_name_the_field():
    with pytest.raises(ConfigError) as err:
        pid_loop_is_stable("roll", 1, 1, 1, P)
    assert err.value.field == "channel"
    with pytest.raises(ConfigError) as err:
        loop_polynomial("yaw", 1, float("nan"), 1, P)
    assert "ki" in err.value.field
    with pytest.raises(ConfigError) as err:
        loop_polynomial("yaw", 1, 1, 1, P, tf=-0.1)
    assert err.value.field == "tf"


def test_baseline_margins():
    for channel, gains in (("surge", (100, 20, 0)), ("pitch", (200, 1, 100)), ("yaw", (100, 20, 100))):
        m = stability_margin(channel, *gains, P)
        assert m.stable
        assert m.decay_rate == pytest.approx(-np.max(closed_loop_poles(channel, *gains, P).real))
    # surge: s^2 (215) + 170 s + 20 -> slowest pole
    r = np.roots([215.0, 170.0, 20.0])
    assert stability_margin("surge", 100, 20, 0, P).decay_rate == pytest.approx(-r.real.max())


# ----------------------------------------------------------------------------- paper's Theorem 1
def test_paper_theorem1_set_counterexamples():
    a, b = (100.0, 112.5, 50.0), (1.0, 0.001, -49.0)
    mid = tuple(0.5 * (x + y) for x, y in zip(a, b, strict=True))
    assert mid == pytest.approx((50.5, 56.2505, 0.5))
    for g in (a, b, (50.5, 56.25, 0.5)):
        assert paper_theorem1_set(*g, d=D66)
    assert pid_loop_is_stable("yaw", *a, P)
    assert pid_loop_is_stable("yaw", *b, P)
    assert not pid_loop_is_stable("yaw", 50.5, 56.25, 0.5, P)
    poles = closed_loop_poles("yaw", 50.5, 56.25, 0.5, P)
    cplx = np.sort_complex(poles[np.abs(poles.imag) > 1e-9])
    np.testing.assert_allclose(cplx, [0.112 - 0.900j, 0.112 + 0.900j], atol=1e-3)
    # missing m: in the paper's S, rejected by the exact test
    assert paper_theorem1_set(10.0, 100.0, 0.0, d=D66)
    assert not pid_loop_is_stable("yaw", 10.0, 100.0, 0.0, P)
    assert not paper_theorem1_set(-1.0, 1.0, 0.0, d=D66)


# ---------------------------------------------------------------------------------------- boxes
def test_reachable_box_and_vertices():
    box = reachable_box((100, 20, 100), (10, -2, 0), (-3, 3))
    assert box == GainBox(kp=(70, 130), ki=(14, 26), kd=(100, 100))
    v = box_vertices(box)
    assert v.shape == (4, 3)
    assert {tuple(r) for r in v} == {(70, 14, 100), (70, 26, 100), (130, 14, 100), (130, 26, 100)}
    assert box_vertices(GainBox(kp=(0, 1), ki=(0, 1), kd=(0, 1))).shape == (8, 3)
    clamped = reachable_box((100, 20, 100), (10, 2, 10), (-3, 3), clamp=GainBox((80, 500), (0, 22), (0, 500)))
    assert clamped == GainBox(kp=(80, 130), ki=(14, 22), kd=(70, 130))
    with pytest.raises(ConfigError):
        reachable_box((100, 20, 100), (10, 2, 10), (-3, 3), clamp=GainBox((0, 10), (0, 1), (0, 1)))
    with pytest.raises(ConfigError) as err:
        GainBox(kp=(2, 1), ki=(0, 1), kd=(0, 1))
    assert err.value.field == "kp"


_box_st = st.tuples(
    *[st.tuples(st.floats(-1e4, 1e4), st.floats(0, 1e4)).map(lambda t: (t[0], t[0] + t[1])) for _ in range(3)]
).map(lambda t: GainBox(*t))


@settings(max_examples=200, deadline=None)
@given(box=_box_st, gains=arrays(np.float64, (5, 3), elements=st.floats(-1e5, 1e5)))
def test_project_into_box_property(box, gains):
    out = project_into_box(gains, box)
    assert out.shape == gains.shape
    assert np.all(out >= box.lo) and np.all(out <= box.hi)
    inside = np.all((gains >= box.lo) & (gains <= box.hi), axis=1)
    np.testing.assert_array_equal(out[inside], gains[inside])
    for row_out in out:
        assert box.contains(row_out)
        assert np.array_equal(project_into_box(row_out, box), row_out)  # idempotent


@pytest.mark.parametrize("channel", ["surge", "pitch", "yaw"])
def test_vertices_suffice_for_the_box(channel):
    """Multi-affine Routh conditions: all vertices stable => every interior point stable."""
    rng = np.random.default_rng(7)
    n_boxes = 0
    for _ in range(400):
        # boxes whose centres lie near the stability boundary, so that the claim is tested where it matters
        c = _random_gains(rng, 1)[0]
        half = rng.uniform(0.0, 60.0, 3)
        box = GainBox(kp=(c[0] - half[0], c[0] + half[0]), ki=(c[1] - half[1], c[1] + half[1]),
                      kd=(c[2] - half[2], c[2] + half[2]))  # fmt: skip
        report = check_vertices(channel, box, P)
        assert report.exact and report.grid_points == 0
        assert report.all_stable == all(pid_loop_is_stable(channel, *g, P) for g in box_vertices(box))
        if not report.all_stable:
            continue
        n_boxes += 1
        pts = rng.uniform(box.lo, box.hi, size=(50, 3))
        for g in pts:
            assert pid_loop_is_stable(channel, *g, P)
            assert np.all(np.roots(loop_polynomial(channel, *g, P)).real < 0)
    assert n_boxes >= 20


def test_box_with_an_unstable_vertex_is_rejected():
    box = reachable_box((100, 35, 100), (50, 25, 60), (-1, 1))  # vertex (50, 60, 40): 90*50 < 80*60
    rep = check_vertices("yaw", box, P)
    assert not rep.all_stable
    assert int(np.sum(~rep.stable)) == 1
    assert not rep.stable[[tuple(v) for v in rep.vertices].index((50.0, 60.0, 40.0))]
    # with a filter the vertex test is evidence only: a grid is added and exact is False
    rep_f = check_vertices("yaw", reachable_box((100, 20, 100), (10, 2, 10), (-1, 1)), P, tf=0.05)
    assert not rep_f.exact and rep_f.grid_points == 9**3 and rep_f.all_stable


# ------------------------------------------------------------------------------------ depth cascade
def _cascade_tf(outer, inner, u0, tf=0.0, derivative="error"):
    kpo, kio, kdo = outer
    kpi, kii, kdi = inner
    if tf == 0:
        c_out = ct.tf([kdo, kpo, kio], [1, 0])
        c_pi = ct.tf([kpi, kii], [1, 0])
        d_in = ct.tf([kdi, 0], [1])
    else:
        c_out = ct.tf([kpo], [1]) + ct.tf([kio], [1, 0]) + ct.tf([kdo, 0], [tf, 1])
        c_pi = ct.tf([kpi], [1]) + ct.tf([kii], [1, 0])
        d_in = ct.tf([kdi, 0], [tf, 1])
    g = ct.tf([1.0], [M55, D55, K55])
    if derivative == "error":
        t_in = ct.feedback((c_pi + d_in) * g, 1)
    else:  # theta = G (C_pi (theta_ref - theta) - Kd s theta), tf = 0, written out to avoid a spurious s/s
        assert tf == 0
        t_in = ct.tf([kpi, kii], np.polyadd([M55, D55, K55, 0.0], [kdi, kpi, kii]))
    # theta_ref = -C_out e_z, z = (-U0/s) theta: loop gain (-C_out) T_in (-U0/s) with negative feedback
    return ct.feedback((-c_out) * t_in * ct.tf([-u0], [1, 0]), 1)


@pytest.mark.parametrize(("tf", "derivative"), [(0.0, "error"), (0.2, "error"), (0.0, "measurement")])
def test_depth_cascade_matches_python_control(tf, derivative):
    rng = np.random.default_rng(5)
    n_stable = 0
    for _ in range(40):
        outer = (rng.uniform(-1, 5), rng.uniform(-0.1, 0.5), rng.uniform(-1, 4))
        inner = (rng.uniform(0, 400), rng.uniform(0, 5), rng.uniform(0, 200))
        u0 = rng.uniform(0.5, 2.5)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = ct.poles(_cascade_tf(outer, inner, u0, tf, derivative))
        ours = depth_cascade_poles(outer, inner, P, speed=u0, tf=tf, inner_derivative=derivative)
        verdict = depth_cascade_is_stable(outer, inner, P, speed=u0, tf=tf, inner_derivative=derivative)
        assert verdict == bool(np.all(ref.real < 0))
        assert len(ref) == len(ours)
        np.testing.assert_allclose(np.sort_complex(ours), np.sort_complex(ref), rtol=1e-5, atol=1e-7)
        n_stable += verdict
    assert 5 < n_stable < 35


def test_depth_cascade_with_heave_matches_interconnection():
    u0, tf = 1.5, 0.1
    a, b = linearize(P, speed=u0)
    idx = [2, 3, 7, 8]
    rest = [i for i in range(10) if i not in idx]
    # at cruise the longitudinal states (z, theta, w, q) do not depend on the others
    assert np.all(a[np.ix_(idx, rest)] == 0)
    plant = ct.ss(a[np.ix_(idx, idx)], b[idx, 1:2], np.eye(4)[:2], 0, inputs="tau", outputs=["z", "theta"])
    for outer, inner in [((2, 0.1, 1), (200, 1, 100)), ((0.5, 0.01, 0.5), (300, 1, 200))]:
        c_out = ct.tf2ss(ct.tf([outer[0]], [1]) + ct.tf([outer[1]], [1, 0]) + ct.tf([outer[2], 0], [tf, 1]))
        c_in = ct.tf2ss(ct.tf([inner[0]], [1]) + ct.tf([inner[1]], [1, 0]) + ct.tf([inner[2], 0], [tf, 1]))
        c_out = ct.ss(c_out, inputs="ez", outputs="v")  # theta_ref = -v
        c_in = ct.ss(c_in, inputs="eth", outputs="tau")
        s1 = ct.summing_junction(inputs=["zr", "-z"], output="ez")
        s2 = ct.summing_junction(inputs=["-v", "-theta"], output="eth")
        sys = ct.interconnect([plant, c_out, c_in, s1, s2], inputs=["zr"], outputs=["z"])
        ref = np.linalg.eigvals(sys.A)
        ours = depth_cascade_poles(outer, inner, P, speed=u0, tf=tf, heave=True)
        np.testing.assert_allclose(np.sort_complex(ours), np.sort_complex(ref), rtol=1e-6, atol=1e-8)


def test_depth_cascade_paper_baseline():
    outer, inner = (2.0, 0.1, 1.0), (200.0, 1.0, 100.0)
    # kinematic model z' = -U0 theta: stable at 1, 1.5, 2 m/s
    for u0 in (1.0, 1.5, 2.0):
        assert depth_cascade_is_stable(outer, inner, P, speed=u0)
    poles = depth_cascade_poles(outer, inner, P, speed=1.5)
    assert -np.max(poles.real) == pytest.approx(0.005, abs=5e-4)  # the slow inner integrator mode
    # with heave and the (destabilising) Munk moment of the paper's model: stable at 1 m/s, not at 1.5 or 2
    assert depth_cascade_is_stable(outer, inner, P, speed=1.0, heave=True)
    assert not depth_cascade_is_stable(outer, inner, P, speed=1.5, heave=True)
    assert not depth_cascade_is_stable(outer, inner, P, speed=2.0, heave=True)
    # the sign matters: the wrong outer sign (nose up for deeper) is unstable
    assert not depth_cascade_is_stable((-2.0, -0.1, -1.0), inner, P, speed=1.5)
    # at rest depth is uncontrollable
    assert not depth_cascade_is_stable(outer, inner, P, speed=0.0)
    assert depth_cascade_matrix(outer, inner, P, speed=1.5).shape == (5, 5)
    assert depth_cascade_matrix(outer, inner, P, speed=1.5, tf=0.1, heave=True).shape == (8, 8)


def test_depth_vertex_check_is_labelled_evidence():
    box = reachable_box((2, 0.1, 1), (0.2, 0.01, 0.1), (-1, 1))
    rep = check_vertices("depth", box, P, speed=1.5, inner=(200, 1, 100))
    assert not rep.exact and rep.grid_points == 9**3
    assert rep.all_stable and rep.vertices.shape == (8, 6)
    with pytest.raises(ConfigError) as err:
        check_vertices("depth", box, P, speed=1.5)
    assert err.value.field == "inner"


# ---------------------------------------------------------------------------------------- Lyapunov
def _assert_cqlf(mats, p):
    assert np.all(np.linalg.eigvalsh(p) > 0)
    for a in mats:
        assert np.max(np.linalg.eigvalsh(a.T @ p + p @ a)) < 0


@pytest.mark.parametrize(
    ("channel", "k0", "scale"),
    [
        ("surge", (100, 20, 0), (20, 5, 20)),
        ("pitch", (200, 1, 100), (20, 0.2, 20)),
        ("yaw", (100, 20, 100), (10, 2, 10)),
    ],
)
def test_common_lyapunov_certifies_small_box(channel, k0, scale):
    box = reachable_box(k0, scale, (-1, 1))
    rep = common_lyapunov(channel, box, P)
    assert rep.status == "certified" and rep.certified
    assert rep.max_lyap_eig < 0 and rep.decay_rate_bound > 0
    mats = [loop_state_matrix(channel, *g, P) for g in box_vertices(box)]
    _assert_cqlf(mats, rep.P)
    # polytopic argument: the same P works at interior points
    rng = np.random.default_rng(3)
    _assert_cqlf([loop_state_matrix(channel, *g, P) for g in rng.uniform(box.lo, box.hi, (30, 3))], rep.P)
    assert common_lyapunov(channel, box, P, solver="SCS").certified


def test_common_lyapunov_rejects_unstable_vertex_and_reports_infeasible():
    bad = reachable_box((100, 35, 100), (50, 25, 60), (-1, 1))
    rep = common_lyapunov("yaw", bad, P)
    assert not rep.certified and rep.P is None and rep.status == "unstable_vertex"
    # frozen-stable at every vertex (exact) but no common quadratic Lyapunov function exists
    wide = reachable_box((100, 20, 100), (60, 15, 60), (-1, 1))
    assert check_vertices("yaw", wide, P).all_stable
    rep = common_lyapunov("yaw", wide, P)
    assert rep.status == "infeasible" and not rep.certified
    # surge ill-posed vertex (m11 + Kd <= 0)
    rep = common_lyapunov("surge", GainBox(kp=(100, 100), ki=(20, 20), kd=(-300, 0)), P)
    assert rep.status == "ill_posed"


def test_common_lyapunov_depth_with_filter():
    box = reachable_box((2, 0.1, 1), (0.2, 0.01, 0.1), (-1, 1))
    rep = common_lyapunov("depth", box, P, speed=1.5, tf=0.1, inner=(200, 1, 100))
    assert rep.certified
    mats = [depth_cascade_matrix(g[:3], (200, 1, 100), P, speed=1.5, tf=0.1) for g in box_vertices(box)]
    _assert_cqlf(mats, rep.P)


# ----------------------------------------------------------------------------------------- certify
def test_certify_baseline_report():
    loops = {
        "surge": {"k0": (100, 20, 0), "dk_scale": (10, 2, 0), "out_range": (-1, 1)},
        "pitch": (200, 1, 100),
        "yaw": {"gains": (100, 20, 100)},
        "depth": {"outer": {"k0": (2, 0.1, 1), "dk_scale": (0.2, 0.01, 0.1), "out_range": (-1, 1)},
                  "inner": (200, 1, 100)},
    }  # fmt: skip
    rep = certify(loops, P, speed=1.5, tf=0.1)
    d = rep.to_dict()
    json.dumps(d)  # JSON-able
    assert set(d["channels"]) == {"surge", "pitch", "yaw", "depth"}
    for name in ("surge", "pitch", "yaw", "depth"):
        assert d["channels"][name]["frozen_stable"]
        assert d["channels"][name]["lyapunov"]["certified"]
    assert rep.ok
    text = rep.format_text()
    assert all(name in text for name in loops) and "certified" in text
    # an unstable configuration is reported as such
    bad = certify({"yaw": {"k0": (100, 35, 100), "dk_scale": (50, 25, 60), "out_range": (-1, 1)}}, P)
    assert bad.channels["yaw"].verdict == "UNSTABLE" and not bad.ok
    with pytest.raises(ConfigError) as err:
        certify({"roll": (1, 1, 1)}, P)
    assert err.value.field == "loops.roll"
    with pytest.raises(ConfigError) as err:
        certify({"yaw": {"k0": (1, 1, 1), "dk_scale": (1, 0, 0)}}, P)
    assert err.value.field == "loops.yaw.out_range"


# -------------------------------------------------------------------------------------------- plot
def test_plot_surge_time_constant_values():
    from auvtrack.plots.stability import plot_stable_region, plot_surge_time_constant

    fig = plot_surge_time_constant(P, kp_range=(0, 500), kd_range=(0, 500), n=11)
    ax = fig.axes[0]
    mesh = ax.collections[0]
    tau = np.asarray(mesh.get_array()).reshape(11, 11)
    grid = np.linspace(0, 500, 11)
    for i, j in [(0, 0), (0, 10), (10, 0), (5, 3), (10, 10)]:
        kd, kp = grid[i], grid[j]
        assert tau[i, j] == pytest.approx((M11 + kd) / (D11 + kp))
    assert tau[0, 2] == pytest.approx(215 / 170)  # Kp = 100, Kd = 0: 1.26 s (paper-notes 5.3)
    assert "K_p" in ax.get_xlabel() and "[kg]" in ax.get_ylabel()
    fig2 = plot_stable_region("yaw", P, kd=0.0, n=21)
    region = np.asarray(fig2.axes[0].collections[0].get_array()).reshape(21, 21)
    kps = kis = np.linspace(0, 200, 21)
    assert region[5, 10] == float(pid_loop_is_stable("yaw", kps[10], kis[5], 0.0, P))
    assert region.min() == 0.0 and region.max() == 1.0
