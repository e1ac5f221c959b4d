"""One episode of acting (and, when training, storing and learning), as a plain function.

The same function trains, evaluates greedily and runs the random baseline, so all three
are measured identically.
"""

from __future__ import annotations

import math
from collections import defaultdict
from time import perf_counter
from typing import Any

import numpy as np

from marl_switch.agents.replay import Transition
from marl_switch.agents.switching_dqn import SwitchingDQN
from marl_switch.envs.actions import JOINT_AGENTS
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.train.closed_loop import EpisodeTrace
from marl_switch.train.config import EVALUATION_SEED
from marl_switch.train.metrics import EpisodeMetrics

__all__ = ["EVALUATION_SEED", "LoopTimer", "episode_seed", "run_episode"]


def episode_seed(run_seed: int, episode: int) -> int:
    """The env seed of an episode: independent streams per (run seed, episode index)."""
    return int(np.random.SeedSequence([run_seed, episode]).generate_state(1)[0])


class LoopTimer:
    """Charges the time since the previous lap to a named part of the loop."""

    def __init__(self) -> None:
        self.totals: defaultdict[str, float] = defaultdict(float)
        self._last = perf_counter()

    def restart(self) -> None:
        self._last = perf_counter()

    def lap(self, part: str) -> None:
        now = perf_counter()
        self.totals[part] += now - self._last
        self._last = now


def _mode_of(observation: dict[str, Any], modes: tuple[str, ...]) -> str:
    """The learner mode of an observation: its camera when switching, else the only mode."""
    if len(modes) == 1:
        return modes[0]
    return modes[int(observation["camera"])]


def run_episode(
    env: SawyerSwitchEnv,
    learner: SwitchingDQN | None,
    rng: np.random.Generator,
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
) -> EpisodeMetrics:
    """Play one episode; with ``learner=None`` every agent acts uniformly at random.

    ``step_log`` collects, for every observation acted on, the camera, the distance and
    the cube's visibility in each camera (for camera-usage analysis); ``trace`` records
    what the closed-loop check needs; ``reset_options`` go to the env's reset.
    """
    timer = timer or LoopTimer()
    agents = list(env.possible_agents)
    joint_rows = [agents.index(agent) for agent in JOINT_AGENTS]
    timer.restart()
    observations, infos = env.reset(seed=env_seed, options=reset_options)
    if trace is not None:
        trace.start(env.state())
    timer.lap("env")
    observation, info = observations[agents[0]], infos[agents[0]]
    modes = learner.modes if learner is not None else ()
    mode = _mode_of(observation, modes) if learner is not None else ""
    q = learner.q_values(mode, observation["image"], observation["joints"]) if learner is not None else None
    timer.lap("act")

    return_ext = return_int = 0.0
    steps = switches = hand_steps = head_seen = hand_seen = 0
    losses: list[float] = []
    distances = [info["distance"]]
    while env.agents:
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
        if learner is not None and q is not None:
            actions = learner.act(q, epsilon)
        else:
            actions = np.array([rng.integers(int(env.action_space(agent).n)) for agent in agents])
        timer.lap("act")

        next_observations, rewards, terminations, _, next_infos = env.step(
            dict(zip(agents, actions.tolist(), strict=True))
        )
        timer.lap("env")
        next_observation, next_info = next_observations[agents[0]], next_infos[agents[0]]
        reward = rewards[agents[0]]
        switches += next_info["camera"] != info["camera"]
        if trace is not None:
            trace.record(actions[joint_rows].tolist(), info, next_info)

        if learner is not None and q is not None:
            next_mode = _mode_of(next_observation, modes)
            next_q = learner.q_values(next_mode, next_observation["image"], next_observation["joints"])
            intrinsic = learner.intrinsic(next_q if learner.config.intrinsic_state == "next" else q)
            timer.lap("act")
            return_int += intrinsic
            if learn:
                loss = learner.store(
                    mode,
                    Transition(
                        image=observation["image"],
                        joints=observation["joints"],
                        actions=actions,
                        reward=reward,
                        intrinsic=intrinsic,
                        next_image=next_observation["image"],
                        next_joints=next_observation["joints"],
                        terminated=bool(terminations[agents[0]]),
                        next_mode=modes.index(next_mode),
                    ),
                )
                if loss is not None:
                    losses.append(loss)
                    timer.lap("update")
            mode, q = next_mode, next_q

        return_ext += reward
        steps += 1
        distances.append(next_info["distance"])
        observation, info = next_observation, next_info
        timer.lap("other")

    return EpisodeMetrics(
        episode=episode,
        env_seed=env_seed,
        steps=steps,
        return_ext=return_ext,
        return_int=return_int if learner is not None else math.nan,
        tracking_error=info["tracking_error"],
        success=int(info["is_success"]),
        final_distance=info["distance"],
        min_distance=min(distances[1:]),
        switches=switches,
        hand_fraction=hand_steps / steps if env.config.sensor_mode != "both" else math.nan,
        head_visible=head_seen / steps,
        hand_visible=hand_seen / steps,
        loss=float(np.mean(losses)) if losses else math.nan,
        updates=len(losses),
        epsilon=epsilon,
        total_steps=total_steps + steps,
    )
