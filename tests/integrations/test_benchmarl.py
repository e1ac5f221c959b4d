"""BenchMARL task (run in its own environment: see requirements.py)."""

from __future__ import annotations

from tests.integrations.requirements import require

require("benchmarl", reason="BenchMARL is not installed: it pins its own torch / TorchRL, see docs/integrations.md")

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


def test_ippo_with_a_cnn_runs_whole_episodes_per_batch(tmp_path):
    experiment = benchmarl_task.make_experiment(frames=400, folder=str(tmp_path), max_cycles=10)
    config = experiment.config
    per_env = config.on_policy_collected_frames_per_batch // config.on_policy_n_envs_per_worker
    assert per_env >= 10  # every env finishes an episode in each batch: no "mean return = nan"
    experiment.run()
    assert experiment.total_frames >= 400
    assert experiment.n_iters_performed >= 1


def test_task_takes_three_cameras_with_one_switcher_action_per_camera():
    from tests.envs.camera_sets import THREE_CAMERAS

    task = SawyerSwitchTask.SWITCH.get_task(config={"max_cycles": 5, "sim": THREE_CAMERAS})
    env = task.get_env_fun(num_envs=1, continuous_actions=False, seed=0, device="cpu")()
    check_env_specs(env)
    assert task.action_spec(env)["switcher", "action"].space.n == 3
    assert ("joint", "info", "cube_visible_front") in task.info_spec(env).keys(True)
