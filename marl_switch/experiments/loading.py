"""An experiment's runs and reference rows, read from their CSV files (``results.ResultsDir``).

What every page reads before it computes anything: kept apart from the statistics (``scores``,
``verdicts``, ``aggregate``) and the rendering (``figures``, ``study``), which all build on it.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass
from functools import cached_property
from typing import Any

from marl_switch.results import ResultsDir, RunDir, read_numeric_rows, read_text_rows
from marl_switch.train import config_io
from marl_switch.train.config import TrainConfig


@dataclass(frozen=True, kw_only=True)
class Run:
    variant: str
    seed: int
    path: RunDir
    metrics: list[dict[str, float]]
    evaluation: list[dict[str, float]]
    steps: list[dict[str, str]]

    @cached_property
    def config(self) -> TrainConfig | None:
        """The config the run recorded (``config.json``, read once), None where it has none."""
        return config_io.load_json(TrainConfig, self.path.config) if self.path.config.is_file() else None


def in_episode_order(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Metrics rows by episode number: a run with several envs writes them in the order episodes ended."""
    return sorted(rows, key=lambda row: row["episode"])


def load_runs(folder: ResultsDir) -> dict[str, list[Run]]:
    """Runs under ``folder`` grouped by variant, seeds in order."""
    runs: dict[str, list[Run]] = {}
    for variant, seed, run in folder.runs():
        runs.setdefault(variant, []).append(
            Run(
                variant=variant,
                seed=seed,
                path=run,
                metrics=in_episode_order(read_numeric_rows(run.metrics)),
                evaluation=read_numeric_rows(run.evaluation) if run.evaluation.is_file() else [],
                steps=read_text_rows(run.evaluation_steps) if run.evaluation_steps.is_file() else [],
            )
        )
    for group in runs.values():
        group.sort(key=lambda run: run.seed)
    return runs


def load_reference(folder: ResultsDir) -> dict[str, list[dict[str, float]]]:
    """The reference controllers' evaluation episodes, by controller (empty when there are none)."""
    path = folder.reference.episodes
    if not path.is_file():
        return {}
    by_controller: dict[str, list[dict[str, float]]] = {}
    for row in read_text_rows(path):
        by_controller.setdefault(row["controller"], []).append(
            {key: float(value) for key, value in row.items() if key != "controller"}
        )
    return by_controller


def reference_means(reference: dict[str, list[dict[str, float]]], column: str) -> dict[str, float]:
    """Each controller's mean of one column over the evaluation episodes."""
    return {name: statistics.fmean(row[column] for row in rows) for name, rows in reference.items()}
