"""One episode of acting (and, when training, storing and learning), as a plain function.

The same function trains, evaluates greedily and runs the random baseline (or any other
``Policy``), so all are measured identically. It sees the env as one system
(``envs.system.SystemView``): one observation, reward and end per step.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from marl_switch.envs.actions import JOINT_AGENTS
from marl_switch.envs.system import SystemView
from marl_switch.train.closed_loop import EpisodeTrace
from marl_switch.train.config import EVALUATION_SEED
from marl_switch.train.env_worker import EnvWorker, step_while
from marl_switch.train.metrics import EpisodeMetrics
from marl_switch.train.policy import Policy
from marl_switch.train.timing import LoopTimer
from marl_switch.train.video import EpisodeRecorder

__all__ = ["EVALUATION_SEED", "LoopTimer", "episode_seed", "run_episode"]


def episode_seed(run_seed: int, episode: int) -> int:
    """The env seed of an episode: independent streams per (run seed, episode index)."""
    return int(np.random.SeedSequence([run_seed, episode]).generate_state(1)[0])


def run_episode(
    system: SystemView | EnvWorker,
    policy: Policy,
    *,
    episode: int,
    env_seed: int,
    epsilon: float,
    learn: bool,
    total_steps: int,
    timer: LoopTimer | None = None,
    step_log: list[dict[str, Any]] | None = None,
    trace: EpisodeTrace | None = None,
    reset_options: dict[str, Any] | None = None,
    video: EpisodeRecorder | None = None,
) -> EpisodeMetrics:
    """Play one episode of ``policy`` (learning from it when ``learn``).

    ``step_log`` collects, for every observation acted on, the camera, the distance and
    the cube's visibility in each camera (for camera-usage analysis); ``trace`` records
    what the closed-loop check needs; ``reset_options`` go to the env's reset; ``video``
    records a frame after the reset and after every step.
    """
    timer = timer or LoopTimer()
    joint_rows = [system.agents.index(agent) for agent in JOINT_AGENTS]
    timer.restart()
    observation, info = system.reset(seed=env_seed, options=reset_options)
    if trace is not None:
        trace.start(system.env.state())
    if video is not None:
        video.record(info)
    timer.lap("env")

    return_ext = return_int = 0.0
    intrinsic_steps = 0
    steps = switches = hand_steps = head_seen = hand_seen = 0
    losses: list[float] = []
    distances = [info["distance"]]
    while system.running:
        if step_log is not None:
            step_log.append(
                {
                    "episode": episode,
                    "step": steps,
                    "camera": info["camera"],
                    "distance": info["distance"],
                    "head_visible": int(info["cube_visible"]["head"]),
                    "hand_visible": int(info["cube_visible"]["hand"]),
                }
            )
        hand_steps += info["camera"] == "hand"
        head_seen += info["cube_visible"]["head"]
        hand_seen += info["cube_visible"]["hand"]
        actions = policy.act(observation, info, epsilon)
        timer.lap("act")

        # The update the previous step made due runs while the env takes this step (in a worker
        # process, at the same time): it reads the replay buffers only, and this step's action
        # was chosen before it, so the order changes no result.
        step, loss = step_while(system, actions, policy.update)  # a learning policy laps its update time
        timer.lap("env")
        if loss is not None:
            losses.append(loss)
        switches += step.info["camera"] != info["camera"]
        if trace is not None:
            trace.record(actions[joint_rows].tolist(), info, step.info)
        if video is not None:
            video.record(step.info)
        feedback = policy.observe(step, learn=learn)  # a learning policy laps its own act / store time
        if feedback.intrinsic is not None:
            return_int += feedback.intrinsic
            intrinsic_steps += 1

        return_ext += step.reward
        steps += 1
        distances.append(step.info["distance"])
        observation, info = step.observation, step.info
        timer.lap("other")
    last = policy.update()  # the last step's update, before the episode's row and the next reset
    if last is not None:
        losses.append(last)
    timer.lap("other")

    return EpisodeMetrics(
        episode=episode,
        env_seed=env_seed,
        steps=steps,
        return_ext=return_ext,
        return_int=return_int if intrinsic_steps else math.nan,
        tracking_error=info["tracking_error"],
        success=int(info["is_success"]),
        final_distance=info["distance"],
        min_distance=min(distances[1:]),
        switches=switches,
        hand_fraction=hand_steps / steps if system.env.config.cameras != "both" else math.nan,
        head_visible=head_seen / steps,
        hand_visible=hand_seen / steps,
        loss=float(np.mean(losses)) if losses else math.nan,
        updates=len(losses),
        epsilon=epsilon,
        total_steps=total_steps + steps,
    )
