"""Reference rows: the controllers of ``marl-switch diagnose`` on the learned runs' evaluation episodes.

Every learned run is evaluated greedily on the held-out episodes
``episode_seed(EVALUATION_SEED, i)``. Playing the reference controllers (oracle, blind reach,
head-, hand- and switching-perception) on exactly those env seeds puts each learned number
between a floor and a ceiling measured on the same cube starts, start poses and cube paths.
The controllers run the same task in their own observation format (the env's defaults for
the learner's format fields: the ternary switcher, rich infos), which changes no reset. Over
more than two cameras, where the ternary switcher is not defined, they switch ``direct`` (one
action per camera), so that the rule's camera is the next one, as with the ternary switcher.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from marl_switch.control.controllers import controllers_for
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.experiments.diagnose import controller_episode_columns, run_diagnosis
from marl_switch.results import ResultsDir, atomic_write_text, count_rows, records_csv
from marl_switch.train.config import EVALUATION_SEED
from marl_switch.train.episode import episode_seed
from marl_switch.train.observers import step_columns

STEP_CONTROLLERS: tuple[str, ...] = ("switching",)
"""Controllers whose every step is kept (the camera-use figure's switching-perception)."""


def evaluation_seeds(episodes: int) -> list[int]:
    """The env seeds of the held-out evaluation episodes every learned run is scored on."""
    return [episode_seed(EVALUATION_SEED, index) for index in range(episodes)]


def run_reference(results: Path, env: SawyerSwitchConfig, episodes: int, *, progress: bool = True) -> bool:
    """Write ``results/reference/`` unless it already holds these episodes; True when it ran."""
    folder = ResultsDir(results).reference
    if count_rows(folder.episodes) == episodes * len(controllers_for(env)):
        return False
    logs: dict[str, list[dict[str, Any]]] = {name: [] for name in STEP_CONTROLLERS}
    if len(env.camera_names) != 2:
        env = env.replace(switcher_actions="direct")
    rows = run_diagnosis(env, seeds=evaluation_seeds(episodes), progress=progress, step_logs=logs)
    folder.path.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder.steps, records_csv(step_columns(env.camera_names), logs["switching"]))
    atomic_write_text(
        folder.episodes, records_csv(controller_episode_columns(env.camera_names), rows)
    )  # last: its row count says done
    return True
