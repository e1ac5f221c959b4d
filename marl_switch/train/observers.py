"""Observers of the one episode loop (``episode.run_episode``): what is kept of an episode
besides its metrics, each its own small object.

The loop calls ``on_reset`` after the env's reset and ``on_step`` after every step (with the
actions, the info they were chosen on and what the step led to). Training, evaluation,
diagnose's reference controllers and the examples all play through that loop; a step log, a
closed-loop trace (``closed_loop.EpisodeTrace``), a video (``video.EpisodeRecorder``) or the
cameras a controller used are observers of it, never copies of it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from marl_switch.envs.faults import NO_FAULT
from marl_switch.envs.observations import Observation
from marl_switch.envs.system import SystemStep
from marl_switch.sim.cameras import CAMERA_NAMES


def step_columns(cameras: Sequence[str] = CAMERA_NAMES) -> tuple[str, ...]:
    """A step log's columns in a world with ``cameras``: for every observation acted on, its camera,
    the end point's distance to the cube and whether each camera saw the cube (``<camera>_visible``;
    evaluation_steps.csv, reference/steps.csv)."""
    return ("episode", "step", "camera", "distance", *(f"{camera}_visible" for camera in cameras))


STEP_COLUMNS = step_columns()
"""``step_columns`` of the default cameras: ``head_visible``, ``hand_visible``."""


class EpisodeObserver(Protocol):
    """Something the loop tells about each reset and step."""

    def on_reset(self, system: Any, episode: int, observation: Observation, info: dict[str, Any]) -> None:
        """After the reset of episode ``episode`` (``system`` is the loop's ``SystemView`` or ``EnvWorker``)."""

    def on_step(self, actions: NDArray[np.int64], info: dict[str, Any], step: SystemStep) -> None:
        """After a step: the system ``actions``, chosen on ``info``, and what they led to."""


class StepLog:
    """One ``step_columns`` row per observation acted on, over every episode observed."""

    def __init__(self, rows: list[dict[str, Any]] | None = None) -> None:
        self.rows: list[dict[str, Any]] = rows if rows is not None else []
        self._episode = 0
        self._step = 0

    def on_reset(self, system: Any, episode: int, observation: Observation, info: dict[str, Any]) -> None:
        self._episode, self._step = episode, 0

    def on_step(self, actions: NDArray[np.int64], info: dict[str, Any], step: SystemStep) -> None:
        self.rows.append(
            {
                "episode": self._episode,
                "step": self._step,
                "camera": info["camera"],
                "distance": info["distance"],
                **{f"{camera}_visible": int(seen) for camera, seen in info["cube_visible"].items()},
            }
        )
        self._step += 1


class CameraUse:
    """Of the observations a step led to: how many came from each camera (``observed``), how many
    showed the cube (in view and unoccluded through a working camera; none counted in ``both``
    mode), and how many came from a faulty camera (in ``both`` mode: with any camera faulty)."""

    def __init__(self) -> None:
        self.steps = self.seen = self.faulty = 0
        self.observed: dict[str, int] = {}

    def on_reset(self, system: Any, episode: int, observation: Observation, info: dict[str, Any]) -> None:
        self.steps = self.seen = self.faulty = 0
        self.observed = {}

    def on_step(self, actions: NDArray[np.int64], info: dict[str, Any], step: SystemStep) -> None:
        camera = step.info["camera"]
        faults = step.info["camera_fault"]
        observed = faults.values() if camera == "both" else (faults[camera],)
        faulty = any(kind != NO_FAULT for kind in observed)
        self.steps += 1
        self.seen += bool(step.info["cube_visible"][camera]) and not faulty if camera != "both" else 0
        self.observed[camera] = self.observed.get(camera, 0) + 1
        self.faulty += faulty
