"""RLlib (new API stack): the env as a multi-agent env, and a CNN RLModule for its Dict observation.

Why a custom RLModule rather than the connector route: RLlib's default catalog builds a
CNN encoder only for a plain image Box, and not even for this env's image alone: it has
no default CNN for 80 x 80, and crashes on uint8 input even with ``conv_filters``
(``obs_layout="image", float_images=True`` with ``conv_filters``, or an 84 x 84 float
image, do work; see docs/integrations.md). Its ``FlattenObservations`` connector would
flatten the image into a vector, losing the spatial structure. The RLModule below runs
``DictObservationEncoder`` (a small CNN on ``image``, concatenated with joints, camera and
agent id) before the policy and value heads, so it reads the default observation as is.

Two modules, mapped by agent-name prefix: ``joint`` (shared by the seven joint agents,
told apart by their agent id) and ``switcher``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import torch
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.core.columns import Columns
from ray.rllib.core.rl_module.apis import ValueFunctionAPI
from ray.rllib.core.rl_module.multi_rl_module import MultiRLModuleSpec
from ray.rllib.core.rl_module.rl_module import RLModuleSpec
from ray.rllib.core.rl_module.torch import TorchRLModule
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.tune.registry import register_env
from torch import nn

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import with_per_camera_switcher
from marl_switch.integrations.encoder import DEFAULT_CHANNELS, DEFAULT_HIDDEN, DictObservationEncoder

ENV_NAME = "marl_switch_sawyer"
GROUPS = ("joint", "switcher")


def group_of(agent_id: str, *args: Any, **kwargs: Any) -> str:
    """Policy mapping by name prefix: ``joint_3`` -> ``joint``, ``switcher`` -> ``switcher``."""
    return agent_id.split("_")[0]


def make_env(env_config: dict[str, Any]) -> ParallelPettingZooEnv:
    """``env_config`` holds SawyerSwitchConfig overrides (RLlib passes it to every env runner)."""
    return ParallelPettingZooEnv(sawyer_switch_v0.parallel_env(**dict(env_config)))  # type: ignore[no-untyped-call]


def register() -> str:
    """Register the env with Ray Tune's registry under ``ENV_NAME``."""
    register_env(ENV_NAME, make_env)
    return ENV_NAME


class SawyerCNNModule(TorchRLModule, ValueFunctionAPI):  # type: ignore[misc]
    """CNN on the image, then MLP with the joints, camera and agent id: policy logits and value."""

    def setup(self) -> None:
        assert isinstance(self.observation_space, gym.spaces.Dict), "expects the env's dict observation layout"
        assert isinstance(self.action_space, gym.spaces.Discrete)
        model_config: dict[str, Any] = dict(self.model_config) if isinstance(self.model_config, dict) else {}
        self._encoder = DictObservationEncoder(
            self.observation_space,
            channels=model_config.get("conv_channels", DEFAULT_CHANNELS),
            hidden=int(model_config.get("hidden", DEFAULT_HIDDEN)),
        )
        self._logits = nn.Linear(self._encoder.features, int(self.action_space.n))
        self._value = nn.Linear(self._encoder.features, 1)

    def _embed(self, batch: dict[str, Any]) -> torch.Tensor:
        embedded: torch.Tensor = self._encoder(batch[Columns.OBS])
        return embedded

    def _forward(self, batch: dict[str, Any], **kwargs: Any) -> dict[str, Any]:
        return {Columns.ACTION_DIST_INPUTS: self._logits(self._embed(batch))}

    def _forward_train(self, batch: dict[str, Any], **kwargs: Any) -> dict[str, Any]:
        embeddings = self._embed(batch)
        return {Columns.ACTION_DIST_INPUTS: self._logits(embeddings), Columns.EMBEDDINGS: embeddings}

    def compute_values(self, batch: dict[str, Any], embeddings: Any = None) -> torch.Tensor:
        if embeddings is None:
            embeddings = self._embed(batch)
        values: torch.Tensor = self._value(embeddings).squeeze(-1)
        return values


def ppo_config(
    env_config: dict[str, Any] | None = None,
    *,
    env_runners: int = 2,
    batch_size: int = 400,
    model: dict[str, Any] | None = None,
) -> PPOConfig:
    """Multi-agent PPO: modules ``joint`` and ``switcher``; the switcher has one action per camera
    unless ``env_config`` says otherwise (the paper's binary switcher for two cameras, ``direct``
    for any other number)."""
    env_config = with_per_camera_switcher(env_config or {})
    probe = sawyer_switch_v0.parallel_env(**env_config)
    spaces = {group: (probe.observation_space(name), probe.action_space(name)) for group, name in
              (("joint", "joint_0"), ("switcher", "switcher"))}  # fmt: skip
    probe.close()
    specs = {
        group: RLModuleSpec(
            module_class=SawyerCNNModule,
            observation_space=observation_space,
            action_space=action_space,
            model_config=dict(model or {}),
        )
        for group, (observation_space, action_space) in spaces.items()
    }
    return (
        PPOConfig()  # type: ignore[no-untyped-call]
        .environment(register(), env_config=env_config)
        .multi_agent(policies=set(GROUPS), policy_mapping_fn=group_of)  # type: ignore[arg-type]
        .rl_module(rl_module_spec=MultiRLModuleSpec(rl_module_specs=specs))
        .env_runners(num_env_runners=env_runners, rollout_fragment_length="auto")
        .training(train_batch_size_per_learner=batch_size, minibatch_size=batch_size // 2, num_epochs=1, lr=3e-4)
    )
