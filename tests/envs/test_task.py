"""Task functions against hand-computed values."""

from __future__ import annotations

import numpy as np
import pytest

from marl_switch.envs.task import distance, extrinsic_reward, is_success, tracking_error


def test_distance_and_reward():
    assert distance(np.array([0.0, 0.0, 0.0]), np.array([3.0, 4.0, 12.0])) == 13.0
    assert extrinsic_reward(0.5, 0.3) == pytest.approx(0.2)
    assert extrinsic_reward(0.3, 0.5) == pytest.approx(-0.2)


def test_success_is_inclusive():
    assert is_success(0.05, 0.05)
    assert not is_success(0.0500001, 0.05)


def test_tracking_error_is_eq_15():
    # min(c) = 0.1, t = 0.5, |K| = 4  ->  0.1 / (0.5 * 4) = 0.05
    assert tracking_error([0.4, 0.2, 0.1, 0.3], 0.5) == pytest.approx(0.05)
    with pytest.raises(ValueError, match="at least one step"):
        tracking_error([], 0.5)
    with pytest.raises(ValueError, match="positive initial distance"):
        tracking_error([0.1], 0.0)
