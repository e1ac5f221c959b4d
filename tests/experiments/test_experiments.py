"""The comparison and transfer commands end to end at a tiny budget, and plot reproducibility."""

from __future__ import annotations

import csv
import json
import re
import shutil
from pathlib import Path

import pytest

from marl_switch import cli
from marl_switch.experiments import PROFILES, plot_all, run_comparison, run_transfer
from marl_switch.train.variants import VARIANTS
from tests.train.helpers import FAST

TINY = PROFILES["tiny"]


def plotted_series(path) -> set[str]:
    with open(path, newline="") as file:
        return {row["variant"] for row in csv.DictReader(file)}


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("compare")
    run_comparison(folder, TINY, base=FAST, workers=2, progress=False)
    return folder


def test_comparison_trains_and_evaluates_every_agent_and_seed(results):
    for agent in VARIANTS:
        for seed in range(TINY.seeds):
            run = results / "runs" / f"{agent}-seed{seed}"
            assert len((run / "metrics.csv").read_text().splitlines()) == TINY.episodes + 1
            assert len((run / "evaluation.csv").read_text().splitlines()) == TINY.evaluation_episodes + 1
            assert (run / "evaluation_steps.csv").is_file() and (run / "config.json").is_file()
    manifest = json.loads((results / "experiment.json").read_text())
    assert manifest["kind"] == "compare" and manifest["package_version"] and manifest["git_commit"]


def test_figures_have_one_line_per_agent(results):
    for name in ("reward", "tracking_error"):
        assert (results / "figures" / f"{name}.png").stat().st_size > 5_000
        assert plotted_series(results / "figures" / f"{name}.csv") == set(VARIANTS)
    assert (results / "figures" / "camera_usage.png").is_file()


def test_summary_has_every_variant_and_the_significance_tests(results):
    summary = (results / "summary.md").read_text()
    labels = ("state switching", "head camera only", "hand camera only", "both cameras", "blind (joint angles only)")
    for label in (*labels, "random policy"):
        assert f"| {label} | 2 | 4 |" in summary
    assert "| switching - head | reward (m) |" in summary and "| switching - hand | tracking error |" in summary
    for camera_agent in ("switching", "head", "hand", "both"):  # every camera must beat the blind baseline
        assert f"| {camera_agent} - blind | reward (m) |" in summary
    assert "| variant | seeds | joint actions differ | follow gain | verdict per seed |" in summary
    assert re.search(r"\| random policy \| 2 \| 0\.0% \| [-0-9.]+ \| open-loop, open-loop \|", summary)


def test_plot_regenerates_the_table_exactly_from_the_csvs(results):
    before = {name: (results / name).read_bytes() for name in ("summary.md", "summary.csv")}
    figure_data = (results / "figures" / "reward.csv").read_bytes()
    for name in before:
        (results / name).unlink()
    assert cli.main(["plot", str(results)]) == 0
    assert {name: (results / name).read_bytes() for name in before} == before
    assert (results / "figures" / "reward.csv").read_bytes() == figure_data


def test_rerunning_the_comparison_resumes_instead_of_retraining(results):
    metrics = (results / "runs" / "head-seed0" / "metrics.csv").read_bytes()
    checkpoint_time = (results / "runs" / "head-seed0" / "checkpoints" / "last.pt").stat().st_mtime_ns
    run_comparison(results, TINY, base=FAST, workers=2, progress=False)
    assert (results / "runs" / "head-seed0" / "metrics.csv").read_bytes() == metrics
    assert (results / "runs" / "head-seed0" / "checkpoints" / "last.pt").stat().st_mtime_ns == checkpoint_time


def test_transfer_fine_tunes_the_comparison_sources_and_trains_from_scratch(results):
    run_transfer(results, TINY, base=FAST, workers=2, progress=False)
    transfer = results / "transfer"
    for kind in ("finetune", "scratch"):
        for seed in range(TINY.seeds):
            run = transfer / kind / f"switching-seed{seed}"
            config = json.loads((run / "config.json").read_text())
            assert config["env"]["domain"]["image_noise"] > 0  # the shifted domain
            assert len((run / "metrics.csv").read_text().splitlines()) == TINY.transfer_episodes + 1
    assert json.loads((transfer / "experiment.json").read_text())["sources"] == str(results)
    for name in ("transfer_reward", "transfer_tracking_error"):
        assert plotted_series(transfer / "figures" / f"{name}.csv") == {"finetune", "scratch"}
    summary = (transfer / "transfer_summary.md").read_text()
    assert "| source, default domain | 2 |" in summary and "| fine-tuned from the default domain | 2 |" in summary


def test_plot_refuses_a_folder_without_runs(tmp_path, capsys):
    assert cli.main(["plot", str(tmp_path)]) == 2
    assert "holds no runs" in capsys.readouterr().err
    assert plot_all(tmp_path).written == []


def test_plot_reproduces_the_committed_quick_tables_exactly(tmp_path):
    """The committed results: regenerating from their CSVs gives the committed tables byte for byte."""
    committed = Path(__file__).resolve().parents[2] / "results" / "quick"
    if not (committed / "summary.md").is_file():
        pytest.skip("no committed quick results in this checkout")
    runs = sorted(path.parent.name for path in (committed / "runs").glob("*/metrics.csv"))
    assert len(runs) == 15, f"results/quick/runs must hold the 15 committed runs' CSVs, found {runs}"
    copy = tmp_path / "quick"
    shutil.copytree(committed, copy, ignore=shutil.ignore_patterns("checkpoints", "tensorboard", "*.png"))
    tables = [
        "summary.md",
        "summary.csv",
        "transfer/transfer_summary.md",
        "figures/reward.csv",
        "figures/tracking_error.csv",
        "figures/camera_usage.csv",
        "transfer/figures/transfer_reward.csv",
        "transfer/figures/transfer_tracking_error.csv",
    ]
    for name in tables:
        (copy / name).unlink()
    plot_all(copy)
    for name in tables:
        assert (copy / name).read_bytes() == (committed / name).read_bytes(), name


def test_parallel_runs_never_oversubscribe_the_cores():
    """runs x processes x threads <= cores: an env worker per run only where a core is free for it."""
    from marl_switch.agents.config import LearnerConfig
    from marl_switch.experiments.runs import env_worker_per_run

    assert LearnerConfig().threads == 1
    for cores in (1, 2, 3, 4, 8):
        for runs in range(1, cores + 1):
            processes = 2 if env_worker_per_run(runs, cores) else 1
            assert runs * processes * LearnerConfig().threads <= cores
    assert env_worker_per_run(1, 2) and not env_worker_per_run(2, 2) and env_worker_per_run(2, 4)
