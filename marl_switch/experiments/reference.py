"""Reference rows: the controllers of ``marl-switch diagnose`` on the learned runs' evaluation episodes.

Every learned run is evaluated greedily on the held-out episodes
``episode_seed(EVALUATION_SEED, i)``. Playing the reference controllers (oracle, blind reach,
head-, hand- and switching-perception) on exactly those env seeds puts each learned number
between a floor and a ceiling measured on the same cube starts, start poses and cube paths.
The controllers run the same task in their own observation format (the env's defaults for
the learner's format fields: the ternary switcher, rich infos), which changes no reset.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from marl_switch.control.controllers import CONTROLLERS
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.experiments.diagnose import CONTROLLER_EPISODE_COLUMNS, run_diagnosis
from marl_switch.results import ResultsDir, atomic_write_text, count_rows, records_csv
from marl_switch.train.config import EVALUATION_SEED
from marl_switch.train.episode import episode_seed
from marl_switch.train.observers import STEP_COLUMNS

STEP_CONTROLLERS: tuple[str, ...] = ("switching",)
"""Controllers whose every step is kept (the camera-use figure's switching-perception)."""


def evaluation_seeds(episodes: int) -> list[int]:
    """The env seeds of the held-out evaluation episodes every learned run is scored on."""
    return [episode_seed(EVALUATION_SEED, index) for index in range(episodes)]


def run_reference(results: Path, env: SawyerSwitchConfig, episodes: int, *, progress: bool = True) -> bool:
    """Write ``results/reference/`` unless it already holds these episodes; True when it ran."""
    folder = ResultsDir(results).reference
    if count_rows(folder.episodes) == episodes * len(CONTROLLERS):
        return False
    logs: dict[str, list[dict[str, Any]]] = {name: [] for name in STEP_CONTROLLERS}
    rows = run_diagnosis(env, seeds=evaluation_seeds(episodes), progress=progress, step_logs=logs)
    folder.path.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder.steps, records_csv(STEP_COLUMNS, logs["switching"]))
    atomic_write_text(folder.episodes, records_csv(CONTROLLER_EPISODE_COLUMNS, rows))  # last: its row count says done
    return True
