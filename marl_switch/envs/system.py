"""The env seen as one system: one observation, one reward, one end, actions as one vector.

The env's agents jointly choose one system action (``actions.py`` splits it into joint
increments and a camera), and they all observe the same image, joints and camera and get
the same extrinsic reward. A controller of the whole system (the state switching DQN, the
random policy, a scripted reference) wants exactly that view, not eight identical dicts:
``SystemView`` maps between the two, the way MaMuJoCo maps local and global actions.

What is one per system: the observation and info (those of the first joint agent; with
``agent_id=True`` the agents' observations differ only in their id), the reward (the
joints' shared r_ext; the switcher's may be 0 with ``switcher_reward="none"``),
termination and truncation (the same for every agent).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from marl_switch.envs.actions import JOINT_AGENTS
from marl_switch.envs.observations import Observation
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv

SYSTEM_AGENT = JOINT_AGENTS[0]
"""The agent whose observation, info and reward stand for the system's."""


@dataclass(frozen=True, kw_only=True)
class SystemStep:
    """What one system action led to."""

    observation: Observation
    info: dict[str, Any]
    reward: float
    """The joints' shared extrinsic reward r_ext (m)."""
    terminated: bool
    """Success: the flange reached the cube."""
    truncated: bool
    """The time limit (``max_cycles``)."""


class System(Protocol):
    """What drives an env as one system: ``SystemView`` here, or an env in a worker process
    (``train.env_worker.EnvWorker``), which resets between ``start_reset`` and ``finish_reset``
    and steps between ``start_step`` and ``finish_step`` while its caller works (or starts
    other workers' steps)."""

    agents: tuple[str, ...]
    action_sizes: tuple[int, ...]

    @property
    def env(self) -> Any:
        """The env (or what of it the caller may read: its config, spaces and ``state()``)."""

    @property
    def running(self) -> bool: ...

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]: ...

    def step(self, actions: NDArray[np.int64]) -> SystemStep: ...

    def start_reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> None: ...

    def finish_reset(self) -> tuple[Observation, dict[str, Any]]: ...

    def start_step(self, actions: NDArray[np.int64]) -> None: ...

    def finish_step(self) -> SystemStep: ...

    def cpu_seconds(self) -> float:
        """CPU time spent stepping the env outside this process (0 in-process)."""


class SystemView:
    """A ``SawyerSwitchEnv`` driven by one system action per step (one integer per agent)."""

    def __init__(self, env: SawyerSwitchEnv) -> None:
        self.env = env
        self.agents: tuple[str, ...] = tuple(env.possible_agents)
        self.action_sizes: tuple[int, ...] = tuple(int(env.action_space(agent).n) for agent in self.agents)
        """Actions of each agent, in agent order (the system action's entries)."""
        self._pending = np.zeros(len(self.agents), dtype=np.int64)
        self._pending_reset: dict[str, Any] = {}

    @property
    def running(self) -> bool:
        """Whether the episode goes on (after ``reset``, until it terminates or truncates)."""
        return bool(self.env.agents)

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        observations, infos = self.env.reset(seed=seed, options=options)
        return observations[SYSTEM_AGENT], infos[SYSTEM_AGENT]

    def start_reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> None:
        """Take the reset's arguments for the next ``finish_reset`` (in-process, the reset happens there)."""
        self._pending_reset = {"seed": seed, "options": options}

    def finish_reset(self) -> tuple[Observation, dict[str, Any]]:
        return self.reset(**self._pending_reset)

    def start_step(self, actions: NDArray[np.int64]) -> None:
        """Take ``actions`` for the next ``finish_step`` (in-process, the step happens there)."""
        self._pending = actions

    def finish_step(self) -> SystemStep:
        return self.step(self._pending)

    def cpu_seconds(self) -> float:
        """No other process steps this env."""
        return 0.0

    def step(self, actions: NDArray[np.int64]) -> SystemStep:
        """Send ``actions[i]`` to agent ``agents[i]``; the system's view of the result."""
        observations, rewards, terminations, truncations, infos = self.env.step(
            dict(zip(self.agents, actions.tolist(), strict=True))
        )
        return SystemStep(
            observation=observations[SYSTEM_AGENT],
            info=infos[SYSTEM_AGENT],
            reward=rewards[SYSTEM_AGENT],
            terminated=bool(terminations[SYSTEM_AGENT]),
            truncated=bool(truncations[SYSTEM_AGENT]),
        )
