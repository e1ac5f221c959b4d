"""AgileRL IPPO with channels-first images (run in its own environment: see requirements.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.integrations.requirements import require

require(
    "agilerl", reason="AgileRL is not installed: it pins tensordict 0.13 and pettingzoo<1.27, see docs/integrations.md"
)
require("peft", reason="AgileRL 2.58 imports peft without declaring it: pip install peft beside it")

from examples import agilerl_ippo


@pytest.fixture
def vec_env():
    env = agilerl_ippo.make_vec_env(2, max_cycles=6)
    yield env
    env.close()


def test_ippo_groups_agents_by_prefix_and_learns(vec_env):
    agent = agilerl_ippo.make_agent(vec_env, learn_step=16)
    assert vec_env.single_observation_space("joint_0").shape == (1, 80, 80)  # channels first
    losses = agilerl_ippo.train(agent, vec_env, rollouts=1)
    assert set(losses[0]) == {"joint", "switcher"}  # one shared network for the joints
    assert all(math.isfinite(value) for value in losses[0].values())


def test_actions_reach_the_env_and_rewards_come_back(vec_env):
    agent = agilerl_ippo.make_agent(vec_env, learn_step=16)
    observations, infos = vec_env.reset(seed=1)
    action, *_ = agent.get_action(obs=observations, infos=infos)
    _, rewards, _, _, infos = vec_env.step(action)
    for agent_id in ("joint_0", "joint_6", "switcher"):
        assert np.array_equal(np.asarray(infos[agent_id]["action"]).ravel(), np.asarray(action[agent_id]).ravel())
    assert np.allclose(rewards["joint_0"], rewards["switcher"]) and np.any(np.asarray(rewards["joint_0"]) != 0)


def test_ippo_takes_three_cameras_with_one_switcher_action_per_camera():
    from tests.envs.camera_sets import THREE_CAMERAS

    env = agilerl_ippo.make_vec_env(2, max_cycles=6, sim=THREE_CAMERAS)
    try:
        assert env.single_action_space("switcher").n == 3  # direct: head, hand, front
        agent = agilerl_ippo.make_agent(env, learn_step=16)
        losses = agilerl_ippo.train(agent, env, rollouts=1)
        assert all(math.isfinite(value) for value in losses[0].values())
    finally:
        env.close()
