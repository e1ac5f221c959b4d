"""Algorithm 1's pieces against hand-worked values: targets, soft update, epsilon, intrinsic reward."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from marl_switch.agents import LearnerConfig, soft_update, td_target
from marl_switch.agents.exploration import epsilon_at, epsilon_greedy
from marl_switch.agents.replay import Batch
from tests.agents.helpers import learner, transition


def test_td_target_hand_worked():
    rewards = torch.tensor([[0.1, 0.5], [0.2, 0.0]])
    next_values = torch.tensor([[1.0, 2.0], [3.0, 4.0]])
    terminated = torch.tensor([False, True])
    y = td_target(rewards, next_values, terminated, gamma=0.9)
    # sample 0: 0.1 + 0.9 * 1 = 1.0, 0.5 + 0.9 * 2 = 2.3; sample 1 is terminal: rewards only
    assert torch.allclose(y, torch.tensor([[1.0, 2.3], [0.2, 0.0]]))


def constant_target(dqn, mode: str, value: float) -> None:
    """Make ``mode``'s target network output ``value`` for every action of every head."""
    net = dqn.target[mode]
    with torch.no_grad():
        net.output.weight.zero_()
        net.output.bias.fill_(value)


def stacked(transitions) -> Batch:
    names = Batch.__dataclass_fields__
    return Batch(**{name: np.stack([np.asarray(getattr(t, name)) for t in transitions]) for name in names})


def test_cross_mode_targets_use_the_mode_switched_to():
    dqn = learner(switcher=False, gamma=0.5)  # no sigmoid head: plain constants
    constant_target(dqn, "head", 1.0)
    constant_target(dqn, "hand", 5.0)
    rng = np.random.default_rng(0)
    batch = stacked(
        [
            transition(rng, next_mode=0, reward=0.1, heads=7),  # stayed on head
            transition(rng, next_mode=1, reward=0.2, heads=7),  # switched to hand
            transition(rng, next_mode=1, reward=0.3, terminated=True, heads=7),  # terminal: no bootstrap
        ]
    )
    y = dqn.targets(batch)
    expected = torch.tensor([0.1 + 0.5 * 1.0, 0.2 + 0.5 * 5.0, 0.3]).unsqueeze(1).expand(3, 7)
    assert torch.allclose(y, expected)


def test_truncated_transitions_still_bootstrap():
    dqn = learner(switcher=False, gamma=0.9)
    constant_target(dqn, "head", 2.0)
    rng = np.random.default_rng(1)
    batch = stacked([transition(rng, next_mode=0, reward=0.0, terminated=False, heads=7)])  # last step, time limit
    assert torch.allclose(dqn.targets(batch), torch.full((1, 7), 1.8))


def test_switcher_head_discounts_with_its_own_gamma():
    dqn = learner(gamma=0.5, switcher_gamma=0.0)
    constant_target(dqn, "head", 2.0)  # the switcher's sigmoid output saturates at its scale
    rng = np.random.default_rng(5)
    batch = stacked([transition(rng, next_mode=0, reward=0.0, intrinsic=0.4)])
    y = dqn.targets(batch)[0]
    assert torch.allclose(y[:7], torch.full((7,), 1.0))  # 0 + 0.5 * 2
    assert y[7].item() == pytest.approx(0.4)  # myopic switcher: no bootstrap


def test_switcher_head_learns_from_the_intrinsic_reward():
    dqn = learner(gamma=0.0, switcher_gamma=0.0)
    rng = np.random.default_rng(2)
    batch = stacked([transition(rng, reward=0.25, intrinsic=0.75)])
    y = dqn.targets(batch)[0]
    assert torch.allclose(y[:7], torch.full((7,), 0.25))
    assert y[7].item() == pytest.approx(0.75)


def test_soft_update_moves_a_tenth_of_the_way():
    online, target = torch.nn.Linear(3, 2), torch.nn.Linear(3, 2)
    before = [p.detach().clone() for p in target.parameters()]
    soft_update(target, online, 0.1)
    for new, old, source in zip(target.parameters(), before, online.parameters(), strict=True):
        assert torch.allclose(new, 0.1 * source + 0.9 * old)


def test_update_changes_only_that_modes_network_and_softly_its_target():
    dqn = learner()
    rng = np.random.default_rng(3)
    hand_before = [p.detach().clone() for p in dqn.online["hand"].parameters()]
    target_before = [p.detach().clone() for p in dqn.target["head"].parameters()]
    for _ in range(dqn.config.batch_size):
        dqn.buffers["head"].add(transition(rng))
    dqn.update("head", dqn.buffers["head"].sample(dqn.config.batch_size))
    assert all(torch.equal(a, b) for a, b in zip(dqn.online["hand"].parameters(), hand_before, strict=True))
    for new, old, online in zip(
        dqn.target["head"].parameters(), target_before, dqn.online["head"].parameters(), strict=True
    ):
        assert torch.allclose(new, 0.1 * online + 0.9 * old, atol=1e-6)


def test_epsilon_decays_exponentially_to_its_floor():
    assert epsilon_at(0, 0.1, 0.99, 0.01) == 0.1
    assert epsilon_at(10, 0.1, 0.99, 0.01) == pytest.approx(0.1 * 0.99**10)
    assert epsilon_at(1000, 0.1, 0.99, 0.01) == 0.01
    with pytest.raises(ValueError, match="episode must be >= 0"):
        epsilon_at(-1, 0.1, 0.99, 0.01)


def test_epsilon_greedy_joint_and_per_agent():
    greedy = np.array([2, 2, 2, 2, 2, 2, 2, 1])
    sizes = (3,) * 7 + (2,)
    rng = np.random.default_rng(0)
    assert np.array_equal(epsilon_greedy(greedy, sizes, 0.0, rng, joint=True), greedy)
    draws = np.array([epsilon_greedy(greedy, sizes, 1.0, rng, joint=True) for _ in range(3000)])
    assert np.all(draws[:, 7] < 2)
    np.testing.assert_allclose(np.bincount(draws[:, 0], minlength=3) / 3000, [1 / 3] * 3, atol=0.04)
    joint = np.array([epsilon_greedy(greedy, sizes, 0.5, rng, joint=True) for _ in range(3000)])
    per_agent = np.array([epsilon_greedy(greedy, sizes, 0.5, rng, joint=False) for _ in range(3000)])
    all_greedy_joint = np.mean(np.all(joint == greedy, axis=1))
    all_greedy_per_agent = np.mean(np.all(per_agent == greedy, axis=1))
    # joint coin: greedy half the time (+ random draws that happen to match); per agent: rarely all greedy
    assert all_greedy_joint > 0.45
    assert all_greedy_per_agent < 0.1


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"gamma": 1.0}, r"gamma must be in \[0, 1\)"),
        ({"batch_size": 0}, "batch_size must be an integer >= 1"),
        ({"batch_size": 64, "buffer_capacity": 32}, "batch_size=64 exceeds buffer_capacity=32"),
        ({"epsilon_min": 0.5}, "epsilon_min must be in"),
        ({"exploration": "boltzmann"}, "exploration must be one of"),
        ({"intrinsic_state": "past"}, "intrinsic_state must be one of"),
    ],
)
def test_bad_learner_config_is_refused(fields, message):
    with pytest.raises(ValueError, match=message):
        LearnerConfig(**fields)
