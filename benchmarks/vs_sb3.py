"""Whole-process wall time: ``marl-switch train`` against Stable-Baselines3 DQN on the same env.

Each pair runs, one after the other (the order alternating between pairs, so machine noise
hits both alike), two fresh processes:

* ``marl-switch train --episodes N`` with the default config (the state switching agent,
  ``TrainConfig.envs`` envs, each in a worker process on 2+ cores, one learner thread, its
  checkpoints, metrics, TensorBoard scalars and end-of-run plot);
* SB3 ``DQN("MultiInputPolicy")`` on the same default env through SuperSuit
  (``pettingzoo_env_to_vec_env_v1``: 1 env = one vector slot per agent, 8 slots, as
  ``marl_switch.integrations.sb3``) with the same number of envs (``concat_vec_envs_v1``
  with that many copies and ``num_cpus`` as many, one process each, as ours), for the same
  number of env steps, at the same update ratio: one gradient step on a minibatch of 32
  every 32 env steps (``train_freq`` 32 / envs vector steps), a 2000-transition buffer per
  stream (SB3's ``buffer_size`` counts all slots together, so 8 x envs x 2000),
  ``learning_starts`` 0, one torch thread unless told.

Both times include the interpreter start and imports. Prints every pair, the medians, the
ratio SB3 / marl-switch per env step (issue 11's goal: >= 1.5) and the settings. Needs the
``sb3`` extra. ``--base REV`` adds a third process to every pair: the same ``marl-switch
train`` with the code of commit REV (``git archive`` into a temporary folder, on
``PYTHONPATH``), and prints this checkout's speed-up over it; the order rotates over the three.

    python -m benchmarks.vs_sb3 [--episodes 40] [--pairs 3] [--sb3-threads 1] [--base REV] [--envs 4]
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.runner import REPOSITORY, code_of, environment_on

BATCH = 32
"""marl-switch's D (``LearnerConfig.batch_size``): the minibatch, and env steps per update."""
BUFFER = 2000
"""marl-switch's replay buffer per camera mode (``LearnerConfig.buffer_capacity``)."""
MAX_CYCLES = 50
"""Steps per episode of the default env."""


def sb3_child(env_steps: int, threads: int, envs: int) -> None:
    """The SB3 process: DQN on the SuperSuit vector env of ``envs`` envs for ``env_steps`` env steps."""
    import torch

    torch.set_num_threads(threads)
    import supersuit as ss
    from stable_baselines3 import DQN
    from stable_baselines3.common.utils import set_random_seed

    from marl_switch.envs import sawyer_switch_v0

    env = sawyer_switch_v0.parallel_env(max_cycles=MAX_CYCLES)
    slots = len(env.possible_agents)
    vector = ss.concat_vec_envs_v1(
        ss.pettingzoo_env_to_vec_env_v1(env), envs, num_cpus=envs, base_class="stable_baselines3"
    )
    set_random_seed(0)
    model = DQN(
        "MultiInputPolicy",
        vector,
        buffer_size=BUFFER * slots * envs,
        batch_size=BATCH,
        train_freq=(max(1, BATCH // envs), "step"),
        gradient_steps=1,
        learning_starts=0,
        verbose=0,
    )
    model.learn(total_timesteps=env_steps * slots)
    vector.close()


def timed(command: list[str], code: Path | None = None) -> float:
    """Wall time of a fresh process; ``code``: a source tree to import marl_switch from instead."""
    started = time.perf_counter()
    environment = environment_on(code)
    subprocess.run(
        command, check=True, cwd=REPOSITORY, env=environment, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    return time.perf_counter() - started


def marl_switch_steps(run_dir: Path) -> int:
    with (run_dir / "metrics.csv").open() as file:
        return sum(int(row["steps"]) for row in csv.DictReader(file))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=40, help="marl-switch training episodes per run")
    parser.add_argument("--pairs", type=int, default=3, help="paired, interleaved runs")
    parser.add_argument("--sb3-threads", type=int, default=1, help="torch threads of the SB3 process")
    parser.add_argument("--base", help="also time marl-switch with this commit's code (e.g. the one before a change)")
    parser.add_argument("--envs", type=int, help="envs of both (default: marl-switch's default TrainConfig.envs)")
    parser.add_argument("--sb3-child", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.envs is None:
        from marl_switch.train.config import TrainConfig

        args.envs = TrainConfig().envs
    if args.sb3_child is not None:
        sb3_child(args.sb3_child, args.sb3_threads, args.envs)
        return
    env_steps = args.episodes * MAX_CYCLES
    marl_switch = str(Path(sys.executable).with_name("marl-switch"))
    sb3 = [
        sys.executable,
        "-m",
        "benchmarks.vs_sb3",
        "--sb3-child",
        str(env_steps),
        "--sb3-threads",
        str(args.sb3_threads),
    ]
    sb3 += ["--envs", str(args.envs)]
    print(
        f"settings: marl-switch train --episodes {args.episodes} --envs {args.envs} (default config, switching agent, "
        f"batch {BATCH}, buffer {BUFFER} per mode, one update per {BATCH} env steps per mode) vs SB3 DQN "
        f"MultiInputPolicy, SuperSuit {args.envs} env(s) x 8 slots in {args.envs} process(es), {env_steps} env "
        f"steps, train_freq {max(1, BATCH // args.envs)}, batch {BATCH}, buffer {BUFFER} x 8 x {args.envs}, "
        f"{args.sb3_threads} torch thread(s); {args.pairs} pairs, order rotating"
    )
    with contextlib.ExitStack() as stack:
        base_code = stack.enter_context(code_of(args.base)) if args.base else None
        pairs(args, marl_switch, sb3, env_steps, base_code)


def pairs(args: argparse.Namespace, marl_switch: str, sb3: list[str], env_steps: int, base_code: Path | None) -> None:
    ours, theirs, base, ours_rate, theirs_rate, base_rate = [], [], [], [], [], []
    for pair in range(args.pairs):
        with tempfile.TemporaryDirectory() as folder:
            run_dir, base_dir = Path(folder) / "run", Path(folder) / "base"
            flags = ["train", "--episodes", str(args.episodes), "--no-progress", "--run-dir"]
            jobs: dict[str, tuple[list[str], Path | None]] = {
                "ours": ([marl_switch, "train", "--envs", str(args.envs), *flags[1:], str(run_dir)], None),
                "sb3": (sb3, None),
            }
            if base_code is not None:
                jobs["base"] = ([sys.executable, "-m", "marl_switch.cli", *flags, str(base_dir)], base_code)
            order = list(jobs)[pair % len(jobs) :] + list(jobs)[: pair % len(jobs)]
            times = {name: timed(*jobs[name]) for name in order}
            steps = marl_switch_steps(run_dir)
            if base_code is not None:
                base.append(times["base"])
                base_rate.append(marl_switch_steps(base_dir) / times["base"])
        a, b = times["ours"], times["sb3"]
        ours.append(a)
        theirs.append(b)
        ours_rate.append(steps / a)
        theirs_rate.append(env_steps / b)
        line = (
            f"pair {pair}: marl-switch {a:6.1f} s for {steps} env steps ({steps / a:5.1f} steps/s) | "
            f"SB3 {b:6.1f} s for {env_steps} env steps ({env_steps / b:5.1f} steps/s) | "
            f"speed ratio {ours_rate[-1] / theirs_rate[-1]:.2f}"
        )
        if base_code is not None:
            line += f" | {args.base} {base[-1]:6.1f} s, this checkout {ours_rate[-1] / base_rate[-1]:.2f}x as fast"
        print(line + f" (order: {', '.join(order)})", flush=True)
    ratio = statistics.median(o / t for o, t in zip(ours_rate, theirs_rate, strict=True))
    print(
        f"medians: marl-switch {statistics.median(ours):.1f} s ({statistics.median(ours_rate):.1f} env steps/s), "
        f"SB3 {statistics.median(theirs):.1f} s ({statistics.median(theirs_rate):.1f} env steps/s); "
        f"marl-switch is {ratio:.2f}x as fast per env step (median of the pairs' ratios; goal >= 1.5)"
    )
    if base_code is not None:
        speedup = statistics.median(o / b for o, b in zip(ours_rate, base_rate, strict=True))
        print(
            f"against {args.base}: {statistics.median(base):.1f} s ({statistics.median(base_rate):.1f} env steps/s); "
            f"this checkout is {speedup:.2f}x as fast per env step (median of the pairs' ratios)"
        )


if __name__ == "__main__":
    main()
