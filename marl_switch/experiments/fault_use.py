"""How often a policy looked through a faulty camera, scored after the fact.

The faults of an episode depend on its env seed alone (``envs.faults.fault_schedule``), so a
run's logged cameras (``evaluation_steps.csv``, ``reference/steps.csv``: the camera of every
observation acted on) can be scored against them without replaying anything. Random switching
is scored the same way: a switcher that picks head / keep / hand uniformly every step (the
``random-switch`` variant's camera), over the same episodes' fault schedules.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from marl_switch.envs.actions import next_camera
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.faults import NO_FAULT, fault_schedule
from marl_switch.sim.cameras import CAMERA_NAMES

RANDOM_SWITCHING_SEED = 0
"""Seed of random switching's camera choices (the same for every call)."""


def faulty_flags(config: SawyerSwitchConfig, steps: Sequence[dict[str, Any]], seeds: Sequence[int]) -> list[bool]:
    """For each row of a step log (``episode``, ``step``, ``camera``; episode i played with env
    seed ``seeds[i]``), whether the observation came from a faulty camera."""
    last: dict[int, int] = {}
    for row in steps:
        episode = int(row["episode"])
        last[episode] = max(last.get(episode, 0), int(row["step"]))
    schedules = {episode: fault_schedule(config.faults, seeds[episode], final) for episode, final in last.items()}
    return [schedules[int(row["episode"])][row["camera"]][int(row["step"])] != NO_FAULT for row in steps]


def faulty_shares(config: SawyerSwitchConfig, steps: Sequence[dict[str, Any]], seeds: Sequence[int]) -> list[float]:
    """Per episode of a step log, the share of its observations that came from a faulty camera."""
    by_episode: dict[int, list[bool]] = {}
    for row, faulty in zip(steps, faulty_flags(config, steps, seeds), strict=True):
        by_episode.setdefault(int(row["episode"]), []).append(faulty)
    return [float(np.mean(by_episode[episode])) for episode in sorted(by_episode)]


def random_switching_shares(config: SawyerSwitchConfig, seeds: Sequence[int]) -> list[float]:
    """Per episode seed, the share of ``max_cycles`` observations a uniformly random switcher
    (ternary: head / keep / hand) would have taken from a faulty camera."""
    rng = np.random.default_rng(RANDOM_SWITCHING_SEED)
    shares = []
    steps = config.max_cycles
    for seed in seeds:
        schedule = fault_schedule(config.faults, seed, steps - 1)
        camera = CAMERA_NAMES.index(config.initial_camera)
        faulty = []
        for step in range(steps):
            faulty.append(schedule[CAMERA_NAMES[camera]][step] != NO_FAULT)
            camera = next_camera(camera, int(rng.integers(3)), "ternary")
        shares.append(float(np.mean(faulty)))
    return shares
