"""How the cube starts and moves on the table: pure numpy, seeded by the caller.

The agents never see these dynamics (the paper's unknown reference dynamics F, eq. 2);
they only see their consequences in the images. All models keep the cube inside the
workspace rectangle by reflecting it at the edges, so it never leaves the table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from marl_switch.choices import check_choice
from marl_switch.sim.types import FloatArray

MotionModel = Literal["static", "random_walk", "bounce"]
StartDistribution = Literal["normal", "sides"]
SIDE_OFFSET = 2.0 / 3.0
"""``sides`` starts: each side's mean lies this fraction of the half-width off the centre line."""


@dataclass(frozen=True, kw_only=True)
class Workspace:
    """The axis-aligned rectangle of the table top (base frame, m) the cube stays in."""

    center: tuple[float, float] = (0.6, 0.05)
    """Centre (x, y) of the rectangle; also the mean of the start distribution."""
    half_extents: tuple[float, float] = (0.25, 0.3)
    """Half sizes along x and y; the start distribution puts its 3 sigma here."""

    def __post_init__(self) -> None:
        if len(self.center) != 2 or len(self.half_extents) != 2:
            raise ValueError(
                f"Workspace center and half_extents must be (x, y) pairs, got {self.center}, {self.half_extents}"
            )
        if min(self.half_extents) <= 0:
            raise ValueError(f"Workspace.half_extents must be positive, got {self.half_extents}")

    @property
    def low(self) -> FloatArray:
        return np.subtract(self.center, self.half_extents).astype(np.float64)

    @property
    def high(self) -> FloatArray:
        return np.add(self.center, self.half_extents).astype(np.float64)

    def contains(self, xy: FloatArray) -> bool:
        return bool(np.all(xy >= self.low - 1e-12) and np.all(xy <= self.high + 1e-12))


@dataclass(frozen=True, kw_only=True)
class CubeMotionConfig:
    """The cube's start distribution and motion model."""

    start: StartDistribution = "sides"
    """``normal``: one normal centred on the workspace, 3 sigma at its edges (v0); ``sides``:
    towards the left or the right of the robot with equal odds (the paper's test scenario),
    a normal about y = centre +- 2/3 of the half-width (sigma 1/6 of it) and x as ``normal``."""
    model: MotionModel = "random_walk"
    """``static``: never moves; ``random_walk``: velocity with momentum plus Gaussian kicks,
    speed capped at ``max_speed``; ``bounce``: constant ``max_speed`` in a random heading,
    reflecting at the edges."""
    max_speed: float = 0.05
    """Largest cube speed in m/s (random_walk cap; bounce speed)."""
    momentum: float = 0.9
    """random_walk: fraction of the velocity kept from one step to the next, in [0, 1)."""
    kick: float = 0.02
    """random_walk: standard deviation (m/s) of the velocity kick added each step."""

    def __post_init__(self) -> None:
        check_choice("CubeMotionConfig.start", self.start, StartDistribution)
        check_choice("CubeMotionConfig.model", self.model, MotionModel)
        if not self.max_speed >= 0:
            raise ValueError(f"CubeMotionConfig.max_speed must be >= 0 m/s, got {self.max_speed}")
        if not 0 <= self.momentum < 1:
            raise ValueError(f"CubeMotionConfig.momentum must be in [0, 1), got {self.momentum}")
        if not self.kick >= 0:
            raise ValueError(f"CubeMotionConfig.kick must be >= 0 m/s, got {self.kick}")


def sample_start(rng: np.random.Generator, workspace: Workspace, start: StartDistribution = "normal") -> FloatArray:
    """A start (x, y) from ``start`` (see ``CubeMotionConfig.start``).

    ``normal``: centred on the workspace, 3 sigma at its edges. ``sides``: a fair coin
    picks left or right, then a normal about that side's mean. Draws outside the
    workspace are redrawn, so the cube always starts on it (a truncated normal).
    """
    half = np.asarray(workspace.half_extents, dtype=np.float64)
    mean = np.asarray(workspace.center, dtype=np.float64)
    sigma = half / 3.0
    if start == "sides":
        side = 1.0 if rng.random() < 0.5 else -1.0
        mean = mean + np.array([0.0, side * SIDE_OFFSET * half[1]])
        sigma = np.array([half[0] / 3.0, half[1] / 6.0])
    while True:
        xy = rng.normal(mean, sigma)
        if workspace.contains(xy):
            return np.asarray(xy, dtype=np.float64)


class CubeMotion:
    """Position and velocity of the cube in the table plane, advanced step by step."""

    def __init__(self, config: CubeMotionConfig, workspace: Workspace) -> None:
        self.config = config
        self.workspace = workspace
        self.position = np.asarray(workspace.center, dtype=np.float64)
        self.velocity = np.zeros(2)

    def reset(self, rng: np.random.Generator, position: FloatArray) -> None:
        self.position = np.array(position, dtype=np.float64)
        if self.config.model == "bounce":
            heading = rng.uniform(0.0, 2.0 * np.pi)
            self.velocity = self.config.max_speed * np.array([np.cos(heading), np.sin(heading)])
        else:
            self.velocity = np.zeros(2)

    def step(self, rng: np.random.Generator, dt: float) -> FloatArray:
        """Advance by ``dt`` seconds and return the new (x, y)."""
        config = self.config
        if config.model == "static":
            return self.position.copy()
        if config.model == "random_walk":
            velocity = config.momentum * self.velocity + rng.normal(0.0, config.kick, size=2)
            speed = float(np.hypot(*velocity))
            if speed > config.max_speed:
                velocity *= config.max_speed / speed
            self.velocity = velocity
        self.position, self.velocity = reflect(self.position + dt * self.velocity, self.velocity, self.workspace)
        return self.position.copy()


def reflect(position: FloatArray, velocity: FloatArray, workspace: Workspace) -> tuple[FloatArray, FloatArray]:
    """Mirror a position that left the rectangle back inside, flipping that velocity axis."""
    low, high = workspace.low, workspace.high
    position = position.copy()
    velocity = velocity.copy()
    for axis in range(2):
        if position[axis] < low[axis]:
            position[axis] = min(2 * low[axis] - position[axis], high[axis])
            velocity[axis] = -velocity[axis]
        elif position[axis] > high[axis]:
            position[axis] = max(2 * high[axis] - position[axis], low[axis])
            velocity[axis] = -velocity[axis]
    return position, velocity
