"""SuperSuit + Stable-Baselines3: spaces accepted, rewards and actions flow, agent ids matter."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import pytest

from tests.integrations.requirements import require

require("stable_baselines3", reason="install marl-switch[sb3] for the Stable-Baselines3 integration")
import supersuit as ss
import torch

from marl_switch.envs.actions import JOINT_AGENTS
from marl_switch.integrations import sb3
from tests.envs.camera_sets import THREE_CAMERAS


@pytest.fixture
def vector():
    vec = sb3.make_vec_env(envs=2, cpus=2, max_cycles=8)
    yield vec
    vec.close()


def test_vector_env_has_one_slot_per_agent_and_passes_actions_and_rewards(vector):
    assert vector.num_envs == 2 * 8
    observations = vector.reset()
    assert observations["image"].shape == (16, 80, 80, 1) and observations["agent_id"].shape == (16, 8)
    actions = np.tile(np.array([0, 1, 2, 0, 1, 2, 0, 2]), 2)
    _, rewards, _, infos = vector.step(actions)
    assert [info["action"] for info in infos] == actions.tolist()  # every agent's action reached the env
    assert np.allclose(rewards[:8], rewards[0]) and np.allclose(rewards[8:], rewards[8])  # one r_ext per env
    assert np.any(rewards != 0)


@pytest.mark.parametrize("algo", ["ppo", "dqn"])
def test_ppo_and_dqn_train_on_the_dict_observation(vector, algo):
    model = sb3.train(algo, 512, vector)
    assert model.num_timesteps >= 512
    observations = vector.reset()
    actions, _ = model.predict(observations, deterministic=True)
    assert actions.shape == (16,) and set(np.unique(actions)) <= {0, 1, 2}


def test_agent_id_gives_each_joint_its_own_action_distribution(vector):
    model = sb3.train("ppo", 256, vector)
    observations = vector.reset()
    joint_rows = slice(0, len(JOINT_AGENTS))  # the first env's joint agents: same image and joints
    assert np.all(observations["image"][joint_rows] == observations["image"][0])
    obs_tensor, _ = model.policy.obs_to_tensor({k: v[joint_rows] for k, v in observations.items()})
    with torch.no_grad():
        distribution: Any = model.policy.get_distribution(obs_tensor)  # type: ignore[operator]
        probabilities = distribution.distribution.probs.numpy()
    assert not np.allclose(probabilities, probabilities[0], atol=1e-4)


def test_supersuit_observation_wrappers_on_the_image_layout():
    env = sb3.image_pipeline(size=40, stack=4, max_cycles=5)
    space = env.observation_space("joint_0")
    assert space.shape == (40, 40, 4) and space.dtype == np.float32
    observations, _ = env.reset(seed=0)
    assert space.contains(observations["joint_0"])
    observations, *_ = env.step(dict.fromkeys(env.agents, 1))
    stacked = observations["joint_0"]
    assert stacked.shape == (40, 40, 4) and stacked.min() >= 0.0 and stacked.max() <= 1.0
    env.close()


def test_cnn_policy_trains_on_the_image_pipeline():
    """Float images in [0, 1] from the pipeline feed CnnPolicy with normalize_images=False."""
    vector = ss.concat_vec_envs_v1(
        ss.pettingzoo_env_to_vec_env_v1(sb3.image_pipeline(size=40, stack=4, channels_first_output=True, max_cycles=5)),
        1,
        num_cpus=1,
        base_class="stable_baselines3",
    )
    try:
        model = sb3.train("ppo", 128, vector, policy="CnnPolicy")
        assert model.policy.normalize_images is False
        assert model.observation_space.shape == (4, 40, 40)
        assert model.num_timesteps >= 128
    finally:
        vector.close()


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"channels_first": True}, "assume channels-last"),
        ({"obs_layout": "flat"}, "use obs_layout='image'"),
        ({"float_images": True}, "drop float_images"),
    ],
)
def test_image_pipeline_refuses_what_supersuit_gets_wrong(overrides, message):
    with pytest.raises(ValueError, match=message):
        sb3.image_pipeline(**overrides)


def test_ppo_trains_on_the_system_env_with_one_multidiscrete_action():
    """The whole robot as one Gymnasium env: SB3's own checker, then PPO's MultiInputPolicy."""
    import gymnasium
    from stable_baselines3.common.env_checker import check_env

    import marl_switch
    from examples import sb3_system_ppo

    env = gymnasium.make(marl_switch.SYSTEM_ENV_ID, max_cycles=8)
    check_env(env.unwrapped)
    env.close()
    model = sb3_system_ppo.train(128, 2, subprocess=False, max_cycles=8)
    assert model.num_timesteps >= 128
    assert isinstance(model.action_space, gymnasium.spaces.MultiDiscrete)
    assert model.action_space.nvec.tolist() == [3] * 8  # the 7 joints and the switcher
    observation, _ = gymnasium.make(marl_switch.SYSTEM_ENV_ID, max_cycles=8).reset(seed=0)
    action, _ = model.predict(observation, deterministic=True)
    assert action.shape == (8,) and all(0 <= a < 3 for a in action)


def test_ppo_trains_over_three_cameras_with_the_cycle_switcher():
    """SuperSuit needs identical spaces: ``cycle`` gives the switcher the joints' Discrete(3) over
    three cameras, and the camera entry counts three."""
    vector = sb3.make_vec_env(envs=1, cpus=1, max_cycles=8, sim=THREE_CAMERAS, switcher_actions="cycle")
    try:
        observations = vector.reset()
        assert isinstance(observations, dict) and observations["image"].shape == (8, 80, 80, 1)
        space = vector.observation_space
        assert isinstance(space, gymnasium.spaces.Dict) and space["camera"] == gymnasium.spaces.Discrete(3)
        _, _, _, infos = vector.step(np.full(8, 2))  # every joint up, the switcher to the next camera
        assert {info["camera"] for info in infos} == {"hand"}
        model = sb3.train("ppo", 256, vector)
        assert model.num_timesteps >= 256
    finally:
        vector.close()
