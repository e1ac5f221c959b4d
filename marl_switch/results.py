"""The results contract: every run file and folder name, run naming, one CSV codec, atomic writes.

A training run lives in one folder (``RunDir``)::

    RUN/config.json              the TrainConfig as it ran
    RUN/metrics.csv              one row per training episode
    RUN/evaluation.csv           greedy held-out episodes (experiments)
    RUN/evaluation_steps.csv     per-step camera, distance, visibility of those episodes
    RUN/timing.json              measured training seconds (experiments)
    RUN/provenance.json          the code and numerics each training session ran on (train.provenance)
    RUN/tensorboard/             the metrics as TensorBoard scalars
    RUN/checkpoints/last.pt      everything needed to continue exactly
    RUN/training.png             the training curves

and an experiment in a results folder (``ResultsDir``) whose ``runs/`` holds one
``VARIANT-seedS`` run folder per (variant, seed), with ``figures/``, ``summary.md``,
``summary.csv``, ``verdicts.csv``, ``protocol.json``, ``experiment.json``, ``timing.md`` beside it and the
transfer experiment in ``transfer/`` (``finetune/``, ``scratch/``, ``source/runs/``, ``transfer_summary.md``).

Every module reads and writes these through this one, so a name is stated once. CSV
files hold numbers as ``repr`` (the shortest text that reads back to the same float) and
``nan``, so a seeded run writes the same bytes every time and reads back exactly. Files
are written atomically: a temporary file beside the target, fsync, rename.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

# -- atomic writes ------------------------------------------------------------------------------


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write to a temporary file beside ``path``, fsync, then rename over it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as file:
            file.write(data)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


# -- the CSV codec ------------------------------------------------------------------------------


def format_value(value: Any) -> str:
    """One CSV cell: floats as ``repr`` (exact round trip) or ``nan``, anything else as ``str``."""
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(float(value))  # numpy floats too
    return str(value)


def csv_line(values: Iterable[Any]) -> str:
    """One CSV row (with its newline), cells formatted by ``format_value``."""
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow([format_value(value) for value in values])
    return out.getvalue()


def csv_text(columns: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A whole CSV file: the header, then one line per row of values (in column order)."""
    return csv_line(columns) + "".join(csv_line(row) for row in rows)


def records_csv(columns: Sequence[str], records: Iterable[dict[str, Any]]) -> str:
    """A CSV file of dict records, the ``columns`` of each in order."""
    return csv_text(columns, ([record[name] for name in columns] for record in records))


def read_text_rows(path: Path) -> list[dict[str, str]]:
    """The rows of a CSV file as text, keyed by the header."""
    with open(path, newline="") as file:
        return list(csv.DictReader(file))


def read_numeric_rows(path: Path) -> list[dict[str, float]]:
    """The rows of an all-numeric CSV file (ints and nan included) as floats."""
    return [{key: float(value) for key, value in row.items()} for row in read_text_rows(path)]


def count_rows(path: Path) -> int:
    """Data rows of a CSV file (0 when it does not exist)."""
    if not path.is_file():
        return 0
    with open(path) as file:
        return max(0, sum(1 for _ in file) - 1)


# -- run naming ---------------------------------------------------------------------------------

RUN_NAME = re.compile(r"^(?P<variant>[a-z]+(?:-[a-z]+)*)-seed(?P<seed>\d+)$")
"""A run folder's name: its variant and seed, ``VARIANT-seedS``."""


def run_name(variant: str, seed: int) -> str:
    """The folder name of the run of variant ``variant`` with ``seed``."""
    name = f"{variant}-seed{seed}"
    if not RUN_NAME.match(name):
        raise ValueError(f"variant {variant!r} and seed {seed!r} do not make a run name VARIANT-seedS")
    return name


def parse_run_name(name: str) -> tuple[str, int] | None:
    """(variant, seed) of a run folder name, or None for any other name."""
    match = RUN_NAME.match(name)
    return (match["variant"], int(match["seed"])) if match else None


# -- folders ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunDir:
    """The files of one training run."""

    path: Path

    @property
    def name(self) -> str:
        return self.path.name

    @property
    def config(self) -> Path:
        return self.path / "config.json"

    @property
    def metrics(self) -> Path:
        return self.path / "metrics.csv"

    @property
    def evaluation(self) -> Path:
        return self.path / "evaluation.csv"

    @property
    def evaluation_steps(self) -> Path:
        return self.path / "evaluation_steps.csv"

    @property
    def timing(self) -> Path:
        return self.path / "timing.json"

    @property
    def provenance(self) -> Path:
        """One segment per training session: the code and numerics it ran on (``train.provenance``)."""
        return self.path / "provenance.json"

    @property
    def tensorboard(self) -> Path:
        return self.path / "tensorboard"

    @property
    def checkpoint(self) -> Path:
        return self.path / CHECKPOINT

    @property
    def plot(self) -> Path:
        return self.path / "training.png"

    @property
    def ray_node(self) -> Path:
        """Which Ray node ran it (runs on a Ray cluster)."""
        return self.path / "ray_node.json"


CHECKPOINT = Path("checkpoints") / "last.pt"
"""A run's checkpoint, relative to its folder (``marl-switch evaluate RUN`` finds it there)."""


@dataclass(frozen=True)
class ResultsDir:
    """An experiment's folder: runs by variant and seed, figures, tables, the transfer part."""

    path: Path

    @property
    def runs_folder(self) -> Path:
        return self.path / "runs"

    def run(self, variant: str, seed: int) -> RunDir:
        return RunDir(self.runs_folder / run_name(variant, seed))

    def runs(self) -> Iterator[tuple[str, int, RunDir]]:
        """(variant, seed, run) of every run folder that has metrics, in name order."""
        folder = self.runs_folder
        for path in sorted(folder.iterdir()) if folder.is_dir() else []:
            parsed = parse_run_name(path.name)
            if parsed is not None and RunDir(path).metrics.is_file():
                yield parsed[0], parsed[1], RunDir(path)

    @property
    def figures(self) -> Path:
        return self.path / "figures"

    def figure(self, name: str) -> Path:
        """A figure's PNG; its data goes beside it with the ``.csv`` suffix."""
        return self.figures / f"{name}.png"

    @property
    def summary(self) -> Path:
        return self.path / "summary.md"

    @property
    def summary_table(self) -> Path:
        return self.path / "summary.csv"

    @property
    def verdicts(self) -> Path:
        """Every verdict of the folder's family with the numbers it rests on (``experiments.page``)."""
        return self.path / "verdicts.csv"

    @property
    def protocol(self) -> Path:
        """The verdict rule declared before the runs (``experiments.protocol``)."""
        return self.path / "protocol.json"

    @property
    def manifest(self) -> Path:
        return self.path / "experiment.json"

    @property
    def timing(self) -> Path:
        return self.path / "timing.md"

    @property
    def transfer(self) -> TransferDir:
        return TransferDir(self.path / "transfer")

    @property
    def reference(self) -> ReferenceDir:
        return ReferenceDir(self.path / "reference")


@dataclass(frozen=True)
class ReferenceDir:
    """The reference controllers of ``marl-switch diagnose`` on the runs' evaluation episodes."""

    path: Path

    @property
    def episodes(self) -> Path:
        """One row per controller and episode (``experiments.diagnose.controller_episode_columns``)."""
        return self.path / "episodes.csv"

    @property
    def steps(self) -> Path:
        """Every step of the switching-perception controller (the evaluation steps' columns)."""
        return self.path / "steps.csv"


@dataclass(frozen=True)
class TransferDir(ResultsDir):
    """The transfer experiment: fine-tuned and from-scratch runs, and its own source runs."""

    GROUPS = ("finetune", "scratch")

    def group(self, name: str) -> ResultsDir:
        """``finetune`` or ``scratch``: a folder of ``VARIANT-seedS`` runs (no ``runs/`` level)."""
        return _FlatRuns(self.path / name)

    @property
    def source(self) -> ResultsDir:
        """Source runs trained here when no comparison was there to fine-tune from."""
        return ResultsDir(self.path / "source")

    @property
    def summary(self) -> Path:
        return self.path / "transfer_summary.md"


@dataclass(frozen=True)
class _FlatRuns(ResultsDir):
    """A folder holding ``VARIANT-seedS`` run folders directly."""

    @property
    def runs_folder(self) -> Path:
        return self.path
