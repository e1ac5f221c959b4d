"""The intrinsic switching reward (paper section 3.3), as pure functions.

The paper's eqs. 13-14 are garbled; this is the definition marl-switch uses. Each head's
Q-values over its actions become a distribution p = softmax(Q / T). Its entropy H is at
most H_max = log(n) for n actions, reached when all Q-values are equal (eq. 14b). The
reward is the normalised gap (H_max - H) / H_max in [0, 1], averaged over the joint
heads: 0 when every head is indifferent between its actions, tending to 1 as each head's
best action dominates. The switcher thus earns more for choosing the camera under which
the joint networks are decisive.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray


def normalized_entropy_gap(q_values: NDArray[np.floating], temperature: float) -> NDArray[np.float64]:
    """(H_max - H) / H_max of softmax(Q / T) along the last axis; one value per row."""
    if temperature <= 0:
        raise ValueError(f"temperature must be > 0, got {temperature}")
    q = np.asarray(q_values, dtype=np.float64)
    n = q.shape[-1]
    if n < 2:
        raise ValueError(f"the entropy gap needs at least 2 actions per head, got {n}")
    logits = (q - q.max(axis=-1, keepdims=True)) / temperature
    log_p = logits - np.log(np.exp(logits).sum(axis=-1, keepdims=True))
    entropy = -(np.exp(log_p) * log_p).sum(axis=-1)
    gap = 1.0 - entropy / np.log(n)
    clipped: NDArray[np.float64] = np.clip(gap, 0.0, 1.0)
    return clipped


def intrinsic_reward(
    joint_q_values: NDArray[np.floating], temperature: float, actions: Sequence[int] | None = None
) -> float:
    """The switcher's reward: the mean entropy gap over the joint heads' Q-values (heads x actions).

    ``actions`` gives each head's number of valid actions when rows are padded (a network
    pads every head to the largest head's width): each head's gap is taken over its first
    ``actions[h]`` Q-values and normalised by log(actions[h]). Without it every column counts.
    """
    q = np.asarray(joint_q_values, dtype=np.float64)
    if actions is None:
        return float(normalized_entropy_gap(q, temperature).mean())
    counts = np.asarray(actions)
    if counts.shape != (q.shape[0],) or counts.min() < 1 or counts.max() > q.shape[1]:
        raise ValueError(
            f"actions must give 1..{q.shape[1]} valid actions for each of {q.shape[0]} heads, got {actions}"
        )
    gaps = np.empty(q.shape[0])
    for n in np.unique(counts):  # heads of equal width in one call (all joint heads have 3)
        rows = counts == n
        gaps[rows] = normalized_entropy_gap(q[rows, :n], temperature)
    return float(gaps.mean())
