"""BenchMARL task (skips unless BenchMARL is installed: it needs an environment of its own)."""

from __future__ import annotations

import pytest

pytest.importorskip(
    "benchmarl", reason="BenchMARL is not installed: it pins its own torch / TorchRL, see docs/integrations.md"
)

from torchrl.envs.utils import check_env_specs

from examples import benchmarl_task
from marl_switch.integrations.benchmarl import SawyerSwitchTask


def test_task_builds_a_torchrl_env_with_split_specs():
    task = SawyerSwitchTask.SWITCH.get_task(config={"max_cycles": 5})
    env = task.get_env_fun(num_envs=1, continuous_actions=False, seed=0, device="cpu")()
    check_env_specs(env)
    assert task.group_map(env) == env.group_map and set(env.group_map) == {"joint", "switcher"}
    assert ("joint", "observation", "image") in task.observation_spec(env).keys(True)
    assert ("joint", "info", "distance") in task.info_spec(env).keys(True)
    assert ("joint", "observation") not in task.info_spec(env).keys(True)


def test_ippo_with_a_cnn_runs(tmp_path):
    experiment = benchmarl_task.make_experiment(frames=400, folder=str(tmp_path), max_cycles=10)
    experiment.run()
    assert experiment.total_frames >= 400
