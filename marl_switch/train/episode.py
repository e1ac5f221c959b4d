"""One episode of acting (and, when training, storing and learning), as a plain function.

The same function trains, evaluates greedily and runs the random baseline (or any other
``Policy``), so all are measured identically. It sees the env as one system
(``envs.system.SystemView``): one observation, reward and end per step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from marl_switch.envs.system import System, SystemView
from marl_switch.train.closed_loop import EpisodeTrace
from marl_switch.train.config import EVALUATION_SEED
from marl_switch.train.env_worker import step_while
from marl_switch.train.metrics import EpisodeMetrics
from marl_switch.train.observers import EpisodeObserver
from marl_switch.train.policy import Policy
from marl_switch.train.timing import LoopTimer

__all__ = ["EVALUATION_SEED", "LoopTimer", "episode_seed", "play", "run_episode"]


def episode_seed(run_seed: int, episode: int) -> int:
    """The env seed of an episode: independent streams per (run seed, episode index)."""
    return int(np.random.SeedSequence([run_seed, episode]).generate_state(1)[0])


def run_episode(
    system: System,
    policy: Policy,
    *,
    episode: int,
    env_seed: int,
    epsilon: float,
    learn: bool,
    total_steps: int = 0,
    timer: LoopTimer | None = None,
    reset_options: dict[str, Any] | None = None,
    observers: Sequence[EpisodeObserver] = (),
) -> EpisodeMetrics:
    """Play one episode of ``policy`` (learning from it when ``learn``); its metrics.

    The one episode loop of the package; over 60 lines on purpose, so that it reads top to
    bottom (reset, then act, step, observe, learn) with the step's bookkeeping beside it.

    ``reset_options`` go to the env's reset; ``observers`` are told of the reset and of every
    step (a step log, a closed-loop trace, a video: ``observers.py``).
    """
    timer = timer or LoopTimer()
    timer.restart()
    observation, info = system.reset(seed=env_seed, options=reset_options)
    for observer in observers:
        observer.on_reset(system, episode, observation, info)
    timer.lap("env")

    return_ext = return_int = 0.0
    intrinsic_steps = 0
    steps = switches = hand_steps = head_seen = hand_seen = 0
    losses: list[float] = []
    distances = [info["distance"]]
    while system.running:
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
        for observer in observers:
            observer.on_step(actions, info, step)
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


def play(system: SystemView, policy: Policy, *, seed: int, options: Mapping[str, Any] | None = None) -> EpisodeTrace:
    """One greedy episode of ``policy`` (any controller: the policy interface), and its closed-loop trace.

    For drivers outside the trainer (scripted controllers, fixed sequences). ``options``
    are reset options; ``closed_loop.twin_options`` gives an episode's twin its start state.
    """
    trace = EpisodeTrace()
    options = dict(options or {})
    run_episode(
        system, policy, episode=0, env_seed=seed, epsilon=0.0, learn=False, reset_options=options, observers=[trace]
    )
    return trace
