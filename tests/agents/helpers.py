"""Small layouts and transitions for learner tests."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from marl_switch.agents import HeadLayout, LearnerConfig, NetworkConfig, SwitchingDQN, Transition
from marl_switch.agents.replay import Batch

TINY_NETWORK = NetworkConfig(conv_channels=(4, 4), kernel_sizes=(3, 3), head_hidden=(16, 8))


def layout(*, image=(16, 16, 1), switcher=True, sigmoid=True, scale=10.0) -> HeadLayout:
    heads = (3,) * 7 + ((2,) if switcher else ())
    return HeadLayout(
        image_shape=image,
        joint_low=(-3.0,) * 7,
        joint_high=(3.0,) * 7,
        head_actions=heads,
        sigmoid_heads=tuple(sigmoid and i == 7 for i in range(len(heads))),
        sigmoid_scale=scale,
    )


def learner(modes=("head", "hand"), *, switcher=True, seed=0, **learner_fields) -> SwitchingDQN:
    return SwitchingDQN(
        layout(switcher=switcher),
        modes,
        switcher_head=7 if switcher else None,
        network=TINY_NETWORK,
        learner=LearnerConfig(**learner_fields),
        seed=seed,
    )


def transition(rng: np.random.Generator, *, next_mode=0, reward=0.1, intrinsic=0.5, terminated=False, heads=8):
    return Transition(
        image=rng.integers(0, 256, (16, 16, 1), dtype=np.uint8),
        joints=rng.uniform(-1, 1, 7).astype(np.float32),
        actions=np.array([int(rng.integers(3)) for _ in range(7)] + ([int(rng.integers(2))] if heads == 8 else [])),
        reward=reward,
        intrinsic=intrinsic,
        next_image=rng.integers(0, 256, (16, 16, 1), dtype=np.uint8),
        next_joints=rng.uniform(-1, 1, 7).astype(np.float32),
        terminated=terminated,
        next_mode=next_mode,
    )


def assert_only_the_trunk_moves_differently(plain: SwitchingDQN, other: SwitchingDQN, batch: Batch) -> None:
    """One update of each on the same minibatch: the returned loss is the TD loss in both, the
    trunk moves differently in ``other`` (its extra loss reaches the trunk), and every Q head
    parameter moves exactly as in ``plain`` (RMSprop is per parameter: the extra loss does not
    reach the heads)."""
    td = (plain.errors("head", batch) * plain._loss_weights).mean().item()
    assert plain.update("head", batch) == pytest.approx(td) == pytest.approx(other.update("head", batch))
    after_plain, after_other = plain.online["head"].state_dict(), other.online["head"].state_dict()
    trunk = [name for name in after_plain if name.startswith("trunk.")]
    heads = [name for name in after_plain if name.startswith(("hidden.", "output."))]
    assert trunk and heads
    assert any(not torch.equal(after_plain[name], after_other[name]) for name in trunk)
    for name in heads:
        torch.testing.assert_close(after_other[name], after_plain[name], rtol=0, atol=1e-7)
