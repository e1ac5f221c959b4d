"""Many envs per learner: each episode played once, acting batched by mode, runs exact and resumable."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from marl_switch import cli
from marl_switch.agents.exploration import epsilon_schedule
from marl_switch.agents.switching_dqn import SwitchingDQN
from marl_switch.envs.system import SystemStep, SystemView
from marl_switch.results import read_numeric_rows as read_csv
from marl_switch.train import config_io
from marl_switch.train import trainer as trainer_module
from marl_switch.train.config import MAX_ENVS, TrainConfig
from marl_switch.train.config_io import ConfigError
from marl_switch.train.episode import episode_seed, groups_of
from marl_switch.train.metrics import COLUMNS, VECTOR_COLUMNS
from marl_switch.train.policy import LearnedPolicy
from marl_switch.train.trainer import build_env, build_learner, check_envs_here, checkpoint_parts, max_envs, train
from tests.train.helpers import fast


def test_every_episode_is_played_once_by_one_env_with_its_own_seed_and_epsilon(tmp_path):
    config = fast(episodes=7, envs=3, checkpoint_every=3)
    result = train(config, tmp_path / "run", progress=False)
    rows = read_csv(tmp_path / "run" / "metrics.csv")
    assert list(rows[0]) == list(VECTOR_COLUMNS) and rows == result.rows
    assert sorted(row["episode"] for row in rows) == list(range(7))
    for row in rows:  # an episode's seed and epsilon follow from its number, whichever env played it
        assert row["env_seed"] == episode_seed(config.seed, int(row["episode"]))
        assert row["epsilon"] == epsilon_schedule(config.learner, int(row["episode"]), config.episodes)
    assert {row["env"] for row in rows} == {0, 1, 2}
    totals = [row["total_steps"] for row in rows]  # rows in the order episodes ended, steps over all envs
    assert totals == sorted(totals) and totals[-1] == sum(row["steps"] for row in rows)
    train(config, tmp_path / "again", progress=False)
    assert (tmp_path / "again" / "metrics.csv").read_bytes() == (tmp_path / "run" / "metrics.csv").read_bytes()
    one = train(fast(episodes=7, envs=1, checkpoint_every=3), tmp_path / "one", progress=False)
    assert list(read_csv(tmp_path / "one" / "metrics.csv")[0]) == list(COLUMNS)  # one env: the old file
    assert [row["env_seed"] for row in one.rows] == [episode_seed(config.seed, e) for e in range(7)]


def test_checkpoints_fall_after_every_kth_episode_and_the_last():
    assert checkpoint_parts(0, 7, 3) == [range(0, 3), range(3, 6), range(6, 7)]
    assert checkpoint_parts(4, 10, 3) == [range(4, 6), range(6, 9), range(9, 10)]
    assert checkpoint_parts(6, 6, 3) == []
    assert groups_of(1) == [range(1)] and groups_of(4) == [range(2), range(2, 4)] and groups_of(5)[1] == range(3, 5)


class CountingLearner:
    """Wraps a learner's batched forward pass, recording each call's mode and batch size."""

    def __init__(self, learner: SwitchingDQN) -> None:
        self.calls: list[tuple[str, int]] = []
        self._forward = learner.q_values_batch
        learner.q_values_batch = self  # type: ignore[method-assign]

    def __call__(self, mode, images, joints):
        self.calls.append((mode, len(images)))
        return self._forward(mode, images, joints)


def test_acting_is_one_forward_pass_per_mode_and_matches_acting_env_by_env():
    config = fast(envs=4)
    env = build_env(config)
    learner = build_learner(config, env)
    policy = LearnedPolicy(learner, config.network_modes)
    counter = CountingLearner(learner)
    observations, infos = {}, {}
    for index, camera in enumerate(["head", "hand", "head", "hand"]):
        observation, info = env.reset(seed=index, options={"camera": camera})
        observations[index], infos[index] = observation["joint_0"], info["joint_0"]
    actions = policy.act(observations, infos, dict.fromkeys(range(4), 0.0))
    assert sorted(counter.calls) == [("hand", 2), ("head", 2)]  # two passes for four envs, not four
    for index in range(4):
        mode = config.network_modes[infos[index]["camera"]]
        alone = learner.q_values(mode, observations[index]["image"], observations[index]["joints"])
        batched = policy._streams[index].q
        assert batched is not None and np.allclose(batched, alone, atol=1e-5)
        valid = np.where(learner.layout.valid_actions, alone, -np.inf)
        assert np.array_equal(actions[index], valid.argmax(axis=1))  # greedy: each head's argmax
    steps = {
        index: SystemStep(
            observation=observations[index], info=infos[index], reward=0.0, terminated=False, truncated=False
        )
        for index in (0, 2, 3)  # env 1 sits this turn out: only the envs given are observed
    }
    counter.calls.clear()
    feedback = policy.observe(steps, learn=True)
    assert sorted(counter.calls) == [("hand", 1), ("head", 2)] and set(feedback) == {0, 2, 3}
    assert sum(len(buffer) for buffer in learner.buffers.values()) == 3
    env.close()


def test_updates_count_transitions_of_all_envs_together_and_go_to_the_env_that_made_them_due():
    config = fast(envs=3)
    env = build_env(config)
    learner = build_learner(config, env)
    policy = LearnedPolicy(learner, {"head": "head", "hand": "hand"})
    observation, info = env.reset(seed=0, options={"camera": "head"})
    observation, info = observation["joint_0"], info["joint_0"]
    batch = config.learner.batch_size
    credited: list[int] = []
    for _ in range(batch):  # three envs in the head camera: 3 x D head transitions make 3 updates due
        policy.act(dict.fromkeys(range(3), observation), dict.fromkeys(range(3), info), dict.fromkeys(range(3), 0.5))
        step = SystemStep(observation=observation, info=info, reward=0.1, terminated=False, truncated=False)
        policy.observe(dict.fromkeys(range(3), step), learn=True)
        credited += [env_index for env_index, _ in policy.update()]
    assert learner.updates == 3 and len(credited) == 3
    # the D-th, 2D-th and 3D-th head transitions were stored by envs (D-1) % 3, (2D-1) % 3, (3D-1) % 3
    assert credited == [(k * batch - 1) % 3 for k in (1, 2, 3)]
    env.close()


@pytest.mark.parametrize("envs", [0, -1, MAX_ENVS + 1, 2.0, "2"])
def test_a_bad_number_of_envs_is_refused_naming_the_flag(envs):
    with pytest.raises(ValueError, match=r"TrainConfig.envs \(--envs\) must be an integer in \[1, 256\]"):
        TrainConfig(envs=envs)


def test_more_envs_than_the_machine_can_step_is_refused_naming_the_flag(monkeypatch, tmp_path, capsys):
    assert max_envs(1) == 8 and max_envs(16) == 64
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    check_envs_here(8)
    with pytest.raises(ConfigError, match="--envs 9 is more than this machine's 2 cores can step"):
        check_envs_here(9)
    assert cli.main(["train", "--envs", "0", "--run-dir", str(tmp_path / "zero"), "--no-progress"]) == 2
    assert "--envs" in capsys.readouterr().err
    assert cli.main(["train", "--envs", "40", "--run-dir", str(tmp_path / "many"), "--no-progress"]) == 2
    assert "--envs 40 is more than" in capsys.readouterr().err


def test_an_old_config_without_envs_loads_as_the_one_env_it_ran_with():
    saved = config_io.to_dict(fast(envs=5))
    del saved["envs"]
    assert config_io.from_dict(TrainConfig, saved).envs == 1  # a whole file from before the field existed
    assert config_io.from_dict(TrainConfig, {"episodes": 3}).envs == TrainConfig().envs  # a user's partial file


def test_a_run_with_several_envs_killed_outright_resumes_to_the_same_bytes(tmp_path):
    """``kill -9`` in the middle of a multi-env run (env workers and all), then ``--resume``."""
    config = fast(episodes=30, envs=2, checkpoint_every=4)
    config_file = tmp_path / "config.json"
    config_file.write_text(config_io.save_json(config))
    train(config, tmp_path / "whole", progress=False, env_worker=True)
    command = [sys.executable, "-m", "marl_switch.cli", "train", "--config", str(config_file), "--no-progress"]
    killed = tmp_path / "killed"
    process = subprocess.Popen([*command, "--run-dir", str(killed)], start_new_session=True)
    try:
        deadline = time.monotonic() + 300
        while not _rows(killed / "metrics.csv") >= 10 and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.05)
        assert process.poll() is None, "the run ended before it could be killed"
        os.killpg(process.pid, signal.SIGKILL)  # the trainer and its env workers, with no chance to clean up
    finally:
        process.wait()
    assert 10 <= _rows(killed / "metrics.csv") < 30
    subprocess.run([*command, "--run-dir", str(killed), "--resume"], check=True)
    assert (killed / "metrics.csv").read_bytes() == (tmp_path / "whole" / "metrics.csv").read_bytes()
    assert json.loads((killed / "config.json").read_text())["envs"] == 2


def _rows(path: Path) -> int:
    return max(len(path.read_text().splitlines()) - 1, 0) if path.is_file() else 0


def test_the_trainer_steps_the_envs_of_a_group_together(monkeypatch, tmp_path):
    """Every env of a run is started before the first one is waited for (their steps overlap)."""
    order: list[str] = []

    class Recording(SystemView):
        def start_step(self, actions):
            order.append("start")
            super().start_step(actions)

        def finish_step(self):
            order.append("finish")
            return super().finish_step()

    monkeypatch.setattr(trainer_module, "SystemView", Recording)
    train(fast(episodes=4, envs=4, checkpoint_every=4), tmp_path / "run", progress=False)
    assert order[:4] == ["start"] * 4  # both groups launched before any step is waited for
    assert order[4:8] == ["finish", "finish", "start", "start"]  # the first group's turn
