"""Polyak averaging of the learned policy (``LearnerConfig.policy_average``), against values
computed here, each test rejecting a named mutant.

The option keeps a moving average of each mode's online weights, hands it out as the policy of a
checkpoint (evaluation, ``--init-from``) and changes nothing of the training run itself.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from marl_switch import cli
from marl_switch.agents import LearnerConfig, SwitchingDQN
from marl_switch.agents.replay import Batch
from marl_switch.results import records_csv
from marl_switch.train import evaluate, train
from marl_switch.train.checkpoint import load_checkpoint
from marl_switch.train.trainer import CHECKPOINT, build_env, build_learner
from tests.agents.helpers import learner, transition
from tests.train.helpers import fast


def flat(net: torch.nn.Module) -> np.ndarray:
    return torch.cat([p.detach().flatten() for p in net.parameters()]).numpy().astype(np.float64)


def test_the_average_is_the_exponential_moving_average_of_the_online_weights_after_each_update():
    """Rejects an average taken before the update, one that steps at the target's weight, one
    shared by the modes and one that never moves."""
    weight = 0.25
    dqn = learner(batch_size=4, buffer_capacity=64, policy_average=weight)
    assert dqn.averaged is not None
    expected = {mode: flat(dqn.online[mode]) for mode in dqn.modes}  # the average starts at the initial weights
    rng = np.random.default_rng(0)
    for step in range(12):
        mode = dqn.modes[step % 2]
        dqn.update(mode, batch_of(dqn, mode, rng))
        expected[mode] = weight * flat(dqn.online[mode]) + (1 - weight) * expected[mode]
        for each in dqn.modes:
            np.testing.assert_allclose(flat(dqn.averaged[each]), expected[each], rtol=1e-5, atol=1e-6)
    assert not np.allclose(flat(dqn.averaged["head"]), flat(dqn.online["head"]))


def batch_of(dqn: SwitchingDQN, mode: str, rng: np.random.Generator) -> Batch:
    """A minibatch of 4 from ``mode``'s buffer after 4 new transitions."""
    for _ in range(4):
        dqn.buffers[mode].add(transition(rng))
    return dqn.buffers[mode].sample(4)


def test_without_the_option_there_is_no_average_and_the_checkpoint_is_the_papers():
    dqn = learner()
    assert dqn.averaged is None
    assert "averaged" not in dqn.state_dict()
    assert LearnerConfig().policy_average == 0.0


def test_training_is_the_same_bit_for_bit_with_the_option_and_evaluation_takes_the_average(tmp_path):
    """Rejects an option that acts or bootstraps from the average while training (the metrics
    would differ), an evaluation that loads the online weights and one that loads the target's."""
    plain = fast(episodes=6, learner=dataclasses.replace(fast().learner, batch_size=8))
    averaged = dataclasses.replace(plain, learner=dataclasses.replace(plain.learner, policy_average=0.2))
    train(plain, tmp_path / "plain", progress=False)
    train(averaged, tmp_path / "averaged", progress=False)
    assert (tmp_path / "plain" / "metrics.csv").read_bytes() == (tmp_path / "averaged" / "metrics.csv").read_bytes()

    state = load_checkpoint(tmp_path / "averaged" / CHECKPOINT)["policy"]
    env = build_env(averaged)
    policy = build_learner(averaged, env)
    env.close()
    policy.load_weights(state)
    for mode in policy.modes:
        saved_average = state["averaged"][mode]
        for name, tensor in policy.online[mode].state_dict().items():
            assert torch.equal(tensor, saved_average[name]), name
        assert not all(torch.equal(state["online"][mode][name], saved_average[name]) for name in saved_average), (
            "the average should differ from the final online weights"
        )
    checkpoint = tmp_path / "averaged" / CHECKPOINT
    by_average = evaluate(checkpoint, episodes=2, progress=False, closed_loop=False)
    by_online = evaluate(checkpoint, episodes=2, progress=False, closed_loop=False, online_weights=True)
    by_plain = evaluate(tmp_path / "plain" / CHECKPOINT, episodes=2, progress=False, closed_loop=False)
    assert by_online.rows == by_plain.rows  # the online weights are the plain run's
    assert by_average.rows != by_online.rows


def test_resume_keeps_the_online_weights_online_and_continues_the_average_exactly(tmp_path):
    """Rejects a resume that loads the average into the online networks (the deployed view)."""
    config = fast(episodes=6, learner=dataclasses.replace(fast().learner, batch_size=8, policy_average=0.2))
    train(config, tmp_path / "whole", progress=False)
    train(dataclasses.replace(config, episodes=4), tmp_path / "parts", progress=False)
    train(config, tmp_path / "parts", resume=True, progress=False)
    whole = load_checkpoint(tmp_path / "whole" / CHECKPOINT)["policy"]
    parts = load_checkpoint(tmp_path / "parts" / CHECKPOINT)["policy"]
    assert (tmp_path / "whole" / "metrics.csv").read_bytes() == (tmp_path / "parts" / "metrics.csv").read_bytes()
    for key in ("online", "averaged"):
        for mode, tensors in whole[key].items():
            for name, tensor in tensors.items():
                assert torch.equal(tensor, parts[key][mode][name]), (key, mode, name)


def test_bad_settings_are_refused_by_name():
    for bad in (-0.1, 1.5):
        with pytest.raises(ValueError, match=rf"LearnerConfig.policy_average must be in \[0, 1\], got {bad}"):
            LearnerConfig(policy_average=bad)


def test_a_learner_that_averages_starts_from_a_checkpoint_without_an_average_at_its_online_weights():
    """``--init-from`` a run made without averaging: online, target and average take the saved
    weights (rejects a refusal, and an average left at the new learner's own initial weights)."""
    source = learner(seed=1)
    rng = np.random.default_rng(0)
    source.update("head", batch_of(source, "head", rng))
    saved = source.state_dict()
    averaging = learner(seed=2, policy_average=0.1)
    averaging.load_weights(saved)
    assert averaging.averaged is not None
    for mode in averaging.modes:
        np.testing.assert_array_equal(flat(averaging.online[mode]), flat(source.online[mode]))
        np.testing.assert_array_equal(flat(averaging.averaged[mode]), flat(source.online[mode]))
        np.testing.assert_array_equal(flat(averaging.target[mode]), flat(source.target[mode]))


def test_evaluate_on_the_command_line_plays_the_average_or_with_a_flag_the_online_weights(tmp_path):
    config = fast(episodes=6, learner=dataclasses.replace(fast().learner, batch_size=8, policy_average=0.2))
    train(config, tmp_path / "run", progress=False)
    expected = {
        online: evaluate(tmp_path / "run" / CHECKPOINT, episodes=2, progress=False, online_weights=online)
        for online in (False, True)
    }
    assert expected[False].rows != expected[True].rows
    for online, evaluation in expected.items():
        out = tmp_path / f"online-{online}.csv"
        flags = ["--online-weights"] if online else []
        argv = ["evaluate", str(tmp_path / "run"), "--episodes", "2", "--no-progress", "--csv", str(out), *flags]
        assert cli.main(argv) == 0
        assert out.read_text() == records_csv(evaluation.columns, evaluation.rows)
