"""Tianshou: PettingZooEnv over the AEC env, a CNN Q-net on the Dict observation, one DQN per agent."""

from __future__ import annotations

import numpy as np
import pytest

from tests.integrations.requirements import require

require("tianshou", reason="install marl-switch[tianshou] for the Tianshou integration")
import torch
from tianshou.data import Batch
from tianshou.env import SubprocVectorEnv

from examples import tianshou_dqn
from marl_switch.integrations.tianshou import SawyerQNet, make_env


def test_the_wrapped_env_passes_actions_and_rewards():
    env = make_env(max_cycles=4)
    observation, _ = env.reset(seed=0)
    assert observation["agent_id"] == "joint_0" and set(observation["obs"]) == {"image", "joints", "camera", "agent_id"}
    agents = env.agents
    for index, agent in enumerate(agents):  # one full cycle: the inner parallel env steps after the last agent
        assert observation["agent_id"] == agent
        observation, rewards, *_ = env.step(index % 3)
    assert observation["agent_id"] == "joint_0"
    assert len(set(rewards)) == 1 and rewards[0] != 0  # every agent got the same r_ext
    infos = env.env.infos
    assert [infos[agent]["action"] for agent in agents] == [index % 3 for index in range(len(agents))]
    env.close()


def test_q_net_reads_a_batch_of_dict_observations():
    env = make_env(max_cycles=4)
    observation, _ = env.reset(seed=0)
    net = SawyerQNet(env.observation_space, 3)
    batch = Batch([observation["obs"], observation["obs"]])  # what Tianshou hands the model
    q_values, state = net(batch)
    assert q_values.shape == (2, 3) and state is None and torch.isfinite(q_values).all()
    env.close()


def test_binary_switcher_and_other_layouts_are_refused_clearly():
    with pytest.raises(ValueError, match=r"identical action spaces.*switcher_actions='binary'"):
        make_env(switcher_actions="binary")
    with pytest.raises(ValueError, match=r"obs_layout='dict'.*'flat'"):
        make_env(obs_layout="flat")


def test_one_dqn_per_agent_trains_for_an_epoch():
    result, algorithm = tianshou_dqn.train(48, 2, batch_size=8, updates_per_step=0.1, max_cycles=3)
    assert result.train_step >= 48 and result.update_step >= 1 and result.train_episode >= 1
    agents = make_env(max_cycles=3).agents
    networks = [algorithm.get_algorithm(agent).policy.model for agent in agents]
    assert len({id(net) for net in networks}) == len(agents)  # eight separate DQNs
    assert all(isinstance(net, SawyerQNet) for net in networks)
    assert np.isfinite(result.best_reward)


def test_subprocess_vector_env_steps_the_env_in_workers():
    envs = SubprocVectorEnv([lambda: make_env(max_cycles=3) for _ in range(2)])
    try:
        envs.seed([0, 1])
        observations, _ = envs.reset()
        assert [observation["agent_id"] for observation in observations] == ["joint_0", "joint_0"]
        observations, rewards, *_ = envs.step(np.array([2, 0]))
        assert [observation["agent_id"] for observation in observations] == ["joint_1", "joint_1"]
        assert all(observation["obs"]["image"].shape == (80, 80, 1) for observation in observations)
        assert rewards.shape == (2, 8)
    finally:
        envs.close()
