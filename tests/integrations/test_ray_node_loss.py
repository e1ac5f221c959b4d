"""Ray: a comparison survives losing the worker node in the middle of a run."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import pytest

from tests.integrations.requirements import require

ray = require("ray", reason="install marl-switch[rllib] for the Ray integration")
from ray.cluster_utils import Cluster

from marl_switch.experiments import run_comparison
from marl_switch.experiments.profiles import Profile
from marl_switch.experiments.ray_backend import ATTEMPTS, ray_submitter
from marl_switch.experiments.runs import finished_episodes
from tests.train.helpers import FAST

PROFILE = Profile(
    name="node-loss", episodes=10, seeds=2, evaluation_episodes=2, transfer_episodes=1, checkpoint_every=2
)
WAIT = 300.0
"""Seconds the test waits for a checkpoint from the worker node, or for the comparison."""


def attempts(run: Path) -> list[dict]:
    path = run / ATTEMPTS
    return json.loads(path.read_text()) if path.is_file() else []


@pytest.fixture
def cluster():
    """A head with one CPU (the driver, the run-folder store) and a worker node with one CPU."""
    two_nodes = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    worker = two_nodes.add_node(num_cpus=1)
    two_nodes.wait_for_nodes()
    ray.init(address=two_nodes.address, log_to_driver=False)
    yield two_nodes, worker
    ray.shutdown()
    two_nodes.shutdown()


def test_losing_the_worker_node_mid_run_loses_no_run(cluster, tmp_path):
    two_nodes, worker = cluster
    submit = ray_submitter(two_nodes.address)
    runs = [tmp_path / "runs" / f"head-seed{seed}" for seed in range(PROFILE.seeds)]
    errors: list[BaseException] = []

    def compare() -> None:
        try:
            run_comparison(tmp_path, PROFILE, variants=("head",), base=FAST, progress=False, submit=submit)
        except BaseException as error:
            errors.append(error)

    comparison = threading.Thread(target=compare)
    comparison.start()
    # Wait until the run on the worker node has sent a checkpoint back, then take the node away.
    deadline = time.monotonic() + WAIT
    doomed = None
    while doomed is None and time.monotonic() < deadline:
        for run in runs:
            on_worker = [a for a in attempts(run) if a["node"] == worker.node_id]
            if on_worker and finished_episodes(run) >= PROFILE.checkpoint_every:
                doomed = run
        time.sleep(0.05)
    assert doomed is not None, "no checkpoint came back from the worker node"
    saved = finished_episodes(doomed)
    assert saved < PROFILE.episodes, "the run finished before the node could be removed: make it longer"
    two_nodes.remove_node(worker, allow_graceful=False)

    comparison.join(WAIT)
    assert not comparison.is_alive() and not errors, errors
    for run in runs:  # every run is there and complete
        assert finished_episodes(run) == PROFILE.episodes
        rows = (run / "metrics.csv").read_text().splitlines()[1:]
        assert [int(row.split(",")[0]) for row in rows] == list(range(PROFILE.episodes))
        assert (run / "evaluation.csv").is_file()
    first, retry = attempts(doomed)
    assert first == {"node": worker.node_id, "start_episode": 0}
    assert retry["node"] != worker.node_id  # Ray retried the task on the surviving node ...
    # ... which resumed from the last checkpoint that reached the driver: what the lost
    # node had trained since then (at most checkpoint_every episodes) is all that was redone.
    assert saved <= retry["start_episode"] < PROFILE.episodes
    assert retry["start_episode"] % PROFILE.checkpoint_every == 0
    assert "| head camera only | 2 |" in (tmp_path / "summary.md").read_text()  # both seeds in the comparison


def test_max_retries_is_validated():
    with pytest.raises(ValueError, match="max_retries must be an integer >= 0, got -1"):
        ray_submitter("auto", max_retries=-1)
