"""# Sawyer camera switching, the whole robot as one Gymnasium env

| Import      | `from marl_switch.envs import sawyer_switch_system_v0`                        |
|-------------|-------------------------------------------------------------------------------|
| Registered  | `gymnasium.make("marl_switch/SawyerSwitchSystem-v0")` after `import marl_switch` |
| Actions     | MultiDiscrete: [3] per joint (7), then the switcher's [3] ([2] when binary)   |
| Observation | what every agent of the PettingZoo env shares: image, joints, camera          |
| Reward      | r_ext = d_k - d_(k+1), the joints' shared reward (m)                          |

In the fixed camera modes (`head`, `hand`, `both`) there is no switcher entry; the
observation has no agent id.

The same simulation as the PettingZoo env, under a single-agent face for single-agent
libraries (Stable-Baselines3 without SuperSuit's agent slots, CleanRL's scripts, Gymnasium's
vector envs, a centralised-controller baseline). It is not a second env: it drives a
``SawyerSwitchEnv`` through ``SystemView``, one system action per step, so config, reset
options, seeding, render modes, ``save_state`` / ``restore_state`` and infos are the parallel
env's, and the same seed and actions give the same trajectory (tested).

The system's info is the one every agent shares, except ``action``: the system action (an
int64 array, one entry per agent in ``agents`` order; -1 each after reset).

The config must have ``agent_id=False`` (the default here): with one agent, an agent id
says nothing.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.errors import InvalidActionError
from marl_switch.envs.observations import Observation
from marl_switch.envs.saved_state import EnvState
from marl_switch.envs.sawyer_switch import NOT_YET, SawyerSwitchEnv
from marl_switch.envs.system import SYSTEM_AGENT, SystemView


class SawyerSwitchSystemEnv(gymnasium.Env[Observation, NDArray[np.int64]]):
    """The Sawyer camera-switching task as one ``gymnasium.Env`` (see the module docs)."""

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(self, config: SawyerSwitchConfig | None = None, render_mode: str | None = None) -> None:
        config = config if config is not None else SawyerSwitchConfig(agent_id=False)
        if not isinstance(config, SawyerSwitchConfig):
            raise TypeError(f"config must be a SawyerSwitchConfig, got {type(config).__name__}")
        if config.agent_id:
            raise ValueError(
                "the system env has one agent, so its observation carries no agent id: build it with "
                "agent_id=False (its default), got agent_id=True"
            )
        self._env = SawyerSwitchEnv(config, render_mode=render_mode)
        self._system = SystemView(self._env)
        self.config = config
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": self._env.metadata["render_fps"]}
        self.agents: tuple[str, ...] = self._system.agents
        """The PettingZoo agent each entry of the action stands for."""
        self.observation_space = self._env.observation_space(SYSTEM_AGENT)
        # MultiDiscrete is a Space of integer arrays; Gymnasium's stubs type it for any integer width
        self.action_space = spaces.MultiDiscrete(np.array(self._system.action_sizes, dtype=np.int64))  # type: ignore[assignment]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        super().reset(seed=seed)  # the env's own RNG is seeded by the inner env; this keeps Gymnasium's contract
        observation, info = self._system.reset(seed=seed, options=options)
        return observation, {**info, "action": np.full(len(self.agents), NOT_YET, dtype=np.int64)}

    def step(self, action: Any) -> tuple[Observation, float, bool, bool, dict[str, Any]]:
        actions = np.asarray(action)
        if actions.shape != (len(self.agents),):
            raise InvalidActionError(
                f"the system action must be {len(self.agents)} integers, one per agent {list(self.agents)} "
                f"(a {self.action_space}); got {action!r} of shape {actions.shape}"
            )
        step = self._system.step(actions)  # the parallel env checks each entry and names a bad one's agent
        info = {**step.info, "action": actions.astype(np.int64)}
        return step.observation, step.reward, step.terminated, step.truncated, info

    def render(self) -> NDArray[np.uint8] | None:  # type: ignore[override]
        return self._env.render()

    def state(self) -> NDArray[np.float32]:
        """The global state (joint angles, end point, cube, camera), as the parallel env's ``state()``."""
        return self._env.state()

    def save_state(self) -> EnvState:
        """Everything that changes while the env runs (see ``SawyerSwitchEnv.save_state``)."""
        return self._env.save_state()

    def restore_state(self, state: EnvState) -> None:
        self._env.restore_state(state)

    def close(self) -> None:
        self._env.close()
