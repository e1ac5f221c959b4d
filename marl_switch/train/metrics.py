"""Per-episode metrics: one CSV row each (the record of a run), mirrored to TensorBoard.

The CSV holds only quantities that follow from the seed and config, never wall-clock
times, so two runs with the same seed and config write the same file byte for byte.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from marl_switch.results import atomic_write_text, csv_line, records_csv
from marl_switch.sim.cameras import CAMERA_NAMES
from marl_switch.train.closed_loop import CLOSED_LOOP_COLUMNS


@dataclass(frozen=True, kw_only=True)
class EpisodeMetrics:
    """What one episode did."""

    episode: int
    env: int
    """Which of the run's envs played it (0 with one env; ``metrics_columns`` omits it then)."""
    env_seed: int
    steps: int
    return_ext: float
    """Sum of the extrinsic reward (the same for every joint agent): d_0 - d_final."""
    return_int: float
    """Sum of the intrinsic reward the switcher head learned from (nan for the random policy)."""
    tracking_error: float
    """The paper's eq. 15."""
    success: int
    final_distance: float
    min_distance: float
    switches: int
    """Camera changes during the episode."""
    camera_fraction: Mapping[str, float]
    """Each camera's fraction of the steps observing it (nan in ``both`` mode); the row holds every
    camera's but the first's (``<camera>_fraction``: ``hand_fraction`` with the default cameras),
    which is one minus the others'."""
    camera_visible: Mapping[str, float]
    """Each camera's fraction of the steps in which the cube was visible to it (``<camera>_visible``)."""
    loss: float
    """Mean loss of this episode's updates (nan when none ran)."""
    updates: int
    epsilon: float
    total_steps: int

    def row(self) -> dict[str, Any]:
        """The episode as one flat record: its fields, with each camera's figures as columns of
        their own (``PER_CAMERA``), in ``vector_columns``' order."""
        cameras = tuple(self.camera_visible)
        row: dict[str, Any] = {}
        for field in fields(self):
            value = getattr(self, field.name)
            if field.name in PER_CAMERA:
                suffix, first = PER_CAMERA[field.name]
                row.update({f"{camera}{suffix}": value[camera] for camera in cameras[first:]})
            else:
                row[field.name] = value
        return row


PER_CAMERA: dict[str, tuple[str, int]] = {"camera_fraction": ("_fraction", 1), "camera_visible": ("_visible", 0)}
"""The per-camera fields of ``EpisodeMetrics``: each camera's column suffix, and the first camera
with a column (the first camera's fraction is one minus the others')."""


def vector_columns(cameras: Sequence[str] = CAMERA_NAMES) -> tuple[str, ...]:
    """The columns of a run with several envs and ``cameras``: every episode's row says which env played it."""
    names: list[str] = []
    for field in fields(EpisodeMetrics):
        if field.name in PER_CAMERA:
            suffix, first = PER_CAMERA[field.name]
            names += [f"{camera}{suffix}" for camera in cameras[first:]]
        else:
            names.append(field.name)
    return tuple(names)


def single_env_columns(cameras: Sequence[str] = CAMERA_NAMES) -> tuple[str, ...]:
    """The columns of a run with one env (those written before runs had several envs, unchanged)."""
    return tuple(name for name in vector_columns(cameras) if name != "env")


VECTOR_COLUMNS: tuple[str, ...] = vector_columns()
"""The columns of a run with several envs on the default cameras."""
COLUMNS: tuple[str, ...] = single_env_columns()
"""The columns of a run with one env on the default cameras."""


def metrics_columns(envs: int, cameras: Sequence[str] = CAMERA_NAMES) -> tuple[str, ...]:
    """The metrics file's columns of a run with ``envs`` envs in a world with ``cameras``."""
    return single_env_columns(cameras) if envs == 1 else vector_columns(cameras)


def evaluation_columns(cameras: Sequence[str] = CAMERA_NAMES) -> tuple[str, ...]:
    """Columns of a run's evaluation file: the episode metrics and the closed-loop check's figures."""
    return single_env_columns(cameras) + CLOSED_LOOP_COLUMNS


EVALUATION_COLUMNS: tuple[str, ...] = evaluation_columns()
"""``evaluation_columns`` of the default cameras."""


class MetricsLog:
    """Appends rows to a run's metrics file (flushed each episode) and to TensorBoard."""

    def __init__(
        self,
        path: Path,
        rows: Sequence[dict[str, Any]],
        tensorboard_dir: Path | None,
        columns: Sequence[str] = COLUMNS,
    ) -> None:
        self.path = path
        self.columns = tuple(columns)
        self.rows: list[dict[str, Any]] = list(rows)
        atomic_write_text(path, records_csv(self.columns, self.rows))  # a resumed run drops rows after its checkpoint
        self._file = open(path, "a", newline="")  # noqa: SIM115 (kept open for the run)
        self._board: Any = None
        if tensorboard_dir is not None:
            from torch.utils.tensorboard import SummaryWriter

            self._board = SummaryWriter(str(tensorboard_dir), purge_step=len(self.rows))

    def append(self, metrics: EpisodeMetrics, extra_scalars: dict[str, float] | None = None) -> None:
        row = metrics.row()
        self.rows.append(row)
        self._file.write(csv_line(row[name] for name in self.columns))
        self._file.flush()
        if self._board is not None:
            for name in self.columns:
                if name not in ("episode", "env", "env_seed"):  # the episode's number, seed and env are no scalars
                    self._board.add_scalar(f"episode/{name}", row[name], metrics.episode)
            for name, value in (extra_scalars or {}).items():
                self._board.add_scalar(f"speed/{name}", value, metrics.episode)

    def close(self) -> None:
        self._file.close()
        if self._board is not None:
            self._board.close()
