"""The intrinsic switching reward against hand-worked values, in the trainer's real layout."""

from __future__ import annotations

import math

import numpy as np
import pytest

from marl_switch.agents.intrinsic import intrinsic_reward, normalized_entropy_gap
from marl_switch.train.trainer import build_env, build_learner
from tests.train.helpers import FAST


@pytest.fixture(scope="module")
def trainer_learner():
    """The learner exactly as ``marl-switch train`` builds it: binary switcher, ternary joints."""
    env = build_env(FAST)
    try:
        dqn = build_learner(FAST, env)
    finally:
        env.close()
    assert dqn is not None
    return dqn


def padded_q(joint_rows: list[list[float]], switcher: tuple[float, float] = (0.3, 0.7)) -> np.ndarray:
    """Q-values as the network returns them: (heads, max_actions), -inf past a head's actions."""
    return np.array([*joint_rows, [*switcher, -math.inf]], dtype=np.float32)


def test_the_trainer_layout_has_a_binary_switcher_and_ternary_joints(trainer_learner):
    assert trainer_learner.layout.head_actions == (3,) * 7 + (2,)
    q = trainer_learner.q_values("head", np.zeros((24, 24, 1), np.uint8), np.zeros(7, np.float32))
    assert q.shape == (8, 3) and q[7, 2] == -math.inf and np.isfinite(q[:7]).all()


def test_intrinsic_reward_uses_every_joint_action_hand_worked(trainer_learner):
    """Rejects the old bug: slicing the joint heads to min(head_actions) = 2 actions (the binary
    switcher's width) and normalising by log 2.

    With T = 0.01 and a head's Q-values (0, 0, T ln 2), p = softmax(Q / T) = (1/4, 1/4, 1/2):
    H = 2 * (1/4) ln 4 + (1/2) ln 2 = 1.5 ln 2, so the gap is 1 - 1.5 ln 2 / ln 3 = 0.05360.
    The sliced version saw (0, 0): gap 0. "Decrease" preferred, (T ln 2, 0, 0), has the same
    distribution up to order, so it must earn the same; the sliced version gave
    1 - H(2/3, 1/3) / ln 2 = 0.08170 instead.
    """
    temperature = trainer_learner.config.intrinsic_temperature
    assert temperature == pytest.approx(0.01)
    g = temperature * math.log(2.0)
    expected = 1.0 - 1.5 * math.log(2.0) / math.log(3.0)
    assert expected == pytest.approx(0.053605, abs=1e-6)
    prefers_increase = padded_q([[0.0, 0.0, g]] * 7)
    prefers_decrease = padded_q([[g, 0.0, 0.0]] * 7)
    assert trainer_learner.intrinsic(prefers_increase) == pytest.approx(expected, rel=1e-5)
    assert trainer_learner.intrinsic(prefers_decrease) == pytest.approx(expected, rel=1e-5)
    mixed = padded_q([[0.0, 0.0, g]] * 4 + [[g, 0.0, 0.0]] * 3)
    assert trainer_learner.intrinsic(mixed) == pytest.approx(expected, rel=1e-5)


def test_the_switchers_q_values_do_not_enter_the_intrinsic_reward(trainer_learner):
    """Rejects averaging the switcher's own head into r_int (its Q-values are not a joint's)."""
    joints = [[0.0, 0.0, 0.0]] * 7  # indifferent joints: r_int is 0 whatever the switcher prefers
    assert trainer_learner.intrinsic(padded_q(joints, switcher=(0.0, 9.0))) == pytest.approx(0.0, abs=1e-9)


def test_intrinsic_reward_over_heads_of_different_widths():
    """Each head over its own valid actions: a 2-action row (log 2) beside a 3-action row (log 3)."""
    q = np.array([[math.log(2.0), 0.0, -math.inf], [0.0, 0.0, math.log(2.0)]])
    two = 1.0 - -(2 / 3 * math.log(2 / 3) + 1 / 3 * math.log(1 / 3)) / math.log(2.0)
    three = 1.0 - 1.5 * math.log(2.0) / math.log(3.0)
    assert intrinsic_reward(q, temperature=1.0, actions=(2, 3)) == pytest.approx((two + three) / 2)
    with pytest.raises(ValueError, match="valid actions for each of 2 heads"):
        intrinsic_reward(q, temperature=1.0, actions=(2, 4))


def test_intrinsic_reward_boundaries():
    equal = np.zeros((7, 3))
    assert intrinsic_reward(equal, temperature=0.01) == pytest.approx(0.0, abs=1e-12)
    dominant = np.tile([10.0, 0.0, 0.0], (7, 1))
    assert intrinsic_reward(dominant, temperature=0.01) == pytest.approx(1.0, abs=1e-9)
    gaps = [intrinsic_reward(np.tile([gap, 0.0, 0.0], (7, 1)), temperature=0.01) for gap in (0.001, 0.01, 0.05)]
    assert 0.0 < gaps[0] < gaps[1] < gaps[2] < 1.0


def test_entropy_gap_against_a_hand_computed_value():
    q = np.array([[math.log(2.0), 0.0]])  # softmax -> (2/3, 1/3)
    entropy = -(2 / 3 * math.log(2 / 3) + 1 / 3 * math.log(1 / 3))
    assert normalized_entropy_gap(q, temperature=1.0)[0] == pytest.approx(1 - entropy / math.log(2))
    with pytest.raises(ValueError, match="temperature must be > 0"):
        normalized_entropy_gap(q, 0.0)
    with pytest.raises(ValueError, match="at least 2 actions"):
        normalized_entropy_gap(np.zeros((2, 1)), 1.0)
