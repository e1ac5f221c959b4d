"""Episodes of acting (and, when training, storing and learning), as one plain loop.

The same loop trains, evaluates greedily and runs the random baseline (or any other
``Policy``), so all are measured identically. It sees each env as one system
(``envs.system.SystemView``, or an ``EnvWorker`` in a child process): one observation,
reward and end per step. It drives a list of envs, each playing its own episodes, in two
groups that take turns: the policy acts for a group's envs at once (one forward pass per
camera mode), and while they step the learner observes and acts for the other group and
runs the updates made due; an env whose episode ended starts the next planned one. With
one env this is exactly the one-episode loop it grew from, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from marl_switch.control.interface import Policy
from marl_switch.envs.observations import Observation
from marl_switch.envs.system import System, SystemStep, SystemView
from marl_switch.train.closed_loop import EpisodeTrace
from marl_switch.train.config import EVALUATION_SEED
from marl_switch.train.metrics import EpisodeMetrics
from marl_switch.train.observers import EpisodeObserver
from marl_switch.train.timing import LoopTimer

__all__ = ["EVALUATION_SEED", "EpisodePlan", "LoopTimer", "episode_seed", "play", "run_episode", "run_episodes"]


def episode_seed(run_seed: int, episode: int) -> int:
    """The env seed of an episode: independent streams per (run seed, episode index)."""
    return int(np.random.SeedSequence([run_seed, episode]).generate_state(1)[0])


@dataclass(frozen=True, kw_only=True)
class EpisodePlan:
    """One episode to play: its number, env seed, exploration, reset options and observers."""

    episode: int
    env_seed: int
    epsilon: float
    reset_options: dict[str, Any] | None = None
    observers: Sequence[EpisodeObserver] = ()
    """Told of the reset and of every step (a step log, a closed-loop trace, a video: ``observers.py``)."""


@dataclass(kw_only=True)
class _Tally:
    """What one episode did so far: its plan, the env that plays it, and the running sums of its metrics."""

    plan: EpisodePlan
    env: int
    observation: Observation
    info: dict[str, Any]
    return_ext: float = 0.0
    return_int: float = 0.0
    intrinsic_steps: int = 0
    steps: int = 0
    switches: int = 0
    camera_steps: dict[str, int] = field(default_factory=dict)
    """Steps observed through each camera (``info["camera"]``: ``both`` in that mode)."""
    camera_seen: dict[str, int] = field(default_factory=dict)
    """Steps at which each camera saw the cube, every camera of the world in its order."""
    losses: list[float] = field(default_factory=list)
    distances: list[float] = field(default_factory=list)

    def acted(self) -> None:
        """Count the observation about to be acted on."""
        camera = self.info["camera"]
        self.camera_steps[camera] = self.camera_steps.get(camera, 0) + 1
        for name, seen in self.info["cube_visible"].items():
            self.camera_seen[name] = self.camera_seen.get(name, 0) + int(seen)

    def stepped(self, step: SystemStep, intrinsic: float | None) -> None:
        """Count what the step led to, and move on to its observation."""
        self.switches += step.info["camera"] != self.info["camera"]
        if intrinsic is not None:
            self.return_int += intrinsic
            self.intrinsic_steps += 1
        self.return_ext += step.reward
        self.steps += 1
        self.distances.append(step.info["distance"])
        self.observation, self.info = step.observation, step.info

    def metrics(self, *, total_steps: int, both_cameras: bool) -> EpisodeMetrics:
        info, steps, losses = self.info, self.steps, self.losses
        return EpisodeMetrics(
            episode=self.plan.episode,
            env=self.env,
            env_seed=self.plan.env_seed,
            steps=steps,
            return_ext=self.return_ext,
            return_int=self.return_int if self.intrinsic_steps else math.nan,
            tracking_error=info["tracking_error"],
            success=int(info["is_success"]),
            final_distance=info["distance"],
            min_distance=min(self.distances[1:]),
            switches=self.switches,
            camera_fraction={
                name: self.camera_steps.get(name, 0) / steps if not both_cameras else math.nan
                for name in self.camera_seen
            },
            camera_visible={name: seen / steps for name, seen in self.camera_seen.items()},
            loss=float(np.mean(losses)) if losses else math.nan,
            updates=len(losses),
            epsilon=self.plan.epsilon,
            total_steps=total_steps,
        )


def _start(systems: Sequence[System], envs: Sequence[int], plans: Iterator[EpisodePlan]) -> dict[int, _Tally]:
    """Reset each of ``envs`` for the next plan (all resets in flight at once), while plans last."""
    planned = {env: plan for env, plan in zip(envs, plans, strict=False)}
    for env, plan in planned.items():
        systems[env].start_reset(seed=plan.env_seed, options=plan.reset_options)
    tallies = {}
    for env, plan in planned.items():
        observation, info = systems[env].finish_reset()
        for observer in plan.observers:
            observer.on_reset(systems[env], plan.episode, observation, info)
        tallies[env] = _Tally(plan=plan, env=env, observation=observation, info=info, distances=[info["distance"]])
    return tallies


def groups_of(envs: int) -> list[range]:
    """The loop's env groups: one with one env, else two halves that take turns, so that the
    learner acts for one half while the other steps (``run_episodes``)."""
    if envs == 1:
        return [range(1)]
    half = (envs + 1) // 2
    return [range(half), range(half, envs)]


def run_episodes(
    systems: Sequence[System],
    policy: Policy,
    plans: Iterable[EpisodePlan],
    *,
    learn: bool,
    total_steps: int = 0,
    timer: LoopTimer | None = None,
) -> Iterator[EpisodeMetrics]:
    """Play ``plans`` on ``systems`` (learning from them when ``learn``); each episode's metrics
    as it ends, in the order episodes end (an env's index breaks ties).

    The one episode loop of the package; over 60 lines on purpose, so that it reads top to
    bottom (reset, then act, step, observe, learn) with the turn's bookkeeping beside it.
    Each env plays the next plan when its episode ends; the loop returns when every plan
    has been played. ``total_steps`` counts env steps over all envs before the first plan
    (an episode's ``total_steps`` is the count when it ended).

    The envs form groups (``groups_of``) that take turns in a fixed order: a group's turn
    finishes its step, observes it, and acts for its next step, while the other group (and
    the learner's due updates) work. The order of every call is fixed, never a matter of
    which env answers first, so a seeded run is the same bit for bit on any machine.
    """
    timer = timer or LoopTimer()
    timer.restart()
    plans = iter(plans)
    both_cameras = [system.env.config.cameras == "both" for system in systems]
    running = _start(systems, range(len(systems)), plans)
    actions: dict[int, NDArray[np.int64]] = {}
    timer.lap("env")
    groups = groups_of(len(systems))
    for group in groups:
        actions.update(_act(systems, policy, {env: running[env] for env in group if env in running}))
        timer.lap("act")
    while running:
        for group in groups:
            stepping = {env: running[env] for env in group if env in running}
            if not stepping:
                continue
            # The updates made due before run while the envs take their steps (in worker processes,
            # at the same time): they read the replay buffers only, and the actions in flight were
            # chosen before them, so the order changes no result.
            credit(running, policy.update())  # a learning policy laps its update time
            steps = {env: systems[env].finish_step() for env in stepping}
            timer.lap("env")
            total_steps += len(steps)
            for env, step in steps.items():
                for observer in stepping[env].plan.observers:
                    observer.on_step(actions[env], stepping[env].info, step)
            feedback = policy.observe(steps, learn=learn)  # a learning policy laps its own act / store time
            for env, step in steps.items():
                stepping[env].stepped(step, feedback[env].intrinsic)
            ended = [env for env, step in steps.items() if step.terminated or step.truncated]
            timer.lap("other")
            if ended:
                credit(running, policy.update(wait=True))  # every update done before an ended episode's row
                for env in ended:
                    yield running.pop(env).metrics(total_steps=total_steps, both_cameras=both_cameras[env])
                timer.lap("other")
                running.update(_start(systems, ended, plans))
                timer.lap("env")
            actions.update(_act(systems, policy, {env: running[env] for env in group if env in running}))
            timer.lap("act")


def _act(systems: Sequence[System], policy: Policy, tallies: Mapping[int, _Tally]) -> dict[int, NDArray[np.int64]]:
    """Choose the next actions of ``tallies``' envs (one policy call) and start their steps."""
    if not tallies:
        return {}
    for tally in tallies.values():
        tally.acted()
    actions = policy.act(
        {env: t.observation for env, t in tallies.items()},
        {env: t.info for env, t in tallies.items()},
        {env: t.plan.epsilon for env, t in tallies.items()},
    )
    for env in tallies:
        systems[env].start_step(actions[env])
    return actions


def credit(running: Mapping[int, _Tally], losses: Iterable[tuple[int, float]]) -> None:
    """Count each update's loss in the episode whose transition made it due."""
    for env, loss in losses:
        running[env].losses.append(loss)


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
    """Play one episode of ``policy`` on one env (``run_episodes`` with one plan); its metrics."""
    plan = EpisodePlan(
        episode=episode, env_seed=env_seed, epsilon=epsilon, reset_options=reset_options, observers=observers
    )
    (metrics,) = run_episodes([system], policy, [plan], learn=learn, total_steps=total_steps, timer=timer)
    return metrics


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
