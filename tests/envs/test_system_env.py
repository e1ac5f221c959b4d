"""The whole robot as one Gymnasium env: Gymnasium's checker, vector envs, and the parallel
env's trajectory under the same seed and actions."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import marl_switch
from marl_switch.envs import InvalidActionError, sawyer_switch_system_v0, sawyer_switch_v0
from marl_switch.envs.actions import SWITCHER
from marl_switch.envs.faults import CameraFaults, FaultConfig
from tests.envs.camera_sets import THREE_CAMERAS

FAULTS = FaultConfig(
    head=CameraFaults(kind="noise", mean_steps_between=3, mean_outage=2, noise_level=30),
    hand=CameraFaults(kind="freeze", mean_steps_between=3, mean_outage=2),
)


@pytest.mark.filterwarnings("ignore:render_mode='human' opens a window")
@pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"cameras": "hand"},
        {"obs_layout": "flat", "switcher_actions": "binary"},
        {"faults": FAULTS},
        {"sim": THREE_CAMERAS, "switcher_actions": "direct"},  # three cameras: MultiDiscrete([3] * 8)
        {"sim": THREE_CAMERAS, "cameras": "both", "obs_layout": "flat"},
    ],
    ids=["default", "hand", "flat_binary", "faults", "three_direct", "three_both_flat"],
)
def test_gymnasiums_checker_passes(overrides):
    env = gymnasium.make(marl_switch.SYSTEM_ENV_ID, max_cycles=8, **overrides).unwrapped  # a spec: render modes too
    check_env(env)
    env.close()  # type: ignore[no-untyped-call]


def nvec(env: gymnasium.Env) -> list[int]:
    space = env.action_space
    assert isinstance(space, gymnasium.spaces.MultiDiscrete)
    return [int(n) for n in space.nvec]


def test_spaces_are_the_shared_observation_and_one_action_per_agent():
    env = sawyer_switch_system_v0.env()
    assert nvec(env) == [3] * 8 and env.agents[-1] == SWITCHER
    assert isinstance(env.observation_space, gymnasium.spaces.Dict)
    assert set(env.observation_space.spaces) == {"image", "joints", "camera"}  # no agent id
    head = sawyer_switch_system_v0.env(cameras="head", switcher_actions="binary")
    assert nvec(head) == [3] * 7  # no switcher in a fixed mode
    binary = sawyer_switch_system_v0.env(switcher_actions="binary")
    assert nvec(binary) == [3] * 7 + [2]
    for made in (env, head, binary):
        made.close()


def test_same_seed_and_actions_give_the_parallel_envs_trajectory():
    system = sawyer_switch_system_v0.env(max_cycles=30)
    parallel = sawyer_switch_v0.parallel_env(max_cycles=30, agent_id=False)
    rng = np.random.default_rng(5)
    observation, info = system.reset(seed=11)
    observations, infos = parallel.reset(seed=11)
    assert data_equivalence(observation, observations["joint_0"])
    assert info["action"].tolist() == [-1] * 8
    done = False
    while not done:
        action = rng.integers(0, 3, size=8)
        observation, reward, terminated, truncated, info = system.step(action)
        observations, rewards, terminations, truncations, infos = parallel.step(
            dict(zip(parallel.agents, action.tolist(), strict=True))
        )
        assert data_equivalence(observation, observations["joint_0"])
        assert reward == rewards["joint_0"] and terminated == terminations["joint_0"]
        assert truncated == truncations["joint_0"]
        assert info["action"].tolist() == action.tolist()
        shared = {key: value for key, value in infos["joint_0"].items() if key != "action"}
        assert data_equivalence({key: value for key, value in info.items() if key != "action"}, shared)
        done = terminated or truncated
    system.close()
    parallel.close()


def test_registered_with_gymnasium_and_built_with_overrides():
    env = gymnasium.make(marl_switch.SYSTEM_ENV_ID, max_cycles=3, render_mode="rgb_array")
    assert isinstance(env.unwrapped, sawyer_switch_system_v0.SawyerSwitchSystemEnv)
    assert env.unwrapped.config.max_cycles == 3
    env.reset(seed=0)
    frame: object = env.render()
    assert isinstance(frame, np.ndarray) and frame.ndim == 3
    env.close()  # type: ignore[no-untyped-call]


def test_async_vector_env_steps_in_worker_processes_like_the_env_itself():
    envs = gymnasium.make_vec(marl_switch.SYSTEM_ENV_ID, num_envs=2, vectorization_mode="async", max_cycles=6)
    actions = np.random.default_rng(0).integers(0, 3, size=(4, 2, 8))
    try:
        observations, _ = envs.reset(seed=[3, 4])  # type: ignore[arg-type]  # a seed per env works
        batched = [observations["image"].copy()]
        for step in actions:
            observations, *_ = envs.step(step)
            batched.append(observations["image"].copy())
    finally:
        envs.close()
    single = sawyer_switch_system_v0.env(max_cycles=6)
    observation, _ = single.reset(seed=4)  # the second sub-env
    assert np.array_equal(batched[0][1], observation["image"])
    for index, step in enumerate(actions):
        observation, *_ = single.step(step[1])
        assert np.array_equal(batched[index + 1][1], observation["image"])
    single.close()


def test_bad_actions_and_configs_are_refused_by_name():
    env = sawyer_switch_system_v0.env()
    env.reset(seed=0)
    with pytest.raises(InvalidActionError, match=r"8 integers, one per agent .*shape \(3,\)"):
        env.step([1, 1, 1])
    with pytest.raises(InvalidActionError, match="switcher"):
        env.step([1] * 7 + [5])
    with pytest.raises(ValueError, match="agent_id=False"):
        sawyer_switch_system_v0.env(agent_id=True)
    env.close()


def test_saved_state_restores_mid_episode():
    env = sawyer_switch_system_v0.env(max_cycles=30)
    env.reset(seed=2)
    plan = np.random.default_rng(1).integers(0, 3, size=(10, 8))
    for action in plan[:4]:
        env.step(action)
    state = env.save_state()
    first = [env.step(action) for action in plan[4:]]
    env.restore_state(state)
    assert data_equivalence([env.step(action) for action in plan[4:]], first)
    env.close()
