"""TorchRL: specs check out for both groupings, actions and rewards flow, worker processes."""

from __future__ import annotations

from typing import Any

import pytest

from tests.integrations.requirements import require

require("torchrl", reason="install marl-switch[torchrl] for the TorchRL integration")
import torch
from torchrl.envs.utils import check_env_specs

from marl_switch.envs.faults import FAULT_KINDS
from marl_switch.envs.presets import preset_overrides
from marl_switch.integrations import torchrl as sawyer_torchrl
from tests.envs.camera_sets import THREE_CAMERAS


@pytest.mark.parametrize("one_group", [False, True])
def test_specs_check_out(one_group):
    env = sawyer_torchrl.make_env(one_group=one_group, max_cycles=6)
    expected = {"agents": 8} if one_group else {"joint": 7, "switcher": 1}
    assert {group: len(agents) for group, agents in env.group_map.items()} == expected
    check_env_specs(env)
    env.close()


def test_specs_check_out_with_camera_faults():
    env = sawyer_torchrl.make_env(max_cycles=6, **preset_overrides("faults"))
    check_env_specs(env)
    codes = set()
    for seed in range(6):  # the head camera is out at reset in two episodes of three
        codes |= set(env.reset(seed=seed)["joint", "info", "camera_fault_head"].flatten().tolist())
    assert codes == {FAULT_KINDS.index("none"), FAULT_KINDS.index("blackout")}
    env.close()


def test_actions_reach_the_env_and_rewards_come_back():
    env = sawyer_torchrl.make_env(max_cycles=6)
    state = env.reset()
    state["joint", "action"] = torch.tensor([[0], [1], [2], [0], [1], [2], [0]]).squeeze(-1)
    state["switcher", "action"] = torch.tensor([1])
    after = env.step(state)["next"]
    assert after["joint", "info", "action"].flatten().tolist() == [0, 1, 2, 0, 1, 2, 0]
    assert after["switcher", "info", "camera"].item() == 1  # the switcher's choice: the hand camera
    rewards = after["joint", "reward"].flatten()
    assert torch.allclose(rewards, rewards[0]) and rewards[0] != 0
    distance_drop = state["joint", "info", "distance"][0] - after["joint", "info", "distance"][0]
    assert rewards[0].item() == pytest.approx(distance_drop.item(), abs=1e-5)
    env.close()


def test_rollout_in_worker_processes():
    rollout = sawyer_torchrl.parallel_rollout(2, 5, max_cycles=5)
    assert rollout["next", "joint", "reward"].shape == (2, 5, 7, 1)
    assert rollout["next", "joint", "observation", "image"].shape == (2, 5, 7, 80, 80, 1)
    assert bool(rollout["next", "done"][:, -1].all())


@pytest.mark.parametrize("one_group", [False, True])
def test_specs_check_out_with_three_cameras(one_group):
    """Per group, the switcher gets one action per camera (``direct``); in one group, ``cycle``
    keeps every agent's Discrete(3); the numeric infos carry the third camera's keys."""
    options: dict[str, Any] = {"switcher_actions": "cycle"} if one_group else {}
    env = sawyer_torchrl.make_env(one_group=one_group, max_cycles=5, sim=THREE_CAMERAS, **options)
    check_env_specs(env)
    group = "agents" if one_group else "switcher"
    assert env.full_action_spec[group, "action"].space.n == 3
    state = env.reset(seed=0)
    info_keys = set(state[group, "info"].keys())
    assert {"cube_visible_front", "camera_fault_front"} <= info_keys
    if not one_group:
        state["joint", "action"] = torch.ones(7, dtype=torch.long)
        state["switcher", "action"] = torch.tensor([2])  # direct: the front camera
        after = env.step(state)["next"]
        assert after["switcher", "info", "camera"].item() == 2
    env.close()
