"""Stable-Baselines3 on the Sawyer env through SuperSuit: one shared policy for all agents.

The vector env and the training call are ``marl_switch.integrations.sb3`` (see its notes
on seeding, channels-first images and ``normalize_images``); this script trains and then
rolls out the greedy policy.

    python examples/sb3_supersuit.py --algo ppo --steps 2048 --envs 2 --cpus 2
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from marl_switch.integrations.sb3 import make_vec_env, train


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
