"""Stable-Baselines3 PPO on the whole robot as one Gymnasium env (no SuperSuit needed).

One centralised controller: ``MultiInputPolicy`` (SB3's CNN on the image beside the joints
and camera) picks every joint's increment and the camera as one ``MultiDiscrete`` action,
and learns from r_ext. Gymnasium's vector env steps the envs in worker processes.

    python examples/sb3_system_ppo.py --steps 20000 --envs 2
"""

from __future__ import annotations

import argparse
from typing import Any

import gymnasium
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv

import marl_switch


def train(steps: int, envs: int = 2, *, subprocess: bool = True, seed: int = 0, **overrides: Any) -> PPO:
    """PPO for ``steps`` env steps over ``envs`` copies of the system env; ``overrides`` are env config fields."""
    vector = make_vec_env(
        marl_switch.SYSTEM_ENV_ID,
        n_envs=envs,
        seed=seed,
        env_kwargs=overrides,
        vec_env_cls=SubprocVecEnv if subprocess else None,
    )
    rollout = max(16, min(512, steps // envs))
    model = PPO("MultiInputPolicy", vector, n_steps=rollout, batch_size=min(64, rollout * envs), seed=seed, verbose=0)
    model.learn(total_timesteps=steps)
    vector.close()
    return model


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=20000, help="env steps to train for")
    parser.add_argument("--envs", type=int, default=2, help="env copies, each in a worker process")
    args = parser.parse_args()
    model = train(args.steps, args.envs, max_cycles=50)
    env = gymnasium.make(marl_switch.SYSTEM_ENV_ID, max_cycles=50)
    observation, _ = env.reset(seed=123)
    total, done = 0.0, False
    while not done:
        action, _ = model.predict(observation, deterministic=True)
        observation, reward, terminated, truncated, _ = env.step(action)
        total += float(reward)
        done = terminated or truncated
    print(f"trained {model.num_timesteps} steps; one greedy episode's reward {total:+.3f} m")


if __name__ == "__main__":
    main()
