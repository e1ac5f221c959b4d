"""The results contract: run names, the CSV codec, atomic writes, the folder layout."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from marl_switch import results
from marl_switch.results import ResultsDir, RunDir


def test_run_names_round_trip_and_other_names_are_not_runs():
    assert results.run_name("switching", 3) == "switching-seed3"
    assert results.parse_run_name("switching-seed3") == ("switching", 3)
    for other in ("figures", "switching-seed", "Switching-seed1", "head-seed1.bak"):
        assert results.parse_run_name(other) is None
    # variant names may hold hyphens (random-switch); the seed is still read off the end
    assert results.parse_run_name(results.run_name("random-switch", 12)) == ("random-switch", 12)
    assert results.parse_run_name("random-switch-seed-1") is None
    for bad in ("two_words", "-lead", "trail-", "a--b"):
        with pytest.raises(ValueError, match="do not make a run name"):
            results.run_name(bad, 1)


def test_the_csv_codec_reads_back_exactly(tmp_path):
    values: list[Any] = [0.1 + 0.2, 1e-17, -3.0, math.nan, np.float64(2.5) / 3, 7, np.int64(4)]
    path = tmp_path / "t.csv"
    path.write_text(results.csv_text([f"c{i}" for i in range(len(values))], [values]))
    assert path.read_text().splitlines()[1] == "0.30000000000000004,1e-17,-3.0,nan,0.8333333333333334,7,4"
    (row,) = results.read_numeric_rows(path)
    back = list(row.values())
    assert back[:3] == values[:3] and math.isnan(back[3]) and back[4] == float(values[4]) and back[5:] == [7.0, 4.0]
    assert results.count_rows(path) == 1 and results.count_rows(tmp_path / "missing.csv") == 0


def test_atomic_writes_replace_whole_files_and_leave_nothing_behind_on_failure(tmp_path, monkeypatch):
    target = tmp_path / "deep" / "file.txt"
    results.atomic_write_text(target, "first")
    results.atomic_write_text(target, "second")
    assert target.read_text() == "second"

    def fail(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        results.atomic_write_text(target, "third")
    assert target.read_text() == "second"
    assert sorted(path.name for path in target.parent.iterdir()) == ["file.txt"]


def test_the_layout_of_an_experiment(tmp_path):
    folder = ResultsDir(tmp_path)
    run = folder.run("head", 2)
    assert run.path == tmp_path / "runs" / "head-seed2"
    assert run.checkpoint == run.path / "checkpoints" / "last.pt"
    run.path.mkdir(parents=True)
    assert list(folder.runs()) == []  # a run folder counts once it has metrics
    run.metrics.write_text("episode\n")
    (tmp_path / "runs" / "notes").mkdir()
    assert list(folder.runs()) == [("head", 2, run)]
    transfer = folder.transfer
    assert transfer.group("finetune").run("switching", 0).path == tmp_path / "transfer" / "finetune" / "switching-seed0"
    assert transfer.source.run("switching", 0).path == tmp_path / "transfer" / "source" / "runs" / "switching-seed0"
    assert transfer.summary == tmp_path / "transfer" / "transfer_summary.md"
    assert RunDir(Path("x")).metrics.name == "metrics.csv"
