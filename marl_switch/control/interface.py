"""The policy interface: what acts on the system (``act``, ``observe``, ``update``, ``state_dict``).

It lives below both ``train`` and ``experiments`` so that the reference controllers (``control``)
can be policies without importing the trainer, and the trainer can use them (the rule-switch
variant) without importing the experiments. ``train.policy`` builds the learned and random
policies on it; see there for how the loop drives a batch of envs.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from marl_switch.envs.observations import Observation
from marl_switch.envs.system import SystemStep

Actions = NDArray[np.int64]
"""A system action: an integer per env agent, in agent order."""


@dataclass(frozen=True, kw_only=True)
class Feedback:
    """What a policy made of one step."""

    intrinsic: float | None = None
    """The intrinsic (switching) reward it computed, None for a policy without one."""


class Policy(Protocol):
    """Anything that acts on the system, for a batch of envs (keys: the envs' indices, ascending)."""

    def act(
        self,
        observations: Mapping[int, Observation],
        infos: Mapping[int, Mapping[str, Any]],
        epsilon: Mapping[int, float],
    ) -> dict[int, Actions]:
        """The system action of each env for its observation (exploring with probability
        ``epsilon[env]``, if it explores). An env whose previous step ended its episode (or that
        was never seen) starts a new one."""
        ...

    def observe(self, steps: Mapping[int, SystemStep], *, learn: bool) -> dict[int, Feedback]:
        """What each env's last action led to; a learning policy stores it when ``learn`` (the
        updates that makes due run in ``update``)."""
        ...

    def update(self, *, wait: bool = False) -> list[tuple[int, float]]:
        """Run the updates the last ``observe`` made due: (env whose transition made it due, loss)
        of each that finished.

        The loop calls it while the envs take the next step: the next actions were chosen before,
        from Q-values computed before these updates, exactly as if they had run inside ``observe``.
        A policy may leave updates running in the background (``LearnerConfig.background_updates``)
        and report them in a later call; ``wait`` (when an episode ends) finishes them all."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to continue exactly (networks, buffers, RNG states), for checkpoints;
        taken between episodes."""
        ...

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Continue from a ``state_dict`` (``--resume``)."""
        ...

    def load_weights(self, state: dict[str, Any]) -> None:
        """Take only the learned parameters of a ``state_dict`` (evaluation, ``--init-from``)."""
        ...


class Controller(ABC):
    """Base of fixed controllers (scripted, reference): they only decide; nothing is learned.

    A controller decides for one observation at a time (``decide``); ``act`` asks it for each
    env of the batch in turn. One that keeps an estimate over an episode (the reference
    controllers) is driven with one env.
    """

    @abstractmethod
    def decide(self, observation: Observation, info: Mapping[str, Any]) -> Actions:
        """The system action for this observation (a controller does not explore)."""

    def act(
        self,
        observations: Mapping[int, Observation],
        infos: Mapping[int, Mapping[str, Any]],
        epsilon: Mapping[int, float],
    ) -> dict[int, Actions]:
        return {env: self.decide(observation, infos[env]) for env, observation in observations.items()}

    def observe(self, steps: Mapping[int, SystemStep], *, learn: bool) -> dict[int, Feedback]:
        return dict.fromkeys(steps, Feedback())

    def update(self, *, wait: bool = False) -> list[tuple[int, float]]:
        return []

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Nothing to restore: a controller keeps no state between episodes."""
        return None

    def load_weights(self, state: dict[str, Any]) -> None:
        """Nothing to load: a controller has no parameters."""
        return None
