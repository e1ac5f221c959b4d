"""Training speed of the full Algorithm 1 loop against the env alone, measured in one run.

Prints: env steps/s of the training loop (acting, env, storing and updating, no
checkpoint or logging I/O), the env-only rate (random actions, same env config), the
split of loop time into env / acting / updates / other, and the time of one minibatch
update. Goal: with the default config the loop runs at least half as fast as the env.

    python benchmarks/train_throughput.py [--episodes 20] [--repeats 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np

from marl_switch.train.config import TrainConfig
from marl_switch.train.episode import LoopTimer
from marl_switch.train.trainer import build_env, train


def env_only_rate(config: TrainConfig, steps: int) -> float:
    """Random actions in the env the trainer builds (same camera setup and spaces)."""
    env = build_env(config)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    start = time.perf_counter()
    for _ in range(steps):
        if not env.agents:
            env.reset()
        env.step({agent: int(rng.integers(int(env.action_space(agent).n))) for agent in env.agents})
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed


def loop_measurement(config: TrainConfig) -> tuple[float, dict[str, float], int, int]:
    timer = LoopTimer()
    with tempfile.TemporaryDirectory() as folder:
        result = train(config, Path(folder), progress=False, timer=timer)
    steps = int(result.rows[-1]["total_steps"])
    updates = int(sum(row["updates"] for row in result.rows))
    return steps / sum(timer.totals.values()), dict(timer.totals), steps, updates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=20, help="training episodes per measurement")
    parser.add_argument("--repeats", type=int, default=2, help="alternating env-only / loop measurements")
    args = parser.parse_args()
    config = dataclasses.replace(TrainConfig(), episodes=args.episodes, tensorboard=False, checkpoint_every=10**6)
    results = []
    for _ in range(args.repeats):  # interleaved, so machine noise hits both alike
        env_rate = env_only_rate(config, steps=args.episodes * config.env.max_cycles)
        loop_rate, totals, steps, updates = loop_measurement(config)
        results.append((env_rate, loop_rate, totals, steps, updates))
    print(
        f"default config: agent {config.variant}, {config.env.image_size[0]}x{config.env.image_size[1]} images, "
        f"batch D={config.learner.batch_size}, conv {config.network.conv_channels}, heads {config.network.head_hidden}"
    )
    for index, (env_rate, loop_rate, totals, steps, updates) in enumerate(results):
        loop_time = sum(totals.values())
        split = ", ".join(f"{part} {100 * seconds / loop_time:.0f}%" for part, seconds in sorted(totals.items()))
        print(
            f"run {index}: env only {env_rate:6.1f} steps/s | training loop {loop_rate:6.1f} steps/s | "
            f"ratio {loop_rate / env_rate:.3f} (goal >= 0.5)"
        )
        print(
            f"       loop time: {split}; {updates} updates of {config.learner.batch_size}, "
            f"{1000 * totals.get('update', 0.0) / max(updates, 1):.1f} ms each; "
            f"acting {1000 * totals.get('act', 0.0) / steps:.2f} ms/step"
        )


if __name__ == "__main__":
    main()
