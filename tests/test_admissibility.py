"""One admissibility standard: FAPID gated over the gains its rule base reaches, the FLC over its slope sector."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import Delaunay

from auvtrack.control.bank import default_bank
from auvtrack.control.gate import OPERATING_ENVELOPE, discrete_closed_loop, flc_slope_box, gate, loop_margins
from auvtrack.control.gate.blocks import fapid_reachable_gains
from auvtrack.control.laws import CP
from auvtrack.control.spec import Autopilot, FAPIDSpec, FLCSpec, GainBounds, PIDSpec
from auvtrack.fuzzy.compiled import fuzzy_eval
from auvtrack.model import ActuatorConfig, paper_auv
from auvtrack.scenarios.loader import load_scenario, scenario_runs
from auvtrack.sim.runner import run_batch_specs

U0, TS = 1.5, 0.01
ACT = ActuatorConfig(tau_r_lag=0.05)
SPEED = PIDSpec(kp=100.0, ki=20.0)
HEADING = 3  # row of the heading loop in Autopilot.pack


@pytest.fixture(scope="module")
def plant():
    return paper_auv()


def _flc(ke, kec, ku):
    return Autopilot(speed=SPEED, heading=FLCSpec(ke=ke, kec=kec, ku=ku, flc_mode="absolute"))


def _origin(ap, plant):
    """The old standard: the FLC's linearisation at the origin only."""
    cl = discrete_closed_loop(ap, plant, ACT, sample_time=TS, speed=U0)
    return cl.spectral_radius, loop_margins(cl.open_loops["heading"], TS).ms


def test_gate_rejects_an_flc_whose_slope_sector_is_unstable(plant):
    # ke = 3 / rad maps the envelope's 1 rad onto the whole universe, where the rule surface's slopes turn negative
    ap = _flc(3.0, 3.0, 300.0)
    rho, ms = _origin(ap, plant)
    assert rho < 1.0 and ms < 2.0  # its linearisation at the origin alone passes ...
    report = gate(ap, plant, ACT, sample_time=TS, speed=U0)
    sector = report.flc_sectors["heading"]
    assert sector.en_max == pytest.approx(3.0) and sector.fe_range[0] < 0.0
    assert not sector.stable and max(sector.vertex_radii) > 1.0
    assert not report.passed and not report.stable  # ... the sector does not
    assert report.methods["heading"] == "FLC slope sector on the operating envelope"


def test_gate_accepts_an_flc_whose_slope_sector_is_stable(plant):
    ap = _flc(1.0, 2.0, 400.0)
    report = gate(ap, plant, ACT, sample_time=TS, speed=U0)
    sector = report.flc_sectors["heading"]
    e_max, ec_max = OPERATING_ENVELOPE["paper5dof"]["heading"]
    assert sector.en_max == pytest.approx(1.0 * e_max) and sector.ecn_max == pytest.approx(2.0 * ec_max)
    assert report.passed and sector.stable
    # independently: the closed loop at each corner of the sector is stable with Ms <= 2
    for fe in sector.fe_range:
        for fec in sector.fec_range:
            cl = discrete_closed_loop(ap, plant, ACT, sample_time=TS, speed=U0, flc_slopes={"heading": (fe, fec)})
            assert cl.spectral_radius < 1.0
            assert loop_margins(cl.open_loops["heading"], TS).ms <= 2.0
    assert report.margins["heading"].ms >= _origin(ap, plant)[1]  # the worst corner, not the origin


@pytest.mark.parametrize(("en_max", "ecn_max"), [(0.6, 0.6), (1.0, 2.0), (3.0, 0.5)])
def test_the_sector_holds_every_equivalent_gain_in_its_region(en_max, ecn_max):
    bank, edges = default_bank()
    row = _flc(1.0, 1.0, 1.0).pack(ACT, edges)[HEADING]
    box = flc_slope_box(row, bank, en_max=en_max, ecn_max=ecn_max)
    whole = flc_slope_box(row, bank)
    assert whole.fe_range[0] <= box.fe_range[0] <= box.fe_range[1] <= whole.fe_range[1]
    rng = np.random.default_rng(3)
    for en, ecn in rng.uniform(-1, 1, size=(300, 2)) * (en_max, ecn_max):
        df = fuzzy_eval(bank, int(row[CP.fz0]), en, ecn, True) - fuzzy_eval(bank, int(row[CP.fz0]), 0.0, 0.0, True)
        corners = [a * en + b * ecn for a in box.fe_range for b in box.fec_range]
        assert min(corners) - 1e-9 <= df <= max(corners) + 1e-9


def test_an_flc_that_cannot_reach_its_command_range_is_reported(plant):
    bank, edges = default_bank()
    row = _flc(1.0, 3.0, 1.0).pack(ACT, edges)[HEADING]
    ku = 62.9 / (row[CP.ku] * np.abs(bank.tables[int(row[CP.fz0])]).max())  # the referee's FLC: 62.9 N m at most
    report = gate(_flc(1.0, 3.0, ku), plant, ACT, sample_time=TS, speed=U0)
    reach, limit = report.command_reach["heading"]
    assert reach == pytest.approx(62.9) and limit == ACT.tau_r_max
    assert any("FLC heading commands at most 62.9" in line for line in report.reach_lines())
    assert "out of its reach" in report.summary()


def _hull_contains(vertices: np.ndarray, points: np.ndarray) -> np.ndarray:
    lo, span = vertices.min(axis=0), np.ptp(vertices, axis=0)
    return Delaunay((vertices - lo) / span).find_simplex((points - lo) / span, tol=1e-9) >= 0


def test_fapid_reachable_set_contains_every_gain_the_kernel_schedules():
    sc = load_scenario("paper/horizontal", {"simulation.record_every": 1})
    run = scenario_runs(sc, ["FAPID"], check_stability=False)[0]
    result = run_batch_specs([run], sc.simulation, record=True)[0]
    scheduled = np.column_stack([result[f"{g}_heading"] for g in ("kp", "ki", "kd")])
    bank, edges = default_bank(input_width=run.autopilot.mf_width)
    row = run.autopilot.pack(sc.actuators, edges)[HEADING]
    vertices, hull = fapid_reachable_gains(row, bank)
    assert hull
    assert np.ptp(scheduled, axis=0).min() > 0  # the run moves every gain
    assert _hull_contains(vertices, scheduled).all()
    # the reachable set is much smaller than the box K0 +- dK the gate used to check
    box = run.autopilot.heading.reachable_box()
    corners = np.array([[a, b, c] for a in box.kp for b in box.ki for c in box.kd])
    assert not _hull_contains(vertices, corners).any()


def test_fapid_gate_ignores_box_corners_its_rule_base_cannot_reach(plant):
    act = ActuatorConfig(tau_r_lag=0.2)
    ts = 0.05
    k0, dk = (700.0, 35.0, 550.0), (300.0, 15.0, 250.0)
    corner = discrete_closed_loop(Autopilot(heading=PIDSpec(kp=1000, ki=50, kd=800)), plant, act,
                                  sample_time=ts, speed=U0)  # fmt: skip
    assert corner.spectral_radius > 1  # the box's upper corner is unstable ...
    spec = FAPIDSpec(kp=k0[0], ki=k0[1], kd=k0[2], dkp=dk[0], dki=dk[1], dkd=dk[2])
    report = gate(Autopilot(heading=spec), plant, act, sample_time=ts, speed=U0)
    bank, edges = default_bank()
    vertices, _ = fapid_reachable_gains(Autopilot(heading=spec).pack(act, edges)[HEADING], bank)
    radii = [
        discrete_closed_loop(Autopilot(heading=PIDSpec(kp=v[0], ki=v[1], kd=v[2])), plant, act,
                             sample_time=ts, speed=U0).spectral_radius
        for v in vertices
    ]  # fmt: skip
    # ... but Table 1 never raises Kp and Ki together: the gate checks the reachable vertices, and only them
    assert report.n_vertices == len(vertices)
    assert report.spectral_radius == pytest.approx(max(radii), rel=1e-12)
    assert report.stable and max(radii) < 1.0  # where the box standard failed on its corner
    assert tuple(report.worst_vertex["heading"]) == pytest.approx(tuple(vertices[int(np.argmax(radii))]))


def test_fapid_where_the_projection_binds_is_gated_over_the_projected_box():
    bank, edges = default_bank()
    floor = GainBounds(kp=(100.0, np.inf), ki=(5.0, np.inf), kd=(50.0, np.inf))
    spec = FAPIDSpec(kp=200.0, ki=10.0, kd=100.0, dkp=300.0, dki=15.0, dkd=150.0, gain_bounds=floor)
    row = Autopilot(heading=spec).pack(ACT, edges)[HEADING]
    vertices, hull = fapid_reachable_gains(row, bank)
    assert not hull and len(vertices) == 8
    scales = (row[CP.dkp] * bank.tables[int(row[CP.fz0])], row[CP.dki] * bank.tables[int(row[CP.fz1])],
              row[CP.dkd] * bank.tables[int(row[CP.fz2])])  # fmt: skip
    top = [t.max() for t in scales]
    assert vertices.min(axis=0) == pytest.approx([100.0, 5.0, 50.0])
    assert vertices.max(axis=0) == pytest.approx(np.array([200.0, 10.0, 100.0]) + top)


def test_a_slope_corner_on_a_flat_part_of_the_surface_is_refused(plant):
    # a depth FLC whose envelope reaches the flat part of the rule surface: its sector has fe = 0 at a corner,
    # which leaves the depth integrator with a pole at z = 1 (rounded to 1 +- 1e-14): not asymptotically stable
    ap = Autopilot(speed=SPEED, depth=FLCSpec(ke=0.7, kec=0.2, ku=1.9, flc_mode="absolute"),
                   pitch=PIDSpec(kp=11459.156, ki=57.29578, kd=5729.578, derivative_filter=0.01))  # fmt: skip
    report = gate(ap, plant, ActuatorConfig(), sample_time=TS, speed=U0)
    sector = report.flc_sectors["depth"]
    assert sector.fe_range[0] == 0.0
    assert abs(report.spectral_radius - 1.0) < 1e-9  # on the unit circle, to rounding
    assert not report.stable and not report.passed


def _reported():
    from auvtrack.scenarios.loader import PAPER_EXPERIMENTS, shipped_scenarios

    return [f"paper/{n}" for n in PAPER_EXPERIMENTS] + [n for n in shipped_scenarios() if n.startswith("remus100/")]


@pytest.mark.parametrize("name", _reported())
def test_every_shipped_tuning_replicate_passes_the_gate_where_it_is_compared(name):
    from auvtrack.comparison import replicate_names
    from auvtrack.control.certification import require_stable

    sc = load_scenario(name)
    if sc.stability_gate != "require":
        pytest.skip(f"{name} reports its gate instead of requiring it (an open-loop manoeuvre)")
    tuned = [m for family in sc.compare for m in replicate_names(sc, family)[1:]]
    speed = sc.reference.speed.value or 1.0
    for m in tuned:  # replicate 0 is gated by every run; the others are pooled into the verdicts
        require_stable(sc.autopilot(m), sc.vehicle.nominal(), speed=speed, where=f"controllers.{m}",
                       actuators=sc.actuators, sample_time=sc.simulation.sample_time)  # fmt: skip
