"""SuperSuit + Stable-Baselines3: spaces accepted, rewards and actions flow, agent ids matter."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3", reason="install marl-switch[sb3] for the Stable-Baselines3 integration")
import torch

from examples import sb3_supersuit
from marl_switch.envs.actions import JOINT_AGENTS


@pytest.fixture
def vector():
    vec = sb3_supersuit.make_vec_env(envs=2, cpus=2, max_cycles=8)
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
    model = sb3_supersuit.train(algo, 512, vector)
    assert model.num_timesteps >= 512
    observations = vector.reset()
    actions, _ = model.predict(observations, deterministic=True)
    assert actions.shape == (16,) and set(np.unique(actions)) <= {0, 1, 2}


def test_agent_id_gives_each_joint_its_own_action_distribution(vector):
    model = sb3_supersuit.train("ppo", 256, vector)
    observations = vector.reset()
    joint_rows = slice(0, len(JOINT_AGENTS))  # the first env's joint agents: same image and joints
    assert np.all(observations["image"][joint_rows] == observations["image"][0])
    obs_tensor, _ = model.policy.obs_to_tensor({k: v[joint_rows] for k, v in observations.items()})
    with torch.no_grad():
        distribution: Any = model.policy.get_distribution(obs_tensor)  # type: ignore[operator]
        probabilities = distribution.distribution.probs.numpy()
    assert not np.allclose(probabilities, probabilities[0], atol=1e-4)


def test_supersuit_observation_wrappers_on_the_image_layout():
    env = sb3_supersuit.image_pipeline(size=40, stack=4, max_cycles=5)
    space = env.observation_space("joint_0")
    assert space.shape == (40, 40, 4) and space.dtype == np.float32
    observations, _ = env.reset(seed=0)
    assert space.contains(observations["joint_0"])
    observations, *_ = env.step(dict.fromkeys(env.agents, 1))
    stacked = observations["joint_0"]
    assert stacked.shape == (40, 40, 4) and stacked.min() >= 0.0 and stacked.max() <= 1.0
    env.close()
