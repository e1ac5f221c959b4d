"""Hindsight labels in the loop (``LearnerConfig.hindsight_auxiliary_weight``, issue 42): transitions
stored unlabelled, labelled when their episode ends from its rewards and tip path alone.

Each test rejects a named wrong version: labels written over transitions that were overwritten,
unlabelled rows counted in the loss, labels read from the cube's true position, a label given to
the wrong step, and a run that does not resume exactly.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from torch.nn import functional

from marl_switch.agents import LearnerConfig
from marl_switch.agents.hindsight import label_episode
from marl_switch.agents.presets import learner_preset
from marl_switch.agents.replay import ReplayBuffer
from marl_switch.agents.switching_dqn import labelled_mse
from marl_switch.sim.scene import CUBE_CENTER_Z
from marl_switch.train.config import TrainConfig
from marl_switch.train.trainer import train
from tests.agents.helpers import transition
from tests.train.helpers import FAST, fast, one_learning_episode

HINDSIGHT = dataclasses.replace(FAST.learner, hindsight_auxiliary_weight=0.1)


def test_a_buffer_labels_the_transitions_it_still_holds_and_skips_the_overwritten():
    rng = np.random.default_rng(0)
    buffer = ReplayBuffer(4, image_shape=(16, 16, 1), n_joints=7, n_heads=8, seed=0, privileged_size=2)
    serials = [
        buffer.add(dataclasses.replace(transition(rng), privileged=np.full(2, np.nan, np.float32))) for _ in range(6)
    ]
    assert serials == list(range(6))
    labels = np.arange(12, dtype=np.float32).reshape(6, 2)
    assert buffer.label(serials, labels) == 4  # serials 0 and 1 were overwritten by 4 and 5
    stored = buffer.state_dict()["arrays"]["privileged"]
    # the ring holds serials 4, 5, 2, 3 in slots 0..3
    np.testing.assert_array_equal(stored, labels[[4, 5, 2, 3]])
    with pytest.raises(ValueError, match=r"one target of shape \(2,\) per serial \(2\), got \(2, 3\)"):
        buffer.label([4, 5], np.zeros((2, 3)))


def test_the_auxiliary_loss_counts_only_labelled_rows():
    predicted = torch.tensor([[0.1, 0.2], [0.5, -0.5], [0.3, 0.3]], requires_grad=True)
    labels = torch.tensor([[0.0, 0.0], [float("nan"), float("nan")], [1.0, 1.0]])
    expected = functional.mse_loss(predicted[[0, 2]], labels[[0, 2]])
    assert torch.equal(labelled_mse(predicted, labels), expected)
    unlabelled = labelled_mse(predicted, torch.full((3, 2), float("nan")))
    unlabelled.backward()  # type: ignore[no-untyped-call]
    assert float(unlabelled.detach()) == 0.0 and predicted.grad is not None and not predicted.grad.any()


def test_a_finished_episode_is_labelled_from_its_rewards_and_tip_path_alone(monkeypatch):
    """After one learning episode, each stored transition x_k holds the fit of the episode's tips
    (the infos' end_effector) and rewards, recomputed here with ``label_episode``, scaled by the
    workspace; the labels lie near the true cube (the fit works on the env's own rewards), and they
    are not the true cube (which the policy never reads)."""
    config = fast(variant="head", learner=HINDSIGHT)
    policy, recorded = one_learning_episode(config, monkeypatch)
    assert policy.hindsight is not None and policy.privileged_bounds is None
    tips = [np.array(info["end_effector"]) for info in recorded.infos]
    cubes = [np.array(info["cube"][:2]) for info in recorded.infos]
    rewards = recorded.rewards
    steps = FAST.env.max_cycles
    assert len(rewards) == steps  # the episode ran to the time limit (no success)
    setup = policy.hindsight
    fitted = label_episode(
        np.array(tips),
        np.array(rewards, dtype=np.float64),
        window=config.learner.hindsight_window,
        plane_z=CUBE_CENTER_Z,
        starts=setup.starts,
        max_residual=config.learner.hindsight_max_residual,
        bounds=(np.asarray(config.env.workspace.low), np.asarray(config.env.workspace.high)),
    )[:-1]
    low, high = np.asarray(config.env.workspace.low), np.asarray(config.env.workspace.high)
    stored = policy.learner.buffers["head"].state_dict()["arrays"]["privileged"]
    assert stored.shape == (steps, 2) and np.isfinite(stored).all()
    np.testing.assert_allclose(stored, 2 * (fitted - low) / (high - low) - 1, atol=1e-6)
    truth = 2 * (np.array(cubes[:steps]) - low) / (high - low) - 1
    assert np.max(np.abs(stored - truth)) < 0.25  # within a few cm of the truth
    assert not np.allclose(stored, truth, atol=1e-4)


def test_bad_hindsight_settings_are_refused_by_name_and_useless_ones_dropped():
    with pytest.raises(ValueError, match="both train the one auxiliary head: choose one label source"):
        LearnerConfig(privileged_auxiliary_weight=0.1, hindsight_auxiliary_weight=0.1)
    with pytest.raises(ValueError, match=r"hindsight_window must be an integer >= 3 \(points per fit\), got 2"):
        LearnerConfig(hindsight_window=2)
    with pytest.raises(ValueError, match=r"hindsight_max_residual must be in > 0, got 0.0"):
        LearnerConfig(hindsight_max_residual=0.0)
    for variant in ("blind", "state"):  # no image trunk to teach
        assert TrainConfig(variant=variant, learner=HINDSIGHT).run_learner.hindsight_auxiliary_weight == 0
    preset = learner_preset("hindsight")
    assert preset.hindsight_auxiliary_weight > 0 and preset.privileged_auxiliary_weight == 0


def test_a_hindsight_run_resumes_exactly(tmp_path):
    config = fast(variant="switching", episodes=4, checkpoint_every=2, learner=HINDSIGHT)
    train(config, tmp_path / "whole", progress=False)
    train(dataclasses.replace(config, episodes=2), tmp_path / "split", progress=False)
    train(config, tmp_path / "split", resume=True, progress=False)
    assert (tmp_path / "whole" / "metrics.csv").read_bytes() == (tmp_path / "split" / "metrics.csv").read_bytes()
