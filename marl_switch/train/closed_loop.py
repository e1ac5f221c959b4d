"""Does a policy look at the cube? The closed-loop check, as plain data and pure functions.

A policy can earn reward on this task without reading its images: from the fixed start
pose, one memorised motion towards the middle of the workspace beats several learned
agents. The check tells such an open-loop policy from one that reacts to the cube. Every
evaluation episode gets a *twin*: the same start state of the arm (pose and camera) and the
same randomness of the policy, but another draw of the cube's start and path. Then:

- **action divergence**: the share of steps (while both twins run) at which the joint
  actions differ. A policy that ignores the cube acts the same in both twins: 0.
- **camera divergence**: the same for the camera chosen for the next observation.
- **follow gain**: how far the final flange moves with the final cube between twins, the
  least-squares slope of the twins' flange difference on their cube difference,
  sum(df . dc) / sum(|dc|^2): about 1 when the flange ends at the cube wherever it is, 0
  when it ends at the same place whatever the cube did, or moves at random relative to it.
- **camera on cube**: at steps where exactly one camera sees the cube, how often the
  camera chosen next is that one (switching agents only; chance is about 1/K of K cameras).
- the spread (RMS distance from their mean) of the final flange and the final cube
  positions over all episodes, twins included.

The verdict: ``closed-loop`` when the actions depend on the cube and the flange follows it,
``reactive`` when the actions depend on the cube but the flange does not follow it,
``open-loop`` when the actions hardly depend on the cube.

The recorder and figures use neither PyBullet nor torch (only the env's names): any driver (the trainer's
evaluation, a scripted controller) records an ``EpisodeTrace`` per episode and its twin,
then calls ``pair_figures`` and ``summarize``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from marl_switch.envs.actions import JOINT_AGENTS

if TYPE_CHECKING:
    pass

CLOSED_LOOP, REACTIVE, OPEN_LOOP = "closed-loop", "reactive", "open-loop"
VERDICTS: tuple[str, ...] = (CLOSED_LOOP, REACTIVE, OPEN_LOOP)

CLOSED_LOOP_COLUMNS: tuple[str, ...] = (
    "twin_shared_steps",
    "twin_action_divergence",
    "twin_camera_divergence",
    "twin_flange_separation",
    "twin_cube_separation",
    "twin_follow_dot",
    "camera_on_cube",
    "final_flange_x",
    "final_flange_y",
    "final_flange_z",
    "final_cube_x",
    "final_cube_y",
    "final_cube_z",
)
"""Per-episode columns the check adds to ``evaluation.csv`` (the figures are recomputed from them)."""


@dataclass(frozen=True, kw_only=True)
class ClosedLoopCriteria:
    """Thresholds of the verdict."""

    min_action_divergence: float = 0.05
    """Below this share of paired steps with different joint actions, the actions do not
    depend on the cube: open-loop. A policy that reads the cube's position differs at most
    steps once the twins' cubes part; one that ignores it differs at none."""
    min_follow_gain: float = 0.25
    """At or above this follow gain the flange goes where the cube goes: closed-loop. Below
    it, a policy whose actions depend on the cube is only ``reactive``."""

    def __post_init__(self) -> None:
        for name in ("min_action_divergence", "min_follow_gain"):
            value = getattr(self, name)
            if not 0 < value < 1:
                raise ValueError(f"ClosedLoopCriteria.{name} must be in (0, 1), got {value!r}")


@dataclass(kw_only=True)
class EpisodeTrace:
    """What the check records of one episode: filled step by step by ``record``."""

    start_joints: NDArray[np.float64] = field(default_factory=lambda: np.full(len(JOINT_AGENTS), math.nan))
    """True joint angles at reset (the twin starts from them); set by ``start``."""
    joint_actions: list[tuple[int, ...]] = field(default_factory=list)
    cameras: list[str] = field(default_factory=list)
    """Camera of each observation acted on."""
    next_cameras: list[str] = field(default_factory=list)
    """Camera of the observation after each step (what a switcher chose)."""
    seeing: list[tuple[str, ...]] = field(default_factory=list)
    """The cameras that saw the cube at each observation acted on, in camera order."""
    final_flange: NDArray[np.float64] = field(default_factory=lambda: np.full(3, math.nan))
    final_cube: NDArray[np.float64] = field(default_factory=lambda: np.full(3, math.nan))
    joint_rows: tuple[int, ...] = ()
    """Where the joint agents' actions sit in the system action (set at reset)."""

    def on_reset(self, system: Any, episode: int, observation: Any, info: dict[str, Any]) -> None:
        """As an observer of the episode loop: the start state, and where the joints' actions sit."""
        self.joint_rows = tuple(system.agents.index(agent) for agent in JOINT_AGENTS)
        self.start(system.env.state())

    def on_step(self, actions: NDArray[np.int64], info: dict[str, Any], step: Any) -> None:
        self.record(actions[list(self.joint_rows)].tolist(), info, step.info)

    def start(self, state: NDArray[np.floating]) -> None:
        """At reset: the env's ``state()``, whose first entries are the joint angles."""
        self.start_joints = np.asarray(state[: len(JOINT_AGENTS)], dtype=np.float64)

    def record(self, joint_actions: Sequence[int], info: Mapping[str, Any], next_info: Mapping[str, Any]) -> None:
        """One step: the joint agents' actions, the info before and the info after it."""
        self.joint_actions.append(tuple(int(a) for a in joint_actions))
        self.cameras.append(str(info["camera"]))
        self.next_cameras.append(str(next_info["camera"]))
        self.seeing.append(tuple(camera for camera, seen in info["cube_visible"].items() if seen))
        self.final_flange = np.asarray(next_info["end_effector"], dtype=np.float64)
        self.final_cube = np.asarray(next_info["cube"], dtype=np.float64)

    @property
    def steps(self) -> int:
        return len(self.joint_actions)


def _share(flags: Sequence[bool]) -> float:
    return float(np.mean(flags)) if len(flags) else math.nan


def camera_on_cube(trace: EpisodeTrace) -> float:
    """Share of the steps where exactly one camera saw the cube at which the next observation
    came from that camera (nan when no step qualifies or the camera never changes)."""
    if len(set(trace.cameras) | set(trace.next_cameras)) < 2:
        return math.nan  # a fixed-camera agent: nothing chosen
    one_camera = [k for k, seeing in enumerate(trace.seeing) if len(seeing) == 1]
    hits = [trace.next_cameras[k] == trace.seeing[k][0] for k in one_camera]
    return _share(hits)


def pair_figures(trace: EpisodeTrace, twin: EpisodeTrace) -> dict[str, float]:
    """The per-episode columns (``CLOSED_LOOP_COLUMNS``) of an episode and its twin."""
    shared = min(trace.steps, twin.steps)
    chooses_camera = len(set(trace.next_cameras + twin.next_cameras + trace.cameras)) > 1
    row: dict[str, float] = {
        "twin_shared_steps": shared,
        "twin_action_divergence": _share([trace.joint_actions[k] != twin.joint_actions[k] for k in range(shared)]),
        "twin_camera_divergence": _share([trace.next_cameras[k] != twin.next_cameras[k] for k in range(shared)])
        if chooses_camera
        else math.nan,
        "twin_flange_separation": float(np.linalg.norm(trace.final_flange - twin.final_flange)),
        "twin_cube_separation": float(np.linalg.norm(trace.final_cube - twin.final_cube)),
        "twin_follow_dot": float(np.dot(trace.final_flange - twin.final_flange, trace.final_cube - twin.final_cube)),
        "camera_on_cube": camera_on_cube(trace),
    }
    for axis, name in enumerate("xyz"):
        row[f"final_flange_{name}"] = float(trace.final_flange[axis])
        row[f"final_cube_{name}"] = float(trace.final_cube[axis])
    return row


def spread(points: NDArray[np.float64]) -> float:
    """RMS distance of points (N, 3) from their mean."""
    if len(points) == 0:
        return math.nan
    return float(np.sqrt(np.mean(np.sum((points - points.mean(axis=0)) ** 2, axis=1))))


@dataclass(frozen=True, kw_only=True)
class ClosedLoopFigures:
    """The check's figures over all evaluation episodes, and its verdict."""

    episodes: int
    action_divergence: float
    """Paired steps with different joint actions over all paired steps."""
    camera_divergence: float
    """The same for the camera chosen next (nan for a fixed-camera agent)."""
    follow_gain: float
    """Least-squares slope of the twins' final flange difference on their final cube difference."""
    separation_ratio: float
    """Mean twin flange separation over mean twin cube separation (any direction)."""
    flange_spread: float
    """RMS spread (m) of the final flange positions."""
    cube_spread: float
    """RMS spread (m) of the final cube positions."""
    camera_on_cube: float
    """Mean over episodes of ``camera_on_cube`` (nan without a switcher)."""
    verdict: str
    """One of ``VERDICTS``: ``closed-loop``, ``reactive`` or ``open-loop``."""

    def describe(self) -> str:
        """A few lines for a terminal: the figures, then the one-line verdict."""
        camera = (
            f"; camera choice differs at {self.camera_divergence:.1%} of paired steps, the camera seeing the cube "
            f"is chosen at {self.camera_on_cube:.1%} of one-camera steps"
            if not math.isnan(self.camera_divergence)
            else ""
        )
        return (
            f"closed-loop check over {self.episodes} episodes, each with a twin (same start, other cube path):\n"
            f"  joint actions differ at {self.action_divergence:.1%} of paired steps{camera}\n"
            f"  final flange spread {self.flange_spread * 100:.1f} cm vs final cube spread "
            f"{self.cube_spread * 100:.1f} cm\n"
            f"  between twins the final flange moves {self.follow_gain:.2f} x the cube's move along it "
            f"(follow gain; separation ratio {self.separation_ratio:.2f})\n"
            f"verdict: {self.verdict}"
        )


def verdict(action_divergence: float, follow_gain: float, criteria: ClosedLoopCriteria) -> str:
    if not action_divergence >= criteria.min_action_divergence:  # nan (no paired steps) is open-loop too
        return OPEN_LOOP
    return CLOSED_LOOP if follow_gain >= criteria.min_follow_gain else REACTIVE


def summarize(rows: Sequence[Mapping[str, float]], criteria: ClosedLoopCriteria | None = None) -> ClosedLoopFigures:
    """The figures and verdict from per-episode rows holding ``CLOSED_LOOP_COLUMNS`` (e.g. evaluation.csv)."""
    criteria = criteria or ClosedLoopCriteria()
    if not rows:
        raise ValueError("the closed-loop check needs at least one evaluated episode with its twin")
    shared = np.array([row["twin_shared_steps"] for row in rows], dtype=np.float64)
    weights = shared / shared.sum() if shared.sum() > 0 else np.zeros_like(shared)

    def pooled(name: str) -> float:
        values = np.array([row[name] for row in rows], dtype=np.float64)
        return float(np.sum(weights * values)) if not np.isnan(values).any() else math.nan

    cube_separation = np.array([row["twin_cube_separation"] for row in rows], dtype=np.float64)
    flange_separation = float(np.mean([row["twin_flange_separation"] for row in rows]))
    cube_energy = float(np.sum(cube_separation**2))
    follow = float(np.sum([row["twin_follow_dot"] for row in rows])) / cube_energy if cube_energy > 0 else math.nan
    ratio = flange_separation / float(cube_separation.mean()) if cube_energy > 0 else math.nan
    on_cube = [row["camera_on_cube"] for row in rows if not math.isnan(row["camera_on_cube"])]
    action_divergence = pooled("twin_action_divergence")
    return ClosedLoopFigures(
        episodes=len(rows),
        action_divergence=action_divergence,
        camera_divergence=pooled("twin_camera_divergence"),
        follow_gain=follow,
        separation_ratio=ratio,
        flange_spread=spread(np.array([[row[f"final_flange_{a}"] for a in "xyz"] for row in rows])),
        cube_spread=spread(np.array([[row[f"final_cube_{a}"] for a in "xyz"] for row in rows])),
        camera_on_cube=float(np.mean(on_cube)) if on_cube else math.nan,
        verdict=verdict(action_divergence, follow, criteria),
    )


def twin_options(trace: EpisodeTrace) -> dict[str, Any]:
    """Reset options that give an episode's twin the same start pose (the cube comes from its seed)."""
    return {"joint_angles": trace.start_joints.tolist()}
