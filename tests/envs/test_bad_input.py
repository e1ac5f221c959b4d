"""Bad input to the env: each error names the agent, the value and what was expected."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from marl_switch.envs import (
    EpisodeStateError,
    InvalidActionError,
    MissingActionError,
    UnknownAgentError,
    sawyer_switch_v0,
)
from marl_switch.envs.actions import JOINT_AGENTS, SWITCHER

KEEP_ALL = {**dict.fromkeys(JOINT_AGENTS, 1), SWITCHER: 1}


def test_step_before_reset(make_env):
    env = make_env()
    with pytest.raises(EpisodeStateError, match=r"step\(\) called before reset\(\)"):
        env.step(KEEP_ALL)
    with pytest.raises(EpisodeStateError, match=r"state\(\) called before reset\(\)"):
        env.state()


def test_step_after_the_episode_ended(make_env):
    env = make_env(max_cycles=1)
    env.reset(seed=0)
    env.step(KEEP_ALL)
    with pytest.raises(EpisodeStateError, match=r"after the episode ended; call reset\(\)"):
        env.step(KEEP_ALL)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (3, r"'joint_4' must be in Discrete\(3\) \(0 decrease, 1 keep, 2 increase\); got 3"),
        (0.5, r"'joint_4' must be an integer in Discrete\(3\).*got 0.5"),
        (float("nan"), r"'joint_4' must be an integer.*got nan"),
        ("up", r"'joint_4' must be an integer.*got 'up' \(str\)"),
    ],
)
def test_bad_action_values(make_env, value, message):
    env = make_env()
    env.reset(seed=0)
    with pytest.raises(InvalidActionError, match=message):
        env.step({**KEEP_ALL, "joint_4": value})


def test_unknown_agent(make_env):
    env = make_env(cameras="head")
    env.reset(seed=0)
    with pytest.raises(UnknownAgentError, match=r"unknown agent\(s\) \['switcher'\]; live agents are \['joint_0'"):
        env.step(KEEP_ALL)
    with pytest.raises(UnknownAgentError, match=r"unknown agent 'joint_7'; this env's agents are"):
        env.observation_space("joint_7")


def test_missing_agents_error_by_default_and_noop_on_request(make_env):
    env = make_env()
    env.reset(seed=0)
    partial = {agent: 2 for agent in JOINT_AGENTS[:5]}
    with pytest.raises(MissingActionError, match=r"no action for agent\(s\) \['joint_5', 'joint_6', 'switcher'\]"):
        env.step(partial)
    lenient = make_env(missing_actions="noop")
    observations, _ = lenient.reset(seed=0)
    before = observations["joint_0"]["joints"].copy()
    observations, _, _, _, infos = lenient.step(partial)
    after = observations["joint_0"]["joints"]
    np.testing.assert_allclose(after[5:], before[5:], atol=5e-3)  # missing joints kept still
    assert infos["joint_6"]["action"] == 1 and infos[SWITCHER]["action"] == 1
    assert observations["joint_0"]["camera"] == 0


def test_actions_must_be_a_dict(make_env):
    env = make_env()
    env.reset(seed=0)
    with pytest.raises(TypeError, match="actions must be a dict of agent name -> action, got list"):
        env.step([1] * 8)


def test_bad_reset_options(make_env):
    env = make_env()
    with pytest.raises(ValueError, match=r"cube_position must be \(x, y\) inside the workspace"):
        env.reset(options={"cube_position": (2.0, 0.0)})
    with pytest.raises(ValueError, match="joint_angles must be 7 angles within the joint limits"):
        env.reset(options={"joint_angles": [0.0] * 6})
    with pytest.raises(ValueError, match=r"camera must be one of \('head', 'hand'\); got 'tail'"):
        env.reset(options={"camera": "tail"})
    head_only = make_env(cameras="head")
    with pytest.raises(ValueError, match="camera needs cameras='switch'"):
        head_only.reset(options={"camera": "hand"})


def test_unknown_reset_options_are_ignored_with_a_warning(make_env):
    env = make_env()
    with pytest.warns(UserWarning, match=r"ignoring unknown reset option\(s\) \['cube'\]; valid options are"):
        env.reset(options={"cube": (0.5, 0.0)})


def test_bad_construction_arguments():
    with pytest.raises(ValueError, match=r"render_mode must be None or one of \['human', 'rgb_array'\], got 'ansi'"):
        sawyer_switch_v0.parallel_env(render_mode="ansi")
    with pytest.raises(TypeError, match="config must be a SawyerSwitchConfig, got dict"):
        sawyer_switch_v0.parallel_env(config={"max_cycles": 3})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"max_cycles must be an integer >= 1, got -3"):
        sawyer_switch_v0.parallel_env(max_cycles=-3)


def test_human_render_without_a_display_warns_once_and_draws_nothing(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    with pytest.warns(UserWarning, match=r"no display was found.*use render_mode='rgb_array'") as caught:
        env = sawyer_switch_v0.parallel_env(render_mode="human", max_cycles=3)
    assert len(caught) == 1
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no more warnings: once is enough
        assert env.render() is None
        env.step(dict.fromkeys(env.agents, 1))  # human mode renders every step: nothing, silently
    assert env._viewer is None  # no window was opened
    env.close()
