"""The deterministic tuning procedure of the FLC and FAPID scalings (auvtrack.tuning)."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest

import auvtrack
from auvtrack import tuning
from auvtrack.control.spec import LoopSpec
from auvtrack.scenarios.loader import load_scenario
from auvtrack.sim.kernel import SIGNAL_NAMES


def test_tune_loop_is_deterministic():
    a = tuning.tune_loop("FAPID", "speed", n_sobol=8, n_refine=4)
    b = tuning.tune_loop("FAPID", "speed", n_sobol=8, n_refine=4)
    assert a.spec == b.spec and a.cost == b.cost and a.baseline_cost == b.baseline_cost
    assert a.evaluations == 12 and a.spec.type == "FAPID"
    assert (a.spec.kp, a.spec.ki, a.spec.kd) == (100.0, 20.0, 0.0)  # K0 is the PID baseline
    assert math.isfinite(a.cost)
    # a different seed explores other points
    c = tuning.tune_loop("FAPID", "speed", n_sobol=8, n_refine=4, seed=tuning.SEED + 7)
    assert c.spec != a.spec


def test_uncertified_fapid_box_is_rejected_before_simulation():
    sc = load_scenario(tuning.TUNING_CASES["heading"])
    shipped = sc.controllers["FAPID"].heading
    assert tuning.certified("heading", shipped, sc)
    # the same scheduler, but Ki may reach 500: that vertex is unstable (see test_cli: --set ...ki=500)
    unstable = shipped.model_copy(update={"dki": 480.0})
    assert unstable.reachable_box().ki[1] == pytest.approx(500.0)
    assert not tuning.certified("heading", unstable, sc)
    values = tuning.evaluate("FAPID", "heading", [shipped, unstable], sc)
    assert math.isfinite(values[0]) and values[1] == math.inf
    # a PID-type point box is certified by the same test: the paper's gains pass, ki = 500 fails
    assert not tuning.certified("heading", LoopSpec(type="FAPID", kp=100.0, ki=500.0, kd=100.0), sc)
    assert tuning.certified("heading", LoopSpec(type="FAPID", kp=100.0, ki=20.0, kd=100.0), sc)
    # FLC candidates have no certificate to pass
    assert tuning.certified("heading", LoopSpec(type="FLC", ku=100.0), sc)


def _with_tau_u(result, tau_u):
    signals = result.signals.copy()
    signals[:, SIGNAL_NAMES.index("tau_u")] = tau_u
    return replace(result, signals=signals)


def test_objective_grows_with_actuator_chatter():
    sc = load_scenario("paper/speed")
    r = auvtrack.simulate(sc, "PID")
    e = r["u_ref"] - r["u"]
    rmse = math.sqrt(float(np.mean(e**2)))
    tau = r["tau_u"]
    chatter = np.where(np.arange(len(tau)) % 2 == 0, 1.0, -1.0)
    costs = []
    for amp in (0.0, 10.0, 50.0):
        u = tau + amp * chatter
        cost = tuning.objective(_with_tau_u(r, u), sc, "speed")
        slew = np.sum(np.abs(np.diff(u))) / (r.time[-1] - r.time[0]) / sc.actuators.tau_u_max
        assert cost == pytest.approx(rmse * (1.0 + slew), rel=1e-12)
        costs.append(cost)
    assert costs[0] < costs[1] < costs[2]
    # a full-scale swing per second doubles the cost (module doc)
    ramp = np.linspace(0.0, sc.actuators.tau_u_max * (r.time[-1] - r.time[0]), len(tau))
    assert tuning.objective(_with_tau_u(r, ramp), sc, "speed") == pytest.approx(2.0 * rmse, rel=1e-12)


def test_objective_of_a_diverged_run_is_infinite():
    sc = load_scenario("paper/speed")
    r = auvtrack.simulate(sc, "PID")
    bad = replace(r, summary={**r.summary, "diverged": True})
    assert tuning.objective(bad, sc, "speed") == math.inf


def test_candidate_spec_maps_the_unit_cube():
    base = load_scenario("paper/speed").controllers["PID"].speed
    dims = tuning.search_space("FAPID", "speed", base)
    assert [d.name for d in dims] == ["ke", "kec", "frac_kp", "frac_ki", "frac_kd"]
    lo = tuning.candidate_spec("FAPID", "speed", base, dims, np.zeros(5))
    hi = tuning.candidate_spec("FAPID", "speed", base, dims, np.ones(5))
    assert lo.ke == pytest.approx(0.1) and hi.ke == pytest.approx(100.0)  # log-uniform over 0.1/e .. 100/e, e = 1
    assert (lo.dkp, hi.dkp) == (0.0, pytest.approx(400.0))  # 0 .. 4 K0
    assert hi.dkd == pytest.approx(400.0)  # Kd0 = 0: the Kd increment is scaled by Kp0
    assert hi.gain_bounds.kp == (10.0, math.inf)  # projected to >= 0.1 K0
    mid = tuning.Dim("k", 1.0, 100.0).value(0.5)
    assert mid == pytest.approx(10.0)


def test_shipped_tuned_values_are_what_the_procedure_produces():
    """Rerunning the tuning with the default budget gives the shipped library, to the printed digit."""
    results = tuning.tune_all()
    text = resources.files("auvtrack.scenarios").joinpath("paper", "controllers.toml").read_text()
    shipped_section = tuning.TUNED_MARKER + text.split(tuning.TUNED_MARKER, 1)[1]
    assert tuning.tuned_section(results) == shipped_section
    # and the parsed values agree family by family (guards against a formatting-only match)
    shipped = tomllib.loads(text)["controllers"]
    for r in results:
        ref = shipped[r.family][r.loop]
        for name in ("ke", "kec", "ku", "dkp", "dki", "dkd"):
            if name in ref:
                assert float(f"{getattr(r.spec, name):.6g}") == ref[name], (r.family, r.loop, name)
        assert r.evaluations == tuning.N_SOBOL + tuning.N_REFINE
