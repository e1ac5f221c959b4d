"""Auxiliary targets made from the reward alone (issue 42): reward prediction
(``LearnerConfig.reward_prediction_weight``) and distance-to-go (``distance_to_go_weight``).

Each test rejects a named wrong version: a head built before the Q heads (it would change the
paper's initial weights), a reward head blind to the actions, a target left unstandardised or
standardised by the minibatch instead of the buffer, unlabelled rows counted in the loss, a loss
that reaches the Q heads, a head that is never trained, and a checkpoint that forgets the labels.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from torch.nn import functional

from marl_switch.agents import LearnerConfig, SwitchingDQN
from marl_switch.agents.networks import QNetwork
from marl_switch.agents.replay import ReplayBuffer, Transition
from marl_switch.train.config import TrainConfig
from tests.agents.helpers import TINY_NETWORK, assert_only_the_trunk_moves_differently, layout, transition


def reward_learner(*, reward: float = 0.0, to_go: float = 0.0, seed: int = 0, **fields) -> SwitchingDQN:
    return SwitchingDQN(
        layout(),
        ("head", "hand"),
        switcher_head=7,
        network=TINY_NETWORK,
        learner=LearnerConfig(reward_prediction_weight=reward, distance_to_go_weight=to_go, **fields),
        seed=seed,
    )


def weights(option: str, weight: float) -> tuple[float, float]:
    """``reward_learner``'s (reward, to_go) weights with only ``option`` (``reward`` or ``to_go``) on."""
    return (weight if option == "reward" else 0.0, weight if option == "to_go" else 0.0)


def bright_pixel(rng: np.random.Generator) -> Transition:
    """A terminal transition whose image holds one bright pixel; its reward is +1 when joint 0's action
    moves towards the pixel's column (action 2 for the right half, 0 for the left), -1 away and 0 for
    keep; its distance to go is the pixel's row in [0, 1]. Both are read from the image and actions."""
    base: Transition = transition(rng, terminated=True)
    image = np.zeros((16, 16, 1), np.uint8)
    row, column = rng.integers(0, 16, 2)
    image[row, column] = 255
    towards = 2 if column >= 8 else 0
    action = int(base.actions[0])
    reward = 0.0 if action == 1 else (1.0 if action == towards else -1.0)
    return dataclasses.replace(base, image=image, reward=reward, to_go=float(row) / 15)


def test_without_the_options_the_network_and_its_initial_weights_are_the_papers():
    plain, both = reward_learner(), reward_learner(reward=0.1, to_go=0.1)
    assert plain.online["head"].reward_head is None and plain.online["head"].to_go_head is None
    assert both.online["head"].reward_head is not None and both.online["head"].to_go_head is not None
    plain_weights = plain.online["head"].state_dict()
    for name, value in both.online["head"].state_dict().items():
        if not name.startswith(("reward_head.", "to_go_head.")):
            assert torch.equal(value, plain_weights[name]), name
    target_names = set(both.target["head"].state_dict())  # a target bootstraps Q-values only
    assert target_names == set(plain.target["head"].state_dict())


def test_the_one_hot_of_the_actions_puts_each_heads_action_in_its_own_block():
    network = QNetwork(layout(), TINY_NETWORK, reward_head=True)
    actions = torch.tensor([[0, 1, 2, 0, 1, 2, 0, 1], [2, 2, 2, 2, 2, 2, 2, 0]])
    expected = np.zeros((2, 7 * 3 + 2), np.float32)
    for row, taken in enumerate(actions.tolist()):
        for head, action in enumerate(taken):
            expected[row, 3 * head + action] = 1.0
    np.testing.assert_array_equal(network.one_hot(actions).numpy(), expected)


def test_the_reward_head_reads_the_actions_taken():
    network = QNetwork(layout(), TINY_NETWORK, reward_head=True)
    images = torch.zeros((2, 16, 16, 1), dtype=torch.uint8)
    joints = torch.zeros((2, 7))
    actions = torch.tensor([[0] * 8, [2] * 7 + [1]])
    outputs = network.forward_for_training(images, joints, actions)
    assert outputs.reward is not None and outputs.reward.shape == (2,)
    assert not torch.equal(outputs.reward[0], outputs.reward[1])  # same image and joints, other actions
    with pytest.raises(ValueError, match="needs the actions taken"):
        network.forward_for_training(images, joints)


def test_the_reward_loss_is_the_squared_error_against_rewards_standardised_by_the_buffer():
    """The loss, recomputed here from the head's output and the buffer's rewards (numpy mean and
    standard deviation over every reward held, not the minibatch's)."""
    rng = np.random.default_rng(1)
    dqn = reward_learner(reward=0.1, batch_size=4, buffer_capacity=32)
    for k in range(20):
        dqn.buffers["head"].add(transition(rng, reward=0.01 * k - 0.05))
    batch = dqn.buffers["head"].sample(4)
    held = 0.01 * np.arange(20, dtype=np.float32) - 0.05
    target = (batch.reward.astype(np.float64) - held.astype(np.float64).mean()) / held.astype(np.float64).std()
    with torch.no_grad():
        outputs = dqn.online["head"].forward_for_training(
            torch.from_numpy(batch.image), torch.from_numpy(batch.joints), torch.from_numpy(batch.actions)
        )
    assert outputs.reward is not None
    expected = functional.mse_loss(outputs.reward, torch.from_numpy(target.astype(np.float32)))
    assert dqn.auxiliary_error("head", batch, "reward") == pytest.approx(float(expected), rel=1e-6)


def test_the_distance_to_go_loss_counts_only_labelled_rows_standardised_by_the_labelled_ones():
    rng = np.random.default_rng(2)
    dqn = reward_learner(to_go=0.1, batch_size=4, buffer_capacity=32)
    labels = [0.5, float("nan"), 0.2, float("nan"), 0.1, 0.4]
    for label in labels:
        dqn.buffers["head"].add(dataclasses.replace(transition(rng), to_go=label))
    batch = dqn.buffers["head"].sample(6)
    finite = np.array([label for label in labels if np.isfinite(label)])
    rows = np.isfinite(batch.to_go)
    target = (batch.to_go[rows] - finite.mean()) / finite.std()
    with torch.no_grad():
        outputs = dqn.online["head"].forward_for_training(
            torch.from_numpy(batch.image), torch.from_numpy(batch.joints), torch.from_numpy(batch.actions)
        )
    assert outputs.to_go is not None
    expected = functional.mse_loss(outputs.to_go[torch.from_numpy(rows)], torch.from_numpy(target.astype(np.float32)))
    assert dqn.auxiliary_error("head", batch, "to_go") == pytest.approx(float(expected), rel=1e-5)


@pytest.mark.parametrize("option", ["reward", "to_go"])
def test_each_loss_trains_the_trunk_and_leaves_the_q_heads_as_the_td_loss_moves_them(option):
    rng = np.random.default_rng(4)
    source = reward_learner(batch_size=8, buffer_capacity=16)
    for _ in range(8):
        source.buffers["head"].add(bright_pixel(rng))
    batch = source.buffers["head"].sample(8)
    plain = reward_learner(batch_size=8, buffer_capacity=16)
    reward, to_go = weights(option, 0.1)
    other = reward_learner(reward=reward, to_go=to_go, batch_size=8, buffer_capacity=16)
    for _ in range(8):  # the same buffer contents: the standardiser's statistics
        other.buffers["head"].add(bright_pixel(np.random.default_rng(4)))
    assert_only_the_trunk_moves_differently(plain, other, batch)


@pytest.mark.parametrize("option", ["reward", "to_go"])
def test_each_head_learns_what_the_image_and_the_actions_say(option):
    """Updates bring the head's held-out error well below that of predicting the mean (the
    standardised target's variance, 1): rejects a head that is never trained or reads another field."""
    rng = np.random.default_rng(0)
    reward, to_go = weights(option, 1.0)
    dqn = reward_learner(reward=reward, to_go=to_go, batch_size=32, buffer_capacity=512, learning_rate=0.003)
    for _ in range(512):
        dqn.buffers["head"].add(bright_pixel(rng))
    test_batch = dqn.buffers["head"].sample(256)
    before = dqn.auxiliary_error("head", test_batch, option)
    for _ in range(400):
        dqn.update("head", dqn.buffers["head"].sample(32))
    held_out = [bright_pixel(rng) for _ in range(256)]
    probe = ReplayBuffer(256, image_shape=(16, 16, 1), n_joints=7, n_heads=8, seed=0)
    for item in held_out:
        probe.add(item)
    after = dqn.auxiliary_error("head", probe.sample(256), option)
    assert before > 0.5 and after < 0.35


def test_a_buffer_labels_distances_to_go_keeps_them_in_checkpoints_and_loads_old_ones_unlabelled():
    rng = np.random.default_rng(3)
    buffer = ReplayBuffer(4, image_shape=(16, 16, 1), n_joints=7, n_heads=8, seed=0)
    serials = [buffer.add(transition(rng)) for _ in range(5)]
    assert np.isnan(buffer.state_dict()["arrays"]["to_go"]).all()
    assert buffer.label(serials, np.array([0.5, 0.4, 0.3, 0.2, 0.1]), target="to_go") == 4
    state = buffer.state_dict()
    np.testing.assert_allclose(state["arrays"]["to_go"], [0.1, 0.4, 0.3, 0.2])  # serial 4 took slot 0
    restored = ReplayBuffer(4, image_shape=(16, 16, 1), n_joints=7, n_heads=8, seed=0)
    restored.load_state_dict(state)
    np.testing.assert_array_equal(restored.state_dict()["arrays"]["to_go"], state["arrays"]["to_go"])
    old = {**state, "arrays": {k: v for k, v in state["arrays"].items() if k != "to_go"}}
    restored.load_state_dict(old)
    assert np.isnan(restored.state_dict()["arrays"]["to_go"]).all()
    with pytest.raises(ValueError, match=r"label sets one of the targets \['privileged', 'to_go'\], got 'reward'"):
        buffer.label(serials, np.zeros(5), target="reward")


def test_bad_settings_are_refused_by_name_and_useless_ones_dropped():
    with pytest.raises(ValueError, match=r"reward_prediction_weight must be in \[0, inf\), got -1.0"):
        LearnerConfig(reward_prediction_weight=-1.0)
    with pytest.raises(ValueError, match=r"distance_to_go_weight must be in \[0, inf\), got -1.0"):
        LearnerConfig(distance_to_go_weight=-1.0)
    learner = LearnerConfig(reward_prediction_weight=0.1, distance_to_go_weight=0.1)
    for variant in ("blind", "state"):  # no image trunk to teach
        run = TrainConfig(variant=variant, learner=learner).run_learner
        assert run.reward_prediction_weight == 0 and run.distance_to_go_weight == 0
    with pytest.raises(ValueError, match="this learner has no reward output"):
        reward_learner().auxiliary_error("head", None, "reward")  # type: ignore[arg-type]


def test_an_update_standardises_by_the_scales_read_when_its_batch_was_drawn():
    """A background update runs while the loop stores more transitions: it must use the scales
    read with its batch (``learn_due`` passes them), not the buffer's when it runs. Two learners
    with the same weights and batch, one whose buffer has grown since, move the same way."""
    rng = np.random.default_rng(5)
    kept, grown = reward_learner(reward=0.1, batch_size=8), reward_learner(reward=0.1, batch_size=8)
    for k in range(16):
        item = dataclasses.replace(transition(rng), reward=0.01 * k)
        kept.buffers["head"].add(item)
        grown.buffers["head"].add(item)
    batch = kept.buffers["head"].sample(8)
    scales = kept.target_scales("head")
    assert set(scales) == {"reward"}
    for _ in range(16):  # stored after the batch was drawn: other statistics
        grown.buffers["head"].add(dataclasses.replace(transition(rng), reward=1.0))
    assert grown.target_scales("head") != scales
    kept.update("head", batch, scales)
    grown.update("head", batch, scales)
    for name, value in kept.online["head"].state_dict().items():
        assert torch.equal(value, grown.online["head"].state_dict()[name]), name
    assert reward_learner().target_scales("head") == {}  # nothing to standardise without the heads
