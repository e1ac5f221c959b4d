"""Ray: RLlib multi-agent PPO and marl-switch compare on a two-node cluster started here."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.integrations.requirements import require

ray = require("ray", reason="install marl-switch[rllib] for the RLlib / Ray integration")
require("ray.rllib", reason="install marl-switch[rllib] for the RLlib / Ray integration")
import torch
from ray.cluster_utils import Cluster
from ray.rllib.core.columns import Columns

from marl_switch.envs.actions import JOINT_AGENTS
from marl_switch.experiments import PROFILES, run_comparison, run_transfer
from marl_switch.experiments.ray_backend import ray_submitter
from marl_switch.integrations import rllib as sawyer_rllib
from tests.train.helpers import FAST


@pytest.fixture(scope="module")
def cluster():
    """Two Ray nodes on loopback, two logical CPUs each."""
    two_nodes = Cluster(initialize_head=True, head_node_args={"num_cpus": 2, "include_dashboard": False})
    two_nodes.add_node(num_cpus=2)
    two_nodes.wait_for_nodes()
    ray.init(address=two_nodes.address, log_to_driver=False)
    yield two_nodes
    ray.shutdown()
    two_nodes.shutdown()


def test_the_cluster_has_two_nodes(cluster):
    assert len([node for node in ray.nodes() if node["Alive"]]) == 2


def test_multi_agent_ppo_with_a_cnn_module_per_group(cluster):
    config = sawyer_rllib.ppo_config({"max_cycles": 10}, env_runners=2, batch_size=80)
    algo = config.build_algo()
    try:
        result = algo.train()
        returns = result["env_runners"]["module_episode_returns_mean"]
        assert set(returns) == {"joint", "switcher"} and all(np.isfinite(v) for v in returns.values())
        module = algo.get_module("joint")
        assert isinstance(module, sawyer_rllib.SawyerCNNModule)
        # the shared joint module gives each joint its own distribution, through the agent id alone
        env = sawyer_rllib.make_env({"max_cycles": 10, "switcher_actions": "binary"})
        observations, _ = env.reset(seed=0)
        batch = {
            key: torch.as_tensor(np.stack([observations[agent][key] for agent in JOINT_AGENTS]))
            for key in observations["joint_0"]
        }
        with torch.no_grad():
            logits = module.forward_inference({Columns.OBS: batch})[Columns.ACTION_DIST_INPUTS]
        assert not torch.allclose(logits, logits[0].expand_as(logits), atol=1e-5)
        # actions go through RLlib's PettingZoo wrapper to the env, rewards come back
        actions = {agent: int(a) for agent, a in zip(JOINT_AGENTS, logits.argmax(dim=1), strict=True)} | {"switcher": 1}
        _, rewards, _, _, infos = env.step(actions)
        assert {agent: infos[agent]["action"] for agent in actions} == actions
        assert len(set(rewards.values())) == 1 and next(iter(rewards.values())) != 0
    finally:
        algo.stop()


def test_compare_and_transfer_runs_spread_over_the_cluster(cluster, tmp_path):
    submit = ray_submitter(cluster.address)
    tiny = PROFILES["tiny"]
    run_comparison(tmp_path, tiny, variants=("switching", "head"), base=FAST, progress=False, submit=submit)
    nodes = set()
    for agent in ("switching", "head"):
        for seed in range(tiny.seeds):
            run = tmp_path / "runs" / f"{agent}-seed{seed}"
            assert (run / "metrics.csv").is_file() and (run / "evaluation.csv").is_file()
            assert (run / "checkpoints" / "last.pt").is_file()  # brought back, so runs resume and transfer
            nodes.add(json.loads((run / "ray_node.json").read_text())["node"])
    assert len(nodes) == 2  # both nodes ran something
    assert "| state switching | 2 |" in (tmp_path / "summary.md").read_text()
    run_transfer(tmp_path, tiny, base=FAST, progress=False, submit=submit)
    assert (tmp_path / "transfer" / "finetune" / "switching-seed0" / "metrics.csv").is_file()


def test_ppo_config_gives_the_switcher_one_action_per_camera_over_three_cameras():
    """No cluster needed: the modules' spaces come from a probe env."""
    from tests.envs.camera_sets import THREE_CAMERAS

    config = sawyer_rllib.ppo_config({"max_cycles": 10, "sim": THREE_CAMERAS}, env_runners=0)
    assert config.env_config["switcher_actions"] == "direct"
    specs = config.rl_module_spec.rl_module_specs
    assert specs["switcher"].action_space.n == 3 and specs["joint"].action_space.n == 3
    assert specs["switcher"].observation_space["camera"].n == 3
    assert sawyer_rllib.ppo_config({"max_cycles": 10}, env_runners=0).env_config["switcher_actions"] == "binary"
    env = sawyer_rllib.make_env(config.env_config)
    env.reset(seed=0)
    _, _, _, _, infos = env.step({**dict.fromkeys(JOINT_AGENTS, 1), "switcher": 2})
    assert infos["joint_0"]["camera"] == "front"
    env.close()
