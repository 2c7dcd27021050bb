"""Each campaign run draws its own noise seed (sensors, a Gauss-Markov current); every controller of a run shares it."""

from __future__ import annotations

import numpy as np

from auvtrack.campaign.chunks import run_chunk
from auvtrack.campaign.plan import build_plan, build_specs
from auvtrack.campaign.spec import NOISE_SEED, Campaign, run_noise_seed, sample_run


def _campaign(**kw) -> Campaign:
    base = {
        "name": "noise", "scenario": "remus100/lawnmower_noisy", "controllers": ["PIDfossen", "PID"], "runs": 4,
        "seed": 11, "chunk_size": 4, "overrides": {"simulation.duration": 30.0},
    }  # fmt: skip
    return Campaign(**{**base, **kw})


def test_every_run_has_its_own_noise_seed_drawn_from_the_campaign_seed():
    c = _campaign()
    seeds = [sample_run(c, i)[NOISE_SEED] for i in range(c.runs)]
    assert len(set(seeds)) == c.runs and all(0 <= s < 2**53 and s == int(s) for s in seeds)
    assert seeds == [run_noise_seed(11, i) for i in range(c.runs)]  # deterministic
    assert sample_run(_campaign(seed=12), 0)[NOISE_SEED] != seeds[0]


def test_the_runs_see_independent_noise_and_the_controllers_of_a_run_the_same():
    plan = build_plan(_campaign(), check_stability=False)
    specs = [build_specs(plan, sample_run(plan.campaign, i)) for i in range(2)]
    assert specs[0][0].sensors.seed == specs[0][1].sensors.seed  # both controllers of run 0
    assert specs[0][0].sensors.seed != specs[1][0].sensors.seed  # run 0 and run 1
    df = run_chunk(plan, 0)
    pid = df[df.controller == "PID"]["rms_cross_track"].to_numpy()
    assert len(set(np.round(pid, 12))) == len(pid)  # nothing else varies: the noise makes the runs differ
    again = run_chunk(build_plan(_campaign(), check_stability=False), 0)
    assert np.array_equal(df["rms_cross_track"].to_numpy(), again["rms_cross_track"].to_numpy())


def test_a_varied_sensor_seed_wins_and_an_integer_choice_stays_integer():
    c = _campaign(vary={"scenario": {"sensors.seed": {"dist": "choice", "values": [1, 2]}}})
    plan = build_plan(c, check_stability=False)
    for i in range(c.runs):
        params = sample_run(c, i)
        (spec, _) = build_specs(plan, params)
        assert spec.sensors.seed == [1, 2][int(params["scenario.sensors.seed"])]
