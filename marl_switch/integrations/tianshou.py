"""Tianshou (2.x): the env as Tianshou's ``PettingZooEnv``, and one DQN per agent.

Tianshou reads PettingZoo's AEC API (``PettingZooEnv(parallel_to_aec(env))``, which is
what ``sawyer_switch_v0.env()`` is) and needs every agent to have the same observation and
action space: keep the default ternary switcher, or ``cycle`` with more than two cameras
(``switcher_actions="binary"`` is refused here with a clear error, Tianshou itself only
asserts). Its stock ``Net`` wants an array
shape and fails on the Dict observation, so ``SawyerQNet`` puts
``marl_switch.integrations.encoder.DictObservationEncoder`` in front of a Q-value head.
``multi_agent_dqn`` builds one DQN per agent under ``MultiAgentOffPolicyAlgorithm``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import torch
from tianshou.algorithm.algorithm_base import OffPolicyAlgorithm
from tianshou.algorithm.modelfree.dqn import DQN, DiscreteQLearningPolicy
from tianshou.algorithm.multiagent.marl import MultiAgentOffPolicyAlgorithm
from tianshou.algorithm.optim import AdamOptimizerFactory
from tianshou.env.pettingzoo_env import PettingZooEnv
from torch import nn

from marl_switch.envs import sawyer_switch_v0
from marl_switch.integrations.encoder import DictObservationEncoder


def make_env(**overrides: Any) -> PettingZooEnv:
    """The env (AEC API) wrapped for Tianshou; ``overrides`` are SawyerSwitchConfig fields."""
    if overrides.get("obs_layout", "dict") != "dict":
        raise ValueError(f"SawyerQNet reads obs_layout='dict'; got obs_layout={overrides['obs_layout']!r}")
    env = sawyer_switch_v0.env(**overrides)
    sizes = {agent: int(env.action_space(agent).n) for agent in env.possible_agents}
    if len(set(sizes.values())) > 1:
        env.close()
        raise ValueError(
            "Tianshou needs identical action spaces for all agents: keep switcher_actions='ternary' (two cameras) "
            "or use 'cycle' (any number), every agent Discrete(3); got switcher_actions="
            f"{overrides.get('switcher_actions', 'ternary')!r} with action space sizes {sizes}"
        )
    return PettingZooEnv(env)


class SawyerQNet(nn.Module):
    """Q-values of one agent from the Dict observation, in Tianshou's ``(obs, state, info)`` protocol."""

    def __init__(self, space: gym.spaces.Dict, actions: int, *, hidden: int = 128) -> None:
        super().__init__()
        self.encoder = DictObservationEncoder(space, hidden=hidden)
        self.head = nn.Linear(self.encoder.features, actions)

    def forward(self, obs: Any, state: Any = None, info: Any = None) -> tuple[torch.Tensor, Any]:
        return self.head(self.encoder(obs)), state


def multi_agent_dqn(
    env: PettingZooEnv,
    *,
    lr: float = 1e-3,
    gamma: float = 0.99,
    eps_training: float = 0.1,
    eps_inference: float = 0.0,
    target_update_freq: int = 100,
) -> MultiAgentOffPolicyAlgorithm:
    """One DQN (own ``SawyerQNet``, own optimiser) per agent of ``env``."""
    space = env.observation_space
    assert isinstance(space, gym.spaces.Dict) and isinstance(env.action_space, gym.spaces.Discrete)
    algorithms: list[OffPolicyAlgorithm] = []
    for _ in env.agents:
        policy = DiscreteQLearningPolicy(
            model=SawyerQNet(space, int(env.action_space.n)),
            action_space=env.action_space,
            eps_training=eps_training,
            eps_inference=eps_inference,
        )
        algorithms.append(
            DQN(policy=policy, optim=AdamOptimizerFactory(lr=lr), gamma=gamma, target_update_freq=target_update_freq)
        )
    return MultiAgentOffPolicyAlgorithm(algorithms=algorithms, env=env)
