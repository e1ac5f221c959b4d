"""Privileged training (``LearnerConfig.privileged_auxiliary_weight``): an auxiliary head regresses
the cube's scaled x, y from the trunk's features during training; the policy acts from images alone.

Each test rejects a named wrong version: the auxiliary loss reaching the Q heads, a target from the
wrong step or unscaled, a head that learns nothing, an option that changes a network without it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from marl_switch.agents import LearnerConfig, SwitchingDQN
from marl_switch.agents.replay import Transition
from marl_switch.envs.system import SystemView
from marl_switch.train.config import TrainConfig
from marl_switch.train.episode import run_episode
from marl_switch.train.policy import LearnedPolicy
from marl_switch.train.trainer import build_env, build_policy
from tests.agents.helpers import TINY_NETWORK, assert_only_the_trunk_moves_differently, layout, transition
from tests.train.helpers import FAST, fast


def privileged_learner(weight: float = 0.1, *, seed: int = 0, **fields) -> SwitchingDQN:
    return SwitchingDQN(
        dataclasses.replace(layout(), privileged_size=2 if weight else 0),
        ("head", "hand"),
        switcher_head=7,
        network=TINY_NETWORK,
        learner=LearnerConfig(privileged_auxiliary_weight=weight, **fields),
        seed=seed,
    )


def with_target(rng: np.random.Generator) -> Transition:
    """A transition whose image holds one bright pixel, and whose target is that pixel's place in [-1, 1].
    Terminal, so that the TD targets are the rewards (random next images would make them diverge)."""
    base: Transition = transition(rng, terminated=True)
    image = np.zeros((16, 16, 1), np.uint8)
    row, column = rng.integers(0, 16, 2)
    image[row, column] = 255
    target = np.array([row, column], np.float32) / 7.5 - 1.0
    return dataclasses.replace(base, image=image, privileged=target)


def test_without_the_option_the_network_and_its_initial_weights_are_the_papers():
    """Rejects an auxiliary head built before the Q heads (it would draw their initial weights)."""
    plain, auxiliary = privileged_learner(0.0), privileged_learner(0.1)
    assert plain.online["head"].auxiliary is None and auxiliary.online["head"].auxiliary is not None
    plain_weights = plain.online["head"].state_dict()
    for name, value in auxiliary.online["head"].state_dict().items():
        if not name.startswith("auxiliary."):
            assert torch.equal(value, plain_weights[name]), name


def test_the_auxiliary_loss_trains_the_trunk_and_leaves_the_q_heads_as_the_td_loss_moves_them():
    """Same seed, same minibatch: with the auxiliary loss the trunk moves differently, every Q head
    parameter moves exactly as without it (RMSprop is per parameter), and the returned loss is the TD
    loss alone. Rejects an auxiliary head that reads detached features, and one that feeds the heads."""
    rng = np.random.default_rng(4)
    batch_source = privileged_learner(0.1, batch_size=8, buffer_capacity=16)
    for _ in range(8):
        batch_source.buffers["head"].add(with_target(rng))
    batch = batch_source.buffers["head"].sample(8)
    plain = privileged_learner(0.0, batch_size=8, buffer_capacity=16)
    auxiliary = privileged_learner(0.1, batch_size=8, buffer_capacity=16)
    assert_only_the_trunk_moves_differently(plain, auxiliary, batch)


def test_the_auxiliary_head_learns_where_a_bright_pixel_is():
    """Updates on transitions whose target is the place of the image's one bright pixel bring the
    head's held-out squared error well below that of predicting the mean (rejects a head that is
    never trained, or trained on another field)."""
    rng = np.random.default_rng(0)
    dqn = privileged_learner(1.0, batch_size=32, buffer_capacity=512, learning_rate=0.003)
    for _ in range(512):
        dqn.buffers["head"].add(with_target(rng))
    held_out = privileged_learner(1.0, batch_size=32, buffer_capacity=256, seed=1)
    for _ in range(256):
        held_out.buffers["head"].add(with_target(rng))
    test_batch = held_out.buffers["head"].sample(256)
    mean_error = float(np.mean((test_batch.privileged - test_batch.privileged.mean(axis=0)) ** 2))
    before = dqn.auxiliary_error("head", test_batch)
    for _ in range(300):
        dqn.update("head", dqn.buffers["head"].sample(32))
    after = dqn.auxiliary_error("head", test_batch)
    assert after < 0.1 * mean_error and before > 0.5 * mean_error


def test_a_policy_stores_the_cube_position_of_the_observation_it_acted_on_scaled_by_the_workspace(monkeypatch):
    """The stored target of x_k is the cube's x, y in the info that came with x_k, mapped to [-1, 1] by
    the workspace (computed here from the info and the config): rejects the next step's cube and the
    unscaled position. The network's inputs stay the joint angles (no cube)."""
    config = fast(variant="head", learner=dataclasses.replace(FAST.learner, privileged_auxiliary_weight=0.1))
    env = build_env(config)
    policy = build_policy(config, SystemView(env), np.random.default_rng(0))
    assert isinstance(policy, LearnedPolicy)
    kept: list[Transition] = []
    monkeypatch.setattr(policy.learner, "store", lambda mode, t, **_: kept.append(t))
    cubes: list[np.ndarray] = []
    real_reset, real_step = env.reset, env.step

    def recording_reset(**kwargs):
        observations, infos = real_reset(**kwargs)
        cubes.append(np.array(infos[env.possible_agents[0]]["cube"][:2]))
        return observations, infos

    def recording_step(actions):
        result = real_step(actions)
        cubes.append(np.array(result[4][env.possible_agents[0]]["cube"][:2]))
        return result

    monkeypatch.setattr(env, "reset", recording_reset)
    monkeypatch.setattr(env, "step", recording_step)
    run_episode(SystemView(env), policy, episode=0, env_seed=2, epsilon=1.0, learn=True, total_steps=0)
    env.close()
    low, high = np.asarray(config.env.workspace.low), np.asarray(config.env.workspace.high)
    assert len(kept) == FAST.env.max_cycles
    for k, stored in enumerate(kept):
        np.testing.assert_allclose(stored.privileged, 2 * (cubes[k] - low) / (high - low) - 1, atol=1e-6)
        assert stored.joints.shape == (7,)
    assert not np.allclose(kept[0].privileged, kept[-1].privileged)  # the cube moved


def test_bad_privileged_settings_are_refused_by_name_and_useless_ones_dropped():
    with pytest.raises(ValueError, match=r"privileged_auxiliary_weight must be in \[0, inf\), got -0.1"):
        LearnerConfig(privileged_auxiliary_weight=-0.1)
    weighted = dataclasses.replace(FAST.learner, privileged_auxiliary_weight=0.1)
    for variant in ("blind", "state"):  # no image trunk to teach: the run goes without the loss
        assert TrainConfig(variant=variant, learner=weighted).run_learner.privileged_auxiliary_weight == 0
    with pytest.raises(ValueError, match=r"network.auxiliary_hidden=\(64,\) shapes the auxiliary head"):
        TrainConfig(learner=FAST.learner, network=dataclasses.replace(FAST.network, auxiliary_hidden=(64,)))
    with pytest.raises(ValueError, match="needs a layout with an auxiliary target"):
        SwitchingDQN(layout(), ("head",), switcher_head=7, network=TINY_NETWORK, learner=weighted, seed=0)
    with pytest.raises(ValueError, match="privileged_size > 0 needs image_input"):
        dataclasses.replace(layout(), image_input=False, privileged_size=2)


def test_a_privileged_checkpoint_resumes_exactly(tmp_path):
    from marl_switch.train.trainer import train

    learner = dataclasses.replace(FAST.learner, privileged_auxiliary_weight=0.1)
    config = fast(variant="switching", episodes=4, checkpoint_every=2, learner=learner)
    train(config, tmp_path / "whole", progress=False)
    train(dataclasses.replace(config, episodes=2), tmp_path / "split", progress=False)
    train(config, tmp_path / "split", resume=True, progress=False)
    assert (tmp_path / "whole" / "metrics.csv").read_bytes() == (tmp_path / "split" / "metrics.csv").read_bytes()
