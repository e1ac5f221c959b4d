"""The tracking task as pure functions: distance, reward, success, tracking error.

The task gets positions, never the robot: the env passes the end point and cube positions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from marl_switch.sim.types import FloatArray


def distance(end_point: FloatArray, cube: FloatArray) -> float:
    """Euclidean distance (m) from the end point (gripper tip or flange) to the cube centre."""
    return math.dist(end_point.tolist(), cube.tolist())


def extrinsic_reward(previous_distance: float, new_distance: float) -> float:
    """r_ext = d_k - d_(k+1): how much closer the step brought the end point (paper 3.2 (a)).

    Over an episode these telescope to d_0 - d_final.
    """
    return previous_distance - new_distance


def is_success(current_distance: float, success_radius: float) -> bool:
    return current_distance <= success_radius


def tracking_error(distances: Sequence[float], initial_distance: float) -> float:
    """The paper's eq. 15: e = min(c) / (t * |K|).

    ``distances`` are the distances after each step of the episode (c_1 .. c_K), so
    |K| = len(distances); ``initial_distance`` is t, the distance right after reset.
    """
    if not distances:
        raise ValueError("tracking_error needs at least one step's distance")
    if initial_distance <= 0:
        raise ValueError(f"tracking_error needs a positive initial distance, got {initial_distance}")
    return float(min(distances)) / (initial_distance * len(distances))
