"""save_state / restore_state, and deepcopy and pickle of running envs through them."""

from __future__ import annotations

import copy
import pickle
from typing import Any

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

from marl_switch.envs import EpisodeStateError, sawyer_switch_v0
from marl_switch.envs.domain import DomainConfig
from marl_switch.envs.saved_state import EnvState
from marl_switch.sim.world import SimConfig

# Every part of the saved state at work: the frame stack, the delay queue, image and
# actuation noise (the RNG), the cube's momentum, the switcher's camera, physics contacts.
RICH: dict[str, Any] = {
    "max_cycles": 40,
    "frame_stack": 3,
    "domain": DomainConfig(actuation_delay=2, actuation_noise=0.01, image_noise=4.0),
}


def action_plan(env, steps: int, seed: int = 0) -> list[dict[str, int]]:
    rng = np.random.default_rng(seed)
    return [
        {agent: int(rng.integers(int(env.action_space(agent).n))) for agent in env.possible_agents}
        for _ in range(steps)
    ]


def replay(env, plan) -> list[Any]:
    return [env.step(actions) for actions in plan]


@pytest.mark.parametrize("overrides", [RICH, {"max_cycles": 40, "sim": SimConfig(control="kinematic")}])
def test_restore_and_replay_gives_identical_steps(make_env, overrides):
    env = make_env(**overrides)
    env.reset(seed=4)
    plan = action_plan(env, 20)
    replay(env, plan[:8])
    state = env.save_state()
    first = replay(env, plan[8:])
    for _ in range(2):  # a state restores any number of times
        env.restore_state(state)
        assert data_equivalence(replay(env, plan[8:]), first)


def test_the_saved_state_is_what_changes(make_env):
    env = make_env(**RICH)
    env.reset(seed=4)
    replay(env, action_plan(env, 5))
    state = env.save_state()
    assert state.steps == 5 and len(state.distances) == 5 and len(state.frames) == 3
    assert len(state.actuation_queue) == 2 and state.agents == tuple(env.possible_agents)
    assert not any(frame.flags.writeable for frame in state.frames)
    assert np.allclose(state.world.joint_targets, env._world._arm.targets)  # the controller's live targets


def test_restore_into_another_env_and_after_the_episode_ended(make_env):
    env, other = make_env(**RICH), make_env(**RICH)
    env.reset(seed=1)
    plan = action_plan(env, 60)
    replay(env, plan[:3])
    state = env.save_state()
    first: list[Any] = []
    while env.agents:
        first.append(env.step(plan[3 + len(first)]))
    other.reset(seed=99)  # a different episode, then the saved one
    other.restore_state(state)
    assert data_equivalence(replay(other, plan[3 : 3 + len(first)]), first)
    assert other.agents == []
    env.restore_state(state)  # back into an episode that had ended
    assert env.agents == list(env.possible_agents)
    assert data_equivalence(env.step(plan[3]), first[0])


def test_state_before_reset_restores_a_fresh_env(make_env):
    env = make_env(max_cycles=5)
    fresh = env.save_state()
    env.reset(seed=0)
    env.restore_state(fresh)
    with pytest.raises(EpisodeStateError, match=r"step\(\) called before reset\(\)"):
        env.step(dict.fromkeys(env.possible_agents, 1))


def test_restore_refuses_another_config_and_other_values(make_env):
    env = make_env(max_cycles=5)
    env.reset(seed=0)
    other = make_env(max_cycles=6)
    with pytest.raises(ValueError, match="same config"):
        other.restore_state(env.save_state())
    with pytest.raises(TypeError, match="takes an EnvState from save_state\\(\\), got dict"):
        env.restore_state({"steps": 3})


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_copies_of_a_running_parallel_env_carry_on_and_branch_independently(make_env, how):
    env = make_env(**RICH)
    env.reset(seed=2)
    plan = action_plan(env, 20)
    replay(env, plan[:6])
    clone = copy.deepcopy(env) if how == "deepcopy" else pickle.loads(pickle.dumps(env))
    assert isinstance(clone.save_state(), EnvState)
    other_plan = action_plan(env, 14, seed=7)
    original = replay(env, plan[6:])  # the original goes one way ...
    branch = replay(clone, other_plan)  # ... the copy another, and that leaves the original alone
    assert not data_equivalence(branch, original)
    reference = make_env(**RICH)  # the copy continues the episode, as a restored state does
    reference.restore_state(clone.save_state())
    env.restore_state(clone.save_state())
    assert data_equivalence(replay(env, plan[:3]), replay(reference, plan[:3]))
    clone.close()


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_copies_of_a_running_aec_env_carry_on(how):
    env = sawyer_switch_v0.env(**RICH)
    env.reset(seed=3)
    rng = np.random.default_rng(5)
    agents = env.possible_agents
    for _ in range(len(agents) * 2 + 3):  # mid-cycle: some agents have acted, the rest not yet
        env.step(int(rng.integers(3)))
    clone = copy.deepcopy(env) if how == "deepcopy" else pickle.loads(pickle.dumps(env))
    actions = [int(a) for a in rng.integers(3, size=len(agents) * 3)]
    traces = []
    for candidate in (env, clone):
        trace = []
        for action in actions:  # past the end of the cycle, where the inner parallel env steps
            candidate.step(action)
            trace.append((candidate.agent_selection, *candidate.last()))
        traces.append(trace)
        candidate.close()
    assert data_equivalence(traces[0], traces[1])


def test_a_closed_env_pickles_as_a_fresh_one(make_env):
    env = make_env(max_cycles=5)
    env.reset(seed=0)
    env.close()
    clone = pickle.loads(pickle.dumps(env))
    observations, _ = clone.reset(seed=0)
    assert set(observations) == set(clone.possible_agents)
    clone.close()
    with pytest.raises(EpisodeStateError, match="closed env"):
        env.save_state()
