"""Stable-Baselines3 on the Sawyer env through SuperSuit: one shared policy for all agents.

SuperSuit turns the PettingZoo ParallelEnv into a vector env with one slot per agent
(``pettingzoo_env_to_vec_env_v1``) and stacks copies in worker processes
(``concat_vec_envs_v1``); PPO and DQN then train one ``MultiInputPolicy`` on the
default Dict observation. The one-hot ``agent_id`` in that observation is what lets the
shared policy act differently for each joint. SuperSuit's observation wrappers
(resize, dtype, normalise, frame stack) work on the ``obs_layout="image"`` layout.

    python examples/sb3_supersuit.py --algo ppo --steps 2048 --envs 2 --cpus 2
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
import supersuit as ss
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnv

from marl_switch.envs import sawyer_switch_v0


def make_vec_env(envs: int = 2, cpus: int = 2, **overrides: Any) -> VecEnv:
    """``envs`` copies of the env, each contributing one vector slot per agent."""
    env = sawyer_switch_v0.parallel_env(**overrides)  # every agent has Discrete(3): SuperSuit needs that
    vector = ss.pettingzoo_env_to_vec_env_v1(env)
    return ss.concat_vec_envs_v1(vector, envs, num_cpus=cpus, base_class="stable_baselines3")  # type: ignore[no-any-return]


def image_pipeline(size: int = 40, stack: int = 4, **overrides: Any) -> Any:
    """The image-only layout through SuperSuit's observation wrappers: (size, size, stack) floats in [0, 1]."""
    env = sawyer_switch_v0.parallel_env(obs_layout="image", **overrides)
    env = ss.resize_v1(env, size, size)
    env = ss.dtype_v0(env, np.float32)
    env = ss.normalize_obs_v0(env, env_min=0.0, env_max=1.0)
    return ss.frame_stack_v1(env, stack)


def train(algo: str, steps: int, vector: VecEnv, seed: int = 0) -> PPO | DQN:
    # Known limit: SuperSuit 3.11's ProcConcatVec has no seed(), which SB3 2.x calls when an
    # algorithm gets seed=...; seed torch / numpy / random directly instead.
    set_random_seed(seed)
    if algo == "ppo":
        model: PPO | DQN = PPO("MultiInputPolicy", vector, n_steps=64, batch_size=128, n_epochs=2, verbose=0)
    else:
        model = DQN("MultiInputPolicy", vector, buffer_size=5000, learning_starts=256, batch_size=32, verbose=0)
    return model.learn(total_timesteps=steps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", choices=("ppo", "dqn"), default="ppo")
    parser.add_argument("--steps", type=int, default=2048, help="agent-steps (each env step is one per agent)")
    parser.add_argument("--envs", type=int, default=2)
    parser.add_argument("--cpus", type=int, default=2)
    args = parser.parse_args()
    vector = make_vec_env(args.envs, args.cpus, max_cycles=50)
    model = train(args.algo, args.steps, vector)
    observations: Any = vector.reset()
    total = np.zeros(vector.num_envs)
    for _ in range(50):
        actions, _ = model.predict(observations, deterministic=True)
        observations, rewards, _, _ = vector.step(actions)
        total += rewards
    print(
        f"{args.algo}: trained {args.steps} agent-steps; greedy return per agent over 50 steps: {total.mean():+.3f} m"
    )
    vector.close()


if __name__ == "__main__":
    main()
