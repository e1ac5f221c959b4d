"""Per-episode metrics: one CSV row each (the record of a run), mirrored to TensorBoard.

The CSV holds only quantities that follow from the seed and config, never wall-clock
times, so two runs with the same seed and config write the same file byte for byte.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from marl_switch.results import atomic_write_text, csv_line, records_csv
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
    hand_fraction: float
    """Fraction of steps observing the hand camera (nan in ``both`` mode)."""
    head_visible: float
    """Fraction of steps in which the cube was visible to the head camera."""
    hand_visible: float
    loss: float
    """Mean loss of this episode's updates (nan when none ran)."""
    updates: int
    epsilon: float
    total_steps: int


VECTOR_COLUMNS: tuple[str, ...] = tuple(field.name for field in fields(EpisodeMetrics))
"""The columns of a run with several envs: every episode's row says which env played it."""
COLUMNS: tuple[str, ...] = tuple(name for name in VECTOR_COLUMNS if name != "env")
"""The columns of a run with one env (the files written before runs had several envs, unchanged)."""


def metrics_columns(envs: int) -> tuple[str, ...]:
    """The metrics file's columns of a run with ``envs`` envs."""
    return COLUMNS if envs == 1 else VECTOR_COLUMNS


EVALUATION_COLUMNS: tuple[str, ...] = COLUMNS + CLOSED_LOOP_COLUMNS
"""Columns of a run's evaluation file: the episode metrics and the closed-loop check's figures."""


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
        row = asdict(metrics)
        self.rows.append(row)
        self._file.write(csv_line(row[name] for name in self.columns))
        self._file.flush()
        if self._board is not None:
            for name in COLUMNS[2:]:  # not the episode's number or seed (nor its env)
                self._board.add_scalar(f"episode/{name}", row[name], metrics.episode)
            for name, value in (extra_scalars or {}).items():
                self._board.add_scalar(f"speed/{name}", value, metrics.episode)

    def close(self) -> None:
        self._file.close()
        if self._board is not None:
            self._board.close()
