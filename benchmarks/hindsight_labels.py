"""How good are cube labels made from the reward alone? Hindsight multilateration, offline.

Issue 42's first gate: before any RL run, the cube positions that ``agents.hindsight`` fits to
an episode's rewards and tip path (forward kinematics of the joint angles) are scored against
the truth, per step, in cm. The privileged label is the truth itself (0 cm); the label-free
baseline is the prior, the centre of the cube's start distribution, which any learner has.

The episodes come from two behaviours a learner shows: ``random`` (every agent uniform, as at
epsilon 1, the start of training) and ``reaching`` (the oracle reference controller with each
joint's action replaced at random with probability 0.3, as a learner that has begun to reach).
The axes: the cube's speed (``cube.max_speed``: still, the task's own, twice that; the default
task's is 5 cm/s, the faults task's 15) and the stretch each fit sees (the whole episode, or a
window of W steps centred on the labelled step).
The last columns are the labels the learner trains on (``LearnerConfig.hindsight_*``:
``label_episode``, one fit per block of ``hindsight_window`` steps, blocks whose residual
exceeds ``hindsight_max_residual`` unlabelled): their error over the labelled steps, the share
of steps labelled, and the fit's time per episode beside the time the episode took to play.
Rewards are rounded to float32, as the replay buffer stores them.

    python -m benchmarks.hindsight_labels --episodes 40
    python -m benchmarks.hindsight_labels --episodes 20 --task faults   # another task preset
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from tqdm import tqdm

from benchmarks.runner import machine_line
from marl_switch.agents.config import LearnerConfig
from marl_switch.agents.hindsight import fit_cube_track
from marl_switch.control.controllers import make_controller, prior_mean
from marl_switch.control.interface import Controller
from marl_switch.control.reaching import ArmModel
from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.presets import TASK_PRESETS, task_preset
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.sim.scene import CUBE_CENTER_Z
from marl_switch.train.hindsight_labels import HindsightSetup

WINDOWS = (None, 25, 10)
"""None: the whole episode; W: the W steps centred on the labelled step."""
SPEED_FACTORS = (0.0, 1.0, 2.0)
"""The cube speeds of the axis, as multiples of the task's own ``cube.max_speed``."""
RANDOM_ACTION_SHARE = 0.3


def play(config: SawyerSwitchConfig, behaviour: str, seeds: Sequence[int]) -> list[dict[str, np.ndarray]]:
    """The episodes of ``seeds`` under ``behaviour``, in one env (and, for ``reaching``, one arm
    model): each its tips (T + 1, 3), float32 rewards (T,), true cubes (T + 1, 3) and success."""
    env = sawyer_switch_v0.parallel_env(config)
    model = ArmModel(config) if behaviour == "reaching" else None
    controller = make_controller("oracle", config, model) if model is not None else None
    try:
        episodes = []
        for seed in seeds:
            started = time.perf_counter()
            episode = _episode(env, controller, seed)
            episode["seconds"] = np.array(time.perf_counter() - started)
            episodes.append(episode)
        return episodes
    finally:
        env.close()
        if model is not None:
            model.close()


def _episode(env: SawyerSwitchEnv, controller: Controller | None, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    observations, infos = env.reset(seed=seed)
    tips, cubes, rewards = [infos["joint_0"]["end_effector"]], [infos["joint_0"]["cube"]], []
    success = False
    while env.agents:
        agents = env.agents
        actions = {agent: int(rng.integers(int(env.action_space(agent).n))) for agent in agents}
        if controller is not None:  # a fresh estimate at each episode's first step (info["step"] == 0)
            planned = controller.decide(observations["joint_0"], infos["joint_0"])
            actions = {
                agent: int(planned[index]) if rng.random() > RANDOM_ACTION_SHARE else actions[agent]
                for index, agent in enumerate(agents)
            }
        observations, reward, terminations, _, infos = env.step(actions)
        rewards.append(np.float32(reward["joint_0"]))
        tips.append(infos["joint_0"]["end_effector"])
        cubes.append(infos["joint_0"]["cube"])
        success = bool(terminations["joint_0"])
    return {
        "tips": np.array(tips),
        "rewards": np.array(rewards, dtype=np.float64),
        "cubes": np.array(cubes),
        "success": np.array(success),
    }


def label_errors(episode: dict[str, np.ndarray], config: SawyerSwitchConfig, window: int | None) -> np.ndarray:
    """|fitted - true| cube (x, y) per step (m), each step labelled by the fit of its stretch."""
    tips, rewards, cubes = episode["tips"], episode["rewards"], episode["cubes"]
    steps = len(tips)
    starts = HindsightSetup.for_task(LearnerConfig(), config).starts  # the learner's 3 x 3 grid
    errors = np.empty(steps)

    def fitted(first: int, last: int) -> np.ndarray:
        returns = np.concatenate([[0.0], np.cumsum(rewards[first:last])])
        ended = bool(episode["success"]) and last == steps - 1
        fit = fit_cube_track(
            tips[first : last + 1],
            returns,
            plane_z=CUBE_CENTER_Z,
            starts=starts,
            velocity_prior=1.0,
            success_radius=config.success_radius if ended else None,
        )
        return fit.positions(last - first + 1)

    if window is None or window >= steps:
        track = fitted(0, steps - 1)
        errors[:] = np.linalg.norm(track - cubes[:, :2], axis=1)
        return errors
    half = window // 2
    for step in range(steps):
        first = max(0, min(step - half, steps - window))
        track = fitted(first, first + window - 1)
        errors[step] = np.linalg.norm(track[step - first] - cubes[step, :2])
    return errors


def learner_labels(episode: dict[str, np.ndarray], config: SawyerSwitchConfig) -> tuple[np.ndarray, float]:
    """The learner's labels of ``episode`` (NaN where unlabelled) and the seconds they took."""
    setup = HindsightSetup.for_task(LearnerConfig(), config)
    started = time.perf_counter()
    labels = setup.fit(episode["tips"], episode["rewards"], success=bool(episode["success"]))
    return labels, time.perf_counter() - started


def summary(values: list[np.ndarray]) -> str:
    flat = np.concatenate(values) * 100
    return f"{np.median(flat):.1f} / {np.percentile(flat, 90):.1f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--task", choices=sorted(TASK_PRESETS), default="default", help="the task preset played")
    args = parser.parse_args()
    base = task_preset(args.task)
    speeds = [factor * base.cube.max_speed for factor in SPEED_FACTORS]
    rows: list[dict[str, Any]] = []
    settings = [(behaviour, speed) for behaviour in ("random", "reaching") for speed in speeds]
    for behaviour, speed in tqdm(settings, desc="settings", unit="setting"):
        cube = dataclasses.replace(base.cube, max_speed=speed, model="static" if speed == 0 else base.cube.model)
        config = base.replace(cube=cube)
        episodes = play(config, behaviour, range(args.seed, args.seed + args.episodes))
        prior = prior_mean(config)[:2]
        row: dict[str, Any] = {
            "behaviour": behaviour,
            "speed": speed,
            "length": float(np.mean([len(e["rewards"]) for e in episodes])),
            "prior": summary([np.linalg.norm(e["cubes"][:, :2] - prior, axis=1) for e in episodes]),
        }
        for window in WINDOWS:
            row[f"window {window or 'all'}"] = summary([label_errors(e, config, window) for e in episodes])
        labelled = [learner_labels(e, config) for e in episodes]
        errors = [
            np.linalg.norm(labels - e["cubes"][:, :2], axis=1)
            for (labels, _), e in zip(labelled, episodes, strict=True)
        ]
        row["learner's labels"] = summary([error[np.isfinite(error)] for error in errors])
        row["labelled"] = f"{np.mean(np.concatenate([np.isfinite(error) for error in errors])):.2f}"
        fit_ms = 1000 * np.mean([seconds for _, seconds in labelled])
        play_ms = 1000 * np.mean([float(e["seconds"]) for e in episodes])
        row["fit / episode (ms)"] = f"{fit_ms:.0f} / {play_ms:.0f}"
        rows.append(row)
    print(machine_line())
    print(f"task {args.task!r}, {args.episodes} episodes per setting (seeds {args.seed}..)")
    print("label error per step, cm: median / 90th pct")
    print()
    columns = [
        "behaviour",
        "speed",
        "length",
        "prior",
        *(f"window {w or 'all'}" for w in WINDOWS),
        "learner's labels",
        "labelled",
        "fit / episode (ms)",
    ]
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        cells = [f"{row[c]:.2f}" if isinstance(row[c], float) else str(row[c]) for c in columns]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
