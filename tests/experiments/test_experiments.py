"""The comparison and transfer commands end to end at a tiny budget, and plot reproducibility."""

from __future__ import annotations

import csv
import dataclasses
import json
import re
import shutil
from pathlib import Path

import pytest

from marl_switch import cli
from marl_switch.control.controllers import CONTROLLERS
from marl_switch.experiments import PROFILES, plot_all, run_comparison, run_transfer
from marl_switch.experiments.compare import comparison_specs
from marl_switch.experiments.runs import RunError, execute_run
from marl_switch.train.config_io import ConfigError
from marl_switch.train.variants import COMPARED_VARIANTS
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
    for agent in COMPARED_VARIANTS:
        for seed in range(TINY.seeds):
            run = results / "runs" / f"{agent}-seed{seed}"
            assert len((run / "metrics.csv").read_text().splitlines()) == TINY.episodes + 1
            assert len((run / "evaluation.csv").read_text().splitlines()) == TINY.evaluation_episodes + 1
            assert (run / "evaluation_steps.csv").is_file() and (run / "config.json").is_file()
    manifest = json.loads((results / "experiment.json").read_text())
    assert manifest["kind"] == "compare" and manifest["package_version"] and manifest["git_commit"]


def test_figures_have_one_line_per_agent_and_one_per_reference_controller(results):
    references = {f"reference:{name}" for name in CONTROLLERS}
    for name in ("reward", "tracking_error"):
        assert (results / "figures" / f"{name}.png").stat().st_size > 5_000
        assert plotted_series(results / "figures" / f"{name}.csv") == set(COMPARED_VARIANTS) | references
    for name in ("camera_usage", "closed_loop"):
        assert (results / "figures" / f"{name}.png").is_file()
    with open(results / "figures" / "camera_usage.csv", newline="") as file:
        shown = {row["variant"] for row in csv.DictReader(file)}
    assert shown == {"switching", "random-switch", "extrinsic-switch", "reference:switching"}


def test_reference_controllers_play_the_runs_evaluation_episodes(results):
    with open(results / "reference" / "episodes.csv", newline="") as file:
        rows = list(csv.DictReader(file))
    assert {row["controller"] for row in rows} == set(CONTROLLERS)
    with open(results / "runs" / "head-seed1" / "evaluation.csv", newline="") as file:
        evaluated = [int(float(row["env_seed"])) for row in csv.DictReader(file)]
    for name in CONTROLLERS:
        assert [int(row["seed"]) for row in rows if row["controller"] == name] == evaluated
    summary = (results / "summary.md").read_text()
    assert "| reference: oracle (true cube position) | - | 2 |" in summary
    steps = (results / "reference" / "steps.csv").read_text().splitlines()
    assert steps[0] == "episode,step,camera,distance,head_visible,hand_visible" and len(steps) > 2


def test_summary_has_every_variant_and_the_significance_tests(results):
    summary = (results / "summary.md").read_text()
    labels = ("state switching", "head camera only", "hand camera only", "both cameras", "blind (joint angles only)")
    for label in (*labels, "random policy"):
        assert f"| {label} | 2 | 4 |" in summary
    assert "| switching - head | held-out reward | 2 and 2 |" in summary
    assert "| switching - hand | success | 2 and 2 |" in summary
    for camera_agent in ("switching", "head", "hand", "both"):  # every camera must beat the blind baseline
        assert f"| {camera_agent} - blind | held-out reward |" in summary
    for control in ("random-switch", "extrinsic-switch"):
        assert f"| switching - {control} | held-out reward |" in summary
    assert "**The rule** (protocol.json, declared before the first run, by `" in summary  # compare wrote it first
    for section in ("## Budget and task", "## Power analysis", "## Decision", "## Verdict", "Not today's default task"):
        assert section in summary
    assert re.search(
        r"2\. \*\*Does learned switching beat head-only and hand-only\?\*\* \*\*(yes|no|not decided)\*\*", summary
    )
    assert "| variant | seeds | joint actions differ | follow gain | verdict per seed |" in summary
    assert re.search(r"\| random policy \| 2 \| 0\.0% \| [-0-9.]+ \| open-loop, open-loop \|", summary)


def test_plot_regenerates_every_table_and_figure_byte_for_byte_from_the_csvs(results, tmp_path):
    """A copy holding only CSVs and configs (no checkpoints, figures or tables) gives the same bytes."""
    outputs = sorted(
        path.relative_to(results)
        for path in results.rglob("*")
        if path.is_file()
        and (path.parent.name == "figures" or path.name in ("summary.md", "summary.csv", "verdicts.csv"))
        and "transfer" not in path.parts
    )
    assert any(path.suffix == ".png" for path in outputs) and Path("summary.md") in outputs
    copy = tmp_path / "copy"
    shutil.copytree(
        results,
        copy,
        ignore=shutil.ignore_patterns("checkpoints", "tensorboard", "*.png", "figures", "summary.*", "verdicts.csv"),
    )
    assert cli.main(["plot", str(copy)]) == 0
    for path in outputs:
        assert (copy / path).read_bytes() == (results / path).read_bytes(), path


def test_rerunning_the_comparison_resumes_instead_of_retraining(results):
    metrics = (results / "runs" / "head-seed0" / "metrics.csv").read_bytes()
    checkpoint_time = (results / "runs" / "head-seed0" / "checkpoints" / "last.pt").stat().st_mtime_ns
    run_comparison(results, TINY, base=FAST, workers=2, progress=False)
    assert (results / "runs" / "head-seed0" / "metrics.csv").read_bytes() == metrics
    assert (results / "runs" / "head-seed0" / "checkpoints" / "last.pt").stat().st_mtime_ns == checkpoint_time


def test_transfer_fine_tunes_the_comparison_sources_and_trains_from_scratch(results, tmp_path):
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

    # committed (no checkpoints anywhere): rerunning the same seeds needs no source and retrains nothing
    copy = tmp_path / "committed"
    shutil.copytree(results, copy, ignore=shutil.ignore_patterns("checkpoints", "tensorboard"))
    metrics = (copy / "transfer" / "finetune" / "switching-seed1" / "metrics.csv").read_bytes()
    run_transfer(copy, TINY, seeds=[0, 1], base=FAST, workers=1, progress=False)
    assert not (copy / "transfer" / "source").exists()
    assert (copy / "transfer" / "finetune" / "switching-seed1" / "metrics.csv").read_bytes() == metrics
    assert json.loads((copy / "transfer" / "experiment.json").read_text())["seeds"] == [0, 1]


def test_plot_refuses_a_folder_without_runs(tmp_path, capsys):
    assert cli.main(["plot", str(tmp_path)]) == 2
    assert "holds no runs" in capsys.readouterr().err
    assert plot_all(tmp_path).written == []


@pytest.mark.parametrize(("folder", "least_runs"), [("quick", 15), ("medium", 32)])
def test_plot_reproduces_the_committed_tables_exactly(tmp_path, folder, least_runs):
    """The committed results: regenerating from their CSVs gives the committed tables byte for byte.

    ``medium`` grows as later sessions add seeds, so it must hold at least the runs committed
    when this test was written (8 variants x seeds 0-3)."""
    committed = Path(__file__).resolve().parents[2] / "results" / folder
    if not (committed / "summary.md").is_file():
        pytest.skip(f"no committed {folder} results in this checkout")
    runs = sorted(path.parent.name for path in (committed / "runs").glob("*/metrics.csv"))
    assert len(runs) >= least_runs, f"results/{folder}/runs must hold the committed runs' CSVs, found {runs}"
    copy = tmp_path / folder
    shutil.copytree(committed, copy, ignore=shutil.ignore_patterns("checkpoints", "tensorboard", "*.png"))
    tables = [
        "summary.md",
        "summary.csv",
        "verdicts.csv",
        "figures/performance_profile.csv",
        "transfer/transfer_summary.md",
        "transfer/verdicts.csv",
        "figures/reward.csv",
        "figures/tracking_error.csv",
        "figures/camera_usage.csv",
        "transfer/figures/transfer_reward.csv",
        "transfer/figures/transfer_tracking_error.csv",
        *(["figures/closed_loop.csv"] if folder == "medium" else []),  # the quick runs predate the closed-loop check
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


def test_seeds_accumulate_in_one_folder_and_committed_runs_are_kept(tmp_path):
    """A second call with other seeds adds runs; a run folder reduced to what is committed (CSVs and
    config, no checkpoint) counts as complete: neither retrained nor broken."""
    folder = tmp_path / "grow"
    run_comparison(folder, TINY, variants=["head"], seeds=[0], base=FAST, workers=1, progress=False)
    run = folder / "runs" / "head-seed0"
    shutil.rmtree(run / "checkpoints")
    kept = {path.name: path.read_bytes() for path in run.iterdir() if path.is_file()}
    run_comparison(folder, TINY, variants=["head"], seeds=[1, 2], base=FAST, workers=1, progress=False)
    assert {path.name: path.read_bytes() for path in run.iterdir() if path.is_file()} == kept
    assert not (run / "checkpoints").exists()
    manifest = json.loads((folder / "experiment.json").read_text())
    assert manifest["seeds"] == [0, 1, 2] and len(manifest["commands"]) == 2
    assert "| head camera only | 3 | 6 |" in (folder / "summary.md").read_text()
    with pytest.raises(ConfigError, match="profile"):  # seeds of one folder share one profile
        run_comparison(folder, PROFILES["quick"], variants=["head"], seeds=[3], base=FAST, workers=1, progress=False)
    other = dataclasses.replace(FAST, learner=dataclasses.replace(FAST.learner, gamma=0.5))
    with pytest.raises(RunError, match="another config"):  # and one config
        execute_run(comparison_specs(folder, TINY, ["head"], [0], other, False)[0])
    (run / "evaluation.csv").write_text((run / "evaluation.csv").read_text().splitlines()[0] + "\n")
    with pytest.raises(RunError, match="without a checkpoint"):  # an incomplete committed run is not retrained
        execute_run(comparison_specs(folder, TINY, ["head"], [0], FAST, False)[0])
    assert (run / "metrics.csv").read_bytes() == kept["metrics.csv"]


def test_a_run_extended_to_more_episodes_is_the_run_trained_that_long_and_evaluated_again(tmp_path):
    """A finished run whose folder joins a bigger budget (as ``medium`` runs copied into a ``long``
    folder) trains on from its checkpoint and replaces its evaluation: both then equal those of the
    run trained to the bigger budget from the start."""
    longer = dataclasses.replace(TINY, episodes=2 * TINY.episodes)
    extended, fresh = tmp_path / "extended", tmp_path / "fresh"
    execute_run(comparison_specs(extended, TINY, ["head"], [0], FAST, False)[0])
    run = extended / "runs" / "head-seed0"
    short_evaluation = (run / "evaluation.csv").read_bytes()
    execute_run(comparison_specs(extended, longer, ["head"], [0], FAST, False)[0])
    execute_run(comparison_specs(fresh, longer, ["head"], [0], FAST, False)[0])
    other = fresh / "runs" / "head-seed0"
    assert (run / "metrics.csv").read_bytes() == (other / "metrics.csv").read_bytes()
    assert (run / "evaluation.csv").read_bytes() == (other / "evaluation.csv").read_bytes()
    assert (run / "evaluation.csv").read_bytes() != short_evaluation
