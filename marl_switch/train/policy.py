"""One interface for everything that acts on the system: ``act``, ``observe``, ``state_dict``.

The learned agent (the state switching DQN and its single-camera baselines), the random
policy and any scripted or reference controller are driven by the same loop
(``episode.run_episode``) through this interface, so they are measured identically and
any of them can be compared with any other on the same episodes.

A policy sees the system (``envs.system``): one observation and info per step, and
answers with one system action, an integer per env agent in agent order.
"""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from marl_switch.agents.replay import Transition
from marl_switch.agents.switching_dqn import SwitchingDQN
from marl_switch.envs.observations import Observation
from marl_switch.envs.system import SystemStep
from marl_switch.train.timing import LoopTimer


@dataclass(frozen=True, kw_only=True)
class Feedback:
    """What a policy made of one step."""

    intrinsic: float | None = None
    """The intrinsic (switching) reward it computed, None for a policy without one."""


class Policy(Protocol):
    """Anything that acts on the system."""

    def act(self, observation: Observation, info: Mapping[str, Any], epsilon: float) -> NDArray[np.int64]:
        """The system action for this observation (exploring with probability ``epsilon``, if it explores)."""
        ...

    def observe(self, step: SystemStep, *, learn: bool) -> Feedback:
        """What the last action led to; a learning policy stores it when ``learn`` (an update it
        makes due runs in ``update``)."""
        ...

    def update(self) -> float | None:
        """Run the update the last ``observe`` made due and return its loss (None when none is due).

        The loop calls it while the env takes the next step: the next action was chosen before,
        from Q-values computed before this update, exactly as if it had run inside ``observe``."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly (networks, buffers, RNG states), for checkpoints."""
        ...

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Continue from a ``state_dict`` (``--resume``)."""
        ...

    def load_weights(self, state: dict[str, Any]) -> None:
        """Take only the learned parameters of a ``state_dict`` (evaluation, ``--init-from``)."""
        ...


class Controller(ABC):
    """Base of fixed controllers (scripted, reference): they only ``act``; nothing is learned or kept."""

    @abstractmethod
    def act(self, observation: Observation, info: Mapping[str, Any], epsilon: float) -> NDArray[np.int64]:
        """The system action for this observation (a controller decides; it does not explore)."""

    def observe(self, step: SystemStep, *, learn: bool) -> Feedback:
        return Feedback()

    def update(self) -> float | None:
        return None

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Nothing to restore: a controller keeps no state."""
        return None

    def load_weights(self, state: dict[str, Any]) -> None:
        """Nothing to load: a controller has no parameters."""
        return None


class RandomPolicy:
    """Every agent acts uniformly at random; nothing is learned."""

    def __init__(self, action_sizes: tuple[int, ...], rng: np.random.Generator) -> None:
        self.action_sizes = action_sizes
        self.rng = rng

    def act(self, observation: Observation, info: Mapping[str, Any], epsilon: float) -> NDArray[np.int64]:
        return np.array([self.rng.integers(size) for size in self.action_sizes])

    def observe(self, step: SystemStep, *, learn: bool) -> Feedback:
        return Feedback()

    def update(self) -> float | None:
        return None

    def state_dict(self) -> dict[str, Any]:
        return {"rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = state["rng"]

    def load_weights(self, state: dict[str, Any]) -> None:
        """Nothing to load: the random policy has no parameters."""


class LearnedPolicy:
    """The state switching DQN acting and learning through the policy interface.

    ``network_modes`` maps each camera the env can report (``info["camera"]``: ``head``,
    ``hand`` or ``both``) to the learner mode, one Q-network and buffer, that acts on it.
    """

    def __init__(
        self,
        learner: SwitchingDQN,
        network_modes: Mapping[str, str],
        *,
        timer: LoopTimer | None = None,
    ) -> None:
        self.learner = learner
        self.network_modes = dict(network_modes)
        self.timer = timer or LoopTimer()
        self._mode = ""
        self._observation: Observation = None
        self._actions: NDArray[np.int64] = np.zeros(0, np.int64)
        self._q: NDArray[np.float32] | None = None
        """Q-values of the observation acted on next (computed when it arrived), None at an episode's start."""

    def _q_values(self, mode: str, observation: Observation) -> NDArray[np.float32]:
        return self.learner.q_values(mode, observation["image"], observation["joints"])

    def act(self, observation: Observation, info: Mapping[str, Any], epsilon: float) -> NDArray[np.int64]:
        if self._q is None:  # the first observation of an episode
            self._mode = self.network_modes[info["camera"]]
            self._q = self._q_values(self._mode, observation)
        self._observation = observation
        actions = self.learner.act(self._q, epsilon)
        self._actions = actions  # stored as executed: a wrapper changing an entry (RandomCameras) changes it here
        return actions

    def observe(self, step: SystemStep, *, learn: bool) -> Feedback:
        learner, q = self.learner, self._q
        assert q is not None, "observe() follows act()"
        next_mode = self.network_modes[step.info["camera"]]
        next_q = self._q_values(next_mode, step.observation)
        intrinsic = learner.intrinsic(next_q if learner.config.intrinsic_state == "next" else q)
        self.timer.lap("act")
        if learn:
            learner.store(
                self._mode,
                Transition(
                    image=self._observation["image"],
                    joints=self._observation["joints"],
                    actions=self._actions,
                    reward=step.reward,
                    intrinsic=intrinsic,
                    next_image=step.observation["image"],
                    next_joints=step.observation["joints"],
                    terminated=step.terminated,
                    next_mode=learner.modes.index(next_mode),
                ),
                defer=True,
            )
            self.timer.lap("store")
        ended = step.terminated or step.truncated
        self._mode, self._q = next_mode, None if ended else next_q
        return Feedback(intrinsic=intrinsic)

    def update(self) -> float | None:
        loss = self.learner.learn_due()
        if loss is not None:
            self.timer.lap("update")
        return loss

    def state_dict(self) -> dict[str, Any]:
        """A snapshot (copied: later learning does not change it)."""
        return copy.deepcopy(self.learner.state_dict())

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.learner.load_state_dict(state)

    def load_weights(self, state: dict[str, Any]) -> None:
        self.learner.load_weights(state)


class RandomCameras:
    """The random-switch control: a ``LearnedPolicy`` whose switcher action (the camera of the
    next observation) is drawn uniformly from ``rng`` every step instead of the learner's choice.

    The draw replaces the entry in the array the learned policy returned, which is the array it
    stores, so the replay buffer holds the camera that was used and the switcher head is trained
    on the random switches.
    """

    def __init__(self, policy: LearnedPolicy, rng: np.random.Generator) -> None:
        switcher = policy.learner.switcher_head
        if switcher is None:
            raise ValueError("random cameras need a learner with a switcher head (a switching variant)")
        self.policy = policy
        self.learner = policy.learner
        self.rng = rng
        self._switcher = switcher
        self._cameras = policy.learner.layout.head_actions[switcher]

    def act(self, observation: Observation, info: Mapping[str, Any], epsilon: float) -> NDArray[np.int64]:
        actions = self.policy.act(observation, info, epsilon)
        actions[self._switcher] = self.rng.integers(self._cameras)
        return actions

    def observe(self, step: SystemStep, *, learn: bool) -> Feedback:
        return self.policy.observe(step, learn=learn)

    def update(self) -> float | None:
        return self.policy.update()

    def state_dict(self) -> dict[str, Any]:
        return {**self.policy.state_dict(), "camera_rng": copy.deepcopy(self.rng.bit_generator.state)}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.policy.load_state_dict(state)
        self.rng.bit_generator.state = state["camera_rng"]

    def load_weights(self, state: dict[str, Any]) -> None:
        self.policy.load_weights(state)
