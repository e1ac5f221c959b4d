"""The env worker: the same trajectories as the env in-process, and the child's errors reported."""

from __future__ import annotations

import numpy as np
import pytest

from marl_switch.envs.system import SystemView
from marl_switch.train.env_worker import EnvWorker, EnvWorkerError
from marl_switch.train.trainer import build_env
from tests.train.helpers import FAST


def test_a_worker_env_steps_exactly_as_the_env_in_process_and_reports_child_errors():
    local = SystemView(build_env(FAST))
    worker, other = EnvWorker.many(FAST.run_env, 2)  # started together; the second resets while the first steps
    try:
        assert worker.agents == local.agents and worker.action_sizes == local.action_sizes
        assert worker.env.observation_space(worker.agents[0]) == local.env.observation_space(local.agents[0])
        rng = np.random.default_rng(0)
        for seed in (3, 4):
            (a, a_info), (b, b_info) = local.reset(seed=seed), worker.reset(seed=seed)
            assert np.array_equal(a["image"], b["image"]) and a_info["distance"] == b_info["distance"]
            while local.running:
                actions = np.array([rng.integers(n) for n in local.action_sizes])
                mine = local.step(actions)
                worker.start_step(actions)
                other.start_reset(seed=seed)  # in flight at the same time as the step
                theirs = worker.finish_step()
                assert other.finish_reset()[1]["distance"] == a_info["distance"]
                assert np.array_equal(mine.observation["image"], theirs.observation["image"])
                assert np.array_equal(mine.observation["joints"], theirs.observation["joints"])
                ends = (theirs.reward, theirs.terminated, theirs.truncated)
                assert (mine.reward, mine.terminated, mine.truncated) == ends
                assert worker.running == local.running
            assert np.array_equal(local.env.state(), worker.env.state())
        worker.reset(seed=5)
        with pytest.raises(EnvWorkerError, match="InvalidActionError"):
            worker.step(np.array([7] * len(worker.agents)))
        worker.reset(seed=5)  # the child goes on after an error in a request
    finally:
        worker.close()
        other.close()
        local.env.close()
    worker.close()  # closing twice is harmless
