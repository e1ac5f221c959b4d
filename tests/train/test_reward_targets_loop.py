"""Reward prediction and distance-to-go in the loop (issue 42): the labels come from the episode's
rewards alone, and a run with them resumes exactly.

Rejects a distance to go summed from the wrong end or shifted by a step, one read from the true
distances, labels given before the episode ended, and a resumed run that drifts.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from marl_switch.train.policy import LearnedPolicy
from marl_switch.train.trainer import train
from tests.train.helpers import FAST, fast, one_learning_episode

TO_GO = dataclasses.replace(FAST.learner, distance_to_go_weight=0.1)


def test_a_finished_episode_labels_each_step_with_the_sum_of_its_rewards_from_that_step_on(monkeypatch):
    """d_k - d_T from the env's own tip and cube distances, recomputed here, equals the stored label
    of x_k (up to float32 rounding of the rewards); the labels arrive when the episode ends."""
    config = fast(variant="head", learner=TO_GO)
    unlabelled_before_the_end: list[bool] = []

    def look(policy: LearnedPolicy) -> None:
        stored = policy.learner.buffers["head"].state_dict()["arrays"]["to_go"]
        unlabelled_before_the_end.append(bool(np.isnan(stored).all()))

    policy, recorded = one_learning_episode(config, monkeypatch, before_step=look)
    assert policy.distance_to_go and policy.hindsight is None
    distances = [float(np.linalg.norm(np.asarray(i["cube"]) - np.asarray(i["end_effector"]))) for i in recorded.infos]
    buffer = policy.learner.buffers["head"]
    steps = FAST.env.max_cycles
    assert len(distances) == steps + 1 and all(unlabelled_before_the_end)
    stored = buffer.state_dict()["arrays"]["to_go"]
    expected = np.array(distances[:-1]) - distances[-1]
    assert stored.shape == (steps,) and np.isfinite(stored).all()
    np.testing.assert_allclose(stored, expected, atol=1e-5)
    assert np.ptp(stored) > 0.01  # the labels differ from step to step (not one episode total)


def test_a_run_with_reward_prediction_and_distance_to_go_resumes_exactly(tmp_path):
    learner = dataclasses.replace(TO_GO, reward_prediction_weight=0.1)
    config = fast(variant="switching", episodes=4, checkpoint_every=2, learner=learner)
    train(config, tmp_path / "whole", progress=False)
    train(dataclasses.replace(config, episodes=2), tmp_path / "split", progress=False)
    train(config, tmp_path / "split", resume=True, progress=False)
    assert (tmp_path / "whole" / "metrics.csv").read_bytes() == (tmp_path / "split" / "metrics.csv").read_bytes()
