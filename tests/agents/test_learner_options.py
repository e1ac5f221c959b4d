"""The learner options beyond the paper, each against hand-worked values, each rejecting a named mutant.

Replay ratio (``updates_per_trigger``), n-step returns across the mode switch (``n_step``),
double DQN targets (``double_dqn``), random-shift augmentation (``augment_shift``) and the
privileged ``state`` variant's input. With every option at its default the learner is the
paper's (``benchmarks/exact_vs_commit.py`` pins that against a commit, byte for byte).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
import torch

from marl_switch.agents import LearnerConfig
from marl_switch.agents.augment import augmented, random_shift
from marl_switch.agents.nstep import NStepWindow
from marl_switch.agents.replay import Batch, Transition
from marl_switch.agents.switching_dqn import SwitchingDQN
from marl_switch.envs.system import SystemView
from marl_switch.train.episode import run_episode
from marl_switch.train.policy import LearnedPolicy
from marl_switch.train.trainer import build_env, build_learner
from tests.agents.helpers import learner, transition
from tests.agents.test_learning_rules import MODE_SCALE, AnalyticQ, analytic_q, mixed_batch, with_analytic_targets
from tests.train.helpers import FAST, fast

# -- replay ratio -------------------------------------------------------------------------------


def test_each_trigger_runs_updates_per_trigger_steps_on_minibatches_of_their_own(monkeypatch):
    """Rejects one step per trigger whatever the option, k steps on one reused minibatch, and
    steps triggered every store once a buffer holds D."""
    dqn = learner(batch_size=4, buffer_capacity=64, updates_per_trigger=3)
    batches: list[Batch] = []

    def update(mode: str, batch: Batch) -> float:
        batches.append(batch)
        return float(len(batches))

    monkeypatch.setattr(dqn, "update", update)
    rng = np.random.default_rng(0)
    losses = [dqn.store("head", transition(rng)) for _ in range(8)]
    assert len(batches) == 6  # two triggers (4th and 8th store), three steps each
    assert losses == [None, None, None, 3.0, None, None, None, 6.0]  # a trigger returns its last step's loss
    second_trigger = [frozenset(b.joints[:, 0].tolist()) for b in batches[3:]]  # 4 of the 8 transitions each
    assert len(set(second_trigger)) > 1


def test_deferred_updates_are_counted_and_credited_per_step(monkeypatch):
    """The policy credits each loss to the env whose transition made it due: with 2 steps per
    trigger the due count is 2 per trigger (rejects counting triggers, which would drop losses)."""
    dqn = learner(batch_size=2, buffer_capacity=16, updates_per_trigger=2)
    monkeypatch.setattr(dqn, "update", lambda mode, batch: 0.5)
    rng = np.random.default_rng(1)
    dqn.store("head", transition(rng), defer=True)
    assert dqn.updates_due == 0
    dqn.store("head", transition(rng), defer=True)
    assert dqn.updates_due == 2
    assert dqn.learn_due() == [0.5, 0.5]


# -- n-step returns -----------------------------------------------------------------------------


def step(index: int, *, mode_next: int, terminated: bool = False) -> Transition:
    """Transition k of an episode: rewards and images that name k, so that sums and ends can be read off."""
    image = np.full((16, 16, 1), index, np.uint8)
    return Transition(
        image=image,
        joints=np.full(7, index, np.float32),
        actions=np.full(8, index % 2, np.int64),
        reward=10.0**index,
        intrinsic=2.0**index,
        next_image=image + 1,
        next_joints=np.full(7, index + 1, np.float32),
        terminated=terminated,
        next_mode=mode_next,
    )


def test_n_step_window_sums_rewards_and_bootstraps_from_the_mode_n_steps_on():
    """Hand-worked with n = 2, gamma 0.5 and the switcher's 0.1, over an episode of three steps in
    modes head, hand, hand that ends in success. Rejects: gamma applied to the first reward; the
    joints' gamma for r_int; x_(k+1) or its mode kept instead of x_(k+n)'s; the transition filed
    under the mode n steps on; the episode's last transitions dropped or bootstrapped after success."""
    window = NStepWindow(2, gamma=0.5, switcher_gamma=0.1)
    assert window.push("head", step(0, mode_next=1), ended=False) == []
    [(mode, first)] = window.push("hand", step(1, mode_next=1), ended=False)
    assert mode == "head"
    assert first.reward == pytest.approx(1 + 0.5 * 10) and first.intrinsic == pytest.approx(1 + 0.1 * 2)
    assert first.steps == 2 and first.next_mode == 1 and not first.terminated
    assert first.image[0, 0, 0] == 0 and first.next_image[0, 0, 0] == 2 and first.next_joints[0] == 2
    assert first.actions.tolist() == [0] * 8
    ready = window.push("hand", step(2, mode_next=1, terminated=True), ended=True)
    assert [(m, t.steps, t.terminated) for m, t in ready] == [("hand", 2, True), ("hand", 1, True)]
    assert ready[0][1].reward == pytest.approx(10 + 0.5 * 100) and ready[1][1].reward == pytest.approx(100)
    assert ready[0][1].next_image[0, 0, 0] == 3 and ready[0][1].image[0, 0, 0] == 1
    assert len(window) == 0


def test_n_step_window_of_one_passes_transitions_through():
    window = NStepWindow(1, gamma=0.9, switcher_gamma=0.9)
    transitions = [step(k, mode_next=k % 2) for k in range(3)]
    assert [t for _, t in window.push("head", transitions[0], ended=False)] == [transitions[0]]
    assert window.push("hand", transitions[1], ended=True)[0][1] is transitions[1]


def test_n_step_time_limit_still_bootstraps_with_fewer_steps():
    """At a truncation the tail keeps bootstrapping (terminated False) over the steps that are left."""
    window = NStepWindow(3, gamma=0.5, switcher_gamma=0.5)
    window.push("head", step(0, mode_next=0), ended=False)
    ready = window.push("head", step(1, mode_next=1), ended=True)
    assert [(t.steps, t.terminated, t.next_mode) for _, t in ready] == [(2, False, 1), (1, False, 1)]


def test_n_step_targets_discount_the_bootstrap_by_gamma_to_the_steps():
    """y = R + gamma^steps max Q_target[next mode](x'), each head with its own gamma. Rejects gamma
    (not gamma^n) on an n-step bootstrap, and the joints' gamma for the switcher's."""
    dqn = with_analytic_targets(learner(gamma=0.5, switcher_gamma=0.2, n_step=3))
    batch = mixed_batch(np.random.default_rng(1))
    batch = dataclasses.replace(batch, steps=np.array([1, 2, 3, 2, 3]))
    y = dqn.targets(batch).numpy()
    for i in range(5):
        q = analytic_q(MODE_SCALE[("head", "hand")[batch.next_mode[i]]], batch.next_image[i : i + 1],
                       batch.next_joints[i : i + 1].astype(np.float64), dqn.layout.head_actions)[0]  # fmt: skip
        keep = 0.0 if batch.terminated[i] else 1.0
        joint = batch.reward[i] + keep * 0.5 ** batch.steps[i] * q.max(axis=1)[:7]
        switcher = batch.intrinsic[i] + keep * 0.2 ** batch.steps[i] * q[7].max()
        np.testing.assert_allclose(y[i], [*joint, switcher], atol=1e-5)


def test_an_episode_with_n_step_returns_stores_every_step_with_its_n_step_sum(monkeypatch):
    """A whole exploring episode (epsilon 1, so the same actions with n = 1 and n = 3): the n = 3
    learner stores as many transitions, each step's reward the discounted sum of the next three
    1-step rewards (fewer at the end), filed under the mode it was collected in."""

    def stored(n_step: int) -> list[tuple[str, Transition]]:
        config = fast(learner=dataclasses.replace(FAST.learner, n_step=n_step, gamma=0.5))
        env = build_env(config)
        dqn = build_learner(config, env)
        kept: list[tuple[str, Transition]] = []
        monkeypatch.setattr(dqn, "store", lambda mode, t, **_: kept.append((mode, t)))
        policy = LearnedPolicy(dqn, config.network_modes)
        run_episode(SystemView(env), policy, episode=0, env_seed=5, epsilon=1.0, learn=True, total_steps=0)
        env.close()
        return kept

    one, three = stored(1), stored(3)
    assert len(one) == len(three) == FAST.env.max_cycles
    rewards = [t.reward for _, t in one]
    for k, (mode, t) in enumerate(three):
        n = min(3, len(one) - k)
        assert mode == one[k][0] and t.steps == n
        assert t.reward == pytest.approx(sum(0.5**i * rewards[k + i] for i in range(n)), abs=1e-9)
        assert t.next_mode == one[k + n - 1][1].next_mode


def test_n_step_with_an_extrinsic_switcher_needs_one_gamma():
    with pytest.raises(ValueError, match="n_step=3 with a switcher trained on r_ext needs switcher_gamma == gamma"):
        learner(n_step=3, switcher_reward="extrinsic", switcher_gamma=0.5, gamma=0.9)


# -- double DQN ---------------------------------------------------------------------------------


def test_double_dqn_takes_the_online_argmax_valued_by_the_target():
    """Online networks stand in with the negated scale, so their argmax is the target's argmin:
    rejects the target's own max, the online network's value, and the collected mode's networks."""
    dqn = with_analytic_targets(learner(gamma=0.5, switcher_gamma=0.2, double_dqn=True))
    for mode in dqn.modes:
        dqn.online[mode] = AnalyticQ(-MODE_SCALE[mode], dqn.layout.head_actions)  # type: ignore[assignment]
    batch = mixed_batch(np.random.default_rng(3))
    values = dqn.bootstrap_values(batch).numpy()
    for i in range(5):
        scale = MODE_SCALE[("head", "hand")[batch.next_mode[i]]]
        args = (batch.next_image[i : i + 1], batch.next_joints[i : i + 1].astype(np.float64), dqn.layout.head_actions)
        target_q, online_q = analytic_q(scale, *args)[0], analytic_q(-scale, *args)[0]
        chosen = online_q.argmax(axis=1)
        np.testing.assert_allclose(values[i], target_q[np.arange(8), chosen], atol=1e-5)
        assert not np.allclose(values[i], target_q.max(axis=1))  # the mutant gives other numbers


# -- augmentation ------------------------------------------------------------------------------


def test_random_shift_crops_the_edge_padded_image_at_offsets_up_to_the_shift():
    """Each output is the input translated by (dy, dx) in [-s, s], its border repeated; different
    images get different offsets. Rejects zero padding, one offset for the batch, and shifts past s."""
    rng = np.random.default_rng(0)
    images = rng.integers(1, 256, (32, 10, 12, 1), dtype=np.uint8)
    shifted = random_shift(images, 2, np.random.default_rng(4))
    assert shifted.shape == images.shape and shifted.dtype == np.uint8
    found = []
    for original, out in zip(images, shifted, strict=True):
        matches = [
            (dy, dx)
            for dy in range(-2, 3)
            for dx in range(-2, 3)
            if np.array_equal(
                out,
                original[np.clip(np.arange(10) + dy, 0, 9)][:, np.clip(np.arange(12) + dx, 0, 11)],
            )
        ]
        assert matches, "every output is an edge-padded translation of its input by at most 2 pixels"
        found.append(matches[0])
    assert len(set(found)) > 5
    assert (shifted > 0).all()  # no zero padding
    assert random_shift(images, 0, rng) is images


def test_augmentation_shifts_both_images_of_a_batch_independently_and_nothing_else():
    rng = np.random.default_rng(1)
    batch = mixed_batch(rng)
    batch = dataclasses.replace(batch, next_image=batch.image.copy())
    out = augmented(batch, 3, np.random.default_rng(2))
    assert not np.array_equal(out.image, out.next_image)
    for name in ("joints", "actions", "reward", "intrinsic", "terminated", "next_mode", "steps"):
        assert np.array_equal(getattr(out, name), getattr(batch, name))


def test_an_augmenting_learner_samples_the_same_minibatches_after_a_checkpoint(monkeypatch):
    """The shifts come from the learner's own seeded generator, saved in its state: rejects an
    unseeded augmentation and one whose generator a resumed run restarts."""

    def filled(dqn: SwitchingDQN) -> SwitchingDQN:
        rng = np.random.default_rng(7)
        for _ in range(6):
            dqn.buffers["head"].add(transition(rng))
        return dqn

    a = filled(learner(augment_shift=2, batch_size=4, buffer_capacity=16))
    a._sample("head")
    saved = a.state_dict()
    b, plain = (filled(learner(augment_shift=shift, batch_size=4, buffer_capacity=16)) for shift in (2, 0))
    b.load_state_dict(saved)
    plain.load_state_dict(saved)
    first, second, unshifted = a._sample("head"), b._sample("head"), plain._sample("head")
    assert np.array_equal(first.image, second.image) and np.array_equal(first.next_image, second.next_image)
    assert np.array_equal(first.reward, unshifted.reward)  # the same transitions, shifted or not
    assert not np.array_equal(first.image, unshifted.image)


# -- the privileged state variant -----------------------------------------------------------------


def test_the_state_variant_reads_the_true_cube_position_beside_the_joint_angles(monkeypatch):
    """Its stored inputs are the 7 joint angles and the cube's (x, y) as the env reports it, and its
    network has no trunk: rejects an image-reading or blind state variant, and a stale cube."""
    config = fast(variant="state")
    env = build_env(config)
    dqn = build_learner(config, env)
    network = dqn.online["state"]
    assert network.trunk is None and network.hidden[0].weight.shape[1] == 9  # type: ignore[index]
    kept: list[Transition] = []
    monkeypatch.setattr(dqn, "store", lambda mode, t, **_: kept.append(t))
    cubes: list[np.ndarray] = []
    real_step = env.step

    def recording_step(actions):
        result = real_step(actions)
        cubes.append(np.array(result[4][env.possible_agents[0]]["cube"][:2]))
        return result

    monkeypatch.setattr(env, "step", recording_step)
    policy = LearnedPolicy(dqn, config.network_modes, cube_state=True)
    run_episode(SystemView(env), policy, episode=0, env_seed=2, epsilon=1.0, learn=True, total_steps=0)
    env.close()
    assert len(kept) == len(cubes) == FAST.env.max_cycles
    for t, cube in zip(kept, cubes, strict=True):
        np.testing.assert_allclose(t.next_joints[7:], cube, atol=1e-6)
    assert not np.allclose(cubes[0], cubes[-1])  # the cube moved: a stale position would fail
    for before, after in itertools.pairwise(kept):
        np.testing.assert_array_equal(after.joints, before.next_joints)


# -- validation ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"updates_per_trigger": 0}, "updates_per_trigger must be an integer >= 1, got 0"),
        ({"n_step": 1.5}, "n_step must be an integer >= 1, got 1.5"),
        ({"n_step": True}, "n_step must be an integer >= 1, got True"),
        ({"augment_shift": -1}, r"augment_shift must be an integer >= 0 \(pixels\), got -1"),
        ({"double_dqn": "yes"}, "double_dqn must be True or False, got 'yes'"),
    ],
)
def test_bad_learner_options_are_refused(fields, message):
    with pytest.raises(ValueError, match=message):
        LearnerConfig(**fields)


def test_old_checkpoints_without_n_step_fields_load_as_one_step():
    dqn = learner(batch_size=2, buffer_capacity=8)
    rng = np.random.default_rng(0)
    for _ in range(3):
        dqn.buffers["head"].add(transition(rng))
    state = dqn.state_dict()
    del state["buffers"]["head"]["arrays"]["steps"], state["buffers"]["hand"]["arrays"]["steps"], state["augment_rng"]
    fresh = learner(batch_size=2, buffer_capacity=8)
    fresh.load_state_dict(state)
    assert fresh.buffers["head"].sample(3).steps.tolist() == [1, 1, 1]
    assert torch.equal(fresh.online["head"].output.weight, dqn.online["head"].output.weight)


def test_a_run_whose_variant_makes_the_learner_invalid_is_refused_by_name():
    """The extrinsic-switch variant sets the switcher's reward to r_ext: with n-step returns and two
    gammas that learner is invalid, and the run config says so at construction (not a traceback later)."""
    from marl_switch.train.config import TrainConfig

    learner_fields = dataclasses.replace(FAST.learner, n_step=3, switcher_gamma=0.5)
    fast(learner=learner_fields)  # the switching variant (r_int) is fine
    with pytest.raises(ValueError, match=r"TrainConfig\(variant='extrinsic-switch'\): LearnerConfig.n_step=3"):
        TrainConfig(variant="extrinsic-switch", learner=learner_fields)
