"""Background updates: the same updates as in the loop's thread, acting one update behind, runs exact."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from marl_switch.agents.config import LearnerConfig
from marl_switch.agents.switching_dqn import SwitchingDQN
from marl_switch.train.trainer import train
from tests.agents.helpers import learner, transition
from tests.train.helpers import fast


def _store(dqn: SwitchingDQN, rng: np.random.Generator, count: int) -> None:
    for _ in range(count):
        dqn.store("head", transition(rng), defer=True)


def test_background_updates_are_the_updates_run_in_the_loop_and_acting_lags_one_update():
    sync, background = learner(batch_size=4), learner(batch_size=4, background_updates=True)
    rng_a, rng_b = np.random.default_rng(0), np.random.default_rng(0)
    probe = transition(np.random.default_rng(9))
    before = background.q_values("head", probe.image, probe.joints)
    _store(sync, rng_a, 4)
    _store(background, rng_b, 4)
    assert len(sync.learn_due(wait=False)) == 1
    assert background.learn_due(wait=False) == []  # started, not finished: its loss comes later
    assert background.updates_due == 0
    # acting stays on the weights from before the update in flight, bit for bit
    assert np.array_equal(background.q_values("head", probe.image, probe.joints), before)
    _store(sync, rng_a, 4)
    _store(background, rng_b, 4)
    sync_losses = sync.learn_due(wait=False)
    assert len(background.learn_due(wait=False)) == 1  # the first one, joined before the second starts
    lagging = background.q_values("head", probe.image, probe.joints)
    assert not np.array_equal(lagging, before)  # now on the first update's weights
    assert background.learn_due(wait=True) and sync_losses
    for mode in ("head", "hand"):  # the same batches in the same order: the same networks
        for name, value in sync.online[mode].state_dict().items():
            assert torch.equal(background.online[mode].state_dict()[name], value)
    online = background.online["head"]
    with torch.no_grad():
        expected = online(torch.from_numpy(probe.image[None].copy()), torch.from_numpy(probe.joints[None].copy()))
    assert np.allclose(background.q_values("head", probe.image, probe.joints), expected[0].numpy())
    background.state_dict()  # nothing in flight after wait: a checkpoint can be taken


def test_a_failing_background_update_is_raised_in_the_loop(monkeypatch):
    dqn = learner(batch_size=2, background_updates=True)
    _store(dqn, np.random.default_rng(1), 2)

    def broken(mode, batch, scales=None):
        raise RuntimeError("the update broke")

    monkeypatch.setattr(dqn, "update", broken)
    dqn.learn_due(wait=False)
    with pytest.raises(RuntimeError, match="the update broke"):
        dqn.learn_due(wait=True)


def test_background_update_runs_are_deterministic_resumable_and_count_every_update(tmp_path):
    learner_config = LearnerConfig(batch_size=8, buffer_capacity=64, background_updates=True)
    config = fast(episodes=6, envs=3, checkpoint_every=2, learner=learner_config)
    whole = train(config, tmp_path / "whole", progress=False)
    train(config, tmp_path / "again", progress=False, env_worker=True)
    assert (tmp_path / "again" / "metrics.csv").read_bytes() == (tmp_path / "whole" / "metrics.csv").read_bytes()
    train(fast(episodes=4, envs=3, checkpoint_every=2, learner=learner_config), tmp_path / "split", progress=False)
    train(config, tmp_path / "split", resume=True, progress=False)
    assert (tmp_path / "split" / "metrics.csv").read_bytes() == (tmp_path / "whole" / "metrics.csv").read_bytes()
    steps = sum(row["steps"] for row in whole.rows)
    assert sum(row["updates"] for row in whole.rows) <= steps // 8  # one per D transitions of a mode
    synchronous = train(fast(episodes=6, envs=3, checkpoint_every=2), tmp_path / "sync", progress=False)
    assert [row["return_int"] for row in synchronous.rows] != [row["return_int"] for row in whole.rows]  # acting lags
