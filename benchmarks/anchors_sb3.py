"""What a user would pick instead: SB3's PPO on the same env, budget and held-out episodes as ours.

Issue 22, section 4. Stable-Baselines3's PPO (``MultiInputPolicy``: SB3's CNN on the image beside
the joint angles) drives the whole robot through the Gymnasium face (``SawyerSwitchSystemEnv``),
one ``MultiDiscrete`` action for the 7 joints and, in ``switching``, the camera of the next
step; it learns from r_ext alone. It gets each variant's env exactly as our learner's runs get it
(``TrainConfig.run_env``), the same number of env steps as a run of ``--profile`` and the same
number of envs (``--envs``, each in a worker process), SB3's default hyperparameters except a
rollout of 512 steps per env (its default 2048 would give a 30 000-step budget three updates).
The trained model is then wrapped as a controller and played through this project's own
evaluation (``trainer.evaluate_policy``): the same held-out episodes and twins, so its reward,
success and closed-loop verdict sit beside ours in docs/learning.md.

    python benchmarks/anchors_sb3.py results/learning/anchors [--variants head,switching]
        [--seeds 0 1] [--profile quick] [--envs 4]

Each run writes ``ROOT/VARIANT-seedS/evaluation.csv`` (one row per evaluation episode, the
closed-loop columns included) and ``timing.json``; finished runs are skipped.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import statistics
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import SubprocVecEnv

from marl_switch.control.interface import Actions, Controller
from marl_switch.envs.observations import Observation
from marl_switch.envs.sawyer_switch_system import SawyerSwitchSystemEnv
from marl_switch.experiments.profiles import PROFILES
from marl_switch.results import atomic_write_text, read_numeric_rows, records_csv
from marl_switch.train.closed_loop import summarize
from marl_switch.train.config import TrainConfig
from marl_switch.train.trainer import evaluate_policy

ROLLOUT_PER_ENV = 512


class SB3Controller(Controller):
    """A trained SB3 model as this project's controller: its deterministic action for each observation."""

    def __init__(self, model: PPO) -> None:
        self.model = model

    def decide(self, observation: Observation, info: Mapping[str, Any]) -> Actions:
        action, _ = self.model.predict(dict(observation), deterministic=True)
        return np.asarray(action, dtype=np.int64)


def run(root: Path, variant: str, seed: int, steps: int, envs: int, episodes: int) -> Path:
    folder = root / f"{variant}-seed{seed}"
    if (folder / "evaluation.csv").exists():
        return folder
    config = dataclasses.replace(TrainConfig(), variant=variant, seed=seed, envs=envs)
    vector = SubprocVecEnv([functools.partial(SawyerSwitchSystemEnv, config.run_env) for _ in range(envs)])
    vector.seed(seed)
    start = time.perf_counter()
    model = PPO("MultiInputPolicy", vector, n_steps=ROLLOUT_PER_ENV, seed=seed, device="cpu", verbose=0)
    model.learn(total_timesteps=steps)
    seconds = time.perf_counter() - start
    vector.close()
    evaluation = evaluate_policy(lambda system: SB3Controller(model), config, episodes=episodes)
    folder.mkdir(parents=True, exist_ok=True)
    columns = list(evaluation.rows[0])
    atomic_write_text(folder / "evaluation.csv", records_csv(columns, evaluation.rows))
    atomic_write_text(folder / "timing.json", json.dumps({"train_seconds": seconds, "env_steps": steps}) + "\n")
    return folder


def table(root: Path) -> str:
    lines = [
        "| anchor | variant | seeds | reward (m) | success | follow gain | verdict per seed | minutes per run |",
        "|---|---|---|---|---|---|---|---|",
    ]
    variants = sorted({path.name.rsplit("-seed", 1)[0] for path in root.glob("*-seed*")})
    for variant in variants:
        folders = sorted(root.glob(f"{variant}-seed*"))
        rows = [read_numeric_rows(folder / "evaluation.csv") for folder in folders]
        figures = [summarize(r) for r in rows]
        rewards = [statistics.fmean(row["return_ext"] for row in r) for r in rows]
        success = [statistics.fmean(row["success"] for row in r) for r in rows]
        minutes = [json.loads((f / "timing.json").read_text())["train_seconds"] / 60 for f in folders]
        lines.append(
            f"| SB3 PPO | {variant} | {len(rows)} | {statistics.fmean(rewards):.3f} "
            f"({', '.join(f'{v:.3f}' for v in rewards)}) | {statistics.fmean(success):.2f} | "
            f"{statistics.fmean(f.follow_gain for f in figures):.2f} | {', '.join(f.verdict for f in figures)} | "
            f"{statistics.fmean(minutes):.1f} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("root", type=Path)
    parser.add_argument("--variants", default="head,switching")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    parser.add_argument("--profile", default="quick", help="budget and evaluation episodes (default: quick)")
    parser.add_argument("--envs", type=int, default=4, help="envs, each in a worker process (default: 4)")
    parser.add_argument("--report-only", action="store_true")
    parser.add_argument("--markdown", type=Path, help="also write the table here")
    args = parser.parse_args()
    profile = PROFILES[args.profile]
    steps = profile.episodes * TrainConfig().env.max_cycles
    if not args.report_only:
        for variant in args.variants.split(","):
            for seed in args.seeds:
                folder = run(args.root, variant, seed, steps, args.envs, profile.evaluation_episodes)
                print(f"{variant} seed {seed}: {folder}")
    text = table(args.root)
    print(text)
    if args.markdown is not None:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(text + "\n")


if __name__ == "__main__":
    main()
