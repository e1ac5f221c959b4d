"""Small layouts and transitions for learner tests."""

from __future__ import annotations

import numpy as np

from marl_switch.agents import HeadLayout, LearnerConfig, NetworkConfig, SwitchingDQN, Transition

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
