"""Tianshou: one DQN per agent on the Sawyer env, for one epoch.

``PettingZooEnv`` over the AEC env in a ``DummyVectorEnv`` (or ``SubprocVectorEnv``), a
``SawyerQNet`` (CNN on the image, plus joints, camera and agent id) per agent, and
``MultiAgentOffPolicyAlgorithm`` over the eight DQNs. Every agent needs the same action
space: the default ternary switcher.

    python examples/tianshou_dqn.py --steps 2000 --envs 2
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
import torch
from tianshou.algorithm.multiagent.marl import MultiAgentOffPolicyAlgorithm
from tianshou.data import Collector, CollectStats, InfoStats, VectorReplayBuffer
from tianshou.env import DummyVectorEnv, SubprocVectorEnv
from tianshou.trainer import OffPolicyTrainerParams

from marl_switch.integrations.tianshou import make_env, multi_agent_dqn


def train(
    steps: int,
    envs: int = 2,
    *,
    subprocess: bool = False,
    seed: int = 0,
    batch_size: int = 32,
    updates_per_step: float = 0.25,
    **overrides: Any,
) -> tuple[InfoStats, MultiAgentOffPolicyAlgorithm]:
    """One epoch of ``steps`` agent-steps (Tianshou counts each agent's turn as a step)."""
    np.random.seed(seed)  # noqa: NPY002 (Tianshou's epsilon-greedy draws from numpy's global RNG)
    torch.manual_seed(seed)
    vector_class = SubprocVectorEnv if subprocess else DummyVectorEnv
    train_envs = vector_class([lambda: make_env(**overrides) for _ in range(envs)])
    test_envs = DummyVectorEnv([lambda: make_env(**overrides)])
    train_envs.seed(seed)
    test_envs.seed(seed + 1)
    algorithm = multi_agent_dqn(make_env(**overrides))
    buffer = VectorReplayBuffer(max(steps, 64) * 2, len(train_envs))
    train_collector = Collector[CollectStats](algorithm, train_envs, buffer, exploration_noise=True)
    test_collector = Collector[CollectStats](algorithm, test_envs)
    try:
        result = algorithm.run_training(
            OffPolicyTrainerParams(
                training_collector=train_collector,
                test_collector=test_collector,
                max_epochs=1,
                epoch_num_steps=steps,
                collection_step_num_env_steps=16,
                test_step_num_episodes=1,
                batch_size=batch_size,
                update_step_num_gradient_steps_per_sample=updates_per_step,
                multi_agent_return_reduction=lambda returns: returns[:, 0],  # every joint gets r_ext
                show_progress=False,
                verbose=False,
            )
        )
    finally:
        train_envs.close()
        test_envs.close()
    return result, algorithm


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=2000, help="agent-steps in the epoch")
    parser.add_argument("--envs", type=int, default=2)
    parser.add_argument("--subprocess", action="store_true", help="SubprocVectorEnv instead of DummyVectorEnv")
    args = parser.parse_args()
    result, _ = train(args.steps, args.envs, subprocess=args.subprocess, max_cycles=50)
    print(f"trained {result.train_step} agent-steps; test return {result.best_reward:+.3f} m")


if __name__ == "__main__":
    main()
