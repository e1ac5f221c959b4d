"""The closed-loop check: hand-made traces, and policies that are known to ignore or follow the cube."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from examples import scripted_reach
from marl_switch.control.interface import Controller
from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import SWITCHER
from marl_switch.envs.system import SystemView
from marl_switch.train import evaluate, train
from marl_switch.train.closed_loop import (
    ClosedLoopCriteria,
    EpisodeTrace,
    camera_on_cube,
    pair_figures,
    spread,
    summarize,
    twin_options,
)
from marl_switch.train.config import TWIN_SEED
from marl_switch.train.episode import play
from marl_switch.train.trainer import CHECKPOINT
from tests.train.helpers import fast


def info(camera: str, head: bool, hand: bool, flange=(0.0, 0.0, 0.0), cube=(0.0, 0.0, 0.0)) -> dict[str, Any]:
    return {"camera": camera, "cube_visible": {"head": head, "hand": hand}, "end_effector": flange, "cube": cube}


def test_pair_figures_hand_worked():
    a, b = EpisodeTrace(), EpisodeTrace()
    a.start(np.zeros(14))
    b.start(np.zeros(14))
    a.record([0] * 7, info("head", True, False), info("hand", False, True))
    a.record([1] * 7, info("hand", False, True), info("hand", False, True))
    a.record([2] * 7, info("hand", True, True), info("head", True, True, flange=(0.1, 0.0, 0.0), cube=(0.2, 0.0, 0.0)))
    b.record([0] * 7, info("head", True, False), info("head", True, False))
    b.record([1] * 6 + [0], info("head", True, False), info("hand", True, False, cube=(-0.2, 0.0, 0.0)))
    row = pair_figures(a, b)
    assert row["twin_shared_steps"] == 2  # b ended after 2 steps (e.g. success)
    assert row["twin_action_divergence"] == 0.5  # step 1 differs in joint 6
    assert row["twin_camera_divergence"] == 0.5  # next cameras: (hand, hand) vs (head, hand)
    assert row["twin_flange_separation"] == pytest.approx(0.1)
    assert row["twin_cube_separation"] == pytest.approx(0.4)
    assert row["twin_follow_dot"] == pytest.approx(0.1 * 0.4)
    # a's one-camera steps: 0 (head sees it, hand chosen: miss) and 1 (hand sees it, hand chosen: hit)
    assert camera_on_cube(a) == 0.5
    assert camera_on_cube(b) == 0.5  # head saw it both times; chosen: head, then hand
    fixed = EpisodeTrace()
    fixed.record([0] * 7, info("head", True, False), info("head", True, False))
    assert math.isnan(camera_on_cube(fixed))  # never changed camera: a fixed-camera agent
    assert row["final_flange_x"] == pytest.approx(0.1) and row["final_cube_x"] == pytest.approx(0.2)


def rows(divergence: float, dot: float, separation: float = 0.2) -> list[dict[str, float]]:
    row = dict.fromkeys(
        ("final_flange_x", "final_flange_y", "final_flange_z", "final_cube_x", "final_cube_y", "final_cube_z"), 0.0
    )
    common = {"twin_shared_steps": 10, "twin_camera_divergence": math.nan, "camera_on_cube": math.nan}
    return [
        row | common | {"twin_action_divergence": divergence, "twin_cube_separation": separation,
                        "twin_flange_separation": abs(dot) / separation, "twin_follow_dot": dot},
        row | common | {"twin_action_divergence": divergence, "twin_cube_separation": separation,
                        "twin_flange_separation": 0.0, "twin_follow_dot": 0.0, "final_cube_x": 0.2},
    ]  # fmt: skip


def test_summary_figures_and_the_three_verdicts():
    follows = summarize(rows(0.6, dot=0.2 * 0.2))  # one twin pair follows fully, the other not at all
    assert follows.follow_gain == pytest.approx(0.04 / (2 * 0.04))  # sum(dot) / sum(|dc|^2) = 0.5
    assert follows.separation_ratio == pytest.approx(0.1 / 0.2)
    assert follows.cube_spread == pytest.approx(0.1) and follows.flange_spread == 0.0
    assert follows.verdict == "closed-loop" and follows.action_divergence == pytest.approx(0.6)
    assert summarize(rows(0.6, dot=0.0)).verdict == "reactive"  # acts on the cube, does not follow it
    assert summarize(rows(0.6, dot=-0.04)).verdict == "reactive"  # flees the cube
    assert summarize(rows(0.01, dot=0.04)).verdict == "open-loop"
    assert summarize(rows(0.2, dot=0.04), ClosedLoopCriteria(min_action_divergence=0.3)).verdict == "open-loop"
    assert "verdict: closed-loop" in follows.describe().splitlines()[-1]
    assert spread(np.array([[0.0, 0, 0], [0.2, 0, 0]])) == pytest.approx(0.1)
    with pytest.raises(ValueError, match="min_follow_gain must be in"):
        ClosedLoopCriteria(min_follow_gain=1.5)


SEQUENCE = [[2, 0, 1, 2, 1, 0, 2], [0, 0, 2, 1, 1, 2, 2], [1, 2, 0, 0, 2, 1, 1]]


class FixedSequence(Controller):
    """A policy that ignores the cube: its actions follow the step count alone."""

    def __init__(self, system: SystemView) -> None:
        self.switcher = SWITCHER in system.agents

    def decide(self, observation: Any, info: Mapping[str, Any]) -> NDArray[np.int64]:
        step = int(info["step"])
        actions = list(SEQUENCE[step % len(SEQUENCE)])
        if self.switcher:
            actions.append(step % 2)
        return np.array(actions, dtype=np.int64)


def test_a_fixed_action_sequence_is_flagged_open_loop():
    env = sawyer_switch_v0.parallel_env(max_cycles=20, image_size=(24, 24), switcher_actions="binary")
    system = SystemView(env)
    fixed_sequence = FixedSequence(system)
    pairs = []
    for episode in range(3):
        trace = play(system, fixed_sequence, seed=episode)
        twin = play(system, fixed_sequence, seed=TWIN_SEED + episode, options=twin_options(trace))
        assert np.allclose(twin.start_joints, trace.start_joints)
        assert not np.allclose(twin.final_cube, trace.final_cube)  # the twin's cube went elsewhere
        pairs.append(pair_figures(trace, twin))
    env.close()
    figures = summarize(pairs)
    assert figures.action_divergence == 0.0 and figures.camera_divergence == 0.0
    assert abs(figures.follow_gain) < 0.05 and figures.cube_spread > 0.05
    assert figures.verdict == "open-loop"


def test_the_scripted_reference_controller_is_closed_loop():
    figures = scripted_reach.closed_loop_check(episodes=3, seed=0)
    assert figures.action_divergence > 0.3
    assert figures.follow_gain > 0.8  # its flange ends at the cube wherever the cube went
    assert figures.verdict == "closed-loop"


def test_evaluate_flags_the_random_policy_open_loop(tmp_path):
    """Its twins replay the same random draws, so its actions do not depend on the cube."""
    train(fast(variant="random", episodes=1), tmp_path, progress=False)
    result = evaluate(tmp_path / CHECKPOINT, episodes=2, progress=False)
    assert result.closed_loop is not None
    assert result.closed_loop.action_divergence == 0.0 and result.closed_loop.verdict == "open-loop"
    assert all(row["twin_shared_steps"] == row["steps"] for row in result.rows)
    plain = evaluate(tmp_path / CHECKPOINT, episodes=2, progress=False, closed_loop=False)
    assert plain.closed_loop is None
    common = set(plain.rows[0])
    assert [{k: r[k] for k in common} for r in result.rows] == plain.rows  # the twins change nothing else
