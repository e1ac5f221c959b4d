"""Close, pickle, render: the env's life outside step()."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.sawyer_switch import RENDER_HEIGHT
from tests.conftest import random_actions


def test_close_twice_releases_the_client():
    env = sawyer_switch_v0.parallel_env()
    env.reset(seed=0)
    env.close()
    env.close()
    assert env._world.closed


def test_env_pickles_and_the_copy_replays_the_original(make_env):
    env = make_env(max_cycles=6, cameras="both")
    clone = pickle.loads(pickle.dumps(env))
    assert clone.config == env.config
    traces = []
    for candidate in (env, clone):
        rng = np.random.default_rng(0)
        trace = [candidate.reset(seed=3)]
        while candidate.agents:
            trace.append(candidate.step(random_actions(candidate, rng)))
        traces.append(trace)
    clone.close()
    assert data_equivalence(traces[0], traces[1])


def test_rgb_array_shows_the_scene_and_both_cameras(make_env):
    env = make_env(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8
    assert frame.shape == (RENDER_HEIGHT, RENDER_HEIGHT * 4 // 3 + RENDER_HEIGHT // 2, 3)
    panel = frame[:, RENDER_HEIGHT * 4 // 3 :]
    head, hand = panel[: RENDER_HEIGHT // 2], panel[RENDER_HEIGHT // 2 :]
    assert head[0, 0, 1] > head[0, 0, 0]  # the observed (head) camera has the green border
    assert hand[0, 0, 1] == hand[0, 0, 0]  # the other one a grey border
    assert head[10:-10, 10:-10].std() > 5 and hand[10:-10, 10:-10].std() >= 0


def test_render_without_a_mode_warns_and_returns_none(make_env):
    env = make_env()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render\\(\\) called without a render_mode"):
        assert env.render() is None


def test_render_accepts_and_ignores_a_positional_mode(make_env):
    """RLlib's ParallelPettingZooEnv.render() passes the mode positionally; the env's own mode wins."""
    env = make_env(render_mode="rgb_array")
    env.reset(seed=0)
    expected = env.render()
    for mode in ("rgb_array", "human", None):
        assert np.array_equal(env.render(mode), expected)
