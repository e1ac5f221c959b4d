"""Replay buffers: ring storage, seeded sampling, one buffer per mode, Algorithm 1's schedule."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from marl_switch.agents import ReplayBuffer
from marl_switch.agents.replay import FIELDS, Batch, Transition
from tests.agents.helpers import learner, transition


def buffer(capacity=5, seed=0) -> ReplayBuffer:
    return ReplayBuffer(capacity, image_shape=(16, 16, 1), n_joints=7, n_heads=8, seed=seed)


def test_ring_keeps_the_newest_transitions():
    ring = buffer(capacity=5)
    rng = np.random.default_rng(0)
    for index in range(8):
        ring.add(transition(rng, reward=float(index)))
    assert len(ring) == 5 and ring.added == 8
    rewards = sorted(ring.sample(5).reward.tolist())
    assert rewards == [3.0, 4.0, 5.0, 6.0, 7.0]


def test_sampling_is_seeded_and_without_replacement():
    a, b = buffer(capacity=50, seed=4), buffer(capacity=50, seed=4)
    rng_a, rng_b = np.random.default_rng(1), np.random.default_rng(1)
    for index in range(50):
        a.add(transition(rng_a, reward=float(index)))
        b.add(transition(rng_b, reward=float(index)))
    first, second = a.sample(20), b.sample(20)
    assert np.array_equal(first.reward, second.reward)
    assert len(set(first.reward.tolist())) == 20
    with pytest.raises(ValueError, match="cannot sample 60 transitions from a buffer holding 50"):
        a.sample(60)


def test_state_dict_round_trip_continues_identically():
    original = buffer(capacity=10, seed=7)
    rng = np.random.default_rng(2)
    for index in range(13):
        original.add(transition(rng, reward=float(index)))
    copy = buffer(capacity=10, seed=99)
    copy.load_state_dict(original.state_dict())
    assert np.array_equal(copy.sample(4).image, original.sample(4).image)
    extra = transition(rng, reward=100.0)
    original.add(extra)
    copy.add(extra)
    assert np.array_equal(copy.sample(10).reward, original.sample(10).reward)


def test_transitions_go_to_the_buffer_of_the_mode_they_were_collected_in():
    dqn = learner(batch_size=4)
    rng = np.random.default_rng(3)
    for _ in range(3):
        dqn.store("hand", transition(rng, next_mode=0))  # collected on hand, switched to head
    assert len(dqn.buffers["hand"]) == 3 and len(dqn.buffers["head"]) == 0
    assert dqn.buffers["hand"].sample(3).next_mode.tolist() == [0, 0, 0]


def test_a_mode_updates_each_time_its_buffer_grew_by_d():
    dqn = learner(batch_size=4)
    rng = np.random.default_rng(4)
    losses: dict[str, list[bool]] = {"head": [], "hand": []}
    for step in range(24):
        mode = "head" if step % 3 else "hand"  # head gets 16 transitions, hand 8
        loss = dqn.store(mode, transition(rng))
        losses[mode].append(loss is not None)
    assert sum(losses["head"]) == 4 and sum(losses["hand"]) == 2
    assert losses["head"][3] and not any(losses["head"][:3])  # the 4th head transition triggers the first update
    assert dqn.updates == 6


def test_batch_stacks_exactly_the_transition_fields_and_storage_follows_their_types():
    assert [f.name for f in fields(Transition)] == [f.name for f in fields(Batch)] == list(FIELDS)
    buffer = ReplayBuffer(3, image_shape=(4, 5, 2), n_joints=7, n_heads=8, seed=0, privileged_size=2)
    stored = buffer.state_dict()["arrays"]
    assert {name: (array.dtype.name, array.shape[1:]) for name, array in stored.items()} == {
        "image": ("uint8", (4, 5, 2)),
        "joints": ("float32", (7,)),
        "actions": ("int64", (8,)),
        "reward": ("float32", ()),
        "intrinsic": ("float32", ()),
        "next_image": ("uint8", (4, 5, 2)),
        "next_joints": ("float32", (7,)),
        "terminated": ("bool", ()),
        "next_mode": ("int64", ()),
        "steps": ("int64", ()),
        "privileged": ("float32", (2,)),
        "to_go": ("float32", ()),
    }
