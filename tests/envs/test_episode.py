"""Whole episodes: rewards against distances we compute, telescoping, determinism, endings."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

from marl_switch.envs.actions import JOINT_AGENTS, SWITCHER
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.sim.cube_motion import CubeMotionConfig
from marl_switch.sim.scene import CUBE_CENTER_Z, TABLE_CENTER_XY, TABLE_SIZE
from marl_switch.sim.world import SimConfig
from tests.conftest import random_actions


def run_episode(env: SawyerSwitchEnv, seed: int, action_seed: int) -> list[Any]:
    """Reset with ``seed`` and act randomly from ``action_seed``; everything returned is kept."""
    rng = np.random.default_rng(action_seed)
    observations, infos = env.reset(seed=seed)
    trace: list[Any] = [(observations, infos)]
    while env.agents:
        trace.append(env.step(random_actions(env, rng)))
    return trace


def test_rewards_are_distance_decreases_and_telescope(make_env):
    env = make_env()
    _, infos = env.reset(seed=11)
    rng = np.random.default_rng(0)
    previous = np.linalg.norm(infos["joint_0"]["end_effector"] - infos["joint_0"]["cube"])
    first = previous
    rewards = []
    while env.agents:
        _, reward, _, _, infos = env.step(random_actions(env, rng))
        current = np.linalg.norm(infos["joint_0"]["end_effector"] - infos["joint_0"]["cube"])
        assert reward["joint_0"] == pytest.approx(previous - current, abs=1e-12)
        assert len(set(reward.values())) == 1  # all agents, switcher included, share r_ext
        assert infos["joint_0"]["distance"] == pytest.approx(current, abs=1e-12)
        rewards.append(reward["joint_0"])
        previous = current
    assert len(rewards) == env.config.max_cycles
    assert math.fsum(rewards) == pytest.approx(first - previous, abs=1e-12)


def test_rewards_stay_within_the_derived_bound(make_env):
    env = make_env(cube=CubeMotionConfig(max_speed=0.2))
    bound = env.config.extrinsic_reward_bound
    assert bound <= 1.0
    rng = np.random.default_rng(1)
    for seed in range(3):
        env.reset(seed=seed)
        while env.agents:
            # all joints the same way: the largest flange motion random play produces
            direction = int(rng.choice([0, 2]))
            _, reward, _, _, _ = env.step(dict.fromkeys(env.agents, direction))
            assert abs(reward["joint_0"]) <= bound


def test_switcher_reward_can_be_zero(make_env):
    env = make_env(switcher_reward="none")
    env.reset(seed=0)
    _, reward, _, _, _ = env.step(dict.fromkeys(env.agents, 2))
    assert reward[SWITCHER] == 0.0
    assert reward["joint_0"] != 0.0


def test_three_whole_episodes_are_identical_for_the_same_seeds_and_actions(make_env):
    first, second = make_env(), make_env()
    for episode in range(3):
        trace_a = run_episode(first, seed=100 + episode, action_seed=episode)
        trace_b = run_episode(second, seed=100 + episode, action_seed=episode)
        assert len(trace_a) == len(trace_b)
        for step_a, step_b in zip(trace_a, trace_b, strict=True):
            assert data_equivalence(step_a, step_b)


def test_a_used_env_replays_a_fresh_one_exactly(make_env):
    used = make_env()
    run_episode(used, seed=5, action_seed=5)
    run_episode(used, seed=6, action_seed=6)
    fresh = make_env()
    assert data_equivalence(run_episode(used, seed=7, action_seed=7), run_episode(fresh, seed=7, action_seed=7))


def test_different_seeds_give_different_cubes(make_env):
    env = make_env()
    _, a = env.reset(seed=1)
    _, b = env.reset(seed=2)
    assert not np.allclose(a["joint_0"]["cube"], b["joint_0"]["cube"])


def test_cube_moves_but_stays_on_the_table(make_env):
    env = make_env()
    workspace = env.config.workspace
    half_table = TABLE_SIZE / 2
    for seed in range(3):
        trace = run_episode(env, seed=seed, action_seed=seed)
        cubes = np.array([step[-1]["joint_0"]["cube"] for step in trace])
        assert np.all(cubes[:, 2] == CUBE_CENTER_Z)
        assert np.all(cubes[:, :2] >= workspace.low) and np.all(cubes[:, :2] <= workspace.high)
        assert np.all(np.abs(cubes[:, :2] - TABLE_CENTER_XY) < half_table)
        path = np.linalg.norm(np.diff(cubes[:, :2], axis=0), axis=1).sum()
        assert path > 0.01  # the default random walk moves it


def test_static_cube_never_moves(make_env):
    env = make_env(cube=CubeMotionConfig(model="static"))
    trace = run_episode(env, seed=0, action_seed=0)
    cubes = np.array([step[-1]["joint_0"]["cube"] for step in trace])
    assert np.all(cubes == cubes[0])


def test_truncation_after_max_cycles_with_tracking_error(make_env):
    env = make_env(max_cycles=5)
    _, infos = env.reset(seed=3)
    initial = infos["joint_0"]["distance"]
    distances = []
    for step in range(5):
        _, _, terminations, truncations, infos = env.step(dict.fromkeys(env.agents, 1))
        distances.append(infos["joint_0"]["distance"])
        assert not any(terminations.values())
        assert all(truncations.values()) == (step == 4)
        assert (infos["joint_0"]["tracking_error"] == -1) == (step != 4)  # "not yet" until the last step
    assert env.agents == []
    assert infos["joint_0"]["tracking_error"] == pytest.approx(min(distances) / (initial * 5))


def test_termination_when_within_the_success_radius(make_env):
    env = make_env(success_radius=0.9)  # every start is closer than 0.9 m, so one step succeeds
    _, infos = env.reset(seed=0)
    initial = infos["joint_0"]["distance"]
    _, _, terminations, truncations, infos = env.step(dict.fromkeys(env.agents, 1))
    assert all(terminations.values())
    assert not any(truncations.values())
    assert infos["joint_0"]["is_success"]
    assert infos["joint_0"]["tracking_error"] == pytest.approx(infos["joint_0"]["distance"] / initial)  # one step
    assert env.agents == []


def test_reset_options_place_cube_arm_and_camera(make_env):
    env = make_env()
    joints = np.array(env.config.start_pose) + 0.1
    observations, infos = env.reset(
        seed=0, options={"cube_position": (0.5, -0.1), "joint_angles": joints, "camera": "hand"}
    )
    np.testing.assert_allclose(infos["joint_0"]["cube"][:2], (0.5, -0.1))
    np.testing.assert_allclose(observations["joint_0"]["joints"], joints, atol=1e-6)
    assert observations["joint_0"]["camera"] == 1
    assert infos["joint_0"]["camera"] == "hand"


def test_switcher_chooses_the_next_camera(make_env):
    env = make_env()
    env.reset(seed=0)
    joints_keep = dict.fromkeys(JOINT_AGENTS, 1)
    observations, _, _, _, infos = env.step({**joints_keep, SWITCHER: 2})
    assert observations["joint_0"]["camera"] == 1 and infos["joint_0"]["camera"] == "hand"
    assert infos["joint_0"]["cube_rendered"] == {"head": False, "hand": True}  # only the active camera
    assert infos["joint_0"]["cube_pixels"]["head"] == -1 and (infos["joint_0"]["cube_centroid"]["head"] == -1).all()
    observations, _, _, _, infos = env.step({**joints_keep, SWITCHER: 1})
    assert observations["joint_0"]["camera"] == 1
    observations, _, _, _, _ = env.step({**joints_keep, SWITCHER: 0})
    assert observations["joint_0"]["camera"] == 0
    binary = make_env(switcher_actions="binary")
    binary.reset(seed=0)
    observations, _, _, _, _ = binary.step({**joints_keep, SWITCHER: 1})
    assert observations["joint_0"]["camera"] == 1


@pytest.mark.parametrize(("mode", "camera"), [("head", 0), ("hand", 1)])
def test_fixed_modes_have_no_switcher_and_a_fixed_camera(make_env, mode, camera):
    env = make_env(cameras=mode)
    assert SWITCHER not in env.possible_agents
    observations, _ = env.reset(seed=0)
    for _ in range(3):
        assert observations["joint_0"]["camera"] == camera
        observations, _, _, _, _ = env.step(dict.fromkeys(env.agents, 2))


@pytest.mark.parametrize(("gripper", "first_step_tolerance"), [(False, 5e-3), (True, 2e-2)])
def test_joints_follow_their_agents_and_settle(make_env, gripper, first_step_tolerance):
    """The bare arm settles within 5 mrad in one step; with the gripper's 0.39 kg on the wrist,
    right_j4 (9 N m) overshoots by up to 20 mrad in the first step and settles in the next."""
    sim = SimConfig(
        gripper=gripper,
        end_effector="gripper_tip" if gripper else "flange",
        hand_camera_mount="eye_in_hand" if gripper else "published",
    )
    env = make_env(sim=sim)
    observations, _ = env.reset(seed=0)
    start = observations["joint_0"]["joints"].copy()
    actions = {"joint_0": 2, "joint_1": 0, "joint_2": 1, "joint_3": 2, "joint_4": 0, "joint_5": 1, "joint_6": 2}
    observations, _, _, _, infos = env.step({**actions, SWITCHER: 1})
    moved = observations["joint_0"]["joints"] - start
    expected = np.array([0.05, -0.05, 0, 0.05, -0.05, 0, 0.05])
    np.testing.assert_allclose(moved, expected, atol=first_step_tolerance)
    assert {agent: infos[agent]["action"] for agent in actions} == actions
    observations, _, _, _, _ = env.step(dict.fromkeys(env.agents, 1))  # hold
    np.testing.assert_allclose(observations["joint_0"]["joints"] - start, expected, atol=5e-3)


def test_visibility_info_matches_the_rendered_mask(make_env):
    env = make_env(render_all_cameras=True)
    rng = np.random.default_rng(4)
    seen: dict[str, set[bool]] = {"head": set(), "hand": set()}
    for seed in range(4):
        _, infos = env.reset(seed=seed)
        while env.agents:
            info = infos["joint_0"]
            assert info["cube_rendered"] == {"head": True, "hand": True}
            for camera in ("head", "hand"):
                assert info["cube_visible"][camera] == (info["cube_pixels"][camera] > 0)
                assert info["cube_visible"][camera] == (info["cube_centroid"][camera] > 0).all()
                seen[camera].add(info["cube_visible"][camera])
            _, _, _, _, infos = env.step(random_actions(env, rng))
    assert seen == {"head": {True, False}, "hand": {True, False}}


def test_state_holds_joints_flange_cube_and_camera(make_env):
    env = make_env()
    observations, infos = env.reset(seed=2)
    state = env.state()
    assert env.state_space.contains(state)
    np.testing.assert_allclose(state[:7], observations["joint_0"]["joints"], atol=1e-6)
    np.testing.assert_allclose(state[7:10], infos["joint_0"]["end_effector"], atol=1e-6)
    np.testing.assert_allclose(state[10:13], infos["joint_0"]["cube"], atol=1e-6)
    assert state[13] == 0
    both = make_env(cameras="both")
    both.reset(seed=2)
    assert both.state().shape == (13,)
