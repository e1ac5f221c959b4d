"""Training speed of the full Algorithm 1 loop against the env alone, measured in one run.

Interleaved, per repeat: the env alone (random actions, same env config, in this process),
the training loop with the env in this process (``--inline-env``), and the training loop
with the env in a worker process stepping while the learner updates (the ``marl-switch
train`` default on 2+ cores). The loop runs as ``train`` runs it: acting, env, storing,
updates, the metrics rows and the checkpoints (every ``checkpoint_every`` episodes, written
by a background thread); no TensorBoard.

For each it prints steps/s, the loop / env ratio of wall time per step and of CPU time per
step (the worker's CPU time is added to the learner's: overlap saves wall time, not CPU
time), and where the loop's time goes. Issue 11's goal: loop time per step <= 1.3 x the env's.

    python benchmarks/train_throughput.py [--episodes 50] [--repeats 3] [--variant switching]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from marl_switch.train.config import TrainConfig
from marl_switch.train.timing import LoopTimer
from marl_switch.train.trainer import build_env, train

GOAL = 1.3
"""Issue 11: the loop's time per step at most this multiple of the env's."""


def env_only(config: TrainConfig, steps: int) -> tuple[float, float]:
    """Wall and CPU seconds per step of random actions in the env the trainer builds."""
    env = build_env(config)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    wall, cpu = time.perf_counter(), time.process_time()
    for _ in range(steps):
        if not env.agents:
            env.reset()
        env.step({agent: int(rng.integers(int(env.action_space(agent).n))) for agent in env.agents})
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    env.close()
    return wall / steps, cpu / steps


def loop(config: TrainConfig, *, worker: bool) -> tuple[float, float, LoopTimer, int, int]:
    """Wall and CPU seconds per step of the training loop, its timer, steps and updates."""
    timer = LoopTimer()
    with tempfile.TemporaryDirectory() as folder:
        result = train(config, Path(folder), progress=False, timer=timer, env_worker=worker)
    steps = int(result.rows[-1]["total_steps"])
    updates = int(sum(row["updates"] for row in result.rows))
    return timer.loop_wall_s / steps, (timer.loop_cpu_s + timer.worker_cpu_s) / steps, timer, steps, updates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=50, help="training episodes per measurement")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved env / inline / worker measurements")
    parser.add_argument("--variant", default="switching", help="variant (default: switching)")
    args = parser.parse_args()
    config = dataclasses.replace(TrainConfig(), episodes=args.episodes, tensorboard=False, variant=args.variant)
    print(
        f"settings: agent {config.variant}, {args.episodes} episodes x {config.env.max_cycles} steps per measurement, "
        f"{config.env.image_size[0]}x{config.env.image_size[1]} images, batch D={config.learner.batch_size}, "
        f"buffer {config.learner.buffer_capacity}, conv {config.network.conv_channels}, heads "
        f"{config.network.head_hidden}, torch threads {config.learner.threads}, checkpoint every "
        f"{config.checkpoint_every} episodes, {args.repeats} interleaved repeats"
    )
    ratios: dict[str, list[float]] = {"inline wall": [], "inline cpu": [], "worker wall": [], "worker cpu": []}
    for repeat in range(args.repeats):  # interleaved, so machine noise hits all alike
        env_wall, env_cpu = env_only(config, steps=args.episodes * config.env.max_cycles)
        print(
            f"repeat {repeat}: env only {1 / env_wall:6.1f} steps/s ({1000 * env_wall:.2f} ms wall, "
            f"{1000 * env_cpu:.2f} ms CPU per step)"
        )
        for name, worker in (("inline", False), ("worker", True)):
            wall, cpu, timer, steps, updates = loop(config, worker=worker)
            ratios[f"{name} wall"].append(wall / env_wall)
            ratios[f"{name} cpu"].append(cpu / env_cpu)
            parts = sum(timer.totals.values())
            split = ", ".join(f"{part} {100 * seconds / parts:.0f}%" for part, seconds in sorted(timer.totals.items()))
            print(
                f"  loop, env {name:6}: {1 / wall:6.1f} steps/s | wall ratio {wall / env_wall:.2f} | "
                f"CPU ratio {cpu / env_cpu:.2f} (learner {1000 * timer.loop_cpu_s / steps:.2f} + env worker "
                f"{1000 * timer.worker_cpu_s / steps:.2f} ms CPU per step)"
            )
            update_ms = 1000 * timer.totals.get("update", 0.0) / max(updates, 1)
            print(
                f"    main thread's time: {split} ('env' is waiting for the env; with the worker the update "
                f"runs during the env step); {updates} updates, {update_ms:.1f} ms each; "
                f"acting {1000 * timer.totals.get('act', 0.0) / steps:.2f} ms/step; checkpoint writer "
                f"thread {timer.checkpoint_write_s:.2f} s in all"
            )
    print(f"medians over {args.repeats} repeats (loop / env time per step; goal <= {GOAL}):")
    for name, values in ratios.items():
        print(f"  {name:11}: {statistics.median(values):.2f}  (runs: {', '.join(f'{v:.2f}' for v in values)})")


if __name__ == "__main__":
    main()
