"""The environments of marl-switch: the PettingZoo env, and the whole robot as one Gymnasium env."""

from marl_switch.envs import sawyer_switch_system_v0, sawyer_switch_v0
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.errors import EpisodeStateError, InvalidActionError, MissingActionError, UnknownAgentError
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv

__all__ = [
    "EpisodeStateError",
    "InvalidActionError",
    "MissingActionError",
    "SawyerSwitchConfig",
    "SawyerSwitchEnv",
    "UnknownAgentError",
    "sawyer_switch_system_v0",
    "sawyer_switch_v0",
]
