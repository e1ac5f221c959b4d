"""``LearnerConfig.optimizer``: Adam beside the paper's RMSprop.

Each test rejects a named wrong version: the option ignored (RMSprop either way), Adam built with
other constants than PyTorch's, RMSprop's constants silently dropped, Adam's moments lost across a
checkpoint.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from marl_switch.agents import LearnerConfig, SwitchingDQN
from tests.agents.helpers import TINY_NETWORK, layout, transition
from tests.train.helpers import FAST, fast


def learner_with(optimizer: str) -> SwitchingDQN:
    return SwitchingDQN(
        layout(),
        ("head",),
        switcher_head=7,
        network=TINY_NETWORK,
        learner=LearnerConfig(optimizer=optimizer, batch_size=8, buffer_capacity=16),  # type: ignore[arg-type]
        seed=0,
    )


def first_step(optimizer: str) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
    """(parameter moves, gradients) of one update from the seeded initial weights on one minibatch."""
    dqn, rng = learner_with(optimizer), np.random.default_rng(3)
    for _ in range(8):
        dqn.buffers["head"].add(transition(rng, terminated=True))
    batch = dqn.buffers["head"].sample(8)
    net = dqn.online["head"]
    before = {name: value.detach().clone() for name, value in net.named_parameters()}
    errors = dqn.errors("head", batch)
    net.zero_grad()
    (errors * dqn._loss_weights).mean().backward()  # type: ignore[no-untyped-call]
    grads = {name: value.grad.detach().clone() for name, value in net.named_parameters() if value.grad is not None}
    dqn.update("head", batch)
    moves = {name: value.detach() - before[name] for name, value in net.named_parameters()}
    return moves, grads


def test_adams_first_step_moves_each_weight_by_the_learning_rate_and_rmsprops_by_more():
    """Adam's first step is lr * m / sqrt(v) = lr * sign(g) (bias-corrected moments of one gradient),
    RMSprop's lr * g / sqrt((1 - rho) g^2) = lr / sqrt(0.1) * sign(g): independent of the network,
    so each is checked against its formula on every weight whose gradient is well above eps."""
    lr = LearnerConfig().learning_rate
    for optimizer, size in (("adam", lr), ("rmsprop", lr / np.sqrt(1 - LearnerConfig().rms_rho))):
        moves, grads = first_step(optimizer)
        checked = 0
        for name, grad in grads.items():
            big = grad.abs() > 1e-3
            expected = -size * torch.sign(grad[big])
            torch.testing.assert_close(moves[name][big], expected, rtol=1e-3, atol=1e-7, msg=f"{optimizer} {name}")
            checked += int(big.sum())
        assert checked > 100, optimizer


def test_rmsprops_constants_with_another_optimizer_are_refused_by_name():
    with pytest.raises(ValueError, match=r"LearnerConfig\.optimizer must be one of"):
        LearnerConfig(optimizer="sgd")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"rms_rho=0.95 is RMSprop's, but the optimizer is 'adam': leave it at 0.9"):
        LearnerConfig(optimizer="adam", rms_rho=0.95)
    with pytest.raises(ValueError, match=r"rms_eps=1e-05 is RMSprop's"):
        LearnerConfig(optimizer="adam", rms_eps=1e-5)
    assert LearnerConfig(optimizer="rmsprop", rms_rho=0.95).rms_rho == 0.95


def test_an_adam_run_resumes_exactly(tmp_path):
    """Rejects a checkpoint that drops Adam's moments or its step count."""
    from marl_switch.train.trainer import train

    config = fast(
        variant="switching", episodes=4, checkpoint_every=2, learner=dataclasses.replace(FAST.learner, optimizer="adam")
    )
    train(config, tmp_path / "whole", progress=False)
    train(dataclasses.replace(config, episodes=2), tmp_path / "split", progress=False)
    train(config, tmp_path / "split", resume=True, progress=False)
    assert (tmp_path / "whole" / "metrics.csv").read_bytes() == (tmp_path / "split" / "metrics.csv").read_bytes()
