"""DFFL (paper Section 5.6) imposes its designed error dynamics on the nominal model.

What "exactly" means here: the kernel computes the DFFL input at each sample t_k from the state at t_k and holds it
(zero-order hold) over [t_k, t_k + Ts), while the model is integrated by RK4. The linearising input is therefore
exact only at the sample instants, and the closed loop matches the continuous design

* surge:       e' + 1.5 e = 0            ->  e(t) = e0 exp(-1.5 t)
* pitch, yaw:  e'' + 4 e' + 4 e = 0      ->  e(t) = e0 (1 + 2 t) exp(-2 t)   (critically damped, e'(0) = 0)

to O(Ts). The tests show the maximum deviation from the closed form over the run halves when Ts halves
(0.05 -> 0.025 -> 0.0125 s, ratio within [1.8, 2.2]), which is what a first-order hold error does and what a
modelling error (a wrong or missing term in the linearisation) would not do, and bound it at Ts = 0.0125 s by
0.5 % of the initial error. Nothing saturates: the commands stay far inside the paper's actuator limits, which the
tests check, so the limits play no part.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import auvtrack
from auvtrack.scenarios.loader import load_scenario

SAMPLE_TIMES = (0.05, 0.025, 0.0125)
BOUND = 0.005  # max |e - e_closed_form| / e0 at the smallest sample time

CASES = {
    # loop: (reference overrides, error signal, e0, closed form)
    "speed": (
        {"reference.speed": {"kind": "constant", "value": 0.5}},
        "e_speed",
        0.5,
        lambda t, e0: e0 * np.exp(-1.5 * t),
    ),
    "pitch": (
        {
            "reference.speed": {"kind": "constant", "value": 0.0},
            "reference.pitch_deg": {"kind": "constant", "value": 10.0},
        },
        "e_pitch",
        np.radians(10.0),
        lambda t, e0: e0 * (1.0 + 2.0 * t) * np.exp(-2.0 * t),
    ),
    "heading": (
        {
            "reference.speed": {"kind": "constant", "value": 0.0},
            "reference.heading_deg": {"kind": "constant", "value": 30.0},
        },
        "e_heading",
        np.radians(30.0),
        lambda t, e0: e0 * (1.0 + 2.0 * t) * np.exp(-2.0 * t),
    ),
}


def _run(loop: str, ts: float):
    refs, _, _, _ = CASES[loop]
    sc = load_scenario(
        "paper/speed",
        {
            "compare": ["DFFL"],
            "loops": [loop],
            "compared_loops": [loop],
            "simulation.duration": 6.0,
            "simulation.sample_time": ts,
            "guidance.mode": "none",
            "initial.u": 0.0,
            # ideal actuators: the closed forms are the law's own error dynamics, without servo lags
            "actuators": {},
            **refs,
        },
    )
    return sc, auvtrack.simulate(sc, "DFFL")


@pytest.mark.parametrize("loop", list(CASES))
def test_designed_error_dynamics_to_first_order_in_the_sample_time(loop):
    _, signal, e0, closed_form = CASES[loop]
    deviations = []
    for ts in SAMPLE_TIMES:
        sc, r = _run(loop, ts)
        assert not r.diverged
        e = r[signal]
        assert e[0] == pytest.approx(e0, rel=1e-12)
        # no saturation: every command well inside its limit
        assert np.max(np.abs(r["tau_u"])) < 0.5 * sc.actuators.tau_u_max
        assert np.max(np.abs(r["tau_q"])) < 0.5 * sc.actuators.pitch_moment_limit(0.0)
        assert np.max(np.abs(r["tau_r"])) < 0.5 * sc.actuators.tau_r_max
        deviations.append(float(np.max(np.abs(e - closed_form(r.time, e0)))))
    ratios = [a / b for a, b in itertools.pairwise(deviations)]
    assert all(1.8 <= q <= 2.2 for q in ratios), (deviations, ratios)
    assert deviations[-1] < BOUND * e0, deviations


def test_other_channels_stay_at_rest():
    """Each case excites only its own channel, so the closed form is the whole story."""
    _, r = _run("pitch", 0.05)
    for name in ("u", "v", "w", "r", "psi", "y", "z"):
        assert np.max(np.abs(r[name])) < 1e-9, name
    _, r = _run("heading", 0.05)
    for name in ("u", "v", "w", "q", "theta", "x", "y", "z"):
        assert np.max(np.abs(r[name])) < 1e-9, name


def test_dffl_uses_the_nominal_model_not_the_drifted_plant():
    """With added mass x1.2 the plant's m11 differs from the model's: the surge error then decays at
    1.5 * m11_nominal / m11_plant (the model's damping is cancelled exactly, the inertia is not), not at 1.5."""
    _, signal, e0, closed_form = CASES["speed"]
    sc, _ = _run("speed", 0.0125)
    drifted = auvtrack.simulate(sc, "DFFL", overrides={"vehicle.added_mass_scale": 1.2})
    vehicle = load_scenario("paper/speed", {"vehicle.added_mass_scale": 1.2}).vehicle
    rho = vehicle.nominal().inertia()["m11"] / vehicle.build().inertia()["m11"]
    assert rho < 0.99
    t, e = drifted.time, drifted[signal]
    dev_mismatch = np.max(np.abs(e - e0 * np.exp(-1.5 * rho * t)))
    dev_design = np.max(np.abs(e - closed_form(t, e0)))
    assert dev_mismatch < BOUND * e0
    assert dev_design > 3 * dev_mismatch
