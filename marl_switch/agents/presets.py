"""Named learner configurations: the paper's (section 4) and the ones measured beside it.

A preset is a set of ``LearnerConfig`` values; ``--learner.preset NAME`` starts from it and the
``--learner.*`` flags change single fields on top. ``config.json`` records every field, so a run
never depends on what a preset holds later. ``paper`` is ``LearnerConfig()``, whose defaults are
the paper's; docs/learning.md has the measurements behind the others.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from marl_switch.agents.config import LearnerConfig

PRESET_CHANGES: dict[str, dict[str, Any]] = {
    "paper": {},
    "replay": {"updates_per_trigger": 8},
    "privileged": {"updates_per_trigger": 8, "privileged_auxiliary_weight": 0.1},
    "privileged-averaged": {"updates_per_trigger": 8, "privileged_auxiliary_weight": 0.1, "policy_average": 0.01},
    "hindsight": {"updates_per_trigger": 8, "hindsight_auxiliary_weight": 0.1, "policy_average": 0.01},
}
"""Preset name -> the fields it changes from ``LearnerConfig()`` (the paper's). ``replay``: 8
gradient steps per D new transitions (replay ratio 8), the one change of docs/learning.md's
causes that turned the head-only learner closed-loop at 600 episodes (follow gain 0.05 -> 0.50,
2 seeds), and the privileged one from 0.41 to 0.53 m; a bigger buffer and a linear epsilon
schedule did not help either at that budget. ``privileged``: ``replay`` plus privileged training
(``privileged_auxiliary_weight`` 0.1: an auxiliary head regresses the cube's position during
training; the policy acts from images and joint angles alone), which turned head-only and
switching closed-loop (docs/learning.md section 7). It reads the cube's position from the infos
while it trains, so its results are labelled "privileged training" and never stand in for a
camera result; a variant without an image trunk runs it without the auxiliary loss
(``TrainConfig.run_learner``). ``privileged-averaged``: ``privileged`` whose checkpoints hand out
the moving average of the online weights (``policy_average`` 0.01, docs/learning.md section 11):
training is the same bit for bit, and the greedy policy no longer swings with the last updates,
which on an AVX-512 machine had one of four 600-episode runs collapse at its final weights (0.21 m
against 0.46 m averaged). ``privileged`` stays as it was, so the committed commands that name it
reproduce their figures and resume their folders. ``hindsight``: ``privileged-averaged`` with
the auxiliary head trained on hindsight labels instead of the cube's position (``hindsight_
auxiliary_weight`` 0.1: cube positions fitted to each finished episode's rewards and tip path,
issue 42): it needs nothing but the reward and the arm's own kinematics, so its results are not
privileged training."""

PRESETS: tuple[str, ...] = tuple(PRESET_CHANGES)

DEFAULT_PRESET = "hindsight"
"""The learner ``marl-switch train`` runs without flags: the best learner measured that needs
nothing but the reward and the arm's own kinematics (docs/learning.md section 12: at 2000
episodes, 3 seeds, head-only and switching closed-loop on every seed and above the blind reach
at p < 0.01, with means above privileged training's, which no test compares). Issue 42's rule made it the default: a
learner that needs only the reward is the one that goes to a real robot. Its results are not
privileged training. ``--learner.preset privileged-averaged`` is the learner that trains with the
cube's position (``results/decisive`` ran it, labelled "privileged training"); the paper's is
``--learner.preset paper``."""


def learner_preset(name: str) -> LearnerConfig:
    """The learner config of preset ``name``."""
    if name not in PRESET_CHANGES:
        raise ValueError(f"unknown learner preset {name!r}; the presets are {list(PRESETS)}")
    return dataclasses.replace(LearnerConfig(), **PRESET_CHANGES[name])


def describe(config: LearnerConfig) -> str:
    """Which preset ``config`` is, or which it differs from least and by what: for the run's first line."""
    values = dataclasses.asdict(config)

    def changes(name: str) -> dict[str, Any]:
        preset = dataclasses.asdict(learner_preset(name))
        return {key: value for key, value in values.items() if preset[key] != value}

    closest = min(PRESETS, key=lambda name: len(changes(name)))
    changed = changes(closest)
    if not changed:
        return f"learner preset {closest!r}"
    return f"learner preset {closest!r} with " + ", ".join(f"{key}={value!r}" for key, value in changed.items())
