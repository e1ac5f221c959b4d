"""Env steps per second against the number of envs per learner, and where each step's CPU goes.

For every N in ``--envs`` (default 1, 2, 4, 8) and every way of stepping the envs (worker
processes, the ``marl-switch train`` default on 2+ cores, and in-process, ``--inline-env``,
what ``compare`` uses when it runs one training run per core), a fresh process trains the
default config for ``--episodes`` episodes. The measurements interleave (the order rotating
between repeats, so machine noise hits all alike). For each it prints:

* whole-process env steps/s (interpreter start, imports and env start-up included) and the
  loop's own rate;
* the CPU per env step, split into the env (the workers' CPU, or the env's share in-process)
  and the learner's process (all its threads: acting, updates, pipes, logging, checkpoints,
  the plotting import), with the loop thread's time acting (forward passes, intrinsic
  reward, storing) and running or waiting for updates;
* the cores the loop kept busy (CPU time / wall time).

The limit is the CPU one env step costs in all (env + acting + update) over the cores.

    python benchmarks/envs_scaling.py [--episodes 60] [--repeats 2] [--envs 1,2,4,8] [--background]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def child(envs: int, episodes: int, worker: bool, background: bool) -> None:
    """One measured training run in this process; prints its figures as one JSON line."""
    from marl_switch.train.config import TrainConfig
    from marl_switch.train.timing import LoopTimer
    from marl_switch.train.trainer import train

    default = TrainConfig()
    learner = dataclasses.replace(default.learner, background_updates=background)
    config = dataclasses.replace(default, episodes=episodes, envs=envs, tensorboard=False, learner=learner)
    timer = LoopTimer()
    with tempfile.TemporaryDirectory() as folder:
        result = train(config, Path(folder), progress=False, timer=timer, env_worker=worker)
    steps = int(result.rows[-1]["total_steps"])
    totals = dict(timer.totals)
    print(
        json.dumps(
            {
                "steps": steps,
                "loop_wall": timer.loop_wall_s,
                "main_cpu": timer.loop_cpu_s,
                "worker_cpu": timer.worker_cpu_s,
                "act": totals.get("act", 0.0),
                "update": totals.get("update", 0.0),
                "env_wait": totals.get("env", 0.0),
            }
        )
    )


def measure(envs: int, episodes: int, worker: bool, background: bool) -> dict[str, float]:
    command = [sys.executable, __file__, "--child", str(envs), "--episodes", str(episodes)]
    if not worker:
        command.append("--inline")
    if background:
        command.append("--background")
    started = time.perf_counter()
    output = subprocess.run(command, check=True, capture_output=True, text=True).stdout
    figures: dict[str, float] = json.loads(output.strip().splitlines()[-1])
    figures["process_wall"] = time.perf_counter() - started
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=60, help="training episodes per measurement")
    parser.add_argument("--repeats", type=int, default=2, help="interleaved measurements of each setting")
    parser.add_argument("--envs", default="1,2,4,8", help="comma-separated numbers of envs")
    parser.add_argument("--child", type=int, help=argparse.SUPPRESS)
    parser.add_argument("--inline", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument(
        "--background",
        action="store_true",
        help="also measure every setting with the updates in a background thread (LearnerConfig.background_updates)",
    )
    args = parser.parse_args()
    if args.child is not None:
        child(args.child, args.episodes, worker=not args.inline, background=args.background)
        return
    modes = (False, True) if args.background else (False,)
    settings = [
        (n, worker, background)
        for n in (int(v) for v in args.envs.split(","))
        for worker in (True, False)
        for background in modes
    ]
    print(
        f"settings: default config, {args.episodes} episodes per measurement, {args.repeats} interleaved repeats, "
        f"{os.cpu_count()} cores; 'workers': one env process per env (train's default here), 'inline': the envs "
        "in the learner's process (compare's, one run per core); 'background': LearnerConfig.background_updates"
    )
    results: dict[tuple[int, bool, bool], list[dict[str, float]]] = {setting: [] for setting in settings}
    for repeat in range(args.repeats):
        order = settings[repeat % len(settings) :] + settings[: repeat % len(settings)]
        for n, worker, background in order:
            figures = measure(n, args.episodes, worker, background)
            results[(n, worker, background)].append(figures)
            print(
                f"repeat {repeat}: N={n} {'workers' if worker else 'inline '} "
                f"{'background' if background else 'in loop   '}: "
                f"{figures['steps'] / figures['process_wall']:6.1f} env steps/s whole process",
                flush=True,
            )
    print()
    print(
        "| N | envs in | updates | env steps/s (process) | loop steps/s | CPU ms per env step: env | learner "
        "(all threads) | of which acting | update in the loop's thread | cores busy |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (n, worker, background), runs in results.items():

        def median(key: str, runs: list[dict[str, float]] = runs) -> float:
            return statistics.median(run[key] for run in runs)

        steps = median("steps")
        process_rate = statistics.median(run["steps"] / run["process_wall"] for run in runs)
        loop_rate = statistics.median(run["steps"] / run["loop_wall"] for run in runs)
        act, update = 1000 * median("act") / steps, 1000 * median("update") / steps
        main_cpu, worker_cpu = 1000 * median("main_cpu") / steps, 1000 * median("worker_cpu") / steps
        # in-process the loop thread's env time is the env's CPU, inside the learner process's
        env = worker_cpu if worker else 1000 * median("env_wait") / steps
        learner = main_cpu if worker else main_cpu - env
        busy = statistics.median((run["main_cpu"] + run["worker_cpu"]) / run["loop_wall"] for run in runs)
        print(
            f"| {n} | {'workers' if worker else 'inline'} | {'background' if background else 'in the loop'} | "
            f"{process_rate:.1f} | {loop_rate:.1f} | {env:.2f} | {learner:.2f} | {act:.2f} | {update:.2f} | "
            f"{busy:.2f} |"
        )


if __name__ == "__main__":
    main()
