"""A study: one ``compare`` folder per task, read side by side (the decisive experiment's page).

A study folder holds a compare folder per task (``FOLDER/TASK/runs/...``, each with its own
reference rows on its own held-out episodes). ``marl-switch plot FOLDER`` regenerates each task's
own page and then this one, from the CSVs alone:

- **final performance**: per arm, each seed's held-out reward, success, tracking error and follow
  gain, the means with 95 % intervals over seeds, and Welch tests of switching against every
  other arm, with the smallest difference the seeds could detect (a "no difference" says how
  much it rules out);
- **learning speed**, the paper's own claim: episodes, env steps and wall minutes until the
  training curve (the trailing mean over ``SPEED_WINDOW`` episodes) first passes halfway from the
  blind reach to head-perception, and the area under the training curve (its mean over all
  episodes, in m);
- **the training curves**, one panel per task (the paper's Figure 5);
- **camera use**: the hand-camera share, the share of observations from a faulty camera and the
  share in which the chosen camera sees the cube (in line of sight and not faulty), beside the
  switching rule of ``diagnose`` on the same episodes.

The wall minutes are the run's measured seconds per env step (``timing.json``) times the env
steps until halfway: a run's time is spent in env steps and the updates they trigger.
"""

from __future__ import annotations

import json
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from marl_switch.agents.presets import describe
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.experiments.diagnose import LABELS as REFERENCE_LABELS
from marl_switch.experiments.fault_use import faulty_flags
from marl_switch.experiments.figures import (
    REFERENCE_STYLES,
    Run,
    color_of,
    curve_bands,
    group_label,
    load_reference,
    load_runs,
    save_png,
)
from marl_switch.experiments.page import task_of
from marl_switch.experiments.power import POWER, detectable_difference, plan, switching_headroom
from marl_switch.experiments.reference import evaluation_seeds
from marl_switch.experiments.stats import mean_ci, welch
from marl_switch.results import (
    ResultsDir,
    atomic_write_text,
    csv_text,
    read_numeric_rows,
    read_text_rows,
)
from marl_switch.train.closed_loop import summarize
from marl_switch.train.config import TrainConfig
from marl_switch.train.plots import moving_average
from marl_switch.train.variants import VARIANTS

SPEED_WINDOW = 50
"""Episodes in the trailing mean whose first pass over halfway times the learning."""
STUDY_ALPHA = 0.01
"""The level the study's tests are read at (the issue's p < 0.01)."""
ARM_ORDER: tuple[str, ...] = VARIANTS
"""Arms in the order of the variants' own list (switching first)."""


@dataclass(frozen=True, kw_only=True)
class Task:
    """One task of the study: its runs by arm, and its reference rows."""

    name: str
    folder: ResultsDir
    arms: dict[str, list[Run]]
    reference: dict[str, list[dict[str, float]]]

    @property
    def halfway(self) -> float:
        """Halfway from the blind reach to head-perception (mean reward on the held-out episodes)."""
        blind = statistics.fmean(row["reward"] for row in self.reference["blind"])
        head = statistics.fmean(row["reward"] for row in self.reference["head"])
        return (blind + head) / 2

    @cached_property
    def env(self) -> SawyerSwitchConfig:
        """The task's env, as its first run recorded it."""
        return self.configs[0].env

    @cached_property
    def learners(self) -> list[str]:
        """Each learner config its runs recorded, as ``agents.presets.describe`` names it (one, in a
        study whose arms differ only in the sensors)."""
        return sorted({describe(config.learner) for config in self.configs})

    @property
    def configs(self) -> list[TrainConfig]:
        """The configs its runs recorded (the runs without a ``config.json`` left out)."""
        return [run.config for runs in self.arms.values() for run in runs if run.config is not None]

    @cached_property
    def title(self) -> str:
        """The task preset the env is, else the folder's name."""
        return task_of(self.env) or self.name

    @cached_property
    def scores(self) -> dict[str, list[dict[str, float]]]:
        """Per arm, each evaluated seed's ``final_scores`` (computed once: the closed-loop summary is not free)."""
        return {arm: [final_scores(run) for run in evaluated(runs)] for arm, runs in self.arms.items()}

    @cached_property
    def speeds(self) -> dict[str, list[Speed]]:
        """Per arm, each seed's ``learning_speed`` to this task's halfway."""
        return {arm: [learning_speed(run, self.halfway) for run in runs] for arm, runs in self.arms.items()}


@dataclass(frozen=True, kw_only=True)
class Speed:
    """One run's learning speed: when its training curve first passed halfway (None: never)."""

    episodes: int | None
    steps: int | None
    minutes: float | None
    area: float
    """Mean training reward over all the run's episodes (m): the area under the curve per episode."""


def task_folders(root: Path) -> list[Path]:
    """The compare folders directly under ``root`` (each holds ``runs/``), by name."""
    return sorted(path for path in root.iterdir() if path.is_dir() and (path / "runs").is_dir())


def load_task(path: Path) -> Task:
    folder = ResultsDir(path)
    arms = load_runs(folder)
    return Task(
        name=path.name,
        folder=folder,
        arms={name: arms[name] for name in ARM_ORDER if name in arms},
        reference=load_reference(folder),
    )


def seconds_per_step(run: Run) -> float | None:
    """The run's measured seconds per env step: ``timing.json``'s seconds over the env steps of the
    episodes it timed (the last ones: an extended run times its extension)."""
    if not run.path.timing.is_file():
        return None
    timing = json.loads(run.path.timing.read_text())
    timed = run.metrics[-int(timing["episodes"]) :]
    steps = sum(row["steps"] for row in timed)
    return float(timing["seconds"]) / steps if steps else None


def learning_speed(run: Run, halfway: float, window: int = SPEED_WINDOW) -> Speed:
    """When the trailing ``window``-episode mean of the run's training reward first reaches ``halfway``."""
    rewards = [row["return_ext"] for row in run.metrics]
    curve = moving_average(rewards, window)
    passed = np.flatnonzero(curve >= halfway)
    area = statistics.fmean(rewards)
    if passed.size == 0:
        return Speed(episodes=None, steps=None, minutes=None, area=area)
    index = int(passed[0])
    steps = int(sum(row["steps"] for row in run.metrics[: index + 1]))
    rate = seconds_per_step(run)
    return Speed(episodes=index + 1, steps=steps, minutes=None if rate is None else rate * steps / 60, area=area)


def evaluated(runs: Sequence[Run]) -> list[Run]:
    return [run for run in runs if run.evaluation]


def final_scores(run: Run) -> dict[str, float]:
    """A seed's held-out scores: the means over its evaluation episodes, and the follow gain."""
    rows = run.evaluation
    return {
        "reward": statistics.fmean(row["return_ext"] for row in rows),
        "success": statistics.fmean(row["success"] for row in rows),
        "tracking_error": statistics.fmean(row["tracking_error"] for row in rows),
        "follow_gain": summarize(rows).follow_gain,
    }


FINAL_METRICS = (("reward", "reward (m)", 3), ("success", "success", 2), ("tracking_error", "tracking error", 4),
                 ("follow_gain", "follow gain", 2))  # fmt: skip
SPEED_METRICS = (("episodes", "episodes to halfway", 0), ("steps", "env steps to halfway", 0),
                 ("minutes", "wall minutes to halfway", 1), ("area", "area under the curve (m)", 3))  # fmt: skip


def _interval(values: Sequence[float], digits: int) -> str:
    if len(values) < 2:
        return f"{values[0]:.{digits}f}" if values else "-"
    return mean_ci(values).text(f".{digits}f")


def _detectable(a: Sequence[float], b: Sequence[float]) -> float:
    """The smallest difference seeds with these spreads detect at p < STUDY_ALPHA (nan without spread)."""
    sds = (statistics.stdev(a), statistics.stdev(b))
    return detectable_difference(min(len(a), len(b)), *sds, alpha=STUDY_ALPHA) if sum(sds) > 0 else float("nan")


def _test_cells(a: Sequence[float], b: Sequence[float], digits: int) -> tuple[str, str, str]:
    """Difference with its interval, p, and the difference these seeds detect at 80 % power."""
    if len(a) < 2 or len(b) < 2:
        return "-", "-", "-"
    comparison = welch(a, b)
    return comparison.text(f"+.{digits}f"), f"{comparison.p_value:.3g}", f"{_detectable(a, b):.{digits}f}"


def verdict_lines(task: Task) -> list[str]:
    """What the task's seeds decide about switching against each other arm, in held-out reward
    and success and in the area under the training curve (learning speed, the paper's claim of
    improved exploration): a difference at p < STUDY_ALPHA, or not decided, with the smallest difference those
    seeds would have detected (what a "no difference" rules out)."""
    if "switching" not in task.arms:
        return []
    scores = {}
    for arm, runs in task.arms.items():  # each evaluated seed's scores with the area of its training curve
        per_seed = iter(task.scores[arm])
        speeds = zip(runs, task.speeds[arm], strict=True)
        scores[arm] = [{**next(per_seed), "area": speed.area} for run, speed in speeds if run.evaluation]
    lines = []
    for other in (arm for arm in scores if arm != "switching"):
        for key, label, digits in (*FINAL_METRICS[:2], ("area", "area under the training curve (m)", 3)):
            a = [seed[key] for seed in scores["switching"]]
            b = [seed[key] for seed in scores[other]]
            if len(a) < 2 or len(b) < 2:
                lines.append(f"- switching against {other}, {label}: not tested (fewer than 2 seeds)")
                continue
            comparison = welch(a, b)
            difference = f"{comparison.difference:+.{digits}f} (p {comparison.p_value:.3g})"
            if comparison.p_value < STUDY_ALPHA:
                word = "higher" if comparison.difference > 0 else "lower"
                lines.append(f"- switching against {other}, {label}: **decided, switching {word}**, {difference}")
                continue
            lines.append(
                f"- switching against {other}, {label}: **not decided**, {difference}; with {len(a)} and {len(b)} "
                f"seeds and this spread only a difference of {_detectable(a, b):.{digits}f} or more would be found "
                f"(p < {STUDY_ALPHA:g}, {POWER * 100:.0f} % power)"
            )
    return lines


ONLINE_WEIGHTS = "evaluation-online-weights.csv"
"""A run's held-out episodes at its final online weights, where they were played (``marl-switch
evaluate RUN --online-weights --csv RUN/evaluation-online-weights.csv``): the same run as the
learner without policy averaging would have handed out (training is the same bit for bit)."""
TEST_HEADER = (
    f"| comparison | metric | difference | p | detectable at p < {STUDY_ALPHA:g}, {POWER * 100:.0f} % power |",
    "|---|---|---|---|---|",
)


def final_section(task: Task) -> tuple[list[str], list[tuple[object, ...]]]:
    scores = task.scores
    lines = [
        "| arm | seeds | " + " | ".join(label for _, label, _ in FINAL_METRICS) + " | reward per seed (m) |",
        "|---|---|" + "---|" * len(FINAL_METRICS) + "---|",
    ]
    rows: list[tuple[object, ...]] = []
    for arm, per_seed in scores.items():
        cells = []
        for key, _, digits in FINAL_METRICS:
            values = [seed[key] for seed in per_seed]
            cells.append(_interval(values, digits))
            for run, value in zip(evaluated(task.arms[arm]), values, strict=True):
                rows.append((task.name, arm, run.seed, key, value))
        each = ", ".join(f"{seed['reward']:.3f}" for seed in per_seed)
        label = group_label(arm, task.arms[arm])
        lines.append(f"| {label} | {len(per_seed)} | " + " | ".join(cells) + f" | {each} |")
    for arm, runs in task.arms.items():  # the same runs at their final online weights, where played
        paths = [run.path.path / ONLINE_WEIGHTS for run in evaluated(runs)]
        if not paths or not all(path.is_file() for path in paths):
            continue
        online = [read_numeric_rows(path) for path in paths]
        reward = _interval([statistics.fmean(row["return_ext"] for row in rows) for rows in online], 3)
        success = _interval([statistics.fmean(row["success"] for row in rows) for rows in online], 2)
        tracking = _interval([statistics.fmean(row["tracking_error"] for row in rows) for rows in online], 4)
        each = ", ".join(f"{statistics.fmean(row['return_ext'] for row in rows):.3f}" for rows in online)
        label = f"{group_label(arm, runs)}, final online weights"
        lines.append(f"| {label} | {len(online)} | {reward} | {success} | {tracking} | - | {each} |")
    for name in ("oracle", "blind", "head", "hand", "switching"):
        episodes = task.reference.get(name)
        if not episodes:
            continue
        reward = _interval([row["reward"] for row in episodes], 3)
        success = _interval([row["success"] for row in episodes], 2)
        tracking = _interval([row["tracking_error"] for row in episodes], 4)
        lines.append(f"| reference: {REFERENCE_LABELS[name]} | - | {reward} | {success} | {tracking} | - | - |")
    lines += ["", *TEST_HEADER]
    if "switching" in scores:
        for other in (arm for arm in scores if arm != "switching"):
            for key, label, digits in FINAL_METRICS[:2]:
                a = [seed[key] for seed in scores["switching"]]
                b = [seed[key] for seed in scores[other]]
                difference, p, detectable = _test_cells(a, b, digits)
                lines.append(f"| switching - {other} | {label} | {difference} | {p} | {detectable} |")
    return lines, rows


def speed_section(task: Task) -> tuple[list[str], list[tuple[object, ...]]]:
    speeds = task.speeds
    lines = [
        f"Halfway from the blind reach to head-perception on this task: {task.halfway:.3f} m (the trailing "
        f"{SPEED_WINDOW}-episode mean of the training reward).",
        "",
        "| arm | seeds | reached halfway | " + " | ".join(label for _, label, _ in SPEED_METRICS) + " |",
        "|---|---|---|" + "---|" * len(SPEED_METRICS),
    ]
    rows: list[tuple[object, ...]] = []
    for arm, per_seed in speeds.items():
        cells = []
        for key, _, digits in SPEED_METRICS:
            values = [getattr(speed, key) for speed in per_seed]
            known = [float(value) for value in values if value is not None]
            cells.append(_interval(known, digits) if len(known) == len(values) else "not reached by every seed")
            for run, value in zip(task.arms[arm], values, strict=True):
                rows.append((task.name, arm, run.seed, key, "" if value is None else value))
        reached = sum(speed.episodes is not None for speed in per_seed)
        label = group_label(arm, task.arms[arm])
        lines.append(f"| {label} | {len(per_seed)} | {reached} of {len(per_seed)} | " + " | ".join(cells) + " |")
    lines += ["", *TEST_HEADER]
    if "switching" in speeds:
        for other in (arm for arm in speeds if arm != "switching"):
            for key, label, digits in SPEED_METRICS:
                a = [getattr(speed, key) for speed in speeds["switching"]]
                b = [getattr(speed, key) for speed in speeds[other]]
                if None in a or None in b:
                    lines.append(
                        f"| switching - {other} | {label} | not tested: a seed never reached halfway | - | - |"
                    )
                    continue
                difference, p, detectable = _test_cells([float(v) for v in a], [float(v) for v in b], digits)
                lines.append(f"| switching - {other} | {label} | {difference} | {p} | {detectable} |")
    return lines, rows


CAMERA_SHARES = ("hand_camera", "faulty_camera", "sees_cube")


def camera_shares(env: SawyerSwitchConfig, steps: Sequence[dict[str, str]], seeds: Sequence[int]) -> tuple[float, ...]:
    """(hand-camera share, faulty-camera share, share in which the chosen camera sees the cube) of a
    step log: each a mean over episodes of the episode's share of observations, so that every
    episode counts once however long it ran (as ``benchmarks/fault_use_report.py`` scores them)."""
    by_episode: dict[int, list[tuple[bool, bool, bool]]] = {}
    for row, faulty in zip(steps, faulty_flags(env, steps, seeds), strict=True):
        sees = row[f"{row['camera']}_visible"] == "1" and not faulty
        by_episode.setdefault(int(row["episode"]), []).append((row["camera"] == "hand", faulty, sees))
    means = np.array([np.mean(flags, axis=0) for flags in by_episode.values()])
    return tuple(float(value) for value in means.mean(axis=0))


def camera_section(task: Task) -> tuple[list[str], list[tuple[object, ...]]]:
    env = task.env
    seeds = evaluation_seeds(max(len(runs[0].evaluation) for runs in task.arms.values()))
    lines = [
        "| policy | seeds | hand camera | faulty camera | chosen camera sees the cube |",
        "|---|---|---|---|---|",
    ]
    rows: list[tuple[object, ...]] = []
    for arm, runs in task.arms.items():
        logged = [run for run in runs if run.steps]
        if not logged or arm in ("head", "hand"):
            continue
        per_seed = [camera_shares(env, run.steps, seeds) for run in logged]
        cells = [_interval([shares[i] for shares in per_seed], 3) for i in range(3)]
        lines.append(f"| {group_label(arm, runs)} | {len(per_seed)} | " + " | ".join(cells) + " |")
        for run, shares in zip(logged, per_seed, strict=True):
            rows += [(task.name, arm, run.seed, name, share) for name, share in zip(CAMERA_SHARES, shares, strict=True)]
    if task.folder.reference.steps.is_file():
        shares = camera_shares(env, read_text_rows(task.folder.reference.steps), seeds)
        lines.append(f"| rule: {REFERENCE_LABELS['switching']} | - | " + " | ".join(f"{v:.3f}" for v in shares) + " |")
    return lines, rows


POWER_ARMS = ("switching", "head")
"""The arms whose seed spread sizes the study (the pilot's: issue 41)."""


def power_section(task: Task) -> list[str]:
    """Seeds per arm for the effect switching-perception shows over the better single-camera
    perception on this task's episodes, at p < STUDY_ALPHA and 80 % power, from the spread of
    ``POWER_ARMS``' seeds."""
    scores = {arm: [seed["reward"] for seed in task.scores.get(arm, [])] for arm in POWER_ARMS}
    if any(len(values) < 2 for values in scores.values()) or "switching" not in task.reference:
        return []
    names = ("oracle", "switching", "head", "hand")
    means = {name: statistics.fmean(row["reward"] for row in task.reference[name]) for name in names}
    single = max(("head", "hand"), key=lambda name: means[name])
    effect = means["switching"] - means[single]
    if effect <= 0:
        return [
            f"Switching-perception earns no more than {REFERENCE_LABELS[single]} here: no effect to size seeds for."
        ]
    calculation = plan(
        scores,
        switching_headroom(means),
        source=f"this task's {' and '.join(POWER_ARMS)} seeds",
        difference=effect,
        difference_source=f"switching-perception - {REFERENCE_LABELS[single]} on these episodes",
        alpha=STUDY_ALPHA,
    )
    return calculation.markdown().splitlines()


def plot_training(tasks: Sequence[Task], path: Path) -> tuple[Path, str]:
    """Training reward against episodes, mean over seeds with its 95 % band, one panel per task."""
    figure = Figure(figsize=(6.5 * len(tasks), 4.5))
    axes = figure.subplots(1, len(tasks), squeeze=False)[0]
    rows = []
    for axis, task in zip(axes, tasks, strict=True):
        for arm, runs in task.arms.items():
            episodes, bands = curve_bands(runs, "return_ext", SPEED_WINDOW)
            means = np.array([band.mean for band in bands])
            axis.plot(episodes + 1, means, color=color_of(arm), linewidth=1.6,
                      label=f"{group_label(arm, runs)} ({len(runs)} seeds)")  # fmt: skip
            axis.fill_between(episodes + 1, [b.low for b in bands], [b.high for b in bands], color=color_of(arm),
                              alpha=0.15, linewidth=0)  # fmt: skip
            rows += [(task.name, arm, int(e) + 1, b.mean, b.low, b.high) for e, b in zip(episodes, bands, strict=True)]
        for name in ("blind", "head", "switching"):
            if name in task.reference:
                level = statistics.fmean(row["reward"] for row in task.reference[name])
                axis.axhline(level, color="k", linestyle=REFERENCE_STYLES[name], linewidth=0.9,
                             label=f"reference: {REFERENCE_LABELS[name]}")  # fmt: skip
        shown = [row[3] for row in rows if row[0] == task.name] + [line.get_ydata()[0] for line in axis.lines[-3:]]
        axis.set_ylim(min(0.0, min(shown)) - 0.05, max(shown) + 0.05)  # bands over 2-3 seeds run far off
        axis.set_title(f"task: {task.title}")
        axis.set_xlabel("episode")
        axis.set_ylabel(f"training reward (m), trailing {SPEED_WINDOW}-episode mean")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7, loc="lower right")
    figure.tight_layout()
    save_png(figure, path)
    return path, csv_text(("task", "arm", "episode", "mean", "low", "high"), rows)


def study_page(root: Path) -> list[Path]:
    """Write ``root``'s study page, its numbers and its figure; the paths written."""
    tasks = [load_task(path) for path in task_folders(root)]
    tasks = [task for task in tasks if task.arms and task.reference]
    if not tasks:
        return []
    figures = root / "figures"
    figures.mkdir(exist_ok=True)
    figure, curve_csv = plot_training(tasks, figures / "training_reward.png")
    atomic_write_text(figures / "training_reward.csv", curve_csv)
    lines = ["# Switching against single cameras, task by task", "",
             "Made by `marl-switch plot` on this folder, from the task folders' CSVs "
             f"({', '.join(task.name for task in tasks)}); each task's own page is its `summary.md`. "
             f"Tests are Welch's over seeds, read at p < {STUDY_ALPHA:g}; 'detectable' is the smallest true "
             f"difference these seeds would find at p < {STUDY_ALPHA:g} with {POWER * 100:.0f} % power given their "
             "spread.", "", "![training curves](figures/training_reward.png)", ""]  # fmt: skip
    numbers: list[tuple[object, ...]] = []
    for task in tasks:
        final, final_rows = final_section(task)
        speed, speed_rows = speed_section(task)
        camera, camera_rows = camera_section(task)
        lines += [f"## Task `{task.title}` ({task.name}/)", "", f"Learner: {'; '.join(task.learners)}.", "",
                  "### Final performance", "",
                  *final, "", "### Learning speed", "", *speed, "", "### Camera use", "", *camera, ""]  # fmt: skip
        lines += ["### Verdict", "", *verdict_lines(task), ""]
        sizing = power_section(task)
        if sizing:
            lines += ["### Seeds this task needs", "", *sizing, ""]
        numbers += [("final", *row) for row in final_rows] + [("speed", *row) for row in speed_rows]
        numbers += [("camera", *row) for row in camera_rows]
    page = root / "summary.md"
    table = root / "summary.csv"
    atomic_write_text(page, "\n".join(lines))
    atomic_write_text(table, csv_text(("section", "task", "arm", "seed", "metric", "value"), numbers))
    return [figure, figures / "training_reward.csv", page, table]
