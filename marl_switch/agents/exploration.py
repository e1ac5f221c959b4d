"""Epsilon-greedy exploration: the schedule and the choice, as pure functions."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from marl_switch.agents.config import LearnerConfig


def epsilon_at(episode: int, start: float, decay: float, minimum: float) -> float:
    """Exponential decay over episodes: max(minimum, start * decay ** episode)."""
    if episode < 0:
        raise ValueError(f"episode must be >= 0, got {episode}")
    return max(minimum, start * decay**episode)


def epsilon_linear(episode: int, start: float, minimum: float, decay_episodes: float) -> float:
    """Linear decay from ``start`` at episode 0 to ``minimum`` at ``decay_episodes``, then flat."""
    if episode < 0:
        raise ValueError(f"episode must be >= 0, got {episode}")
    if decay_episodes <= 0:
        raise ValueError(f"decay_episodes must be > 0, got {decay_episodes}")
    return max(minimum, start + (minimum - start) * min(1.0, episode / decay_episodes))


def epsilon_schedule(config: LearnerConfig, episode: int, episodes: int) -> float:
    """Epsilon of training episode ``episode`` of ``episodes``, by ``config.epsilon_schedule``."""
    if config.epsilon_schedule == "budget":
        return epsilon_linear(
            episode, config.epsilon_start, config.epsilon_min, config.epsilon_decay_fraction * episodes
        )
    return epsilon_at(episode, config.epsilon_start, config.epsilon_decay, config.epsilon_min)


def epsilon_greedy(
    greedy: NDArray[np.int64],
    head_actions: tuple[int, ...],
    epsilon: float,
    rng: np.random.Generator,
    *,
    joint: bool,
) -> NDArray[np.int64]:
    """Greedy actions per head, replaced by uniform ones with probability ``epsilon``.

    ``joint``: one coin for the whole system action (Algorithm 1's a_k in A); otherwise
    one coin per head.
    """
    sizes = np.asarray(head_actions)
    random_actions = np.floor(rng.random(len(sizes)) * sizes).astype(np.int64)
    if joint:
        return random_actions if rng.random() < epsilon else greedy.copy()
    explore = rng.random(len(sizes)) < epsilon
    return np.where(explore, random_actions, greedy)
