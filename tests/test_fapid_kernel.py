"""The compiled FAPID scheduler never leaves its reachable box, whatever the fuzzy output (property test)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from auvtrack.control.spec import LOOPS, FAPIDSpec, GainBounds, PIDSpec
from auvtrack.errors import ConfigError
from auvtrack.scenarios.loader import load_scenario, scenario_runs
from auvtrack.sim.runner import run_batch_specs

GAINS = ("kp", "ki", "kd")
# the PID baseline of each loop (paper) gives K0; the random part is everything else
K0 = {
    "speed": (100.0, 20.0, 0.0),
    "depth": (2.0, 0.1, 1.0),
    "pitch": (200.0, 1.0, 100.0),
    "heading": (100.0, 20.0, 100.0),
}


@pytest.fixture(scope="module")
def short_case():
    """All four loops active (paper/comprehensive), 20 s."""
    sc = load_scenario("paper/comprehensive", {"simulation.duration": 20.0})
    return sc, scenario_runs(sc, ["PID"])[0]


scaling = st.floats(0.01, 100.0)


@st.composite
def bounds(draw, k0: float, dk: float):
    """A projection interval that meets [K0 - dK, K0 + dK] (lo <= hi; either side may be infinite)."""
    a, b = k0 - dk, k0 + dk
    lo = draw(st.one_of(st.just(-math.inf), st.floats(a - abs(k0) - 1.0, b)))
    hi = draw(st.one_of(st.just(math.inf), st.floats(max(lo, a), b + abs(k0) + 1.0)))
    return (lo, hi)


@st.composite
def fapid_spec(draw, loop: str):
    kp, ki, kd = K0[loop]
    scale = max(kp, 1.0)
    dk = {g: draw(st.floats(0.0, 5.0 * scale)) for g in GAINS}
    gb = {g: draw(bounds(k, dk[g])) for g, k in zip(GAINS, (kp, ki, kd), strict=True)}
    return FAPIDSpec(
        kp=kp,
        ki=ki,
        kd=kd,
        ke=draw(scaling),
        kec=draw(scaling),
        dkp=dk["kp"],
        dki=dk["ki"],
        dkd=dk["kd"],
        gain_bounds=GainBounds(**gb) if draw(st.booleans()) else None,
        fuzzy_path=draw(st.sampled_from(["table", "exact"])),
    )


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(specs=st.fixed_dictionaries({loop: fapid_spec(loop) for loop in LOOPS}))
def test_scheduled_gains_never_leave_the_reachable_box(short_case, specs):
    sc, base = short_case
    run = replace(base, label="random", autopilot=base.autopilot.model_copy(update=specs))
    (r,) = run_batch_specs([run], sc.simulation)
    alive = np.isfinite(r.states).all(axis=1)  # a random gain set may diverge; the record after that is NaN
    assert alive[0]
    for loop, spec in specs.items():
        box = spec.reachable_box()
        for g in GAINS:
            lo, hi = getattr(box, g)
            assume(lo <= hi)
            k = r[f"{g}_{loop}"][alive]
            assert np.isfinite(k).all()
            assert np.all(k >= lo) and np.all(k <= hi), (loop, g, float(k.min()), float(k.max()), lo, hi)


def test_reachable_box_hand_values():
    spec = FAPIDSpec(kp=2.0, ki=0.1, kd=1.0, dkp=5.0, dki=0.05, dkd=0.5, gain_bounds={"kp": (0.2, 4.0)})
    box = spec.reachable_box()
    assert box.kp == (0.2, 4.0)  # K0 - dK = -3 is cut at 0.2; K0 + dK = 7 at 4
    assert box.ki == pytest.approx((0.05, 0.15))
    assert box.kd == (0.5, 1.5)
    pid = PIDSpec(kp=3.0, ki=2.0, kd=1.0)
    assert pid.reachable_box().kp == (3.0, 3.0)  # a fixed PID is a point


def test_projection_bound_is_reached_when_the_fuzzy_layer_pushes_past_it(short_case):
    """A tight projection bound is hit (the clamp is active), so the property above is not satisfied vacuously."""
    sc, base = short_case
    spec = FAPIDSpec(kp=100.0, ki=20.0, kd=0.0, ke=1.0, kec=2.0, dkp=200.0, gain_bounds={"kp": (50.0, 120.0)})
    # a cold start (zero thrust at 1.5 m/s) gives the speed loop a large error for the fuzzy layer to act on
    run = replace(base, autopilot=base.autopilot.model_copy(update={"speed": spec}), start="cold")
    (r,) = run_batch_specs([run], sc.simulation)
    kp = r["kp_speed"]
    assert kp.min() == 50.0 and kp.max() <= 120.0
    assert np.sum(kp == 50.0) >= 10  # held at the bound while the fuzzy layer asks for K0 - 200 * f < 50
    assert np.ptp(kp) > 20.0


def test_inverted_gain_bounds_are_rejected():
    with pytest.raises(ConfigError):
        GainBounds(kp=(5.0, 1.0))


def test_gain_bounds_disjoint_from_the_schedule_are_rejected():
    with pytest.raises(ConfigError):
        FAPIDSpec(kp=100.0, dkp=10.0, gain_bounds={"kp": (200.0, 300.0)})
