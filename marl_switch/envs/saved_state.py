"""A running env's complete state, as one picklable value.

``env.save_state()`` returns an ``EnvState``; ``env.restore_state(state)`` puts it back, into
the same env or into another one built with the same config, so that the same actions then
give bit-identical observations, rewards and infos. It is what ``copy.deepcopy`` and
``pickle`` of an env go through, and what planning (MCTS), replay checks and debugging
need. The physics part is PyBullet's own saved world (``marl_switch.sim``); the rest is
the env's bookkeeping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.faults import FaultState
from marl_switch.sim.world import WorldState


@dataclass(frozen=True, kw_only=True, eq=False)
class EnvState:
    """Everything that changes while an env runs; restoring it replays the env bit for bit."""

    config: SawyerSwitchConfig
    """The config of the env that saved it: a state restores only into an env built alike."""
    started: bool
    """Whether ``reset()`` had been called (a state saved before it restores a fresh env)."""
    agents: tuple[str, ...]
    """The live agents (empty once the episode has ended)."""
    world: WorldState
    """Joint positions and velocities, motor targets, the cube's pose and contacts."""
    rng: np.random.Generator
    """A copy of the env's random generator (cube motion, noise, start draws)."""
    steps: int
    """Steps taken in this episode."""
    camera: int
    """The active camera index (0 head, 1 hand)."""
    distances: tuple[float, ...]
    """Flange-to-cube distances after each step so far (for the tracking error)."""
    initial_distance: float
    """The distance at reset."""
    last_distance: float
    """The distance after the latest step (the next reward's baseline)."""
    cube_position: tuple[float, float]
    """The cube's (x, y) in the motion model."""
    cube_velocity: tuple[float, float]
    """The cube's velocity (m/s) in the motion model."""
    actuation_queue: tuple[tuple[float, ...], ...]
    """Joint increments commanded but not yet applied (``actuation_delay``), oldest first."""
    frames: tuple[NDArray[np.uint8], ...]
    """The frame stack, oldest first (read-only copies)."""
    faults: FaultState
    """The camera fault processes: which camera is failed, the frame a frozen one repeats,
    and their generators."""


def frozen_copy(array: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """A read-only copy, so a saved state cannot change after it was saved."""
    copied = np.array(array, copy=True)
    copied.flags.writeable = False
    return copied
