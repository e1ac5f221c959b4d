"""The per-agent action mapping: parsing, deltas, camera switching, round trips."""

from __future__ import annotations

import numpy as np
import pytest

from marl_switch.envs import actions as act
from marl_switch.envs.errors import InvalidActionError


@pytest.mark.parametrize("value", [0, 1, 2, np.int64(2), np.int8(1), 2.0, np.float32(1.0), np.array(1), np.array([2])])
def test_integers_in_any_common_form_are_accepted(value):
    assert act.parse_action("joint_3", value, "ternary") == int(np.asarray(value).reshape(()))


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (3, r"action for agent 'joint_3' must be in Discrete\(3\) \(0 decrease, 1 keep, 2 increase\); got 3"),
        (-1, r"got -1"),
        (1.5, r"must be an integer in Discrete\(3\).*got 1.5"),
        (float("nan"), r"must be an integer .* got nan"),
        (float("inf"), r"must be an integer"),
        ("1", r"must be an integer .* got '1' \(str\)"),
        (None, r"got None \(NoneType\)"),
        (True, r"\(bool\)"),
        (np.array([1, 2]), r"got an array of shape \(2,\)"),
    ],
)
def test_bad_actions_name_agent_value_and_space(value, message):
    with pytest.raises(InvalidActionError, match=message):
        act.parse_action("joint_3", value, "ternary")


def test_binary_switcher_space_is_described():
    with pytest.raises(InvalidActionError, match=r"'switcher' must be in Discrete\(2\) \(0 head, 1 hand\); got 2"):
        act.parse_action("switcher", 2, "binary")
    assert act.action_space("switcher", "binary").n == 2
    assert act.action_space("switcher", "ternary").n == 3
    assert act.action_space("joint_0", "binary").n == 3


def test_joint_deltas_and_their_inverse():
    step = 0.05
    actions = [0, 1, 2, 2, 1, 0, 1]
    deltas = act.joint_deltas(actions, step)
    np.testing.assert_allclose(deltas, [-0.05, 0, 0.05, 0.05, 0, -0.05, 0])
    assert act.joint_actions_from_deltas(deltas, step) == actions


@pytest.mark.parametrize("switcher_actions", ["ternary", "binary"])
def test_camera_switching_round_trips(switcher_actions):
    for camera in (act.HEAD, act.HAND):
        for wanted in (act.HEAD, act.HAND):
            action = act.switcher_action_for(camera, wanted, switcher_actions)
            assert act.next_camera(camera, action, switcher_actions) == wanted
        noop = act.noop_action("switcher", switcher_actions, camera)
        assert act.next_camera(camera, noop, switcher_actions) == camera


def test_ternary_switcher_meanings():
    assert act.next_camera(act.HAND, act.SWITCH_TO_HEAD, "ternary") == act.HEAD
    assert act.next_camera(act.HEAD, act.SWITCH_TO_HAND, "ternary") == act.HAND
    assert act.next_camera(act.HAND, act.SWITCH_KEEP, "ternary") == act.HAND


def test_split_actions_gives_deltas_and_next_camera():
    actions = {f"joint_{i}": 2 for i in range(7)} | {"switcher": act.SWITCH_TO_HAND}
    deltas, camera = act.split_actions(actions, act.HEAD, "ternary", 0.1)
    np.testing.assert_allclose(deltas, np.full(7, 0.1))
    assert camera == act.HAND
    without_switcher = {f"joint_{i}": 0 for i in range(7)}
    _, camera = act.split_actions(without_switcher, act.HEAD, "ternary", 0.1)
    assert camera == act.HEAD


def test_agent_names_per_camera_setup():
    assert act.agent_names("switch") == (*(f"joint_{i}" for i in range(7)), "switcher")
    for mode in ("head", "hand", "both"):
        assert "switcher" not in act.agent_names(mode)
