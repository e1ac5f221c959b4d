"""A training config small enough to run in a second, and one learning episode, recorded."""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from marl_switch.agents.config import LearnerConfig, NetworkConfig
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.system import SystemView
from marl_switch.sim.world import SimConfig
from marl_switch.train.config import TrainConfig
from marl_switch.train.episode import run_episode
from marl_switch.train.policy import LearnedPolicy
from marl_switch.train.trainer import build_env, build_policy

FAST = TrainConfig(
    episodes=4,
    seed=3,
    tensorboard=False,
    checkpoint_every=2,
    env=SawyerSwitchConfig(image_size=(24, 24), max_cycles=12, sim=SimConfig(control="kinematic")),
    network=NetworkConfig(conv_channels=(4, 4), kernel_sizes=(3, 3), head_hidden=(16, 8)),
    learner=LearnerConfig(batch_size=8, buffer_capacity=64),
)


def fast(**changes: Any) -> TrainConfig:
    return dataclasses.replace(FAST, **changes)


@dataclasses.dataclass
class Recorded:
    """What one learning episode showed: the first agent's info at the reset and after each step,
    and each step's reward as the buffer keeps it (float32)."""

    infos: list[dict[str, Any]]
    rewards: list[np.float32]


def one_learning_episode(
    config: TrainConfig, monkeypatch: pytest.MonkeyPatch, before_step: Callable[[LearnedPolicy], None] | None = None
) -> tuple[LearnedPolicy, Recorded]:
    """Build ``config``'s env and learned policy, record what its env gives while one learning
    episode of random actions runs (env seed 2), and return both; ``before_step`` looks at the
    policy before each step."""
    env = build_env(config)
    policy = build_policy(config, SystemView(env), np.random.default_rng(0))
    assert isinstance(policy, LearnedPolicy)
    agent = env.possible_agents[0]
    recorded = Recorded([], [])
    real_reset, real_step = env.reset, env.step

    def recording_reset(**kwargs: Any) -> Any:
        observations, infos = real_reset(**kwargs)
        recorded.infos.append(copy.deepcopy(infos[agent]))
        return observations, infos

    def recording_step(actions: Any) -> Any:
        if before_step is not None:
            before_step(policy)
        result = real_step(actions)
        recorded.infos.append(copy.deepcopy(result[4][agent]))
        recorded.rewards.append(np.float32(result[1][agent]))
        return result

    monkeypatch.setattr(env, "reset", recording_reset)
    monkeypatch.setattr(env, "step", recording_step)
    run_episode(SystemView(env), policy, episode=0, env_seed=2, epsilon=1.0, learn=True, total_steps=0)
    env.close()
    return policy, recorded
