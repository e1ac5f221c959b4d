"""Send experiment runs to a Ray cluster instead of local processes.

Nodes need not share a file system: each run's folder (checkpoint included, so a run
resumes where it stopped) and its ``--init-from`` checkpoint travel to the worker with
the task, the run executes in a temporary folder there, and every file it wrote comes
back and is written into the local results folder. Every node needs the same
marl-switch installed (``pip install marl-switch`` with the same torch build).
"""

from __future__ import annotations

import dataclasses
import json
import tempfile
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from typing import Any

from marl_switch.experiments.runs import RunSpec, execute_run
from marl_switch.results import RunDir, atomic_write_bytes

PackedFiles = dict[str, bytes]
INIT_FROM = "init_from.pt"


def pack_folder(folder: Path) -> PackedFiles:
    """Every file under ``folder``, by relative path."""
    if not folder.is_dir():
        return {}
    return {path.relative_to(folder).as_posix(): path.read_bytes() for path in folder.rglob("*") if path.is_file()}


def unpack_folder(folder: Path, files: PackedFiles) -> None:
    for relative, data in files.items():
        atomic_write_bytes(folder / relative, data)


def execute_packed_run(spec: RunSpec, run_files: PackedFiles, init_from: bytes | None) -> dict[str, Any]:
    """On a worker: rebuild the run folder in a temporary place, run, return what it holds."""
    import ray

    with tempfile.TemporaryDirectory(prefix="marl-switch-") as scratch:
        run_dir = Path(scratch) / "run"
        unpack_folder(run_dir, run_files)
        local_init = None
        if init_from is not None:
            local_init = Path(scratch) / INIT_FROM
            local_init.write_bytes(init_from)
        execute_run(dataclasses.replace(spec, run_dir=str(run_dir), init_from=str(local_init) if local_init else None))
        return {"files": pack_folder(run_dir), "node": ray.get_runtime_context().get_node_id()}


def ray_submitter(address: str) -> Callable[[RunSpec], Future[dict[str, Any]]]:
    """A ``submit`` for ``run_all``: one Ray task per run, spread over the cluster's nodes."""
    import ray

    ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    remote = ray.remote(num_cpus=1, scheduling_strategy="SPREAD", max_retries=1)(execute_packed_run)

    def submit(spec: RunSpec) -> Future[dict[str, Any]]:
        run_dir = Path(spec.run_dir)
        init_from = Path(spec.init_from).read_bytes() if spec.init_from and Path(spec.init_from).is_file() else None
        reference = remote.remote(spec, pack_folder(run_dir), init_from)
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
