"""Send experiment runs to a Ray cluster instead of local processes, and survive a lost node.

Nodes need not share a file system. A ``RunFolderStore`` actor lives on the driver's node
and reads and writes the local results folder there. Each run is a Ray task: it fetches
its run folder from the store (so a retried task sees the latest checkpoint), trains in a
temporary folder on whichever node Ray picked, and after every checkpoint sends the whole
run folder back to the store, which writes it into the local results folder at once. When
the task ends, every file it wrote comes back the same way.

A lost worker node (its machine dies, its raylet is killed) fails the task with a system
error; Ray retries it (``max_retries``) on a node that is still alive, and the retry
resumes from the last checkpoint that reached the driver, so at most ``checkpoint_every``
episodes of that run are trained twice. ``ray_attempts.json`` in each run folder records
every attempt (node, and the episode it started from). Limits: the driver's node (the Ray
head, in ``marl-switch compare --ray-address``) must survive, since the store and the
results live there; a run that fails by its own error is not retried. Every node needs
the same marl-switch installed (``pip install marl-switch`` with the same torch build).
"""

from __future__ import annotations

import dataclasses
import json
import tempfile
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from typing import Any

from marl_switch.experiments.runs import RunSpec, execute_run, finished_episodes
from marl_switch.results import RunDir, atomic_write_bytes

PackedFiles = dict[str, bytes]
INIT_FROM = "init_from.pt"
ATTEMPTS = "ray_attempts.json"
DEFAULT_MAX_RETRIES = 3
"""Ray task retries after a system failure (a lost node); a run's own errors are not retried."""


def pack_folder(folder: Path) -> PackedFiles:
    """Every file under ``folder``, by relative path (temporary files of atomic writes left out)."""
    if not folder.is_dir():
        return {}
    return {
        path.relative_to(folder).as_posix(): path.read_bytes()
        for path in folder.rglob("*")
        if path.is_file() and not path.name.endswith(".tmp")
    }


def unpack_folder(folder: Path, files: PackedFiles) -> None:
    for relative, data in files.items():
        atomic_write_bytes(folder / relative, data)


class RunFolderStore:
    """The local results folder as seen from the cluster: runs read from and write into it."""

    def read(self, run_dir: str) -> PackedFiles:
        return pack_folder(Path(run_dir))

    def write(self, run_dir: str, files: PackedFiles) -> None:
        unpack_folder(Path(run_dir), files)

    def record_attempt(self, run_dir: str, attempt: dict[str, Any]) -> None:
        path = Path(run_dir) / ATTEMPTS
        attempts = json.loads(path.read_text()) if path.is_file() else []
        atomic_write_bytes(path, (json.dumps([*attempts, attempt], indent=2) + "\n").encode())


def execute_packed_run(spec: RunSpec, init_from: bytes | None, store: Any) -> dict[str, Any]:
    """On a worker: rebuild the run folder from the store, run, mirroring each checkpoint back."""
    import ray

    node = ray.get_runtime_context().get_node_id()
    with tempfile.TemporaryDirectory(prefix="marl-switch-") as scratch:
        run_dir = Path(scratch) / "run"
        files = ray.get(store.read.remote(spec.run_dir))
        unpack_folder(run_dir, {name: data for name, data in files.items() if name != ATTEMPTS})  # the store's own
        ray.get(store.record_attempt.remote(spec.run_dir, {"node": node, "start_episode": finished_episodes(run_dir)}))
        local_init = None
        if init_from is not None:
            local_init = Path(scratch) / INIT_FROM
            local_init.write_bytes(init_from)

        def mirror(folder: Path) -> None:  # blocks until the driver's node holds the checkpoint
            ray.get(store.write.remote(spec.run_dir, pack_folder(folder)))

        local_spec = dataclasses.replace(spec, run_dir=str(run_dir), init_from=str(local_init) if local_init else None)
        execute_run(local_spec, on_checkpoint=mirror)
        return {"files": pack_folder(run_dir), "node": node}


def ray_submitter(
    address: str, *, max_retries: int = DEFAULT_MAX_RETRIES
) -> Callable[[RunSpec], Future[dict[str, Any]]]:
    """A ``submit`` for ``run_all``: one Ray task per run, spread over the cluster's nodes."""
    import ray
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    if not (isinstance(max_retries, int) and max_retries >= 0):
        raise ValueError(f"max_retries must be an integer >= 0, got {max_retries!r}")
    ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    here = NodeAffinitySchedulingStrategy(node_id=ray.get_runtime_context().get_node_id(), soft=False)
    store = ray.remote(num_cpus=0)(RunFolderStore).options(scheduling_strategy=here).remote()
    remote = ray.remote(num_cpus=1, scheduling_strategy="SPREAD", max_retries=max_retries, retry_exceptions=False)(
        execute_packed_run
    )

    def submit(spec: RunSpec) -> Future[dict[str, Any]]:
        run_dir = Path(spec.run_dir)
        init_from = Path(spec.init_from).read_bytes() if spec.init_from and Path(spec.init_from).is_file() else None
        reference = remote.remote(spec, init_from, store)
        result: Future[dict[str, Any]] = Future()

        def bring_back(done: Future[Any]) -> None:
            try:
                output = done.result()
                unpack_folder(run_dir, output["files"])
                atomic_write_bytes(RunDir(run_dir).ray_node, json.dumps({"node": output["node"]}).encode())
                result.set_result({"name": spec.name, "run_dir": spec.run_dir, "node": output["node"]})
            except BaseException as error:  # a failed run fails its future, as locally
                result.set_exception(error)

        reference.future().add_done_callback(bring_back)
        return result

    return submit
