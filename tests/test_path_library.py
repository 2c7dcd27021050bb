"""The path library's geometry, projection and a closed loop on a curved path, against independent references.

References: central finite differences of the compiled points (tolerances from the truncation and rounding error
of each difference), closed forms (circle, helix, lawnmower points, the lemniscate of Bernoulli's equation,
speed, curvature and perimeter with scipy's complete elliptic integral), brute-force nearest points (dense
sampling refined by scipy.optimize.minimize_scalar), and the steady-state kinematics of LOS and pursuit on REMUS 100.

Conventions checked: NED (x north, y east, z down), heading clockwise from north, signed curvature
kappa = (x'y'' - y'x'') / |p'|^3 positive turning to starboard (clockwise seen from above), cross-track error
positive to starboard of the path's direction.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from scipy.special import ellipe, ellipk

from auvtrack.guidance.geometry import arc_length, is_arc_length, is_graph, path_point, path_points, project
from auvtrack.guidance.laws import GSTATE, N_GSTATE, track_path
from auvtrack.guidance.paths import Path
from auvtrack.guidance.row import PATH_CODES
from auvtrack.scenarios.loader import scenario_from_dict
from auvtrack.sim.build import scenario_runs
from auvtrack.sim.runner import run_batch_specs

EPS = np.finfo(float).eps
ULPS = 8  # rounding of one evaluation of a point: a few ulps of its size (a handful of flops, trig to ~1 ulp)

CASES = {
    "line-north": dict(kind="line"),
    "line-037-grade": dict(kind="line", heading_deg=37.5, grade=0.1, x0=10.0, y0=-5.0, z0=3.0),
    "line-240": dict(kind="line", heading_deg=-120.0, x0=-40.0, y0=25.0),
    "sinusoid": dict(kind="sinusoid", amplitude=5.0, wavelength=80.0, x0=10.0, y0=2.0, z0=4.0),
    "pulse": dict(kind="pulse", amplitude=4.0, wavelength=60.0, x0=-5.0, y0=1.0),
    "circle-stbd": dict(kind="circle", radius=50.0),
    "circle-port-135": dict(kind="circle", radius=30.0, heading_deg=135.0, turn="port", x0=20.0, y0=-10.0, z0=5.0),
    "helix-stbd-m60": dict(kind="helix", radius=40.0, heading_deg=-60.0, grade=0.05, z0=5.0),
    "helix-port-300": dict(kind="helix", radius=25.0, heading_deg=300.0, turn="port", grade=-0.1, z0=30.0,
                           x0=-7.0, y0=12.0),
    "lemniscate": dict(kind="lemniscate", radius=60.0),
    "lemniscate-070": dict(kind="lemniscate", radius=40.0, heading_deg=70.0, x0=15.0, y0=-20.0, z0=8.0),
    "lawnmower-stbd": dict(kind="lawnmower", radius=20.0, length=100.0, legs=4),
    "lawnmower-port-200": dict(kind="lawnmower", radius=15.0, length=80.0, legs=3, heading_deg=200.0, turn="port",
                               x0=30.0, y0=40.0, z0=2.0),
}  # fmt: skip
NOT_GRAPH = [k for k, c in CASES.items() if c["kind"] not in ("sinusoid", "pulse")]


def _path(case: str) -> Path:
    return Path(**CASES[case])


def _frame(p: Path):
    """Start point, unit initial direction t0 and unit normal n0 toward the side of the first turn."""
    chi = math.radians(p.heading_deg)
    d = 1.0 if p.turn == "starboard" else -1.0
    return (
        np.array([p.x0, p.y0]),
        np.array([math.cos(chi), math.sin(chi)]),
        d * np.array([-math.sin(chi), math.cos(chi)]),
    )


def _cycle(p: Path) -> float:
    return p.length + math.pi * p.radius


def _lawnmower_total(p: Path) -> float:
    return p.legs * p.length + (p.legs - 1) * math.pi * p.radius


def _span(p: Path) -> tuple[float, float]:
    """A parameter range covering the interesting part of each kind (some of it before the start)."""
    if p.kind == "line":
        return -50.0, 300.0
    if p.kind in ("sinusoid", "pulse"):
        return p.x0 - 20.0, p.x0 + 2.0 * p.wavelength
    if p.kind in ("circle", "helix"):
        return 0.0, 3.0 * math.pi * p.radius
    if p.kind == "lemniscate":
        return 0.0, 2.0 * math.pi
    return -20.0, _lawnmower_total(p) + 50.0


def _kinks(p: Path) -> np.ndarray:
    """Parameters where a derivative of the path jumps (finite differences must not straddle them)."""
    if p.kind == "sinusoid":
        return np.array([p.x0])  # straight before x0: the curvature jumps there
    if p.kind == "pulse":
        return p.x0 + 0.5 * p.wavelength * np.arange(0, 6)  # the steps
    if p.kind == "lawnmower":
        c = _cycle(p)
        return np.array([x for i in range(p.legs - 1) for x in (i * c + p.length, (i + 1) * c)])
    return np.array([])


def _spectral_max(f, order: int, n: int = 512) -> float:
    """max |f^(order)| over one 2 pi period of a smooth periodic vector function f(t) -> (..., n), spectrally.

    The lemniscate and the sinusoid's speed are analytic and periodic: their Fourier coefficients decay
    geometrically, so 512 samples give the derivative to near machine precision (an independent bound, not the
    kernel's formulas).
    """
    t = 2.0 * np.pi * np.arange(n) / n
    vals = np.atleast_2d(f(t))
    k = np.fft.fftfreq(n, 1.0 / n)
    mult = (1j * k) ** order
    if order % 2:
        mult[n // 2] = 0.0
    der = np.real(np.fft.ifft(mult * np.fft.fft(vals, axis=-1), axis=-1))
    return float(np.max(np.sqrt(np.sum(der * der, axis=0))))


def _bernoulli(a: float):
    """Bernoulli's lemniscate of half-length a in its own axes: (u, v)(t) = a (cos t, sin t cos t) / (1 + sin^2 t)."""
    return lambda t: np.array([a * np.cos(t), a * np.sin(t) * np.cos(t)]) / (1.0 + np.sin(t) ** 2)


def _derivative_bounds(p: Path) -> tuple[float, float]:
    """Bounds M3, M4 on |p'''(w)| and |p''''(w)| (horizontal; z is linear in w for every kind)."""
    if p.kind in ("line", "pulse"):
        return 0.0, 0.0
    if p.kind == "sinusoid":
        k = 2.0 * math.pi / p.wavelength
        return abs(p.amplitude) * k**3, abs(p.amplitude) * k**4
    if p.kind == "lemniscate":  # the parameter is an angle: invariant under the kernel's shift, mirror, rotation
        f = _bernoulli(p.radius)
        return _spectral_max(f, 3), _spectral_max(f, 4)
    return p.radius**-2, p.radius**-3  # circle, helix, lawnmower: arcs of radius R by arc length (legs: 0)


# --- derivatives, curvature, arc length ----------------------------------------------------------------------------


@pytest.mark.parametrize("case", list(CASES))
def test_derivatives_equal_central_finite_differences(case):
    p = _path(case)
    g = p.row()
    lo, hi = _span(p)
    m3, m4 = _derivative_bounds(p)
    w_grid = np.linspace(lo, hi, 97)
    pts = path_points(g, w_grid)
    # rounding scale of a point: its size plus |w| |p'| (the rounding of w itself moves the point by eps |w| |p'|)
    m0 = float(np.max(np.abs(pts[:, :3])) + np.max(np.abs(w_grid)) * np.max(np.abs(pts[:, 3:6])) + 1.0)
    # steps that balance truncation against rounding (first: h^2/6 M3 vs ULPS eps M0 / h; second: h^2/12 M4 vs
    # 4 ULPS eps M0 / h^2); kinds with M3 = 0 have no truncation error and take a 1-unit step
    h1 = (3.0 * ULPS * EPS * m0 / m3) ** (1 / 3) if m3 > 0 else 1.0
    h2 = (48.0 * ULPS * EPS * m0 / m4) ** 0.25 if m4 > 0 else 1.0
    kinks = _kinks(p)
    w = np.array([x for x in w_grid if kinks.size == 0 or np.min(np.abs(kinks - x)) > 1.5 * max(h1, h2)])
    assert w.size > 80
    c = path_points(g, w)
    first = (path_points(g, w + h1)[:, :3] - path_points(g, w - h1)[:, :3]) / (2.0 * h1)
    second = (path_points(g, w + h2)[:, :2] - 2.0 * c[:, :2] + path_points(g, w - h2)[:, :2]) / (h2 * h2)
    tol1 = h1 * h1 / 6.0 * m3 + ULPS * EPS * m0 / h1
    tol2 = h2 * h2 / 12.0 * m4 + 4.0 * ULPS * EPS * m0 / (h2 * h2)
    np.testing.assert_allclose(c[:, 3:6], first, rtol=0, atol=tol1)
    np.testing.assert_allclose(c[:, 6:8], second, rtol=0, atol=tol2)
    # the tolerances are far below the derivatives they check (a wrong factor or sign could not pass)
    assert tol1 < 1e-5 * np.max(np.abs(c[:, 3:5]))
    if np.max(np.abs(c[:, 6:8])) > 0:
        assert tol2 < 1e-3 * np.max(np.abs(c[:, 6:8]))


@pytest.mark.parametrize("case", [k for k in CASES if CASES[k]["kind"] in ("circle", "helix")])
def test_circle_and_helix_closed_form_and_curvature(case):
    p = _path(case)
    g = p.row()
    r = p.radius
    p0, t0, n0 = _frame(p)
    d = 1.0 if p.turn == "starboard" else -1.0
    s = np.linspace(0.0, 2.5 * math.pi * r, 301)
    pts = path_points(g, s)
    # closed form: p(s) = p0 + R sin(s/R) t0 + R (1 - cos(s/R)) n0 (n0 toward the turn), z = z0 + grade s
    ref = p0 + r * np.sin(s / r)[:, None] * t0 + r * (1.0 - np.cos(s / r))[:, None] * n0
    tol = 64 * EPS * (np.max(np.abs(p0)) + r + np.max(s))  # rounding of the kernel's centre + angle arithmetic
    np.testing.assert_allclose(pts[:, :2], ref, rtol=0, atol=tol)
    np.testing.assert_allclose(pts[:, 2], p.z0 + p.grade * s, rtol=0, atol=tol)
    # signed curvature: +1/R for a starboard turn, -1/R for port
    kappa = (pts[:, 3] * pts[:, 7] - pts[:, 4] * pts[:, 6]) / np.hypot(pts[:, 3], pts[:, 4]) ** 3
    np.testing.assert_allclose(kappa, d / r, rtol=16 * EPS)
    # ...and starboard means clockwise seen from above: the heading of the tangent increases
    gamma = np.unwrap(np.arctan2(pts[:, 4], pts[:, 3]))
    assert np.all(np.sign(np.diff(gamma)) == d)
    # after a quarter turn the path heads 90 deg to the side of the turn, R ahead and R to that side
    x, y, _, tx, ty, *_ = path_point(g, 0.5 * math.pi * r)
    np.testing.assert_allclose([x, y], p0 + r * t0 + r * n0, atol=tol)
    np.testing.assert_allclose([tx, ty], n0, atol=16 * EPS)


@pytest.mark.parametrize("case", [k for k in CASES if is_arc_length(PATH_CODES[CASES[k]["kind"]])])
def test_arc_length_kinds_have_unit_speed(case):
    p = _path(case)
    g = p.row()
    lo, hi = _span(p)
    pts = path_points(g, np.linspace(lo, hi, 1001))
    np.testing.assert_allclose(np.hypot(pts[:, 3], pts[:, 4]), 1.0, rtol=0, atol=8 * EPS)
    assert arc_length(g, 3.0, 17.5, 1) == 17.5 - 3.0  # exact (no quadrature) for these kinds


def test_kind_predicates():
    assert {k for k, c in PATH_CODES.items() if is_graph(c)} == {"sinusoid", "pulse"}
    assert {k for k, c in PATH_CODES.items() if is_arc_length(c)} == {"line", "circle", "helix", "lawnmower"}


@pytest.mark.parametrize("case", ["helix-stbd-m60", "helix-port-300"])
def test_helix_gains_grade_per_metre_and_closes_each_turn(case):
    p = _path(case)
    g = p.row()
    turn = 2.0 * math.pi * p.radius
    x0, y0, *_ = path_point(g, 0.0)
    for n in (1, 2, 3):
        x, y, z, *_ = path_point(g, n * turn)
        tol = 64 * EPS * (abs(p.x0) + abs(p.y0) + p.radius + n * turn)
        assert abs(x - x0) < tol and abs(y - y0) < tol  # back over the start...
        assert z == pytest.approx(p.z0 + p.grade * n * turn, abs=tol)  # ...grade metres deeper per metre of path
    # the helix is the circle of the same parameters seen from above
    circle = Path(**{**CASES[case], "kind": "circle", "grade": 0.0}).row()
    s = np.linspace(0.0, 2.0 * turn, 77)
    np.testing.assert_array_equal(
        path_points(g, s)[:, [0, 1, 3, 4, 6, 7]], path_points(circle, s)[:, [0, 1, 3, 4, 6, 7]]
    )


@pytest.mark.parametrize("case", ["lemniscate", "lemniscate-070"])
def test_lemniscate_is_bernoulli_with_its_perimeter(case):
    p = _path(case)
    g = p.row()
    a = p.radius
    chi = math.radians(p.heading_deg)
    w = np.linspace(0.0, 2.0 * math.pi, 401)[1:-1]
    pts = path_points(g, w)
    dx, dy = pts[:, 0] - p.x0, pts[:, 1] - p.y0
    u, v = dx * math.cos(chi) + dy * math.sin(chi), -dx * math.sin(chi) + dy * math.cos(chi)  # axis, starboard
    rho2 = u * u + v * v
    # on the curve (u^2 + v^2)^2 = a^2 (u^2 - v^2)
    np.testing.assert_allclose(rho2 * rho2, a * a * (u * u - v * v), rtol=0, atol=64 * EPS * a**4)
    # the far lobe (ahead along the axis) first, the near one second
    assert np.all(u[w < math.pi - 1e-9] > 0) and np.all(u[w > math.pi + 1e-9] < 0)
    # speed a / sqrt(1 + cos^2 w) in the kernel's parameter (a / sqrt(1 + sin^2 t), t = w + pi/2)
    speed = np.hypot(pts[:, 3], pts[:, 4])
    np.testing.assert_allclose(speed, a / np.sqrt(1.0 + np.cos(w) ** 2), rtol=32 * EPS)
    # curvature |kappa| = 3 rho / a^2; the far lobe turns to port (it starts 45 deg to starboard of the axis and
    # comes round the tip), the near lobe to starboard
    kappa = (pts[:, 3] * pts[:, 7] - pts[:, 4] * pts[:, 6]) / speed**3
    np.testing.assert_allclose(np.abs(kappa), 3.0 * np.sqrt(rho2) / a**2, rtol=1e-12, atol=1e-12 / a)
    assert np.all(kappa[w < math.pi - 1e-9] < 0) and np.all(kappa[w > math.pi + 1e-9] > 0)
    # the start: the crossing point, heading 45 deg to starboard of the axis
    x, y, z, tx, ty, *_ = path_point(g, 0.0)
    assert math.hypot(x - p.x0, y - p.y0) < 64 * EPS * (a + abs(p.x0) + abs(p.y0)) and z == p.z0
    assert math.atan2(ty, tx) == pytest.approx(chi + math.pi / 4, abs=8 * EPS)
    # perimeter of Bernoulli's lemniscate of half-length a: 2 sqrt(2) a K(k = 1/sqrt 2) (scipy's m = k^2 = 1/2)
    perimeter = 2.0 * math.sqrt(2.0) * a * ellipk(0.5)
    assert perimeter == pytest.approx(5.2441151 * a, rel=1e-7)
    n = 64  # the kernel's own panel count at the start of a run
    h = 2.0 * math.pi / n
    speed_4 = _spectral_max(lambda t: a / np.sqrt(1.0 + np.cos(t) ** 2), 4)
    simpson = 2.0 * math.pi * h**4 / 180.0 * speed_4  # Simpson's error bound over the period
    assert abs(arc_length(g, 0.0, 2.0 * math.pi, n) - perimeter) <= simpson + 64 * EPS * perimeter
    assert abs(arc_length(g, 0.0, math.pi, n) - 0.5 * perimeter) <= 0.5 * simpson + 64 * EPS * perimeter
    assert simpson < 1e-4 * perimeter


def test_sinusoid_arc_length_is_the_elliptic_integral():
    p = _path("sinusoid")
    g = p.row()
    k = 2.0 * math.pi / p.wavelength
    b = p.amplitude * k
    # int_0^lambda sqrt(1 + b^2 cos^2 kx) dx = (4 / k) sqrt(1 + b^2) E(m = b^2 / (1 + b^2))
    exact = 4.0 / k * math.sqrt(1.0 + b * b) * ellipe(b * b / (1.0 + b * b))
    n = 64
    h = p.wavelength / n
    # Simpson's bound with f = sqrt(1 + b^2 cos^2 kx): d^4 f / dx^4 = k^4 d^4 f / dtheta^4 at theta = kx
    f4 = k**4 * _spectral_max(lambda t: np.sqrt(1.0 + b * b * np.cos(t) ** 2), 4)
    bound = p.wavelength * h**4 / 180.0 * f4 + 64 * EPS * exact
    assert abs(arc_length(g, p.x0, p.x0 + p.wavelength, n) - exact) <= bound
    assert exact > 1.03 * p.wavelength and bound < 1e-3 * (exact - p.wavelength)  # the check can see the waviness


# --- lawnmower -----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("case", ["lawnmower-stbd", "lawnmower-port-200"])
def test_lawnmower_legs_turns_and_total_length(case):
    p = _path(case)
    g = p.row()
    p0, t0, n0 = _frame(p)
    big_l, r, cycle = p.length, p.radius, _cycle(p)
    d = 1.0 if p.turn == "starboard" else -1.0
    tol = 64 * EPS * (np.max(np.abs(p0)) + p.legs * (big_l + 2 * r))
    ends = []
    for i in range(p.legs):
        t_i = t0 if i % 2 == 0 else -t0  # alternating direction
        start = p0 + (big_l * t0 if i % 2 else 0.0) + 2.0 * r * i * n0  # legs 2R apart toward the first turn's side
        end = start + big_l * t_i
        ends.append((end, t_i))
        for frac in (0.0, 0.3, 1.0):
            x, y, z, tx, ty, *_ = path_point(g, i * cycle + frac * big_l)
            np.testing.assert_allclose([x, y], start + frac * big_l * t_i, atol=tol)
            np.testing.assert_allclose([tx, ty], t_i, atol=16 * EPS)
            assert z == p.z0
        if i == p.legs - 1:
            break
        centre = end + r * n0
        phi = np.linspace(0.0, math.pi, 25)  # its ends belong to the legs too: curvature on the inner points
        turn = path_points(g, i * cycle + big_l + r * phi)
        np.testing.assert_allclose(np.hypot(turn[:, 0] - centre[0], turn[:, 1] - centre[1]), r, atol=tol)
        np.testing.assert_allclose([turn[12, 0], turn[12, 1]], centre + r * t_i, atol=tol)  # half way round
        np.testing.assert_allclose([turn[12, 3], turn[12, 4]], n0, atol=16 * EPS)  # ...heading across the legs
        kappa = (turn[:, 3] * turn[:, 7] - turn[:, 4] * turn[:, 6])[1:-1]  # |p'| = 1
        np.testing.assert_allclose(kappa, d * (-1) ** i / r, rtol=16 * EPS)  # turns alternate side
    total = _lawnmower_total(p)
    last_end, last_dir = ends[-1]
    x, y, _ = p.at_arc_length(np.array([0.0, total, total + 25.0]))
    np.testing.assert_allclose(np.c_[x, y], [p0, last_end, last_end + 25.0 * last_dir], atol=tol)  # straight on


def test_lawnmower_of_one_leg_is_a_line():
    p = Path(kind="lawnmower", radius=10.0, length=50.0, legs=1, heading_deg=45.0)
    line = Path(kind="line", heading_deg=45.0).row()
    s = np.linspace(-10.0, 200.0, 43)
    np.testing.assert_allclose(path_points(p.row(), s), path_points(line, s), atol=64 * EPS * 200.0)


# --- start, direction, graphs --------------------------------------------------------------------------------------


@pytest.mark.parametrize("case", list(CASES))
def test_every_path_starts_at_its_start_and_leaves_toward_its_heading(case):
    p = _path(case)
    x, y, z = (float(c) for c in p.at_arc_length(0.0))
    tol = 64 * EPS * (abs(p.x0) + abs(p.y0) + p.radius)
    assert abs(x - p.x0) < tol and abs(y - p.y0) < tol and z == p.z0
    if p.kind in ("line", "circle", "helix", "lawnmower"):
        _, _, _, tx, ty, *_ = path_point(p.row(), 0.0)
        diff = math.atan2(ty, tx) - math.radians(p.heading_deg)
        assert abs(math.remainder(diff, 2.0 * math.pi)) < 16 * EPS


@pytest.mark.parametrize("case", ["sinusoid", "pulse", "line-north"])
def test_graph_kinds_reproduce_y_of_x(case):
    p = _path(case)
    x = np.linspace(p.x0 - 30.0, p.x0 + 3.0 * p.wavelength, 997)
    x = x[np.min(np.abs(x[:, None] - (p.x0 + 0.5 * p.wavelength * np.arange(8))[None, :]), axis=1) > 1e-6]
    pts = path_points(p.row(), x)
    np.testing.assert_array_equal(pts[:, 1], p.y_of_x(x))
    np.testing.assert_array_equal(pts[:, 0], x)
    phase = np.maximum(x - p.x0, 0.0) / p.wavelength
    if p.kind == "sinusoid":
        ref = p.y0 + p.amplitude * np.sin(2.0 * np.pi * phase)
    elif p.kind == "pulse":
        ref = p.y0 + p.amplitude * (np.mod(phase, 1.0) >= 0.5)  # y0 the first half of every wavelength
    else:
        ref = np.full_like(x, p.y0)
    np.testing.assert_allclose(pts[:, 1], ref, rtol=0, atol=64 * EPS * (abs(p.y0) + abs(p.amplitude) + 1.0) * 10)


# --- projection and cross-track error --------------------------------------------------------------------------------


def _min_radius(p: Path) -> float:
    """Smallest radius of curvature (lines: a length scale of the test)."""
    if p.kind == "line":
        return 50.0
    if p.kind == "lemniscate":
        return p.radius / 3.0  # 1 / max |kappa| = a^2 / (3 a)
    return p.radius


def _brute_nearest(g, w_true, half_window, x, y):
    """Nearest point of the path within w_true +- half_window: dense samples, then minimize_scalar around the best.

    Returns the parameter and the method's stopping tolerance. minimize_scalar's bounded method stops at
    sqrt(eps) |u| + xatol / 3, so it works on the offset u from the best sample (|u| <= one sample spacing).
    """
    ws = np.linspace(w_true - half_window, w_true + half_window, 4001)
    pts = path_points(g, ws)
    f = (pts[:, 0] - x) ** 2 + (pts[:, 1] - y) ** 2
    i = int(np.argmin(f))
    assert 0 < i < ws.size - 1  # an interior minimum (the window holds the local nearest point)
    dw = ws[1] - ws[0]

    def dist2(u):
        px, py, *_ = path_point(g, ws[i] + u)
        return (px - x) ** 2 + (py - y) ** 2

    res = minimize_scalar(dist2, bounds=(-dw, dw), method="bounded", options={"xatol": 1e-12 * dw})
    return float(ws[i] + res.x), 1e-12 * dw + math.sqrt(EPS) * dw


@pytest.mark.parametrize("case", NOT_GRAPH)
def test_project_equals_the_brute_force_nearest_point(case):
    p = _path(case)
    g = p.row()
    rho = _min_radius(p)
    lo, hi = _span(p)
    rng = np.random.default_rng(20261216)
    n_pts = 40
    w_true = rng.uniform(lo, hi, n_pts)
    offset = rng.uniform(-0.5 * rho, 0.5 * rho, n_pts)  # within half the smallest radius of curvature
    for wt, off in zip(w_true, offset, strict=True):
        px, py, pz, tx, ty, _, ax, ay = path_point(g, wt)
        speed = math.hypot(tx, ty)
        nx, ny = -ty / speed, tx / speed  # unit normal to starboard of the path's direction
        x, y = px + off * nx, py + off * ny
        m0 = abs(px) + abs(py) + abs(wt) * speed + rho
        w_start = wt + rng.uniform(-0.1, 0.1) * rho / speed  # a nearby parameter, as the previous sample's
        w_n = project(g, w_start, x, y)
        half = 0.75 * rho / speed
        w_b, stop = _brute_nearest(g, wt, half, x, y)
        # f(w) = |p(w) - r|^2 is flat at its minimum: with each coordinate of p rounded by delta = ULPS eps m0,
        # f is rounded by eps_f = 2 sqrt(2) D delta + 2 delta^2 + 2 eps D^2, which hides a parameter error up to
        # sqrt(2 eps_f / f''), f'' = 2 (|p'|^2 + (p - r).p''), on top of the method's stopping tolerance; Newton's
        # own error after its fixed iterations from 0.1 rho away is quadratically smaller and negligible
        big_d = abs(off)
        delta = ULPS * EPS * m0
        f2 = 2.0 * (speed * speed - off * (nx * ax + ny * ay))
        eps_f = 2.0 * math.sqrt(2.0) * big_d * delta + 2.0 * delta * delta + 2.0 * EPS * big_d * big_d
        tol_w = math.sqrt(2.0 * eps_f / f2) + stop
        assert abs(w_n - w_b) <= tol_w, (wt, off, w_n, w_b, tol_w)
        assert abs(w_b - wt) <= tol_w  # the constructed foot is the nearest point (the offset is inside rho/2)
        # Newton solves F(w) = (p - r).p' = 0 itself, so it is sharper than the brute force: F and the constructed
        # point r each carry about 2 sqrt(2) delta |p'| of rounding (hence the 2), F' = f''/2 turns it into w
        assert abs(w_n - wt) <= 2.0 * math.sqrt(2.0) * delta * speed / (0.5 * f2) * 2.0
        # cross-track error of track_path: the signed distance, positive to starboard
        gs = np.zeros(N_GSTATE)
        gs[GSTATE.w] = w_start
        track_path(g, gs, x, y, pz)
        assert gs[GSTATE.w] == w_n
        qx, qy, *_ = path_point(g, w_b)
        dist = math.hypot(x - qx, y - qy)
        assert abs(dist - abs(off)) <= ULPS * EPS * m0 + 0.5 * f2 * tol_w**2  # brute force agrees on the distance
        assert gs[GSTATE.cross] == pytest.approx(off, abs=4 * ULPS * EPS * m0 + math.hypot(ax, ay) * big_d * tol_w)
        d_gamma = math.remainder(gs[GSTATE.gamma] - math.atan2(ty, tx), 2.0 * math.pi)
        assert abs(d_gamma) <= math.hypot(ax, ay) / speed * tol_w + 16 * EPS  # |dgamma/dw| <= |p''| / |p'|


def test_project_on_a_line_is_exact_from_anywhere():
    p = _path("line-037-grade")
    g = p.row()
    rng = np.random.default_rng(3)
    for _ in range(20):
        s, off = rng.uniform(-100, 400), rng.uniform(-50, 50)
        px, py, *_ = path_point(g, s)
        chi = math.radians(p.heading_deg)
        x, y = px - off * math.sin(chi), py + off * math.cos(chi)
        # one Newton step is exact on a line: only rounding of |w| <= 1400 remains (ULPS eps 1400 = 2.5e-12)
        assert project(g, s + rng.uniform(-1000, 1000), x, y) == pytest.approx(s, abs=1e-9)


def test_cross_track_signs_by_hand():
    # a northward line: a point east of it (to starboard) is positive; a starboard circle from north: a point
    # inside the circle is to starboard of the path's direction, hence positive
    for kind, expected in (("line", 3.0), ("circle", 3.0)):
        g = Path(kind=kind, radius=50.0).row()
        gs = np.zeros(N_GSTATE)
        track_path(g, gs, 0.0, 3.0, 0.0)
        assert gs[GSTATE.cross] == pytest.approx(expected, abs=1e-12)
        track_path(g, gs, 0.0, -3.0, 0.0)
        assert gs[GSTATE.cross] == pytest.approx(-expected, abs=1e-12)


def test_graph_paths_project_to_x_with_the_first_order_cross_track():
    p = _path("sinusoid")
    g = p.row()
    k = 2.0 * math.pi / p.wavelength
    for x, y in ((37.0, 9.0), (61.5, -4.0), (100.0, 2.0)):
        assert project(g, 0.0, x, y) == x  # the parameter is north itself
        gs = np.zeros(N_GSTATE)
        track_path(g, gs, x, y, 0.0)
        f = p.y0 + p.amplitude * math.sin(k * (x - p.x0))
        gamma = math.atan(p.amplitude * k * math.cos(k * (x - p.x0)))
        assert gs[GSTATE.gamma] == pytest.approx(gamma, abs=1e-14)
        assert gs[GSTATE.cross] == pytest.approx((y - f) * math.cos(gamma), abs=1e-12)


def test_glide_slope_vertical_track_error():
    # a line descending 0.1 m per m: the perpendicular distance in the vertical plane of a point dz below the
    # path is dz cos(atan 0.1); the vertical path angle is -atan(0.1) (negative: descending)
    p = _path("line-037-grade")
    g = p.row()
    px, py, pz, *_ = path_point(g, 80.0)
    gs = np.zeros(N_GSTATE)
    pi_v = track_path(g, gs, px, py, pz + 2.0)
    assert pi_v == pytest.approx(-math.atan(0.1), abs=1e-15)
    assert gs[GSTATE.z_path] == pytest.approx(pz, abs=1e-12)
    assert gs[GSTATE.vertical] == pytest.approx(2.0 * math.cos(math.atan(0.1)), abs=1e-12)


# --- closed loop on REMUS 100 --------------------------------------------------------------------------------------

U = 1.5  # speed reference [m/s]
TS = 0.02  # sample time [s] (every sample recorded)


def _remus(path: dict, guidance: dict, duration: float, current: float = 0.0, initial: dict | None = None):
    data = {
        "name": "path_library", "controllers_from": "remus100/controllers", "compare": ["PIDfossen"],
        "loops": ["speed", "depth", "pitch", "heading"], "metric": "cross_track", "vehicle": {"preset": "remus100"},
        "simulation": {"duration": duration, "sample_time": TS},
        "initial": {"z": 10.0, "u": U, **(initial or {})},
        "reference": {"speed": {"kind": "constant", "value": U}, "depth": {"kind": "constant", "value": 10.0},
                      "path": path},
        "guidance": guidance,
        "disturbance": {"current": {"speed": current, "direction_deg": 90.0}},  # toward east
    }  # fmt: skip
    sc = scenario_from_dict(data)
    (spec,) = scenario_runs(sc, ["PIDfossen"])
    res = run_batch_specs([spec], sc.simulation)[0]
    assert not res.diverged
    return res


@pytest.mark.parametrize("turn", ["starboard", "port"])
def test_los_on_a_circle_converges_to_its_kinematic_equilibrium(turn):
    """LOS on a circle of 100 m in still water.

    Along a curved path the heading loop holds psi = psi_d - e_h (e_h its error) and the course is the heading
    plus the crab angle beta (here the sideslip of the turn). The cross-track error obeys de/dt = V sin(chi -
    gamma) (V the ground speed, chi the course, gamma the path's tangent), and LOS sets psi_d = gamma - atan(e /
    Delta), so at every instant atan(e / Delta) = beta - e_h - asin(de/dt / V): once de/dt ~ 0 the only offset LOS
    can leave is Delta tan(beta - e_h), a few degrees' worth for REMUS turning at U / R = 0.015 rad/s.
    """
    radius, delta, heading = 100.0, 20.0, 30.0
    r = _remus({"kind": "circle", "radius": radius, "turn": turn, "heading_deg": heading, "speed": U},
               {"mode": "los", "lookahead": delta}, duration=300.0, initial={"psi_deg": heading})  # fmt: skip
    t, x, y, e = r.time, r["x"], r["y"], r["cross_track"]
    assert np.allclose(np.diff(t), TS)
    d = 1.0 if turn == "starboard" else -1.0
    chi = math.radians(heading)
    cx, cy = radius * math.cos(chi + d * math.pi / 2), radius * math.sin(chi + d * math.pi / 2)
    # the recorded cross-track error is the signed distance to the circle (the centre lies to the turn's side)
    np.testing.assert_allclose(e, d * (radius - np.hypot(x - cx, y - cy)), rtol=0, atol=64 * EPS * 2 * radius)
    late = (t > 200.0) & (t < t[-1] - 0.5)  # np.gradient is one-sided at the ends: leave them out
    # converged: settled, and inside Delta tan(5 deg) = 1.75 m (a sideslip plus heading lag of < 5 deg)
    assert np.ptp(e[late]) < 0.05
    assert np.max(np.abs(e[late])) < delta * math.tan(math.radians(5.0))
    # the equilibrium itself: e = Delta tan(beta - e_h - asin(de/dt / V)), de/dt and V by central differences
    e_dot = np.gradient(e, TS)
    xd, yd = np.gradient(x, TS), np.gradient(y, TS)
    speed = np.hypot(xd, yd)
    arg = r["crab"] - r["e_heading"] - np.arcsin(e_dot / speed)
    # np.gradient errs by h^2/6 times the third derivative: bound |e'''| and |p'''| by differencing again
    e3 = np.gradient(np.gradient(e_dot, TS), TS)
    p3 = np.hypot(np.gradient(np.gradient(xd, TS), TS), np.gradient(np.gradient(yd, TS), TS))
    err_edot = TS**2 / 6.0 * np.max(np.abs(e3[late]))
    err_speed = TS**2 / 6.0 * np.max(p3[late])
    sec2 = 1.0 + np.tan(arg[late]) ** 2
    bound = delta * sec2 * (err_edot + np.abs(e_dot[late]) * err_speed / speed[late]) / speed[late] + 1e-12
    assert np.all(np.abs(e[late] - delta * np.tan(arg[late])) <= 2.0 * bound + 1e-10)
    # dropping the de/dt term would miss by more than the bound (the check resolves the slow drift)
    assert np.max(np.abs(e[late] - delta * np.tan(r["crab"][late] - r["e_heading"][late]))) > 10 * np.max(bound)
    # it keeps going round: along-track progress at the ground speed
    along = r["along_track"]
    assert np.all(np.diff(along) > 0) and along[-1] > 0.9 * U * t[-1]


def _cross_current_crab(speed: float, current: float, rel_dir: float) -> tuple[float, float]:
    """Steady crab angle beta and flow speed u_r on a straight course in a current (flow along the body axis).

    The current makes angle ``rel_dir`` with the course; the speed loop holds the surge through the water
    u_r = ``speed``, and u_r sin(beta) = V_c sin(rel_dir) (no drift off the course).
    """
    return math.asin(current * math.sin(rel_dir) / speed), speed


def test_pursuit_trails_the_reference_at_offset_d_sin_beta():
    """Pursuit of a point moving north in a constant east current.

    Pursuit points the heading at the target, psi_d = atan2(y_r - y, x_r - x); in steady state the course is
    along the line, so the heading is the crab angle beta to port of it and the vehicle sits at the lateral offset
    e = d sin(beta) from the line, d its distance to the target. Exactly, with the heading loop's error e_h and
    the course chi: e = d sin(beta - e_h - chi). A steady state exists when the point moves at the vehicle's
    ground speed along the line, sqrt(u_r^2 - V_c^2) with u_r = U (the speed loop holds the surge through the
    water, sin beta = V_c / u_r); the point is given that speed.
    """
    vc = 0.3
    beta, u_r = _cross_current_crab(U, vc, math.pi / 2)
    r = _remus({"kind": "line", "speed": math.sqrt(u_r**2 - vc**2)}, {"mode": "pursuit"}, duration=400.0, current=vc,
               initial={"x": -20.0})  # fmt: skip
    t, x, y = r.time, r["x"], r["y"]
    late = (t > 250.0) & (t < t[-1] - 0.5)  # np.gradient is one-sided at the ends: leave them out
    d = np.hypot(r["x_ref"] - x, r["y_ref"] - y)
    course = np.arctan2(np.gradient(y, TS), np.gradient(x, TS))
    # steady state: the course is along the line and the gap holds
    assert np.max(np.abs(course[late])) < 1e-4 and np.ptp(d[late]) < 0.05
    crab, e_h, e = r["crab"][late], r["e_heading"][late], r["cross_track"][late]
    np.testing.assert_array_equal(e, y[late])  # a northward line through y = 0
    # the offset from the measured gap and crab: e = d sin(beta - delta) with delta = e_h + chi differs from
    # d sin(beta) by at most d |delta| cos(beta) + d delta^2 / 2 <= d |delta| (|delta| < 1e-3 << 1 - cos beta)
    residual = np.abs(e - d[late] * np.sin(crab))
    assert np.all(residual <= d[late] * (np.abs(e_h) + np.abs(course[late])) + 1e-9)
    # with e_h and chi kept, only the course's central difference errs: h^2/6 |p'''| / V (|p'''| by differencing)
    xd, yd = np.gradient(x, TS), np.gradient(y, TS)
    p3 = np.hypot(np.gradient(np.gradient(xd, TS), TS), np.gradient(np.gradient(yd, TS), TS))[late]
    course_err = TS**2 / 6.0 * np.max(p3) / np.min(np.hypot(xd, yd)[late])
    assert np.all(np.abs(e - d[late] * np.sin(crab - e_h - course[late])) <= 2.0 * d[late] * course_err + 1e-9)
    assert np.all(e > 3.5)  # a real offset (not the trivial e = d = 0): about 20 m sin(11 deg)
    # the crab is the cross-current theory's, to a tenth of its difference from a loop holding the surge over
    # ground at U (u_r - V_c^2 / u_r = U)
    over_ground = math.asin(vc / (0.5 * (U + math.sqrt(U * U + 4 * vc * vc))))
    np.testing.assert_allclose(crab, beta, rtol=0, atol=0.1 * abs(over_ground - beta))
