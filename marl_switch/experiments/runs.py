"""One experiment run as a picklable spec, and running many of them in parallel.

A run trains (or continues, or skips when complete), then evaluates greedily on
held-out episodes and writes the evaluation's episodes and steps beside its metrics
(``results.RunDir``). Runs are independent processes, so a crash or interruption loses at most the
episodes since each run's last checkpoint: rerunning the same command resumes them.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from marl_switch.results import RunDir, atomic_write_text, count_rows, records_csv
from marl_switch.train import config_io
from marl_switch.train.allocator import keep_freed_memory
from marl_switch.train.checkpoint import load_checkpoint
from marl_switch.train.config import TrainConfig
from marl_switch.train.observers import step_columns
from marl_switch.train.trainer import evaluate, train


class RunError(RuntimeError):
    """A run folder that cannot be continued as asked (its message says why)."""


@dataclass(frozen=True, kw_only=True)
class RunSpec:
    """What one worker does: train ``config`` in ``run_dir``, then evaluate it."""

    name: str
    config: dict[str, Any]
    """The TrainConfig as a dict (so the spec pickles and travels to other machines)."""
    run_dir: str
    evaluation_episodes: int
    init_from: str | None = None
    env_worker: bool = False
    """Step the env in a child process of the run (see ``env_worker_per_run``); results are the same either way."""

    @property
    def train_config(self) -> TrainConfig:
        return config_io.from_dict(TrainConfig, self.config)


def finished_episodes(run_dir: Path) -> int:
    """Episodes covered by the run's checkpoint (0 without one)."""
    path = RunDir(run_dir).checkpoint
    return int(load_checkpoint(path)["episode"]) if path.is_file() else 0


def holds_whole_run(run_dir: Path, episodes: int, evaluation_episodes: int) -> bool:
    """Whether a run folder's CSVs cover ``episodes`` of training and its whole evaluation."""
    files = RunDir(run_dir)
    return count_rows(files.metrics) >= episodes and count_rows(files.evaluation) == evaluation_episodes


def committed_complete(run_dir: Path, episodes: int, evaluation_episodes: int) -> bool:
    """Whether a run folder without a checkpoint holds a whole run: its config, one metrics row
    per training episode and its evaluation. Committed run folders keep only these files (no
    checkpoints), and such a run counts as done: it is neither retrained nor re-evaluated."""
    files = RunDir(run_dir)
    if files.checkpoint.is_file() or not files.evaluation.is_file():
        return False  # a run in progress (or one that crashed before its first checkpoint)
    if not (holds_whole_run(run_dir, episodes, evaluation_episodes) and files.config.is_file()):
        raise RunError(
            f"{run_dir} holds a finished run without a checkpoint ({count_rows(files.metrics)} training and "
            f"{count_rows(files.evaluation)} evaluation episodes), not the {episodes} and {evaluation_episodes} "
            "asked for: it cannot be continued; use another results folder or the profile it was made with"
        )
    return True


def execute_run(spec: RunSpec, on_checkpoint: Callable[[Path], None] | None = None) -> dict[str, Any]:
    """Train (fresh, resumed or skipped when complete), then evaluate; returns timings.

    ``on_checkpoint(run_dir)`` runs after each checkpoint (see ``train``).
    """
    import torch

    torch.set_num_threads(1)  # one thread per run (runs x processes x threads <= cores) until a learner sets its own
    config = spec.train_config
    run_dir = Path(spec.run_dir)
    files = RunDir(run_dir)
    if committed_complete(run_dir, config.episodes, spec.evaluation_episodes):
        saved = config_io.load_json(TrainConfig, files.config)
        if saved != config:
            differences = config_io.config_differences(
                config_io.to_dict(saved), config_io.to_dict(config), ("committed", "now")
            )
            raise RunError(f"{run_dir} was made with another config: " + "; ".join(differences))
        return {"name": spec.name, "run_dir": spec.run_dir}
    done = finished_episodes(run_dir)
    started = time.perf_counter()
    trained = done < config.episodes
    if trained:
        train(
            config,
            run_dir,
            resume=done > 0,
            init_from=Path(spec.init_from) if spec.init_from and done == 0 else None,
            progress=False,
            on_checkpoint=on_checkpoint,
            env_worker=spec.env_worker,
        )
        seconds = time.perf_counter() - started
        atomic_write_text(
            files.timing,
            json.dumps({"episodes": config.episodes - done, "seconds": seconds}, indent=2) + "\n",
        )
    # a run extended here (more episodes than its folder held) has an evaluation of its older checkpoint
    if trained or count_rows(files.evaluation) != spec.evaluation_episodes:
        if not files.checkpoint.is_file():
            raise RunError(
                f"{run_dir}: its evaluation has {count_rows(files.evaluation)} episodes, not "
                f"{spec.evaluation_episodes}, and it has no checkpoint to evaluate again"
            )
        steps: list[dict[str, Any]] = []
        result = evaluate(files.checkpoint, episodes=spec.evaluation_episodes, progress=False, step_log=steps)
        atomic_write_text(files.evaluation_steps, records_csv(step_columns(config.env.camera_names), steps))
        atomic_write_text(files.evaluation, records_csv(result.columns, result.rows))
    return {"name": spec.name, "run_dir": spec.run_dir}


def _progress(specs: Sequence[RunSpec]) -> tuple[int, int]:
    """Episodes done so far over all runs (from their metrics files) and the total."""
    done = 0
    for spec in specs:
        done += count_rows(RunDir(Path(spec.run_dir)).metrics)
    return done, sum(spec.train_config.episodes for spec in specs)


PARENT_POLL_SECONDS = 2.0
"""How often a run worker checks that the process that started it is still alive."""


def _exit_with(parent: int, poll: float) -> None:
    """End this process once ``parent`` is gone (this process was handed to another parent)."""
    while os.getppid() == parent:
        time.sleep(poll)
    os._exit(1)  # the parent is gone: nobody collects this run's result, and its checkpoint resumes it


def start_run_worker(parent: int, poll: float = PARENT_POLL_SECONDS) -> None:
    """A run worker's initializer: the allocator setting, and a watch on the parent. A ``compare``
    stopped by a signal (SIGTERM, SIGKILL, a closed session) cannot shut its pool down, and its
    workers would go on training runs no one waits for, writing into folders a rerun then
    shares; with the watch they end within ``poll`` seconds, and the rerun resumes each run from
    its last checkpoint."""
    keep_freed_memory()
    threading.Thread(target=_exit_with, args=(parent, poll), daemon=True, name="exit-with-parent").start()


def run_all(
    specs: Sequence[RunSpec],
    *,
    workers: int,
    progress: bool = True,
    submit: Callable[[RunSpec], Future[dict[str, Any]]] | None = None,
) -> list[dict[str, Any]]:
    """Run every spec, ``workers`` at a time in local processes (or through ``submit``).

    A progress bar counts training episodes over all runs, with rate and ETA.
    """
    executor: ProcessPoolExecutor | None = None
    if submit is None:
        executor = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=start_run_worker,
            initargs=(os.getpid(),),
        )
        submit = lambda spec: executor.submit(execute_run, spec)  # noqa: E731
    try:
        futures = [submit(spec) for spec in specs]
        done, total = _progress(specs)
        bar = tqdm(total=total, initial=done, desc="experiment", unit="ep", disable=not progress)
        while not all(future.done() for future in futures):
            time.sleep(2.0)
            bar.update(_progress(specs)[0] - bar.n)
        bar.update(_progress(specs)[0] - bar.n)
        bar.close()
        return [future.result() for future in futures]  # re-raises a failed run's error
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


def env_worker_per_run(runs: int, cores: int | None = None) -> bool:
    """Whether each of ``runs`` parallel runs steps its env in a worker process of its own.

    The rule (runs x processes x threads <= cores): every learner has one torch thread
    (``LearnerConfig.threads``), and a run gets a second process for its env only when there
    is a core for it, ``cores >= 2 x runs``. With the default of one run per core, each core
    trains one run in one process, which keeps both cores of a 2-core machine busy with two
    runs; ``--workers 1`` there gives the one run the env worker instead.
    """
    return (cores or default_workers()) >= 2 * runs
