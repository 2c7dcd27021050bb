"""The discrete gate (auvtrack.control.gate) against python-control, the compiled kernel and physics."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from auvtrack.control.bank import default_bank
from auvtrack.control.gate import discrete_closed_loop, flc_linearisation, flc_slope_box, gate, loop_margins
from auvtrack.control.laws import CP, N_CS, loop_command
from auvtrack.control.spec import Autopilot, DFFLSpec, FAPIDSpec, FLCSpec, GainBounds, PIDSpec
from auvtrack.fuzzy.compiled import fuzzy_eval
from auvtrack.model import ActuatorConfig, paper_auv
from auvtrack.scenarios.schema import Simulation
from auvtrack.sim.kernel import N_REF, REF
from auvtrack.sim.runner import RunSpec, run_batch_specs

U0 = 1.5
DEG = 57.29578  # the per-degree reading of the paper's inner gains
PAPER_SPEED = PIDSpec(kp=100.0, ki=20.0, kd=0.0)
PAPER_OUTER = PIDSpec(kp=2.0, ki=0.1, kd=1.0)
RADIAN_INNER = PIDSpec(kp=200.0, ki=1.0, kd=100.0)
DEGREE_INNER = PIDSpec(kp=200.0 * DEG, ki=1.0 * DEG, kd=100.0 * DEG)
# the kernel starts in trim (integrators and actuators at the trim command) if it supports it
TRIM_START = "start" in {f.name for f in dataclasses.fields(RunSpec)}


@pytest.fixture(scope="module")
def plant():
    return paper_auv()


def _kernel(autopilot, plant, actuators, ts, x0, duration, substeps=2):
    sim = Simulation(duration=duration, sample_time=ts, substeps=substeps)
    ref = np.zeros((sim.n_steps, N_REF))
    ref[:, REF.u] = U0  # depth, heading and pitch references 0
    extra = {"start": "trim"} if TRIM_START else {}
    spec = RunSpec(
        label="gate", plant=plant, model=plant, actuators=actuators, autopilot=autopilot, x0=x0, reference=ref, **extra
    )
    return run_batch_specs([spec], sim)[0]


def _x0(**offsets):
    x = np.zeros(10)
    x[5] = U0
    names = ("x", "y", "z", "theta", "psi", "u", "v", "w", "q", "r")
    for k, v in offsets.items():
        x[names.index(k)] += v
    return x


def _prony_dominant(y: np.ndarray, dt: float, order: int = 4) -> complex:
    """Least-squares linear prediction of order ``order``; the s-plane root of largest real part."""
    rows = np.column_stack([y[order - i - 1 : len(y) - i - 1] for i in range(order)])
    c, *_ = np.linalg.lstsq(rows, y[order:], rcond=None)
    s = np.log(np.roots(np.concatenate([[1.0], -c])).astype(complex)) / dt
    return complex(s[np.argmax(s.real + 1e-9 * s.imag)])


# ------------------------------------------------------------------------------- 1. against python-control
def _pid_z(control, kp, ki, kd, tf, ts):
    """The kernel's discrete PID, by hand: kp + Ts ki / (z - 1) + kd (z - 1) / ((Tf + Ts)(z - a))."""
    z = control.tf([1, 0], [1], ts)
    a = tf / (tf + ts)
    return kp + ts * ki / (z - 1) + kd * (z - 1) / ((tf + ts) * (z - a))


def _lag_z(control, lag, ts):
    """applied_k = al applied_{k-1} + (1 - al) target_k."""
    z = control.tf([1, 0], [1], ts)
    if lag == 0:
        return control.tf([1], [1], ts)
    al = math.exp(-ts / lag)
    return (1 - al) * z / (z - al)


def _compare_with_control(control, cl, loop, loop_sys, ts):
    """Poles and margins of the hand-built discrete loop ``loop_sys`` (python-control) against the gate's."""
    poles = control.feedback(loop_sys, 1).poles()
    eig = cl.eigenvalues()
    for p in poles:  # every pole of the hand-built loop is an eigenvalue of the gate's closed loop
        assert np.min(np.abs(eig - p)) < 1e-6, p
    assert cl.spectral_radius == pytest.approx(np.max(np.abs(poles)), rel=1e-8)
    # python-control's polynomial method finds spurious crossings for these loops (integrators at z = 1 and a
    # gain spanning 1e8); its frequency-response method on a dense grid is accurate to ~1e-8
    w = np.geomspace(1e-3, math.pi / ts * (1 - 1e-9), 20000)
    gm, pm, sm, _, wgc, _ = control.stability_margins(control.frd(loop_sys, w))
    ours = loop_margins(cl.open_loops[loop], ts)
    if math.isfinite(gm):
        assert ours.gain_margin == pytest.approx(gm, rel=1e-6)
    else:  # the grid stops short of the Nyquist frequency, where L is real: check that crossing by hand
        nyquist = complex(np.squeeze(loop_sys(-1.0)))
        assert nyquist.real < 0
        assert ours.gain_margin == pytest.approx(1.0 / abs(nyquist), rel=1e-9)
    # either way, the loop scaled by the gain margin has a closed-loop pole on the unit circle
    critical = control.feedback(ours.gain_margin * loop_sys, 1).poles()
    assert np.max(np.abs(critical)) == pytest.approx(1.0, abs=1e-6)
    assert ours.phase_margin == pytest.approx(pm, rel=1e-6)
    assert ours.crossover == pytest.approx(wgc, rel=1e-6)
    assert ours.ms == pytest.approx(1.0 / sm, rel=1e-6)
    return ours


def test_surge_loop_matches_python_control(plant):
    control = pytest.importorskip("control")
    ts, kp, ki, kd, tf, lag = 0.05, 100.0, 20.0, 40.0, 0.1, 0.3
    ap = Autopilot(speed=PIDSpec(kp=kp, ki=ki, kd=kd, derivative_filter=tf))
    cl = discrete_closed_loop(ap, plant, ActuatorConfig(tau_u_lag=lag), sample_time=ts, speed=U0)
    m11 = plant.m - plant.X_udot
    d11 = -plant.X_u - 2.0 * plant.X_uu * U0  # derivative of (a + b|u|) u at U0
    g = control.c2d(control.ss([[-d11 / m11]], [[1 / m11]], [[1.0]], [[0.0]]), ts, method="zoh")
    loop_sys = control.series(control.ss(_pid_z(control, kp, ki, kd, tf, ts) * _lag_z(control, lag, ts)), g)
    ours = _compare_with_control(control, cl, "speed", loop_sys, ts)
    assert ours.phase_margin > 0 and cl.spectral_radius < 1


@pytest.mark.parametrize("lag", [0.0, 0.2])
def test_yaw_loop_with_sway_coupling_matches_python_control(plant, lag):
    control = pytest.importorskip("control")
    ts, kp, ki, kd, tf = 0.05, 400.0, 20.0, 300.0, 0.1
    ap = Autopilot(heading=PIDSpec(kp=kp, ki=ki, kd=kd, derivative_filter=tf))
    cl = discrete_closed_loop(ap, plant, ActuatorConfig(tau_r_lag=lag), sample_time=ts, speed=U0)
    assert cl.dropped_states == ("z", "theta", "u", "w", "q")
    m11, m22, m66 = plant.m - plant.X_udot, plant.m - plant.Y_vdot, plant.I_z - plant.N_rdot
    d22, d66 = -plant.Y_v, -plant.N_r
    # paper-notes section 1 at straight cruise: psi' = r, m22 v' = -m11 U r - d22 v, m66 r' = (m11 - m22) U v - d66 r
    a = np.array([[0, 0, 1], [0, -d22 / m22, -m11 * U0 / m22], [0, (m11 - m22) * U0 / m66, -d66 / m66]])
    b = np.array([[0], [0], [1 / m66]])
    g = control.c2d(control.ss(a, b, [[1, 0, 0]], [[0]]), ts, method="zoh")
    loop_sys = control.series(control.ss(_pid_z(control, kp, ki, kd, tf, ts) * _lag_z(control, lag, ts)), g)
    _compare_with_control(control, cl, "heading", loop_sys, ts)


# ------------------------------------------------------------------------------------- 2. against the kernel
def test_radian_reading_depth_cascade_is_unstable_and_grows_in_the_kernel(plant):
    ts = 0.05
    ap = Autopilot(speed=PAPER_SPEED, depth=PAPER_OUTER, pitch=RADIAN_INNER)
    act = ActuatorConfig()
    report = gate(ap, plant, act, sample_time=ts, speed=U0)
    assert not report.stable and not report.passed
    assert report.spectral_radius > 1.0
    s = report.dominant_continuous
    assert s.real > 0.05 and abs(s.imag) > 1.0  # a growing oscillation, not a drift
    # the kernel, started 0.1 mm off the set-point, oscillates with growing then sustained (saturated) amplitude
    res = _kernel(ap, plant, act, ts, _x0(z=1e-4), 150.0)
    z = res["z"]
    t = res.time
    late = np.abs(z[t > 120.0]).max()
    assert late > 50 * 1e-4
    assert np.abs(z[(t > 40) & (t < 60)]).max() > 5 * np.abs(z[t < 20]).max()


def test_per_degree_reading_at_10_ms_is_stable_and_decays_in_the_kernel(plant):
    ts = 0.01
    ap = Autopilot(speed=PAPER_SPEED, depth=PAPER_OUTER, pitch=DEGREE_INNER)
    act = ActuatorConfig()
    report = gate(ap, plant, act, sample_time=ts, speed=U0)
    assert report.stable and report.spectral_radius < 1.0
    res = _kernel(ap, plant, act, ts, _x0(z=1e-3), 60.0)
    z = res["z"]
    assert np.abs(z[res.time > 50.0]).max() < 0.05 * 1e-3
    # the same autopilot at the radian reading's 50 ms sample time is rejected: the fast inner loop needs Ts small
    assert not gate(ap, plant, act, sample_time=0.05, speed=U0).stable


def test_dominant_eigenvalue_matches_the_rate_measured_in_the_kernel(plant):
    """Growth rate and frequency of the radian cascade's dominant mode, from a small-signal kernel run."""
    ts = 0.05
    ap = Autopilot(speed=PAPER_SPEED, depth=PAPER_OUTER, pitch=RADIAN_INNER)
    report = gate(ap, plant, ActuatorConfig(), sample_time=ts, speed=U0)
    res = _kernel(ap, plant, ActuatorConfig(), ts, _x0(z=1e-5), 60.0)
    y = res["z"][res.time >= 15.0][::5]
    measured = _prony_dominant(y, 5 * ts)
    gate_s = report.dominant_continuous
    assert measured.real == pytest.approx(gate_s.real, rel=0.03)
    assert abs(measured.imag) == pytest.approx(abs(gate_s.imag), rel=0.03)


def test_paper_heading_pid_mode_matches_the_kernel(plant):
    """The paper's yaw PID with the sway coupling: a lightly damped pair, measured in the kernel."""
    ts = 0.05
    ap = Autopilot(speed=DFFLSpec(k1=1.5), heading=PIDSpec(kp=100.0, ki=20.0, kd=100.0))
    report = gate(ap, plant, ActuatorConfig(), sample_time=ts, speed=U0)
    assert report.stable
    res = _kernel(ap, plant, ActuatorConfig(), ts, _x0(psi=1e-5), 60.0)
    y = res["psi"][res.time >= 15.0][::5]
    measured = _prony_dominant(y, 5 * ts)
    gate_s = report.dominant_continuous
    assert measured.real == pytest.approx(gate_s.real, rel=0.03)
    assert abs(measured.imag) == pytest.approx(abs(gate_s.imag), rel=0.03)
    # conditionally stable: the Munk moment needs gain, so the critical gain margin is a gain reduction
    assert report.margins["heading"].gain_margin < 1.0


FAMILIES = {
    "PID, D on measurement, lags": (
        Autopilot(
            speed=PIDSpec(kp=100, ki=20, kd=10),
            depth=PIDSpec(kp=0.5, ki=0.01, kd=0.5, derivative_on="measurement"),
            pitch=PIDSpec(kp=2000, ki=100, kd=800, derivative_on="measurement"),
            heading=PIDSpec(kp=400, ki=20, kd=300),
        ),
        ActuatorConfig(tau_u_lag=0.3, plane_lag=0.1, tau_r_lag=0.2),
    ),
    "FLC absolute and incremental": (
        Autopilot(
            speed=FLCSpec(ku=200, ke=2, kec=1, flc_mode="incremental"),
            depth=FLCSpec(ku=0.3, ke=1, kec=1, flc_mode="absolute"),
            pitch=PIDSpec(kp=2000, ki=100, kd=800),
            heading=FLCSpec(ku=800, ke=3, kec=3, flc_mode="absolute"),
        ),
        ActuatorConfig(plane_lag=0.05),
    ),
    "DFFL": (
        Autopilot(
            speed=DFFLSpec(k1=1.5),
            depth=PIDSpec(kp=0.5, ki=0.01, kd=0.5),
            pitch=DFFLSpec(k1=4, k2=4),
            heading=DFFLSpec(k1=4, k2=4),
        ),
        ActuatorConfig(plane_lag=0.1),
    ),
}


@pytest.mark.parametrize("family", list(FAMILIES))
def test_linear_closed_loop_reproduces_a_small_signal_kernel_run(plant, family):
    ap, act = FAMILIES[family]
    ts = 0.05
    cl = discrete_closed_loop(ap, plant, act, sample_time=ts, speed=U0)
    x0 = _x0(z=1e-4, psi=1e-4, theta=0.0)
    res = _kernel(ap, plant, act, ts, x0, 30.0)
    lin = cl.simulate(cl.start_state(x0, trimmed=TRIM_START), res.states.shape[0])
    for i, name in enumerate(("z", "theta", "psi", "u", "v", "w", "q", "r"), start=2):
        kernel = res.states[:, i] - (U0 if name == "u" else 0.0)
        linear = lin[:, cl.state_names.index(name)]
        assert np.abs(kernel - linear).max() < 2e-3 * 1e-4, name  # the error is second order in the offset


# ----------------------------------------------------------------------------------------------------- 3. FLC
def _flc_row(**kw):
    bank, edges = default_bank()
    ap = Autopilot(heading=FLCSpec(**kw))
    return ap.pack(ActuatorConfig(), edges)[3].copy(), bank


@pytest.mark.parametrize("path", ["table", "exact"])
def test_flc_linearisation_against_finite_differences(path):
    row, bank = _flc_row(fuzzy_path=path)
    tab = path == "table"
    fe, fec = flc_linearisation(row, bank)
    assert fe > 0 and fec > 0
    # one-sided differences converge to the same slopes (the table: exactly, inside its first cell)
    for h in (1e-3, 1e-4):
        assert fuzzy_eval(bank, 3, h, 0.0, tab) / h == pytest.approx(fe, rel=2e-3 if not tab else 1e-9)
        assert fuzzy_eval(bank, 3, 0.0, -h, tab) / -h == pytest.approx(fec, rel=2e-3 if not tab else 1e-9)
    other = flc_linearisation(row, bank, use_table=not tab)
    assert other != (fe, fec)  # the path matters, and the override is honoured


@pytest.mark.parametrize(("ke", "kec", "ku", "mode"), [(1, 1, 500, "absolute"), (3, 0.5, 80, "absolute"),
                                                     (0.2, 4, 1000, "incremental")])  # fmt: skip
def test_flc_local_law_equals_the_kernel_command_for_small_inputs(ke, kec, ku, mode):
    row, bank = _flc_row(ke=ke, kec=kec, ku=ku, flc_mode=mode, fuzzy_path="table")
    fe, fec = flc_linearisation(row, bank)
    ts = 0.05
    tf = 0.1
    for e0, e1 in ((1e-5, 3e-5), (-2e-5, 1e-5), (4e-6, -6e-6)):
        cs = np.zeros(N_CS)
        loop_command(row, cs, bank, e0, -e0, ts)  # first sample: initialises the memories (ec = 0)
        u = loop_command(row, cs, bank, e1, -e1, ts)
        ec = (e1 - e0) / (tf + ts)
        law = row[CP.ku] * (fe * row[CP.ke] * e1 + fec * row[CP.kec] * ec)
        expected = law if mode == "absolute" else ts * law  # the incremental FLC started from 0
        assert u == pytest.approx(expected, rel=1e-3)
    # and the gate uses exactly these equivalent gains
    cl = discrete_closed_loop(
        Autopilot(heading=FLCSpec(ke=ke, kec=kec, ku=ku, flc_mode=mode)),
        paper_auv(),
        ActuatorConfig(),
        sample_time=ts,
        speed=U0,
    )
    kp_eq = ku * fe * ke if mode == "absolute" else ku * fec * kec
    assert cl.gains["heading"][0] == pytest.approx(kp_eq, rel=1e-12)


@pytest.mark.parametrize("path", ["table", "exact"])
def test_flc_slope_box_contains_every_equivalent_gain(path):
    row, bank = _flc_row(fuzzy_path=path)
    box = flc_slope_box(row, bank)
    tab = path == "table"
    assert box.fe_range[0] <= box.fe <= box.fe_range[1]
    rng = np.random.default_rng(1)
    for en, ecn in rng.uniform(-3, 3, size=(300, 2)):
        # mean-value theorem: f(x) - f(0) = grad(xi) . x with grad(xi) in the box
        df = fuzzy_eval(bank, 3, en, ecn, tab) - fuzzy_eval(bank, 3, 0.0, 0.0, tab)
        corners = [a * en + b * ecn for a in box.fe_range for b in box.fec_range]
        assert min(corners) - 1e-9 <= df <= max(corners) + 1e-9


def test_gate_reports_the_flc_slope_sector(plant):
    ap = Autopilot(speed=DFFLSpec(k1=1.5), heading=FLCSpec(ku=800, ke=3, kec=3, flc_mode="absolute"))
    report = gate(ap, plant, ActuatorConfig(), sample_time=0.05, speed=U0)
    ev = report.flc_sectors["heading"]
    assert len(ev.vertex_radii) == 4
    assert ev.stable == (max(ev.vertex_radii) < 1.0)
    assert report.methods["heading"] == "FLC slope sector on the operating envelope"
    d = report.to_dict()
    assert d["flc_sectors"]["heading"]["fe_range"] == list(ev.fe_range)
    assert "FLC heading slope sector" in report.summary()


# --------------------------------------------------------------------------------------------------- 4. FAPID
def test_fapid_worst_vertex_is_no_better_than_the_centre(plant):
    ts = 0.01
    centre = Autopilot(speed=DFFLSpec(k1=1.5), depth=PAPER_OUTER, pitch=DEGREE_INNER)
    boxed = centre.model_copy(update={"depth": FAPIDSpec(kp=2.0, ki=0.1, kd=1.0, dkp=1.0, dki=0.05, dkd=0.5)})
    at_centre = gate(centre, plant, ActuatorConfig(), sample_time=ts, speed=U0)
    over_box = gate(boxed, plant, ActuatorConfig(), sample_time=ts, speed=U0)
    assert over_box.n_vertices > 8 and at_centre.n_vertices == 1  # the hull of the reachable gains
    assert over_box.methods["depth"] == "FAPID reachable gains (hull vertices)"
    assert over_box.spectral_radius >= at_centre.spectral_radius
    for loop in ("pitch",):
        assert over_box.margins[loop].ms >= at_centre.margins[loop].ms
        assert over_box.margins[loop].phase_margin <= at_centre.margins[loop].phase_margin
    assert set(over_box.worst_vertex) == {"depth"}


def test_fapid_with_one_unstable_reachable_vertex_fails(plant):
    act = ActuatorConfig(tau_r_lag=0.2)
    ts = 0.05
    k0, dk = (700.0, 35.0, 550.0), (400.0, 20.0, 350.0)
    centre = gate(Autopilot(heading=PIDSpec(kp=k0[0], ki=k0[1], kd=k0[2])), plant, act,
                  sample_time=ts, speed=U0)  # fmt: skip
    assert centre.stable
    spec = FAPIDSpec(kp=k0[0], ki=k0[1], kd=k0[2], dkp=dk[0], dki=dk[1], dkd=dk[2])
    report = gate(Autopilot(heading=spec), plant, act, sample_time=ts, speed=U0)
    assert not report.stable and not report.passed
    kp, ki, kd = report.worst_vertex["heading"]
    # the worst vertex, frozen as a PID, is the unstable closed loop the report names
    worst = discrete_closed_loop(Autopilot(heading=PIDSpec(kp=kp, ki=ki, kd=kd)), plant, act,
                                 sample_time=ts, speed=U0)  # fmt: skip
    assert worst.spectral_radius > 1
    assert report.spectral_radius == pytest.approx(worst.spectral_radius, rel=1e-12)
    # gain bounds that exclude it make it pass the stability test (gated over the projected box)
    bounds = GainBounds(kp=(0.0, 800.0), ki=(0.0, 40.0), kd=(0.0, 600.0))
    safe = FAPIDSpec(kp=k0[0], ki=k0[1], kd=k0[2], dkp=dk[0], dki=dk[1], dkd=dk[2], gain_bounds=bounds)
    bounded = gate(Autopilot(heading=safe), plant, act, sample_time=ts, speed=U0)
    assert bounded.stable and bounded.methods["heading"] == "FAPID reachable gains (box: the projection binds)"


# ------------------------------------------------------------------------------------------------ 5. physics
@pytest.mark.parametrize(("loop", "field", "spec"), [
    ("heading", "tau_r_lag", PIDSpec(kp=400, ki=20, kd=300)),
    ("pitch", "plane_lag", PIDSpec(kp=1000, ki=200, kd=300)),
])  # fmt: skip
def test_actuator_lag_reduces_the_phase_margin(plant, loop, field, spec):
    pms = []
    for lag in (0.0, 0.05, 0.1, 0.2, 0.3):
        cl = discrete_closed_loop(
            Autopilot(**{loop: spec}), plant, ActuatorConfig(**{field: lag}), sample_time=0.05, speed=U0
        )
        pms.append(loop_margins(cl.open_loops[loop], 0.05).phase_margin)
    assert all(b < a for a, b in itertools.pairwise(pms)), pms
    assert pms[0] - pms[-1] > 5.0


def test_report_to_dict_and_summary(plant):
    import json

    report = gate(Autopilot(speed=PAPER_SPEED, depth=PAPER_OUTER, pitch=RADIAN_INNER), plant, ActuatorConfig(),
                  sample_time=0.05, speed=U0)  # fmt: skip
    d = json.loads(json.dumps(report.to_dict()))
    assert d["stable"] is False and d["spectral_radius"] == report.spectral_radius
    assert set(d["margins"]) == {"speed", "pitch"}
    assert "FAILED (unstable)" in report.summary()
    assert any("psi, v, r" in n for n in report.notes)  # the uncontrolled lateral channel is named


def test_frequency_response_of_a_defective_loop_matches_python_control():
    # Jordan blocks (a double pole at 0.6, a pure three-sample delay) are not diagonalisable: the Schur path
    control = pytest.importorskip("control")
    from auvtrack.control.gate.margins import OpenLoop

    a = np.zeros((6, 6))
    a[0, 0] = a[1, 1] = 0.6
    a[0, 1] = 1.0
    a[2, 3] = a[3, 4] = 1.0
    a[5, 5] = 0.95
    rng = np.random.default_rng(7)
    b, c = rng.normal(size=(6, 1)), rng.normal(size=(1, 6))
    ts = 0.01
    ol = OpenLoop("test", a, b, c)
    assert ol._modal is None  # the case under test
    w = np.geomspace(1e-3, math.pi, 300) / ts
    ours = ol.frequency_response(w, ts)
    ref = control.ss(a, b, -c, 0.0, ts)(np.exp(1j * w * ts))  # L(z) = -c (zI - a)^-1 b
    np.testing.assert_allclose(ours, np.ravel(ref), rtol=1e-11)
    # a single point (a root search's) gives the grid's bits: the signs at a bracket agree
    for k in (0, 137, 299):
        assert ol.frequency_response(w[k : k + 1], ts)[0] == ours[k]
