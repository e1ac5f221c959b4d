"""What the task sweeps share: one CSV row per candidate, written after each, so that an
interrupted sweep resumes (``fault_sweep``, ``camera_sweep``)."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from tqdm import tqdm

from marl_switch.results import atomic_write_text, read_text_rows, records_csv


def resumable_sweep(
    csv_path: Path,
    columns: Sequence[str],
    names: Sequence[str],
    only: Sequence[str] | None,
    episodes: int,
    make_row: Callable[[str], dict[str, Any]],
    description: str,
) -> list[dict[str, Any]]:
    """The rows of ``names`` (those in ``only``, when given) in order: those the CSV already holds for
    these ``episodes``, the others made by ``make_row``; the CSV is rewritten after every new row
    (keeping rows of other candidates)."""
    done = {
        row["candidate"]: row
        for row in (read_text_rows(csv_path) if csv_path.exists() else [])
        if int(row["episodes"]) == episodes
    }
    rows: list[dict[str, Any]] = []
    for name in tqdm([name for name in names if not only or name in only], desc=description, unit="candidate"):
        rows.append(done.get(name) or make_row(name))
        made = {row["candidate"] for row in rows}
        atomic_write_text(csv_path, records_csv(columns, rows + [r for n, r in done.items() if n not in made]))
    return rows


def sweep_parser(description: str | None, episodes: int, out: Path) -> argparse.ArgumentParser:
    """A sweep's command line: ``--episodes`` per candidate, ``--out`` folder, ``--only`` some candidates."""
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=episodes)
    parser.add_argument("--out", type=Path, default=out)
    parser.add_argument("--only", nargs="*", help="run just these candidates (names as in the CSV)")
    return parser


def write_table(
    rows: list[dict[str, Any]], csv_path: Path, md_path: Path, markdown: Callable[[list[dict[str, Any]]], str]
) -> None:
    """Write the sweep's Markdown table beside its CSV and print it."""
    atomic_write_text(md_path, markdown(rows))
    print(markdown(rows))
    print(f"wrote {csv_path} and {md_path}")
