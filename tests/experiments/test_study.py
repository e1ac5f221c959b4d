"""The study page (experiments/study.py): learning speed and camera use against hand-computed
values, and ``marl-switch plot`` on a folder of task folders, against each task's own tables."""

from __future__ import annotations

import csv
import io
import json
import shutil
import statistics
from pathlib import Path

import pytest

from marl_switch import cli
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.experiments.loading import Run
from marl_switch.experiments.scores import learning_speed
from marl_switch.experiments.study import camera_shares
from marl_switch.results import RunDir

ROOT = Path(__file__).resolve().parents[2]


def run_with(tmp_path: Path, rewards: list[float], steps: list[int], seconds: float | None) -> Run:
    folder = RunDir(tmp_path / "switching-seed0")
    folder.path.mkdir()
    if seconds is not None:  # the run timed its last two episodes (an extension)
        folder.timing.write_text(json.dumps({"episodes": 2, "seconds": seconds}))
    metrics = [{"episode": i, "return_ext": r, "steps": s} for i, (r, s) in enumerate(zip(rewards, steps, strict=True))]
    return Run(variant="switching", seed=0, path=folder, metrics=metrics, evaluation=[], steps=[])


def test_learning_speed_is_the_first_pass_of_the_trailing_mean(tmp_path):
    rewards = [0.0, 0.2, 0.4, 0.6, 0.6]
    steps = [50, 40, 30, 20, 10]
    run = run_with(tmp_path, rewards, steps, seconds=60.0)
    # trailing means over 2: 0.0, 0.1, 0.3, 0.5, 0.6 -> 0.45 first passed at episode 4 (index 3)
    speed = learning_speed(run, 0.45, window=2)
    assert (speed.episodes, speed.steps) == (4, 140)
    assert speed.minutes == pytest.approx(60.0 / (20 + 10) * 140 / 60)  # the timed episodes' rate
    assert speed.area == pytest.approx(statistics.fmean(rewards))
    never = learning_speed(run, 0.7, window=2)
    assert (never.episodes, never.steps, never.minutes) == (None, None, None)


def test_camera_shares_count_every_episode_once_and_a_faulty_camera_sees_nothing():
    steps = [  # episode 0: 2 steps, episode 1: 4 steps
        {"episode": "0", "step": "0", "camera": "head", "head_visible": "1", "hand_visible": "0"},
        {"episode": "0", "step": "1", "camera": "hand", "head_visible": "1", "hand_visible": "1"},
        *(
            {"episode": "1", "step": str(k), "camera": "head", "head_visible": "0", "hand_visible": "1"}
            for k in range(4)
        ),
    ]
    hand, faulty, sees = camera_shares(SawyerSwitchConfig(), steps, [11, 12])  # no camera fails here
    assert (hand, faulty, sees) == pytest.approx(((0.5 + 0) / 2, 0.0, (1.0 + 0.0) / 2))


def test_plot_on_a_folder_of_task_folders_writes_the_study_page(tmp_path, capsys):
    """Two committed compare folders as the tasks: the study page's rewards are each task's own
    (its summary.csv), its halfway is the reference rows' own, and a second plot writes the same bytes."""
    sources = {"default": ROOT / "results/learning/privileged-avx512", "faults": ROOT / "results/faults-check"}
    if not all((path / "summary.csv").is_file() for path in sources.values()):
        pytest.skip("no committed task folders in this checkout")
    study = tmp_path / "study"
    for name, source in sources.items():
        shutil.copytree(source, study / name, ignore=shutil.ignore_patterns("checkpoints", "tensorboard", "*.png"))
    assert cli.main(["plot", str(study)]) == 0
    assert f"wrote {study / 'summary.md'}" in capsys.readouterr().out
    page = (study / "summary.md").read_text()
    with open(study / "summary.csv", newline="") as file:
        numbers = list(csv.DictReader(file))
    for name in sources:
        with open(study / name / "summary.csv", newline="") as file:
            own = {(row["group"], row["metric"]): float(row["value"]) for row in csv.DictReader(file)}
        wanted = ("final", name, "switching", "reward")
        keys = ("section", "task", "arm", "metric")
        rewards = [float(row["value"]) for row in numbers if tuple(row[key] for key in keys) == wanted]
        assert statistics.fmean(rewards) == pytest.approx(own[("switching", "return_ext")])
        with open(study / name / "reference" / "episodes.csv", newline="") as file:
            reference = list(csv.DictReader(file))
        blind = statistics.fmean(float(row["reward"]) for row in reference if row["controller"] == "blind")
        head = statistics.fmean(float(row["reward"]) for row in reference if row["controller"] == "head")
        assert f"head-perception on this task: {(blind + head) / 2:.3f} m" in page
    assert "state switching (privileged training)" in page  # privileged-avx512's learner: labelled
    online = [  # its runs were also played at their final online weights: a row of their own
        statistics.fmean(float(row["return_ext"]) for row in csv.DictReader(io.StringIO(path.read_text())))
        for path in sorted((study / "default" / "runs").glob("switching-seed*/evaluation-online-weights.csv"))
    ]
    assert len(online) == 2
    row = next(line for line in page.splitlines() if line.startswith("| state switching (privileged training), final"))
    assert row.endswith(" | " + ", ".join(f"{value:.3f}" for value in online) + " |")
    assert "| head camera only | 2 |" in page  # faults-check's replay learner: not labelled
    # each task names its learner, from its runs' config.json (privileged-avx512: replay's 8 updates
    # per trigger, the position head and policy averaging; faults-check: replay's alone)
    assert page.count("\nLearner: `privileged-averaged`, **privileged training**.\n") == 1
    assert page.count("\nLearner: `replay`.\n") == 1
    words = ("**higher**", "**lower**", "**not decided**", "**not tested**", "equivalent to")
    for line in (line for line in page.splitlines() if line.startswith("- switching - ")):
        assert any(word in line for word in words), line  # one of the rule's verdicts
    assert page.count("- switching - head, held-out reward: **") == 2  # one verdict per task
    for name in sources:  # each task's verdicts are its own page's, line for line
        own = (study / name / "summary.md").read_text()
        task_lines = [line for line in own.splitlines() if line.startswith("- switching - head, ")]
        assert task_lines and all(line in page for line in task_lines)
    answer = (study / "answer.md").read_text()
    assert answer in page and answer.count("**Task `") == 2
    first = (study / "summary.md").read_bytes(), (study / "summary.csv").read_bytes()
    assert cli.main(["plot", str(study)]) == 0
    assert ((study / "summary.md").read_bytes(), (study / "summary.csv").read_bytes()) == first


def test_plot_regenerates_the_committed_study_byte_for_byte(tmp_path):
    """results/decisive as committed: its study page and every task folder's tables come back
    byte for byte from the CSVs (the issue's "regenerates byte-exact with marl-switch plot")."""
    committed = ROOT / "results" / "decisive"
    if not (committed / "summary.md").is_file():
        pytest.skip("no committed study in this checkout")
    copy = tmp_path / "decisive"
    shutil.copytree(committed, copy, ignore=shutil.ignore_patterns("*.png"))
    tables = [
        "summary.md",
        "summary.csv",
        "answer.md",
        "figures/training_reward.csv",
        "figures/performance_profile.csv",
    ]
    for task in (path.name for path in committed.iterdir() if (path / "runs").is_dir()):
        tables += [f"{task}/summary.md", f"{task}/summary.csv", f"{task}/verdicts.csv", f"{task}/figures/reward.csv"]
    for name in tables:
        (copy / name).unlink()
    assert cli.main(["plot", str(copy)]) == 0
    for name in tables:
        assert (copy / name).read_bytes() == (committed / name).read_bytes(), name
