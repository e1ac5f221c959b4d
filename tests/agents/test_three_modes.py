"""Algorithm 1 over three camera modes: the cross-mode bootstrap takes the target network of the
mode switched to, each mode keeps its own buffer and is updated when that buffer grows by D, and
a checkpoint carries all three. Each test names the wrong version ("mutant") it rejects."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from marl_switch.agents import LearnerConfig, SwitchingDQN
from marl_switch.agents.networks import HeadLayout
from marl_switch.agents.replay import Batch
from tests.agents.helpers import TINY_NETWORK, transition
from tests.agents.test_learning_rules import AnalyticQ, expected_targets, stacked

MODES = ("head", "hand", "front")
SCALES = {"head": 1.0, "hand": -3.0, "front": 2.5}
"""Distinct scales per mode, so that any other mode's target gives other numbers."""
SWITCHER = 7


def three_mode_learner(**fields) -> SwitchingDQN:
    """Seven joint heads and a switcher with one action per camera (``direct`` at K = 3)."""
    heads = (3,) * 7 + (3,)
    layout = HeadLayout(
        image_shape=(16, 16, 1),
        joint_low=(-3.0,) * 7,
        joint_high=(3.0,) * 7,
        head_actions=heads,
        sigmoid_heads=(False,) * 8,
    )
    return SwitchingDQN(
        layout, MODES, switcher_head=SWITCHER, network=TINY_NETWORK, learner=LearnerConfig(**fields), seed=0
    )


def batch_over_three_modes() -> Batch:
    rng = np.random.default_rng(3)
    rows = [(0, 0.1, False), (2, -0.2, False), (1, 0.3, False), (2, 0.05, True), (0, 0.0, False), (1, 0.2, False)]
    return stacked(
        [transition(rng, next_mode=mode, reward=reward, intrinsic=0.3, terminated=done) for mode, reward, done in rows]
    )


def targets_by_hand(batch: Batch, head_actions, gamma: float, switcher_gamma: float, mode_of) -> torch.Tensor:
    """y = r + gamma * (1 - done) * max_a' Q_target[mode_of(next_mode)](x', a'), in numpy."""
    scales = [SCALES[mode_of(index)] for index in range(len(MODES))]
    targets: torch.Tensor = expected_targets(batch, head_actions, gamma, switcher_gamma, SWITCHER, scales=scales)
    return targets


def test_each_sample_bootstraps_under_the_target_network_of_the_mode_it_switched_to():
    """Rejects bootstrapping from a wrong mode's network: the mode collected in, a fixed mode, or
    the next index over (a mutant that maps 0, 1, 2 to 1, 2, 0); all give other numbers here."""
    dqn = three_mode_learner(gamma=0.5, switcher_gamma=0.2)
    for mode in MODES:
        dqn.target[mode] = AnalyticQ(SCALES[mode], dqn.layout.head_actions)  # type: ignore[assignment]
    batch = batch_over_three_modes()
    right = targets_by_hand(batch, dqn.layout.head_actions, 0.5, 0.2, lambda index: MODES[index])
    torch.testing.assert_close(dqn.targets(batch), right, atol=1e-5, rtol=0)
    for name, wrong_mode in (
        ("the next mode over", lambda index: MODES[(index + 1) % 3]),
        ("always head", lambda index: "head"),
        ("front taken as hand", lambda index: MODES[min(index, 1)]),
    ):
        wrong = targets_by_hand(batch, dqn.layout.head_actions, 0.5, 0.2, wrong_mode)
        assert not torch.allclose(wrong, right, atol=1e-3), f"the stubs must tell {name} apart"


def test_every_mode_keeps_its_own_buffer_and_is_updated_when_it_grows_by_d(monkeypatch):
    """Rejects: a mode's transitions dropped or stored in another mode's buffer; one count over all
    modes; updating a mode whose buffer did not grow."""
    dqn = three_mode_learner(batch_size=3, buffer_capacity=32)
    calls: list[tuple[str, tuple[int, ...]]] = []

    def update(mode: str, batch: Batch) -> float:
        assert len(batch.reward) == 3
        calls.append((mode, tuple(dqn.buffers[m].added for m in MODES)))
        return 0.0

    monkeypatch.setattr(dqn, "update", update)
    rng = np.random.default_rng(7)
    plan = ["head", "front", "front", "hand", "front", "head", "hand", "head", "hand", "front", "front", "front"]
    rewards: dict[str, list[float]] = {mode: [] for mode in MODES}
    for step, mode in enumerate(plan):
        reward = 0.01 * step
        rewards[mode].append(reward)
        dqn.store(mode, transition(rng, next_mode=MODES.index(mode), reward=reward))
    assert tuple(dqn.buffers[m].added for m in MODES) == (3, 3, 6)
    # front reaches 3 at step 4 and 6 at step 11; head 3 at step 7; hand 3 at step 8
    assert calls == [("front", (1, 1, 3)), ("head", (3, 2, 3)), ("hand", (3, 3, 3)), ("front", (3, 3, 6))]
    for mode in MODES:  # each buffer holds exactly its own mode's transitions
        buffer = dqn.buffers[mode]
        held = buffer.sample(len(buffer)).reward  # all of it, in some order
        np.testing.assert_allclose(np.sort(held), np.sort(rewards[mode]), rtol=1e-6, err_msg=mode)


def test_a_checkpoint_carries_all_three_modes_and_refuses_two(tmp_path):
    """Rejects a state that saves or restores only the first two modes' networks."""
    dqn = three_mode_learner(batch_size=2, buffer_capacity=16)
    rng = np.random.default_rng(0)
    for step in range(6):
        dqn.store(MODES[step % 3], transition(rng, next_mode=step % 3))
    state = dqn.state_dict()
    restored = three_mode_learner(batch_size=2, buffer_capacity=16)
    restored.load_state_dict(state)
    for mode in MODES:
        for name, value in dqn.online[mode].state_dict().items():
            torch.testing.assert_close(restored.online[mode].state_dict()[name], value, rtol=0, atol=0)
    front = dqn.online["front"].state_dict()
    assert any(not torch.equal(front[name], value) for name, value in dqn.online["head"].state_dict().items()), (
        "the three networks were trained apart"
    )
    two = SwitchingDQN(
        dqn.layout, ("head", "hand"), switcher_head=SWITCHER, network=TINY_NETWORK, learner=dqn.config, seed=0
    )
    with pytest.raises(ValueError, match=r"checkpoint has networks for modes \['head', 'hand', 'front'\]"):
        two.load_state_dict(state)
