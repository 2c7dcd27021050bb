"""The fair tuning protocol (auvtrack.tuning): gate, cost, budget, determinism, shipped values."""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import numpy as np
import pytest

import auvtrack
from auvtrack import tuning
from auvtrack.control.spec import FLCSpec, PIDSpec
from auvtrack.scenarios.loader import load_scenario


@pytest.fixture(scope="module")
def speed_case():
    return tuning.tuning_case("speed")


@pytest.fixture(scope="module")
def heading_case():
    return tuning.tuning_case("heading")


def _shipped():
    text = resources.files("auvtrack.scenarios").joinpath("paper", "controllers.toml").read_text()
    return text, tomllib.loads(text)["controllers"]


def test_tune_loop_is_deterministic_and_counts_only_admissible_candidates(speed_case):
    a = tuning.tune_loop("PID", "speed", n_admissible=8, case=speed_case)
    b = tuning.tune_loop("PID", "speed", n_admissible=8, case=speed_case)
    assert a.spec == b.spec and a.cost == b.cost and a.evaluations == 8
    c = tuning.tune_loop("PID", "speed", n_admissible=8, case=speed_case, seed=tuning.TUNE_SEED + 7)
    assert c.spec != a.spec  # another seed explores other points
    assert a.cost < a.baseline_cost  # the search improves on the paper's gains it starts from


def test_gate_refuses_what_it_must_and_admits_the_shipped_tuned_families(heading_case):
    base = heading_case.runs[0].autopilot
    # the paper's heading PID is stable but far from the robustness target (Ms ~ 6)
    assert tuning.gate_violation(base, heading_case) > 0
    # Ki = 500 destabilises the yaw loop: refused, and ranked after every stable candidate (violation >= 100)
    unstable = base.model_copy(update={"heading": PIDSpec(kp=100.0, ki=500.0, kd=100.0)})
    assert tuning.gate_violation(unstable, heading_case) >= 100.0 > tuning.gate_violation(base, heading_case)
    sc = load_scenario("tuning/heading")
    for family in ("PID", "FLC", "FAPID"):
        assert tuning.gate_violation(sc.autopilot(family), heading_case) == 0.0, family


def test_cost_is_normalised_error_plus_total_variation(speed_case):
    """The cost's effort term is the kernel's total-variation accumulator, equal to the recorded signal's."""
    rmse, cost = tuning._costs_of(speed_case, [speed_case.runs[0].autopilot])
    np.testing.assert_allclose(rmse[0] / speed_case.reference_rmse, 1.0, rtol=1e-12)  # the normaliser is the paper PID
    sc = speed_case.draws[0]
    r = auvtrack.simulate(sc, tuning.PAPER_FAMILY)
    trim = auvtrack.model.trim_inputs(sc.vehicle.build(), sc.initial.vector())[0]  # the thrust before t = 0
    tv = float(np.sum(np.abs(np.diff(r["tau_u"])))) + abs(r["tau_u"][0] - trim)
    assert r.summary["total_variation_tau_u"] == pytest.approx(tv, rel=1e-9)
    expected = 1.0 + tuning.EFFORT_WEIGHT * tv / (sc.actuators.tau_u_max * r.summary["simulated_time"])
    assert cost[0, 0] == pytest.approx(expected, rel=1e-9)


def test_saturating_or_diverging_candidates_cost_infinity(speed_case):
    # a bang-bang FLC (huge output scaling) saturates the thruster most of the time
    ap = speed_case.runs[0].autopilot
    bang = ap.model_copy(update={"speed": FLCSpec(ke=50.0, kec=0.1, ku=1e7, flc_mode="incremental")})
    _, cost = tuning._costs_of(speed_case, [bang])
    assert np.all(np.isinf(cost))


def test_candidate_spec_maps_the_unit_cube():
    base = PIDSpec(kp=100.0, ki=20.0, kd=0.0)
    dims = tuning.search_space("FAPID", "speed", base)
    assert [d.name for d in dims] == ["ke", "kec", "frac_kp", "frac_ki", "frac_kd"]
    lo = tuning.candidate_spec("FAPID", "speed", base, dims, np.zeros(5))
    hi = tuning.candidate_spec("FAPID", "speed", base, dims, np.ones(5))
    assert lo.ke == pytest.approx(0.1) and hi.ke == pytest.approx(100.0)  # log-uniform over 0.1/e .. 100/e, e = 1
    assert (lo.dkp, hi.dkp) == (0.0, pytest.approx(200.0))  # 0 .. 2 K0
    assert hi.dkd == pytest.approx(200.0)  # Kd0 = 0: the Kd increment is scaled by Kp0
    assert hi.gain_bounds.kp == (10.0, math.inf)  # projected to >= 0.1 K0
    pid = tuning.search_space("PID", "speed", base)
    assert [d.name for d in pid] == ["kp", "ki"]  # the speed loop stays a PI, as the paper's
    mid = tuning.candidate_spec("PID", "speed", base, pid, np.full(2, 0.5))
    assert (mid.kp, mid.ki) == (pytest.approx(100.0), pytest.approx(20.0))  # the centre is the paper's gains


def test_fapid_uses_the_tuned_pid_as_k0():
    _, shipped = _shipped()
    for loop in ("speed", "depth", "heading"):
        pid, fapid = shipped["PID"][loop], shipped["FAPID"][loop]
        assert (fapid["kp"], fapid["ki"], fapid["kd"]) == (pid["kp"], pid["ki"], pid["kd"]), loop


def test_shipped_flc_speed_stage_is_what_the_protocol_produces(speed_case):
    """Rerunning one stage with the full budget reproduces the shipped values to the printed digit.

    (The whole protocol takes minutes; every stage is seeded the same way, and the speed case has no other loop, so
    this stage does not depend on the others.)
    """
    text, shipped = _shipped()
    r = tuning.tune_loop("FLC", "speed", case=speed_case)
    assert r.evaluations == tuning.N_ADMISSIBLE
    ref = shipped["FLC"]["speed"]
    for name in ("ke", "kec", "ku"):
        assert float(f"{getattr(r.spec, name):.6g}") == ref[name], name
    assert f"# FLC speed: cost {r.cost:.6g}" in text


def test_tuning_cases_start_from_the_papers_gains_not_from_the_librarys_tuned_pid():
    """The protocol's starting point is fixed: rerunning it cannot depend on what it wrote last time."""
    for loop, case in (("speed", tuning.tuning_case("speed")), ("depth", tuning.tuning_case("depth"))):
        ap = case.runs[0].autopilot
        assert (ap.speed.kp, ap.speed.ki, ap.speed.kd) == (100.0, 20.0, 0.0), loop
        if loop == "depth":
            assert (ap.depth.kp, ap.depth.ki, ap.depth.kd) == (2.0, 0.1, 1.0)
