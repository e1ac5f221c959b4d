"""One policy interface: the learned agent and the random policy act through the same loop."""

from __future__ import annotations

from typing import get_args

import numpy as np
import pytest

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import JOINT_AGENTS, SWITCHER
from marl_switch.envs.system import SystemView
from marl_switch.experiments.figures import DISPLAY_ORDER
from marl_switch.train.episode import episode_seed, run_episode
from marl_switch.train.policy import LearnedPolicy, RandomPolicy
from marl_switch.train.trainer import build_env, build_policy
from marl_switch.train.variants import VARIANT_SPECS, VARIANTS, Variant
from tests.train.helpers import FAST, fast


def test_the_agent_kind_table_lists_every_kind_once_in_display_order():
    assert get_args(Variant) == VARIANTS
    assert all(spec.name == name for name, spec in VARIANT_SPECS.items())
    assert DISPLAY_ORDER[: len(VARIANTS)] == VARIANTS
    assert len({spec.color for spec in VARIANT_SPECS.values()}) == len(VARIANTS)


@pytest.mark.parametrize("agent", [kind for kind in VARIANTS if VARIANT_SPECS[kind].learns])
def test_each_learning_kind_maps_every_camera_its_env_reports_to_one_of_its_modes(agent):
    config = fast(variant=agent)
    env = build_env(config)
    system = SystemView(env)
    cameras = {system.reset(seed=0)[1]["camera"]}
    for _ in range(6):  # a few random steps: the switching agent's env shows both cameras
        sizes = np.array(system.action_sizes)
        cameras.add(system.step(np.arange(len(sizes)) % sizes).info["camera"])
    env.close()
    assert cameras <= set(config.network_modes)
    assert set(config.network_modes.values()) == set(config.modes)


def test_the_system_view_sends_one_action_per_agent_and_reports_the_joints_view():
    env = sawyer_switch_v0.parallel_env(max_cycles=2, switcher_actions="binary", agent_id=False)
    system = SystemView(env)
    assert system.agents == (*JOINT_AGENTS, SWITCHER) and system.action_sizes == (3,) * 7 + (2,)
    observation, info = system.reset(seed=3)
    assert info["camera"] == "head" and observation["image"].shape == (80, 80, 1)
    step = system.step(np.array([2] * 7 + [1]))
    assert step.info["camera"] == "hand" and [info["action"] for info in [step.info]] == [2]
    assert not step.terminated and not step.truncated and system.running
    step = system.step(np.array([1] * 8))
    assert step.truncated and not system.running
    env.close()


@pytest.mark.parametrize("agent", ["switching", "random"])
def test_a_policy_restored_from_its_state_replays_the_same_episode(agent):
    config = fast(variant=agent)
    system = SystemView(build_env(config))
    policy = build_policy(config, system, np.random.default_rng(5))
    assert isinstance(policy, LearnedPolicy if agent == "switching" else RandomPolicy)

    def play(index: int):
        return run_episode(
            system, policy, episode=index, env_seed=episode_seed(1, index), epsilon=0.5, learn=True, total_steps=0
        )

    play(0)
    state = policy.state_dict()
    first = play(1)
    policy.load_state_dict(state)
    again = play(1)
    system.env.close()
    assert repr(again) == repr(first)  # exact, nan included
    assert (np.isnan(first.return_int) and first.updates == 0) if agent == "random" else first.updates > 0


def test_the_learned_policy_stores_what_the_loop_saw():
    config = FAST
    system = SystemView(build_env(config))
    policy = build_policy(config, system, np.random.default_rng(0))
    assert isinstance(policy, LearnedPolicy)
    metrics = run_episode(system, policy, episode=0, env_seed=7, epsilon=1.0, learn=True, total_steps=0)
    system.env.close()
    stored = sum(len(buffer) for buffer in policy.learner.buffers.values())
    assert stored == metrics.steps == config.env.max_cycles
