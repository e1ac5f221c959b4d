"""A training config small enough to run in a second."""

from __future__ import annotations

import dataclasses
from typing import Any

from marl_switch.agents.config import LearnerConfig, NetworkConfig
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.sim.world import SimConfig
from marl_switch.train.config import TrainConfig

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
