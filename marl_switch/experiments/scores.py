"""One number per seed and metric: what every verdict and aggregate is computed from.

A run's held-out scores come from its greedy evaluation episodes, its learning speed from its
training curve (``metrics.csv``) against the task's halfway, which the reference controllers on
the same held-out episodes give: halfway from the blind reach to head-perception.
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from marl_switch.experiments.loading import Run
from marl_switch.train.closed_loop import summarize
from marl_switch.train.plots import moving_average

SPEED_WINDOW = 50
"""Episodes in the trailing mean whose first pass over halfway times the learning."""


def halfway(reference: dict[str, list[dict[str, float]]]) -> float | None:
    """Halfway from the blind reach to head-perception (mean reward on the held-out episodes); None
    without those two controllers' rows."""
    if "blind" not in reference or "head" not in reference:
        return None
    blind = statistics.fmean(row["reward"] for row in reference["blind"])
    head = statistics.fmean(row["reward"] for row in reference["head"])
    return (blind + head) / 2


@dataclass(frozen=True, kw_only=True)
class Speed:
    """One run's learning speed: when its training curve first passed halfway (None: never)."""

    episodes: int | None
    steps: int | None
    minutes: float | None
    area: float
    """Mean training reward over all the run's episodes (m): the area under the curve per episode."""


def seconds_per_step(run: Run) -> float | None:
    """The run's measured seconds per env step: ``timing.json``'s seconds over the env steps of the
    episodes it timed (the last ones: an extended run times its extension)."""
    if not run.path.timing.is_file():
        return None
    timing = json.loads(run.path.timing.read_text())
    timed = run.metrics[-int(timing["episodes"]) :]
    steps = sum(row["steps"] for row in timed)
    return float(timing["seconds"]) / steps if steps else None


def learning_speed(run: Run, halfway: float, window: int = SPEED_WINDOW) -> Speed:
    """When the trailing ``window``-episode mean of the run's training reward first reaches ``halfway``."""
    rewards = [row["return_ext"] for row in run.metrics]
    curve = moving_average(rewards, window)
    passed = np.flatnonzero(curve >= halfway)
    area = statistics.fmean(rewards)
    if passed.size == 0:
        return Speed(episodes=None, steps=None, minutes=None, area=area)
    index = int(passed[0])
    steps = int(sum(row["steps"] for row in run.metrics[: index + 1]))
    rate = seconds_per_step(run)
    return Speed(episodes=index + 1, steps=steps, minutes=None if rate is None else rate * steps / 60, area=area)


def evaluated(runs: Sequence[Run]) -> list[Run]:
    return [run for run in runs if run.evaluation]


def final_scores(run: Run) -> dict[str, float]:
    """A seed's held-out scores: the means over its evaluation episodes, and the follow gain."""
    rows = run.evaluation
    return {
        "reward": statistics.fmean(row["return_ext"] for row in rows),
        "success": statistics.fmean(row["success"] for row in rows),
        "tracking_error": statistics.fmean(row["tracking_error"] for row in rows),
        "follow_gain": summarize(rows).follow_gain,
    }


def seed_value(run: Run, metric: str, halfway_level: float | None) -> float | None:
    """The run's one number for a protocol metric (``protocol.METRICS``); None where it has none: no
    evaluation (reward, success), no training curve (area), or a curve that never passed halfway, or a
    task without the reference rows that place halfway (halfway)."""
    if metric in ("reward", "success"):
        column = "return_ext" if metric == "reward" else "success"
        return statistics.fmean(row[column] for row in run.evaluation) if run.evaluation else None
    if metric == "area":
        return statistics.fmean(row["return_ext"] for row in run.metrics) if run.metrics else None
    if metric == "halfway":
        if halfway_level is None or not run.metrics:
            return None
        episodes = learning_speed(run, halfway_level).episodes
        return None if episodes is None else float(episodes)
    raise ValueError(f"unknown metric {metric!r}; expected reward, success, area or halfway")
