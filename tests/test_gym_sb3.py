"""auvtrack.gym.sb3: SB3's same-step resets, terminal_observation and TimeLimit.truncated (checked against single
envs, without SB3), a tiny PPO through the adapter, and torch's threads set whatever the import order."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from auvtrack.errors import ConfigError
from auvtrack.gym import make
from auvtrack.gym.sb3 import SB3Steps, make_sb3_env

KW = {"max_steps": 6, "depth_bound": 0.6}  # some seeded starts (z ~ N(0, 0.5 m)) terminate, the others truncate


def test_sb3_steps_equal_a_plain_loop_over_single_envs():
    n, seed = 4, 9
    steps = SB3Steps(make("paper/comprehensive", num_envs=n, autoreset_mode="SameStep", **KW))
    singles = [make("paper/comprehensive", **KW) for _ in range(n)]
    obs = steps.reset(seed=seed)
    assert np.array_equal(obs, np.array([env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]))
    rng = np.random.default_rng(2)
    seen = {True: 0, False: 0}  # TimeLimit.truncated values met
    for _ in range(20):
        act = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        obs, rewards, dones, infos = steps.step(act)
        assert rewards.dtype == np.float32 and dones.dtype == np.bool_ and len(infos) == n
        for i, env in enumerate(singles):
            o, r, te, tr, _ = env.step(act[i])
            assert rewards[i] == np.float32(r) and dones[i] == (te or tr)
            if te or tr:
                assert np.array_equal(infos[i]["terminal_observation"], o)
                assert infos[i]["TimeLimit.truncated"] == (tr and not te)
                seen[infos[i]["TimeLimit.truncated"]] += 1
                o = env.reset()[0]
            else:
                assert infos[i] == {}
            assert np.array_equal(obs[i], o)  # same-step: an ended env already shows its new episode
    assert seen[True] > 0 and seen[False] > 0


def test_sb3_steps_refuse_next_step_autoreset():
    with pytest.raises(ConfigError, match="autoreset_mode"):
        SB3Steps(make("paper/comprehensive", num_envs=2, max_steps=3))


def test_missing_sb3_says_how_to_install_it_without_cuda(monkeypatch):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    monkeypatch.setitem(sys.modules, "stable_baselines3.common.vec_env", None)
    with pytest.raises(ImportError, match=r"download\.pytorch\.org/whl/cpu"):
        make_sb3_env("paper/comprehensive", num_envs=2)


def test_tiny_ppo_trains_through_the_adapter():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    venv = VecMonitor(make_sb3_env("paper/comprehensive", num_envs=4, seed=0, max_steps=20))
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=2, seed=0, verbose=0)
    model.learn(total_timesteps=256)
    assert model.num_timesteps == 256
    lengths = [ep["l"] for ep in model.ep_info_buffer]
    # same-step resets: an episode is max_steps steps (next-step resets without the adapter would count 21)
    assert lengths and all(1 <= n <= 20 for n in lengths) and 20 in lengths
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (4, 2)


_ORDER = """
import torch
torch.set_num_threads(2)
from auvtrack.gym.sb3 import make_sb3_env
make_sb3_env("paper/comprehensive", num_envs=2, max_steps=3)
print(torch.get_num_threads())
"""


def test_torch_threads_set_when_torch_was_imported_first():
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    out = subprocess.run([sys.executable, "-c", _ORDER], capture_output=True, text=True, check=True, timeout=600)
    assert out.stdout.split() == ["1"]
