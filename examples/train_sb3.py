"""Train a small PPO policy for the heading and depth loops of ``paper/comprehensive`` with stable-baselines3.

Not run in CI. Needs stable-baselines3 and PyTorch; install torch's CPU build first, or pip brings a CUDA one::

    python -m pip install torch --index-url https://download.pytorch.org/whl/cpu
    python -m pip install -e ".[sb3]"
    python examples/train_sb3.py --timesteps 200000 --out heading_depth_ppo.zip

The policy replaces the scenario's heading and depth controllers (its actions are the yaw moment and the pitch
reference, normalised to [-1, 1]); the speed and pitch loops keep the scenario's PID, and the vehicle, actuators,
references and pursuit guidance are the scenario's (see ``auvtrack.gym``). Episodes are cut to ``--episode-steps``
samples (20 s by default) so that PPO sees many starts; each start is a seeded perturbation of the scenario's.
PPO collects from ``--envs`` vehicles of the native vector env (one compiled call per step) through
:func:`auvtrack.gym.sb3.make_sb3_env`, which also sets torch to one thread. At the end the script compares the
trained policy's mean return with that of zero commands over the same five held-out seeded starts.
"""

from __future__ import annotations

import argparse

import numpy as np

from auvtrack.gym import make
from auvtrack.gym.sb3 import make_sb3_env


def evaluate(policy, episodes: int, episode_steps: int, seed: int) -> float:
    """Mean return of ``policy(obs) -> action`` over seeded episodes of the task.

    Parameters
    ----------
    policy : callable
        Maps an observation (13,) to an action (2,).
    episodes : int
        Number of episodes (seeds ``seed``, ``seed + 1``, ...).
    episode_steps : int
        Samples per episode.
    seed : int
        First seed.
    """
    env = make("paper/comprehensive", max_steps=episode_steps)
    total = 0.0
    for e in range(episodes):
        obs, _ = env.reset(seed=seed + e)
        done = False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(policy(obs))
            total += reward
            done = terminated or truncated
    return total / episodes


def main() -> None:
    """Train, save, and compare with a zero policy (the actuators at their trim commands)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=200_000, help="PPO training steps")
    ap.add_argument("--envs", type=int, default=8, help="environments PPO collects from")
    ap.add_argument("--episode-steps", type=int, default=2000, help="samples per episode (10 ms each)")
    ap.add_argument("--out", default="heading_depth_ppo.zip", help="where to save the policy")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    venv = VecMonitor(make_sb3_env("paper/comprehensive", args.envs, seed=args.seed, max_steps=args.episode_steps))
    model = PPO("MlpPolicy", venv, n_steps=1024, batch_size=256, gamma=0.995, seed=args.seed, verbose=1)
    model.learn(total_timesteps=args.timesteps)
    model.save(args.out)
    print(f"saved {args.out}")

    trained = evaluate(lambda o: model.predict(o, deterministic=True)[0], 5, args.episode_steps, 1000)
    zero = evaluate(lambda o: np.zeros(2, dtype=np.float32), 5, args.episode_steps, 1000)
    print(f"mean return over 5 held-out starts: trained {trained:.1f}, zero commands {zero:.1f}")


if __name__ == "__main__":
    main()
