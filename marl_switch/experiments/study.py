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

import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from marl_switch.agents.presets import describe
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.experiments.decision import Decision
from marl_switch.experiments.diagnose import LABELS as REFERENCE_LABELS
from marl_switch.experiments.fault_use import faulty_flags
from marl_switch.experiments.figures import (
    PRIVILEGED_LABEL,
    REFERENCE_STYLES,
    color_of,
    curve_bands,
    folder_decision,
    group_label,
    plot_performance_profiles,
    save_png,
    trained_with_privileged,
)
from marl_switch.experiments.loading import Run, load_reference, load_runs
from marl_switch.experiments.page import decision_section, task_of
from marl_switch.experiments.power import plan, switching_headroom
from marl_switch.experiments.protocol import METRICS, plural
from marl_switch.experiments.reference import evaluation_seeds
from marl_switch.experiments.scores import (
    SPEED_WINDOW,
    Speed,
    evaluated,
    final_scores,
    halfway,
    learning_speed,
)
from marl_switch.experiments.stats import mean_ci
from marl_switch.experiments.verdicts import Verdict
from marl_switch.results import (
    ResultsDir,
    atomic_write_text,
    csv_text,
    read_numeric_rows,
    read_text_rows,
)
from marl_switch.train.config import TrainConfig
from marl_switch.train.variants import VARIANTS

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
        level = halfway(self.reference)
        if level is None:
            raise ValueError(f"task {self.name} has no blind and head reference rows to place halfway")
        return level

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


FINAL_METRICS = (("reward", "reward (m)", 3), ("success", "success", 2), ("tracking_error", "tracking error", 4),
                 ("follow_gain", "follow gain", 2))  # fmt: skip
SPEED_METRICS = (("episodes", "episodes to halfway", 0), ("steps", "env steps to halfway", 0),
                 ("minutes", "wall minutes to halfway", 1), ("area", "area under the curve (m)", 3))  # fmt: skip


def _interval(values: Sequence[float], digits: int) -> str:
    if len(values) < 2:
        return f"{values[0]:.{digits}f}" if values else "-"
    return mean_ci(values).text(f".{digits}f")


ONLINE_WEIGHTS = "evaluation-online-weights.csv"
"""A run's held-out episodes at its final online weights, where they were played (``marl-switch
evaluate RUN --online-weights --csv RUN/evaluation-online-weights.csv``): the same run as the
learner without policy averaging would have handed out (training is the same bit for bit)."""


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


def power_section(task: Task, decision: Decision) -> list[str]:
    """Seeds per arm for the effect switching-perception shows over the better single-camera
    perception on this task's episodes, at the family's strictest Holm level (alpha / m) and 80 %
    power, from the spread of ``POWER_ARMS``' seeds."""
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
        alpha=decision.protocol.alpha / len(decision.protocol.tests()),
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


def task_decision(task: Task) -> Decision:
    """The task's decision, as its own compare page makes it (``figures.folder_decision``)."""
    return folder_decision(task.folder, dict(task.arms), task.reference)


def learner_words(task: Task) -> str:
    """The learner the task's runs trained with, and 'privileged training' where they read the cube's position."""
    names = " and ".join(name.replace("learner preset ", "").replace("'", "`") for name in task.learners)
    runs = [run for runs in task.arms.values() for run in runs]
    return f"{names}, **{PRIVILEGED_LABEL}**" if trained_with_privileged(runs) else names


def answer_paragraph(task: Task, decision: Decision) -> str:
    """The task's answer in words, built from its verdicts alone: every comparison on the primary
    metric, then the secondary tests that decided something, then what ran under other conditions."""
    rule = decision.protocol
    primary = METRICS[rule.primary]
    episodes = sorted({config.episodes for config in task.configs})
    evaluated_seeds = {arm: len(evaluated(runs)) for arm, runs in task.arms.items()}
    held_out = sorted({len(run.evaluation) for runs in task.arms.values() for run in evaluated(runs)})
    seeds = ", ".join(f"{arm} {n}" for arm, n in evaluated_seeds.items())
    head = (
        f"**Task `{task.title}`** (learner {learner_words(task)}; {'/'.join(map(str, episodes))} episodes per run, "
        f"{'/'.join(map(str, held_out))} held-out episodes; seeds: {seeds}; Holm over "
        f"{plural(len(rule.tests()), 'test')} at alpha {rule.alpha:g})."
    )

    def said(verdict: Verdict, with_metric: bool) -> str:
        w, spec = verdict.test.welch, METRICS[verdict.metric]
        where = f"against {verdict.test.comparison.second}" + (f" in {spec.label}" if with_metric else "")
        if w is None:
            return f"{where}: **not tested**"
        numbers = f"{spec.value(w.difference, sign=True)} [{w.low:+.{spec.digits}f}, {w.high:+.{spec.digits}f}]"
        if verdict.word in ("higher", "lower"):
            welch_only = ", Welch only" if verdict.exact_out_of_reach else ""
            return f"{where}: **{verdict.word}** ({numbers}, Holm p {verdict.p_holm:.2g}{welch_only})"
        if verdict.word == "equivalent":
            margin = spec.value(verdict.margin)
            return f"{where}: **equivalent** within ±{margin} (TOST Holm p {verdict.equivalence_holm:.2g})"
        return f"{where}: **not decided** ({numbers}, Holm p {verdict.p_holm:.2g})"

    in_family = [v for v in decision.verdicts if v.word != "outside the family"]
    by_first: dict[str, list[Verdict]] = {}
    for verdict in (v for v in in_family if v.metric == rule.primary):
        by_first.setdefault(verdict.test.comparison.first, []).append(verdict)
    sentences = [
        f"In {primary.label}, the primary metric, {first} " + "; ".join(said(v, False) for v in verdicts) + "."
        for first, verdicts in by_first.items()
    ]
    secondary = [v for v in in_family if v.metric != rule.primary]
    decided = [v for v in secondary if v.word in ("higher", "lower", "equivalent")]
    if decided:
        grouped: dict[str, list[Verdict]] = {}
        for verdict in decided:
            grouped.setdefault(verdict.test.comparison.first, []).append(verdict)
        parts = [f"{first} " + "; ".join(said(v, True) for v in verdicts) for first, verdicts in grouped.items()]
        rest = len(secondary) - len(decided)
        sentences.append(
            "Secondary metrics: " + "; ".join(parts) + f"; the other {plural(rest, 'secondary test')} decide nothing."
        )
    elif secondary:
        sentences.append(f"No secondary test decides anything ({plural(len(secondary), 'test')}).")
    flagged = sorted({v.test.comparison.name for v in in_family if v.conditions})
    if flagged:
        sentences.append(
            f"Arms that ran under different code or numerics (provenance.json): {', '.join(flagged)}; "
            "their verdicts mix a difference of arms with a difference of conditions."
        )
    elif decision.conditions is None:
        sentences.append("Whether the arms ran under matched code and numerics is not recorded.")
    return " ".join([head, *sentences])


ANSWER_FILE = "answer.md"
"""The study's answer, generated: the README and docs/results.md carry it verbatim (a docs test checks)."""


def answer_text(tasks: Sequence[Task], decisions: Sequence[Decision]) -> str:
    paragraphs = [answer_paragraph(task, decision) for task, decision in zip(tasks, decisions, strict=True)]
    return "\n\n".join(paragraphs) + "\n"


def study_page(root: Path) -> list[Path]:
    """Write ``root``'s study page, its numbers, its figures and its answer (``ANSWER_FILE``); the paths written."""
    tasks = [load_task(path) for path in task_folders(root)]
    tasks = [task for task in tasks if task.arms and task.reference]
    if not tasks:
        return []
    decisions = [task_decision(task) for task in tasks]
    figures = root / "figures"
    figures.mkdir(exist_ok=True)
    figure, curve_csv = plot_training(tasks, figures / "training_reward.png")
    atomic_write_text(figures / "training_reward.csv", curve_csv)
    profiles = plot_performance_profiles(
        [(task.title, decision) for task, decision in zip(tasks, decisions, strict=True)],
        figures / "performance_profile.png",
    )
    answer = answer_text(tasks, decisions)
    lines = ["# Switching against single cameras, task by task", "",
             "Made by `marl-switch plot` on this folder, from the task folders' CSVs "
             f"({', '.join(task.name for task in tasks)}); each task's own page is its `summary.md`, and each "
             "task is decided by its own protocol (its `protocol.json`), as its page decides it.", "",
             "## The answer", "", f"Generated from the verdicts below (`{ANSWER_FILE}`):", "", answer,
             "![training curves](figures/training_reward.png)", ""]  # fmt: skip
    if profiles is not None:
        lines += ["![performance profiles](figures/performance_profile.png)", ""]
    numbers: list[tuple[object, ...]] = []
    for task, decision in zip(tasks, decisions, strict=True):
        final, final_rows = final_section(task)
        speed, speed_rows = speed_section(task)
        camera, camera_rows = camera_section(task)
        decided, _ = decision_section(decision)
        lines += [f"## Task `{task.title}` ({task.name}/)", "", f"Learner: {learner_words(task)}.", "",
                  "### Final performance", "",
                  *final, "", "### Learning speed", "", *speed, "", "### Camera use", "", *camera, ""]  # fmt: skip
        lines += ["### Decision", "", *decided]
        sizing = power_section(task, decision)
        if sizing:
            lines += ["### Seeds this task needs", "", *sizing, ""]
        numbers += [("final", *row) for row in final_rows] + [("speed", *row) for row in speed_rows]
        numbers += [("camera", *row) for row in camera_rows]
    page = root / "summary.md"
    table = root / "summary.csv"
    atomic_write_text(page, "\n".join(lines))
    atomic_write_text(table, csv_text(("section", "task", "arm", "seed", "metric", "value"), numbers))
    atomic_write_text(root / ANSWER_FILE, answer)
    written = [figure, figures / "training_reward.csv", page, table, root / ANSWER_FILE]
    return written + ([profiles, profiles.with_suffix(".csv")] if profiles is not None else [])
