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


# Tianshou's own PettingZoo recipe, without marl-switch's adapter: what a user who reads
# Tianshou's docs first would write. It stacks every agent's info into its buffer, so it
# needs infos of one structure from reset to the last step (and no NaN in them).
def tianshou_recipe_env(**overrides):
    from pettingzoo.utils.conversions import parallel_to_aec
    from tianshou.env import PettingZooEnv

    from marl_switch.envs import sawyer_switch_v0

    return PettingZooEnv(parallel_to_aec(sawyer_switch_v0.parallel_env(**overrides)))


class UsersCNN(torch.nn.Module):
    """A user's own small Q-net on the Dict observation (image and joints), Tianshou's protocol."""

    def __init__(self, actions: int) -> None:
        super().__init__()
        self.conv = torch.nn.Sequential(
            torch.nn.Conv2d(1, 8, 8, stride=4), torch.nn.ReLU(), torch.nn.Flatten(), torch.nn.LazyLinear(32)
        )
        self.head = torch.nn.Sequential(torch.nn.ReLU(), torch.nn.Linear(32 + 7, actions))

    def forward(self, obs, state=None, info=None):
        image = torch.as_tensor(obs.image, dtype=torch.float32).permute(0, 3, 1, 2) / 255.0
        joints = torch.as_tensor(obs.joints, dtype=torch.float32)
        return self.head(torch.cat([self.conv(image), joints], dim=1)), state


def test_tianshous_own_recipe_collects_randomly_with_switching():
    from tianshou.data import Collector, CollectStats, VectorReplayBuffer
    from tianshou.env import DummyVectorEnv

    from marl_switch.integrations.tianshou import multi_agent_dqn

    envs = DummyVectorEnv([lambda: tianshou_recipe_env(max_cycles=20) for _ in range(2)])
    envs.seed([0, 1])
    algorithm = multi_agent_dqn(tianshou_recipe_env(max_cycles=20))
    buffer = VectorReplayBuffer(800, len(envs))
    stats = Collector[CollectStats](algorithm, envs, buffer).collect(n_step=400, random=True, reset_before_collect=True)
    envs.close()
    assert stats.n_collected_steps >= 400 and stats.n_collected_episodes >= 1  # 20-cycle episodes of 8 turns
    filled = buffer.sample_indices(0)  # every stored transition, across both envs' sub-buffers
    assert len(filled) >= 400
    cameras = {str(camera) for camera in buffer.info.camera[filled]}
    assert cameras == {"head", "hand"}  # the random switcher switched, and the buffer took both
    assert buffer.info.cube_centroid.hand.shape[1:] == (2,)


def test_tianshous_own_recipe_trains_a_dqn_per_agent_with_a_users_cnn():
    from tianshou.algorithm.algorithm_base import OffPolicyAlgorithm
    from tianshou.algorithm.modelfree.dqn import DQN, DiscreteQLearningPolicy
    from tianshou.algorithm.multiagent.marl import MultiAgentOffPolicyAlgorithm
    from tianshou.algorithm.optim import AdamOptimizerFactory
    from tianshou.data import Collector, CollectStats, VectorReplayBuffer
    from tianshou.env import DummyVectorEnv
    from tianshou.trainer import OffPolicyTrainerParams

    torch.manual_seed(0)
    np.random.seed(0)  # noqa: NPY002 (Tianshou's epsilon-greedy draws from numpy's global RNG)
    env = tianshou_recipe_env(max_cycles=20)
    sample = Batch([env.reset(seed=0)[0]["obs"]])
    algorithms: list[OffPolicyAlgorithm] = []
    for _ in env.agents:
        net = UsersCNN(int(env.action_space.n))
        net(sample)  # materialise the lazy layer
        policy = DiscreteQLearningPolicy(model=net, action_space=env.action_space, eps_training=0.2)
        algorithms.append(DQN(policy=policy, optim=AdamOptimizerFactory(lr=1e-3), target_update_freq=20))
    algorithm = MultiAgentOffPolicyAlgorithm(algorithms=algorithms, env=env)
    train_envs = DummyVectorEnv([lambda: tianshou_recipe_env(max_cycles=20) for _ in range(2)])
    test_envs = DummyVectorEnv([lambda: tianshou_recipe_env(max_cycles=20)])
    train_envs.seed(0)
    test_envs.seed(1)
    buffer = VectorReplayBuffer(1024, len(train_envs))
    try:
        result = algorithm.run_training(
            OffPolicyTrainerParams(
                training_collector=Collector[CollectStats](algorithm, train_envs, buffer, exploration_noise=True),
                test_collector=Collector[CollectStats](algorithm, test_envs),
                max_epochs=1,
                epoch_num_steps=400,  # 50 env steps: episodes end, and the epsilon-greedy switcher switches
                collection_step_num_env_steps=40,
                test_step_num_episodes=1,
                batch_size=8,
                update_step_num_gradient_steps_per_sample=0.1,
                multi_agent_return_reduction=lambda returns: returns[:, 0],
                show_progress=False,
                verbose=False,
            )
        )
    finally:
        train_envs.close()
        test_envs.close()
    assert result.train_step >= 400 and result.train_episode >= 1 and result.update_step >= 1
    assert np.isfinite(result.best_reward)


def test_tianshous_own_recipe_collects_over_three_cameras():
    """``cycle`` keeps every agent's Discrete(3), so Tianshou's recipe takes three cameras, and its
    buffer stacks the infos of all three."""
    from tianshou.data import Collector, CollectStats, VectorReplayBuffer
    from tianshou.env import DummyVectorEnv

    from marl_switch.integrations.tianshou import multi_agent_dqn
    from tests.envs.camera_sets import THREE_CAMERAS

    def build():
        return tianshou_recipe_env(max_cycles=20, sim=THREE_CAMERAS, switcher_actions="cycle")

    envs = DummyVectorEnv([build for _ in range(2)])
    envs.seed([0, 1])
    algorithm = multi_agent_dqn(build())
    buffer = VectorReplayBuffer(800, len(envs))
    Collector[CollectStats](algorithm, envs, buffer).collect(n_step=400, random=True, reset_before_collect=True)
    envs.close()
    filled = buffer.sample_indices(0)
    assert {str(camera) for camera in buffer.info.camera[filled]} == {"head", "hand", "front"}
    assert buffer.info.cube_centroid.front.shape[1:] == (2,)
    direct = make_env(sim=THREE_CAMERAS, switcher_actions="direct", max_cycles=4)  # Discrete(3) at K = 3 too
    assert direct.action_space.n == 3
    direct.close()
