"""Epsilon-greedy exploration: the schedule and the choice, as pure functions."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def epsilon_at(episode: int, start: float, decay: float, minimum: float) -> float:
    """Exponential decay over episodes: max(minimum, start * decay ** episode)."""
    if episode < 0:
        raise ValueError(f"episode must be >= 0, got {episode}")
    return max(minimum, start * decay**episode)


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
