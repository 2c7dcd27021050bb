"""Gymnasium IDs of the shipped scenarios (gym.make, gym.make_vec, EnvSpec), the default controlled loops,
autoreset modes and the rgb_array frame."""

from __future__ import annotations

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.envs.registration import EnvSpec  # noqa: E402
from gymnasium.vector import AutoresetMode  # noqa: E402

from auvtrack.errors import ConfigError  # noqa: E402
from auvtrack.gym import ENV_IDS, AuvTrackEnv, AuvTrackVectorEnv, make  # noqa: E402
from auvtrack.scenarios import load_scenario, shipped_scenarios  # noqa: E402


def _camel(name: str) -> str:
    return "auvtrack/" + "".join(part.capitalize() for part in name.replace("/", "_").split("_")) + "-v0"


def test_every_shipped_scenario_without_sensors_is_registered_under_its_camel_case_id():
    expected = {_camel(n): n for n in shipped_scenarios() if not load_scenario(n).sensors.enabled}
    assert ENV_IDS == expected
    for env_id in ENV_IDS:
        assert env_id in gymnasium.registry


def test_gym_make_passes_keyword_arguments_and_applies_gymnasiums_checker():
    env = gymnasium.make("auvtrack/PaperComprehensive-v0", max_steps=5, seed=3)
    assert isinstance(env.unwrapped, AuvTrackEnv)
    assert env.unwrapped.setup.max_steps == 5
    ref = make("paper/comprehensive", max_steps=5, seed=3)
    assert np.array_equal(env.reset()[0], ref.reset()[0])
    with pytest.raises(ConfigError, match="max_steps"):
        gymnasium.make("auvtrack/PaperComprehensive-v0", max_steps=0)


def test_make_vec_builds_the_native_vector_env():
    vec = gymnasium.make_vec("auvtrack/PaperComprehensive-v0", num_envs=3, max_steps=5, seed=2)
    assert isinstance(vec, AuvTrackVectorEnv) and vec.num_envs == 3
    ref = make("paper/comprehensive", num_envs=3, max_steps=5, seed=2)
    assert np.array_equal(vec.reset()[0], ref.reset()[0])
    same = gymnasium.make_vec("auvtrack/PaperComprehensive-v0", num_envs=2, autoreset_mode="SameStep")
    assert same.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP


def test_env_spec_round_trips_through_json():
    spec = gymnasium.spec("auvtrack/PaperHorizontal-v0")
    back = EnvSpec.from_json(spec.to_json())
    assert back == spec
    env = gymnasium.make(back, max_steps=3)
    assert env.unwrapped.setup.scenario.name == load_scenario("paper/horizontal").name
    assert env.unwrapped.spec.to_json() == gymnasium.make(spec, max_steps=3).unwrapped.spec.to_json()


@pytest.mark.parametrize(
    ("scenario", "loops"),
    [("paper/comprehensive", ("heading", "depth")), ("paper/horizontal", ("heading",)), ("paper/speed", ("speed",))],
)
def test_default_controlled_follows_the_scenarios_active_loops(scenario, loops):
    env = make(scenario, max_steps=3)
    assert env.setup.controlled == loops
    assert env.action_space.shape == (len(loops),)


def test_autoreset_modes_refused_with_the_field_named():
    with pytest.raises(ConfigError, match=r"autoreset_mode.*Disabled"):
        make("paper/comprehensive", num_envs=2, autoreset_mode=AutoresetMode.DISABLED)
    with pytest.raises(ConfigError, match=r"autoreset_mode.*sometimes"):
        make("paper/comprehensive", num_envs=2, autoreset_mode="sometimes")
    with pytest.raises(ConfigError, match=r"autoreset_mode.*num_envs"):
        make("paper/comprehensive", autoreset_mode="SameStep")


def test_same_step_autoreset_equals_a_plain_loop_over_single_envs():
    n, seed, steps = 4, 5, 6
    kw = {"max_steps": steps, "depth_bound": 0.6}  # some starts (z ~ N(0, 0.5 m)) terminate, others truncate
    vec = make("paper/comprehensive", num_envs=n, autoreset_mode="SameStep", **kw)
    singles = [make("paper/comprehensive", **kw) for _ in range(n)]
    obs = vec.reset(seed=seed)[0]
    s_obs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    assert np.array_equal(obs, np.array(s_obs))
    rng = np.random.default_rng(1)
    ends = {"terminated": 0, "truncated": 0}
    for _ in range(20):
        act = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        obs, rew, term, trunc, info = vec.step(act)
        for i, env in enumerate(singles):
            o, r, te, tr, _ = env.step(act[i])
            assert (r, te, tr) == (rew[i], term[i], trunc[i])
            if te or tr:
                ends["terminated" if te else "truncated"] += 1
                assert info["_final_obs"][i] and np.array_equal(info["final_obs"][i], o)
                o = env.reset()[0]  # the single env's next start: the same generator draw
            else:
                assert "final_obs" not in info or not info["_final_obs"][i]
            assert np.array_equal(obs[i], o)
    assert ends["terminated"] > 0 and ends["truncated"] > 0


def test_rgb_array_frame_shows_the_vehicle_moving():
    env = make("paper/comprehensive", max_steps=400, render_mode="rgb_array", seed=0)
    env.reset()
    first = env.render()
    assert first.shape == (400, 400, 3) and first.dtype == np.uint8
    for _ in range(300):
        env.step(np.zeros(2, dtype=np.float32))
    later = env.render()
    assert later.shape == first.shape
    assert np.count_nonzero(np.any(later != first, axis=2)) > 100  # the track grew, the vehicle moved
    assert make("paper/comprehensive", max_steps=3).render() is None
    with pytest.raises(ConfigError, match="render_mode"):
        make("paper/comprehensive", render_mode="human")
    with pytest.raises(ConfigError, match="render_mode"):
        make("paper/comprehensive", num_envs=2, render_mode="rgb_array")
