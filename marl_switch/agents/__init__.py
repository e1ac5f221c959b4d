"""The state switching DQN (Algorithm 1): networks, replay, intrinsic reward, learner."""

from marl_switch.agents.config import LearnerConfig, NetworkConfig
from marl_switch.agents.networks import HeadLayout, QNetwork
from marl_switch.agents.replay import ReplayBuffer, Transition
from marl_switch.agents.switching_dqn import SwitchingDQN, soft_update, td_target

__all__ = [
    "HeadLayout",
    "LearnerConfig",
    "NetworkConfig",
    "QNetwork",
    "ReplayBuffer",
    "SwitchingDQN",
    "Transition",
    "soft_update",
    "td_target",
]
