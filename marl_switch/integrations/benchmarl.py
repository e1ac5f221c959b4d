"""BenchMARL: the Sawyer env as a BenchMARL task (a ``TaskClass`` over the TorchRL wrapper).

BenchMARL runs TorchRL envs; this task builds the TorchRL env of
``marl_switch.integrations.torchrl`` (groups ``joint`` and ``switcher``, numeric infos) and tells
BenchMARL which parts of the specs are observations and which are infos. Use it with
IPPO or MAPPO and BenchMARL's CNN model on the image.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from enum import Enum
from typing import Any

from benchmarl.environments.common import Task, TaskClass
from torchrl.data import Composite
from torchrl.envs import EnvBase

from marl_switch.integrations.torchrl import make_env

DEFAULT_CONFIG: dict[str, Any] = {"max_cycles": 50, "info_format": "numeric"}
"""What a task config holds unless told; the switcher then gets one action per camera (``make_env``:
the paper's binary switcher for two cameras, ``direct`` for any other number)."""


class SawyerSwitchTaskClass(TaskClass):  # type: ignore[misc]
    """One configured Sawyer task; ``self.config`` holds SawyerSwitchConfig overrides."""

    def get_env_fun(
        self, num_envs: int, continuous_actions: bool, seed: int | None, device: Any
    ) -> Callable[[], EnvBase]:
        if continuous_actions:
            raise ValueError("the Sawyer switching task has discrete actions only; use continuous_actions=False")
        overrides = {**DEFAULT_CONFIG, **copy.deepcopy(dict(self.config))}
        return lambda: make_env(seed=seed, device=device, **overrides)

    def supports_continuous_actions(self) -> bool:
        return False

    def supports_discrete_actions(self) -> bool:
        return True

    def has_render(self, env: EnvBase) -> bool:
        return False

    def max_steps(self, env: EnvBase) -> int:
        return int(self.config.get("max_cycles", DEFAULT_CONFIG["max_cycles"]))

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return dict(env.group_map)

    def observation_spec(self, env: EnvBase) -> Composite:
        spec = env.full_observation_spec.clone()
        for group in self.group_map(env):
            del spec[group, "info"]
        return spec

    def info_spec(self, env: EnvBase) -> Composite:
        spec = env.full_observation_spec.clone()
        for group in self.group_map(env):
            del spec[group, "observation"]
        return spec

    def state_spec(self, env: EnvBase) -> Composite | None:
        return None

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        return None

    @staticmethod
    def env_name() -> str:
        return "marl_switch"


class SawyerSwitchTask(Task, Enum):  # type: ignore[misc]
    """BenchMARL task enum: ``SawyerSwitchTask.SWITCH.get_task(config={...})``."""

    SWITCH = None

    @staticmethod
    def associated_class() -> type[TaskClass]:
        return SawyerSwitchTaskClass
