"""Learning happens: short runs beat the random policy on the same held-out episodes.

A simpler setting than the default keeps this in test time: marl-switch v0's task (the
``v0`` preset: bare flange, centre-crop images, the open table, one start distribution;
the budgets below were measured on it) with a static cube, 40 x 40 images, kinematic
joints and smaller heads. Runs are seeded, but float rounding differs
between CPUs and a few thousand DQN updates amplify it, so a run's outcome is fixed only
per platform: the budgets and margins below hold for every seed tried. Measured while
choosing them (greedy evaluation, 10 held-out episodes; random policy: return -0.24 m,
tracking error 0.018):

- head-only, 250 episodes, seeds 0-6: return 0.16 to 0.41 m;
- switching, 500 episodes, seeds 0-5: tracking error 0.0043 to 0.0093 (0.24 to 0.52 of
  random's). Its greedy return still varies widely at this budget (-0.20 to 0.40 m), so
  the reward claim is the head-only test's, and this one asserts the paper's eq. 15.

Neither test needs a policy that reads the cube: with a static cube a memorised reach
lowers the tracking error and earns reward. The closed-loop test does: the privileged
``state`` variant (the cube's position beside the joint angles) with 4 updates per trigger,
150 episodes, must get the closed-loop verdict (each held-out episode beside a twin with
another cube: actions that differ, a final flange that follows the cube), which an
open-loop policy cannot. Measured, seeds 0-3: follow gain 1.48, 0.72, 0.41 and 0.61,
reward 0.46, 0.33, 0.29 and 0.27 m, all closed-loop; with one update per trigger (the
paper's) seed 0 was only reactive (follow gain 0.08).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from marl_switch.agents.config import LearnerConfig, NetworkConfig
from marl_switch.envs.presets import task_preset
from marl_switch.train import TrainConfig, evaluate, train
from marl_switch.train.config import Variant
from marl_switch.train.trainer import CHECKPOINT, Evaluation

SIMPLE = TrainConfig(
    episodes=100,
    seed=0,
    tensorboard=False,
    checkpoint_every=1000,
    env=task_preset(
        "v0",
        image_size=(40, 40),
        cube=dataclasses.replace(task_preset("v0").cube, model="static"),
        sim=dataclasses.replace(task_preset("v0").sim, control="kinematic"),
    ),
    network=NetworkConfig(head_hidden=(64, 32)),
    learner=LearnerConfig(epsilon_decay=0.97),
)
EPISODES = 10


def trained(agent: Variant, episodes: int, folder: Path) -> Evaluation:
    config = dataclasses.replace(SIMPLE, variant=agent, episodes=episodes)
    train(config, folder, progress=False)
    return evaluate(folder / CHECKPOINT, episodes=EPISODES, progress=False)


@pytest.fixture(scope="module")
def random_policy(tmp_path_factory) -> Evaluation:
    return trained("random", 1, tmp_path_factory.mktemp("random"))


def test_single_camera_dqn_earns_clearly_more_reward_than_random(tmp_path, random_policy):
    learned = trained("head", 250, tmp_path)  # 12500 steps
    assert learned.mean_return > random_policy.mean_return + 0.25
    assert learned.mean_return > 0.05  # it really brings the flange closer


def test_switching_dqn_has_a_lower_tracking_error_than_random_on_a_static_cube(tmp_path, random_policy):
    learned = trained("switching", 500, tmp_path)  # 25000 steps
    assert learned.mean_tracking_error < 0.7 * random_policy.mean_tracking_error


def test_a_privileged_learner_closes_the_loop_which_an_open_loop_policy_cannot(tmp_path):
    learner = dataclasses.replace(SIMPLE.learner, updates_per_trigger=4)
    config = dataclasses.replace(SIMPLE, variant="state", episodes=150, learner=learner)
    train(config, tmp_path, progress=False)
    result = evaluate(tmp_path / CHECKPOINT, episodes=EPISODES, progress=False)
    assert result.closed_loop is not None
    assert result.closed_loop.verdict == "closed-loop", result.closed_loop.describe()
    assert result.mean_return > 0.1
