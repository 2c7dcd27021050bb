"""The compiled FAPID and FLC laws against the Python fuzzy engine, computed independently of the kernel."""

import numpy as np
import pytest

from auvtrack.control.bank import default_bank
from auvtrack.control.laws import CS, N_CS, loop_command, loop_update
from auvtrack.control.spec import Autopilot, FAPIDSpec, FLCSpec, GainBounds
from auvtrack.fuzzy import standard_flc, table1
from auvtrack.model import ActuatorConfig

TS = 0.05
TF = 0.1


def _errors(n=200, seed=3):
    rng = np.random.default_rng(seed)
    return np.cumsum(rng.normal(0, 0.05, n)) + 0.8 * np.sin(np.arange(n) * 0.07)


def _filtered_rate(e):
    """The front end's error rate, written out from its definition: backward-Euler s/(Tf s + 1)."""
    ec = np.zeros_like(e)
    for k in range(1, len(e)):
        ec[k] = TF / (TF + TS) * ec[k - 1] + (e[k] - e[k - 1]) / (TF + TS)
    return ec


def _drive(spec, loop, e):
    """Run the compiled law of ``loop`` (kernel row order) on the error sequence ``e`` (measurement 0).

    Returns the commands (n,) and the scheduled gains (n, 3) of every sample.
    """
    bank, edges = default_bank()
    cp = Autopilot(**{loop: spec}).pack(ActuatorConfig(), edges)[("speed", "depth", "pitch", "heading").index(loop)]
    cs = np.zeros(N_CS)
    u, gains = np.empty(len(e)), np.empty((len(e), 3))
    for k in range(len(e)):
        u[k] = loop_command(cp, cs, bank, e[k], 0.0, TS)
        loop_update(cp, cs, u[k], TS)
        gains[k] = cs[CS.kp], cs[CS.ki], cs[CS.kd]
    return u, gains


@pytest.mark.parametrize("path", ["exact", "table"])
def test_fapid_gains_follow_table1_and_stay_in_the_box(path):
    spec = FAPIDSpec(
        kp=100, ki=20, kd=0, ke=2.0, kec=1.5, dkp=80, dki=30, dkd=40, fuzzy_path=path,
        derivative_filter=TF, gain_bounds=GainBounds(kp=(30.0, 150.0), ki=(5.0, 45.0), kd=(0.0, 30.0)),
    )  # fmt: skip
    dkp, dki, dkd = table1()
    e = _errors()
    ec = _filtered_rate(e)
    box = spec.reachable_box()
    _, gains = _drive(spec, "speed", e)
    for k in range(len(e)):
        kw = {"use_table": path == "table"}
        want = (
            np.clip(100 + 80 / 3 * dkp.evaluate(2.0 * e[k], 1.5 * ec[k], **kw), *box.kp),
            np.clip(20 + 30 / 3 * dki.evaluate(2.0 * e[k], 1.5 * ec[k], **kw), *box.ki),
            np.clip(0 + 40 / 3 * dkd.evaluate(2.0 * e[k], 1.5 * ec[k], **kw), *box.kd),
        )
        np.testing.assert_allclose(gains[k], want, rtol=0, atol=1e-9)
        assert box.kp[0] <= gains[k, 0] <= box.kp[1] and box.kd[0] <= gains[k, 2] <= box.kd[1]


def test_flc_command_is_the_scaled_mamdani_output():
    spec = FLCSpec(ke=1.2, kec=0.7, ku=800.0, flc_mode="absolute", derivative_filter=TF)
    flc = standard_flc()
    e = 0.5 * _errors(seed=5)
    ec = _filtered_rate(e)
    lo, hi = flc.output_range
    commands, _ = _drive(spec, "heading", e)
    for k, u in enumerate(commands):
        want = np.clip(
            800.0 / max(abs(lo), abs(hi)) * flc.evaluate(1.2 * e[k], 0.7 * ec[k], use_table=True), -1000, 1000
        )
        assert u == pytest.approx(float(want), abs=1e-9)


def test_incremental_flc_integrates_its_output():
    spec = FLCSpec(ke=1.0, kec=1.0, ku=300.0, flc_mode="incremental", derivative_filter=TF)
    flc = standard_flc()
    e = 0.3 * _errors(seed=9)
    ec = _filtered_rate(e)
    u_prev = 0.0
    commands, _ = _drive(spec, "speed", e)
    for k, u in enumerate(commands):
        want = np.clip(u_prev + TS * 300.0 / 1.0 * flc.evaluate(e[k], ec[k], use_table=True), -700, 700)
        assert u == pytest.approx(float(want), abs=1e-9)
        u_prev = u


def test_table_and_exact_paths_agree_in_closed_loop():
    """The lookup table changes the closed-loop speed RMSE by far less than the controllers differ."""
    import auvtrack

    exact = auvtrack.simulate("paper/speed", "FAPID", overrides={"controllers.FAPID.speed.fuzzy_path": "exact"})
    table = auvtrack.simulate("paper/speed", "FAPID")
    pid = auvtrack.simulate("paper/speed", "PID")
    rms = {k: float(np.sqrt(np.mean(r["e_speed"] ** 2))) for k, r in (("e", exact), ("t", table), ("p", pid))}
    assert abs(rms["e"] - rms["t"]) < 0.05 * abs(rms["p"] - rms["e"])
