"""Hindsight labels in the training loop: each finished episode's transitions get the cube positions
fitted to its rewards and tip path (``LearnerConfig.hindsight_auxiliary_weight``, issue 42), or
their distance to go, the sum of the rewards still to come (``distance_to_go_weight``).

The learned policy stores a transition as soon as its n-step return is complete, before the
episode has ended, so the label cannot travel with it: it is stored unlabelled (NaN, which the
auxiliary loss skips) and remembered by its buffer serial. When the episode ends, the tips of
its observations (the info's ``end_effector``: forward kinematics of the joint angles, the
paper's section 3.1) and its rewards are fitted in blocks (``agents.hindsight.label_episode``),
and each transition still in its buffer gets the fitted cube of its observation x_k, scaled to
[-1, 1] by the workspace as the privileged label is. Nothing here reads the cube's position.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from marl_switch.agents.config import LearnerConfig
from marl_switch.agents.hindsight import label_episode
from marl_switch.agents.replay import ReplayBuffer
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.sim.scene import CUBE_CENTER_Z

GRID_POINTS = 3
"""Starting guesses of each fit per workspace axis (a 3 x 3 grid, as benchmarks.hindsight_labels)."""


@dataclass(frozen=True, kw_only=True)
class HindsightSetup:
    """What a fit needs from the task and the learner: no position of the cube."""

    window: int
    max_residual: float
    plane_z: float
    """Height of the cube's centre: it rests on the table."""
    starts: NDArray[np.float64]
    """(n, 2) starting guesses over the workspace."""
    success_radius: float
    low: NDArray[np.float64]
    """The workspace's (x, y) bounds: the cube stays within them (a fit outside gets no label),
    and they scale a label to [-1, 1] as the privileged one is."""
    high: NDArray[np.float64]

    @classmethod
    def for_task(cls, learner: LearnerConfig, env: SawyerSwitchConfig) -> HindsightSetup:
        low = np.asarray(env.workspace.low, dtype=np.float64)
        high = np.asarray(env.workspace.high, dtype=np.float64)
        axes = [np.linspace(low[axis], high[axis], GRID_POINTS) for axis in range(len(low))]
        starts = np.array([[x, y] for x in axes[0] for y in axes[1]])
        return cls(
            window=learner.hindsight_window,
            max_residual=learner.hindsight_max_residual,
            plane_z=CUBE_CENTER_Z,
            starts=starts,
            success_radius=env.success_radius,
            low=low,
            high=high,
        )

    @property
    def unlabelled(self) -> NDArray[np.float32]:
        """A transition's target until its episode's fit labels it."""
        return np.full(len(self.low), np.nan, np.float32)

    def fit(self, tips: NDArray[np.float64], rewards: NDArray[np.float64], *, success: bool) -> NDArray[np.float64]:
        """The fitted cube (x, y) at each of an episode's points (``label_episode`` with these
        settings), NaN where no label: what the learner stores, and what the benchmarks score."""
        return label_episode(
            tips,
            rewards,
            window=self.window,
            plane_z=self.plane_z,
            starts=self.starts,
            max_residual=self.max_residual,
            success_radius=self.success_radius if success else None,
            bounds=(self.low, self.high),
        )

    def scaled(self, positions: NDArray[np.float64]) -> NDArray[np.float32]:
        """Fitted (x, y) rows scaled to [-1, 1] by the workspace (NaN rows stay NaN), in float32
        as ``LearnedPolicy.privileged`` scales the true cube."""
        low, high = self.low.astype(np.float32), self.high.astype(np.float32)
        middle, half = (high + low) / 2, (high - low) / 2
        return ((positions.astype(np.float32) - middle) / half).astype(np.float32)


@dataclass
class EpisodeRecord:
    """One env's episode so far, as the fit needs it."""

    tips: list[NDArray[np.float64]] = field(default_factory=list)
    """The tip at each observation x_0, x_1, ... (the last one, x_T, added when the episode ends)."""
    rewards: list[float] = field(default_factory=list)
    stored: list[tuple[str, int]] = field(default_factory=list)
    """(mode, buffer serial) of each stored transition, in the order of their observations x_0, x_1, ..."""

    def see(self, info: Mapping[str, Any]) -> None:
        self.tips.append(np.asarray(info["end_effector"], dtype=np.float64))

    def label(self, setup: HindsightSetup, buffers: Mapping[str, ReplayBuffer], *, success: bool) -> int:
        """Fit the finished episode and label its stored transitions; how many were labelled
        (still held by their buffers, and in a block whose fit was trusted)."""
        if not self.stored:
            return 0
        self._check()
        positions = setup.fit(np.array(self.tips), np.array(self.rewards), success=success)
        labels = setup.scaled(positions[:-1])  # x_T starts no transition
        labelled = 0
        for mode in dict.fromkeys(mode for mode, _ in self.stored):
            rows = [
                k for k, (row_mode, _) in enumerate(self.stored) if row_mode == mode and np.isfinite(labels[k]).all()
            ]
            if rows:
                labelled += buffers[mode].label([self.stored[k][1] for k in rows], labels[rows])
        return labelled

    def label_to_go(self, buffers: Mapping[str, ReplayBuffer]) -> int:
        """Label the finished episode's stored transitions with their distance to go, d_k - d_T =
        r_k + ... + r_(T-1) (``LearnerConfig.distance_to_go_weight``); how many were still held."""
        if not self.stored:
            return 0
        self._check()
        rewards = np.asarray(self.rewards, dtype=np.float32).astype(np.float64)  # as the buffer keeps them
        to_go = np.cumsum(rewards[::-1])[::-1]
        labelled = 0
        for mode in dict.fromkeys(mode for mode, _ in self.stored):
            rows = [k for k, (row_mode, _) in enumerate(self.stored) if row_mode == mode]
            serials = [self.stored[k][1] for k in rows]
            labelled += buffers[mode].label(serials, to_go[rows], target="to_go")
        return labelled

    def _check(self) -> None:
        if len(self.stored) != len(self.rewards) or len(self.tips) != len(self.rewards) + 1:
            raise ValueError(
                f"an episode record of {len(self.tips)} tips, {len(self.rewards)} rewards and {len(self.stored)} "
                "stored transitions: expected T + 1, T and T"
            )
