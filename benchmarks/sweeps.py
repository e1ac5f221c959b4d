"""What the task sweeps share: one CSV row per candidate, written after each, so that an
interrupted sweep resumes (``fault_sweep``, ``camera_sweep``)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from tqdm import tqdm

from marl_switch.results import atomic_write_text, read_text_rows, records_csv


def resumable_sweep(
    csv_path: Path,
    columns: Sequence[str],
    names: Sequence[str],
    episodes: int,
    make_row: Callable[[str], dict[str, Any]],
    description: str,
) -> list[dict[str, Any]]:
    """The rows of ``names`` in order: those the CSV already holds for these ``episodes``, the others
    made by ``make_row``; the CSV is rewritten after every new row (keeping rows of other candidates)."""
    done = {
        row["candidate"]: row
        for row in (read_text_rows(csv_path) if csv_path.exists() else [])
        if int(row["episodes"]) == episodes
    }
    rows: list[dict[str, Any]] = []
    for name in tqdm(names, desc=description, unit="candidate"):
        rows.append(done.get(name) or make_row(name))
        made = {row["candidate"] for row in rows}
        atomic_write_text(csv_path, records_csv(columns, rows + [r for n, r in done.items() if n not in made]))
    return rows
