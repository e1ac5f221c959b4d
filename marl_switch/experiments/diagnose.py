"""``marl-switch diagnose``: what each camera is worth in a task, bounded by reference controllers.

It runs the controllers of ``controllers.py`` (oracle, blind, head-, hand- and
switching-perception) over the same seeded episodes of one env config and writes

    OUT/episodes.csv       one row per controller and episode
    OUT/sensor_value.csv   per controller: mean and 95 % interval of each metric
    OUT/sensor_value.md    that table, Welch tests between every pair, and the issue's targets
    OUT/sensor_value.png   the four metrics with their intervals

Episode i of every controller is ``env.reset(seed=seed + i)``: the same cube start, the
same start pose and the same cube motion (the cube's random walk does not depend on the
actions), so differences come from what the controllers see.
"""

from __future__ import annotations

import io
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from marl_switch.control.controllers import NON_CAMERA_CONTROLLERS, ControllerName, controllers_for, make_controller
from marl_switch.control.reaching import ArmModel
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.envs.system import SystemView
from marl_switch.experiments.stats import Comparison, Interval, mean_ci, welch
from marl_switch.results import atomic_write_bytes, atomic_write_text, csv_text, records_csv
from marl_switch.sim.cameras import CAMERA_NAMES
from marl_switch.train.config_io import ConfigError
from marl_switch.train.episode import run_episode
from marl_switch.train.metrics import EpisodeMetrics
from marl_switch.train.observers import CameraUse, StepLog
from marl_switch.train.video import EpisodeRecorder

METRICS: tuple[str, ...] = ("success", "reward", "tracking_error", "final_distance")
"""The per-episode numbers the table summarises, in column order."""
METRIC_LABELS = {
    "success": "success rate",
    "reward": "reward (m)",
    "tracking_error": "tracking error (eq. 15)",
    "final_distance": "final distance (m)",
}
HIGHER_IS_BETTER = {"success": True, "reward": True, "tracking_error": False, "final_distance": False}
LABELS = {
    "oracle": "oracle (true cube position)",
    "blind": "blind (fixed reach)",
    "head": "head-perception",
    "hand": "hand-perception",
    "switching": "switching-perception",
}
"""The default task's controllers' names in tables (``label``: any camera's)."""
CAMERA_WORDS = {"hand": "wrist"}
"""How a table's column headers name a camera (the hand camera is the wrist camera), else by its name."""


def label(controller: str) -> str:
    """A controller's name in tables: ``LABELS``, else ``<camera>-perception`` for a camera's."""
    return LABELS.get(controller, f"{controller}-perception")


def is_camera_controller(controller: str) -> bool:
    """Whether ``controller`` is a camera's perception controller (named after its camera)."""
    return controller not in NON_CAMERA_CONTROLLERS


def controller_episode_columns(cameras: Sequence[str] = CAMERA_NAMES) -> tuple[str, ...]:
    """episodes.csv's columns in a world with ``cameras``: the metrics, then the shares of the
    observations that saw the cube, came through each camera but the first (``hand_fraction``
    by default) and came from a faulty camera."""
    return (
        "controller",
        "episode",
        "seed",
        *METRICS,
        "steps",
        "seen_fraction",
        *(f"{camera}_fraction" for camera in cameras[1:]),
        "faulty_fraction",
    )


EPISODES_FILE = "episodes.csv"
TABLE_CSV = "sensor_value.csv"
TABLE_MD = "sensor_value.md"
FIGURE = "sensor_value.png"
"""The files ``write_report`` puts in its folder."""
DEFAULT_EPISODES = 200
ALPHA = 0.01
"""Significance level of the targets: switching must beat both cameras with p < 0.01."""


@dataclass(frozen=True, kw_only=True)
class Targets:
    """The bars of a task in which switching has room to help: each camera alone short of the
    oracle, switching between them clearly ahead of both."""

    oracle_success: float = 0.9
    blind_success: float = 0.3
    camera_gap: float = 0.1
    """Each single camera's success at least this far below the oracle's."""
    switching_margin: float = 0.1
    """Switching-perception's success at least this far above each single camera's (p < ALPHA)."""
    switching_reward_margin: float = 0.0
    """Switching-perception's reward (m) at least this far above each single camera's (p < ALPHA);
    0: not checked (on the default task reward cannot show switching's worth)."""


FAULT_TARGETS = Targets(switching_margin=0.15, switching_reward_margin=0.05)
"""The bars of a task with camera faults in which switching pays in reward too."""
TASK_TARGETS: dict[str, Targets] = {"faults": FAULT_TARGETS}
"""Task preset -> its targets (the others: ``Targets()``)."""


def targets_for(preset: str | None) -> Targets:
    return TASK_TARGETS.get(preset or "", Targets())


VISIBILITY_BANDS: tuple[float, ...] = (0.1, 0.3)
"""Distance (m, end point to cube) edges of the visibility table's bands."""


def visibility_columns(cameras: Sequence[str] = CAMERA_NAMES) -> tuple[str, ...]:
    """visibility.csv's columns: the band, its steps, each camera's share, either and neither."""
    return ("band", "steps", *cameras, "either", "neither")


VISIBILITY_FILE = "visibility.csv"


def controller_row(metrics: EpisodeMetrics, use: CameraUse, cameras: Sequence[str] = CAMERA_NAMES) -> dict[str, float]:
    """An episode of a reference controller as diagnose reports it: reward, success, tracking
    error and final distance, and of the observations its steps led to, the share that saw the
    cube through their camera, the share that came from each camera but the first (``hand`` by
    default), and the share that came from a faulty camera."""
    return {
        "success": float(metrics.success),
        "reward": metrics.return_ext,
        "tracking_error": float(metrics.tracking_error),
        "final_distance": float(metrics.final_distance),
        "steps": float(metrics.steps),
        "seen_fraction": use.seen / use.steps,
        **{f"{camera}_fraction": use.observed.get(camera, 0) / use.steps for camera in cameras[1:]},
        "faulty_fraction": use.faulty / use.steps,
    }


def run_diagnosis(
    config: SawyerSwitchConfig,
    *,
    episodes: int = DEFAULT_EPISODES,
    seed: int = 0,
    controllers: Sequence[ControllerName] | None = None,
    progress: bool = True,
    seeds: Sequence[int] | None = None,
    step_logs: dict[str, list[dict[str, Any]]] | None = None,
    videos: dict[str, EpisodeRecorder] | None = None,
    video_episode: int = 0,
) -> list[dict[str, Any]]:
    """Every controller over episodes ``seed .. seed + episodes - 1`` (or over the env ``seeds``
    given, e.g. the learned runs' held-out evaluation episodes): one row per episode.
    ``step_logs[name]``, for the controllers named there, gets each step (``run_episode``) with
    its episode index. ``videos[name]`` records episode ``video_episode`` of that controller
    (the env then renders ``rgb_array`` frames; no trajectory changes)."""
    try:
        names = controllers_for(config)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    controllers = list(controllers) if controllers is not None else list(names)
    seeds = list(seeds) if seeds is not None else [seed + episode for episode in range(episodes)]
    episodes = len(seeds)
    if episodes < 2:
        raise ValueError(f"diagnose needs at least 2 episodes per controller for intervals, got {episodes}")
    unknown = [name for name in controllers if name not in names]
    if unknown:
        raise ValueError(f"unknown controller(s) {unknown}; this task's controllers are {list(names)}")
    model = ArmModel(config)
    try:
        built = [make_controller(name, config, model) for name in controllers]  # refuse bad configs first
    except ValueError:
        model.close()
        raise
    if videos and not 0 <= video_episode < episodes:
        raise ValueError(f"video_episode must be one of the episodes 0..{episodes - 1}, got {video_episode}")
    env = SawyerSwitchEnv(config, render_mode="rgb_array" if videos else None)
    for recorder in (videos or {}).values():
        recorder.bind(env.render, float(env.metadata["render_fps"]))
    system = SystemView(env)
    rows: list[dict[str, Any]] = []
    bar = tqdm(total=episodes * len(controllers), desc="diagnose", unit="episode", disable=not progress)
    try:
        for name, controller in zip(controllers, built, strict=True):
            bar.set_postfix_str(name)
            log = [StepLog(step_logs[name])] if step_logs is not None and name in step_logs else []
            video = (videos or {}).get(name)
            for episode, env_seed in enumerate(seeds):
                use = CameraUse()
                filmed = [video] if video is not None and episode == video_episode else []
                for recorder in filmed:
                    recorder.start(f"{label(name)}, episode {episode}")
                metrics = run_episode(
                    system, controller, episode=episode, env_seed=env_seed, epsilon=0.0, learn=False,
                    observers=[use, *log, *filmed],
                )  # fmt: skip
                row = controller_row(metrics, use, config.camera_names)
                rows.append({"controller": name, "episode": episode, "seed": env_seed, **row})
                bar.update()
    finally:
        bar.close()
        model.close()
        system.env.close()
    return rows


def _grouped(rows: Sequence[dict[str, Any]], columns: Sequence[str] = METRICS) -> dict[str, dict[str, list[float]]]:
    """Per controller (in order of appearance), each column's values over its episodes."""
    groups: dict[str, dict[str, list[float]]] = {}
    for row in rows:
        values = groups.setdefault(str(row["controller"]), {column: [] for column in columns})
        for column in columns:
            values[column].append(float(row[column]))
    return groups


def intervals(rows: Sequence[dict[str, Any]]) -> dict[str, dict[str, Interval]]:
    """Per controller and metric, the mean and 95 % interval."""
    return {name: {m: mean_ci(v) for m, v in metrics.items()} for name, metrics in _grouped(rows).items()}


def comparisons(rows: Sequence[dict[str, Any]]) -> dict[tuple[str, str], dict[str, Comparison]]:
    """Welch tests of a - b for every pair of controllers and every metric."""
    groups = _grouped(rows)
    return {
        (a, b): {metric: welch(groups[a][metric], groups[b][metric]) for metric in METRICS}
        for a, b in itertools.combinations(groups, 2)
    }


def _better(comparison: Comparison, metric: str) -> bool:
    """Whether a is better than b in ``metric`` at the targets' significance level."""
    sign = 1 if HIGHER_IS_BETTER[metric] else -1
    return comparison.p_value < ALPHA and sign * comparison.difference > 0


def target_checks(rows: Sequence[dict[str, Any]], targets: Targets | None = None) -> list[tuple[str, bool, str]]:
    """The issue's targets as (statement, met, evidence); only those whose controllers ran."""
    targets = targets or Targets()
    table = intervals(rows)
    tests = comparisons(rows)

    def test(a: str, b: str, metric: str) -> tuple[bool, Comparison]:
        if (a, b) in tests:
            comparison = tests[(a, b)][metric]
            return _better(comparison, metric), comparison
        flipped = tests[(b, a)][metric]
        reverse = Comparison(
            difference=-flipped.difference,
            t=-flipped.t,
            dof=flipped.dof,
            p_value=flipped.p_value,
            low=-flipped.high,
            high=-flipped.low,
        )
        return _better(reverse, metric), reverse

    checks: list[tuple[str, bool, str]] = []
    if "oracle" in table:
        success = table["oracle"]["success"].mean
        checks.append(
            (f"oracle success >= {targets.oracle_success}", success >= targets.oracle_success, f"{success:.3f}")
        )
    if "blind" in table:
        success = table["blind"]["success"].mean
        checks.append((f"blind success <= {targets.blind_success}", success <= targets.blind_success, f"{success:.3f}"))
        if "oracle" in table:
            met, comparison = test("oracle", "blind", "reward")
            checks.append(("blind reward clearly below the oracle's", met, _evidence(comparison)))
    cameras = [name for name in table if is_camera_controller(name)]
    for camera in cameras:
        if "oracle" in table:
            _, comparison = test("oracle", camera, "success")
            checks.append(
                (
                    f"{camera}-perception success at least {targets.camera_gap} below the oracle's",
                    comparison.difference >= targets.camera_gap,
                    _evidence(comparison),
                )
            )
    for camera in cameras:
        if "switching" in table:
            by_success, on_success = test("switching", camera, "success")
            _, on_distance = test("switching", camera, "final_distance")
            checks.append(
                (
                    f"switching beats {camera}-perception by at least {targets.switching_margin} in success "
                    f"(p < {ALPHA}), with a smaller final distance",
                    by_success and on_success.difference >= targets.switching_margin and on_distance.difference < 0,
                    f"success {_evidence(on_success)}; final distance {_evidence(on_distance)}",
                )
            )
            if targets.switching_reward_margin > 0:
                by_reward, on_reward = test("switching", camera, "reward")
                checks.append(
                    (
                        f"switching beats {camera}-perception by at least {targets.switching_reward_margin} m in "
                        f"reward (p < {ALPHA})",
                        by_reward and on_reward.difference >= targets.switching_reward_margin,
                        _evidence(on_reward),
                    )
                )
    return checks


def _evidence(comparison: Comparison) -> str:
    return f"diff {comparison.text('+.4g')}, p = {_p(comparison)}"


def _p(comparison: Comparison) -> str:
    return f"{comparison.p_value:.2g}" if comparison.p_value >= 1e-4 else "< 1e-4"


def _fmt(interval: Interval) -> str:
    digits = 3 if abs(interval.mean) >= 0.01 or interval.mean == 0 else 5
    return interval.text(f".{digits}f")


def _band_names() -> list[str]:
    edges = [0.0, *VISIBILITY_BANDS]
    names = [f"{low:g}-{high:g} m" for low, high in itertools.pairwise(edges)]
    return [*names, f">= {VISIBILITY_BANDS[-1]:g} m"]


def visibility(steps: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per band of end-point-to-cube distance, the fraction of steps in which each camera sees the cube.

    ``steps`` is a step log (``run_episode``), normally the oracle's: its path is the one every
    perception controller would like to follow, so this says where along it each camera helps.
    The observed camera's visibility comes from its segmentation mask, the other's from the
    env's render-free ray test (``infos["cube_visible"]``).
    """
    distance = np.array([step["distance"] for step in steps], dtype=np.float64)
    cameras = [key.removesuffix("_visible") for key in (steps[0] if steps else {}) if key.endswith("_visible")]
    seen = {camera: np.array([step[f"{camera}_visible"] for step in steps], dtype=bool) for camera in cameras}
    anyone = np.logical_or.reduce(list(seen.values())) if seen else np.zeros(len(steps), dtype=bool)
    bands = np.digitize(distance, VISIBILITY_BANDS)
    rows = []
    for index, name in enumerate(_band_names()):
        inside = bands == index
        n = int(inside.sum())

        def share(flags: NDArray[np.bool_], inside: NDArray[np.bool_] = inside, n: int = n) -> float:
            return float(flags[inside].mean()) if n else math.nan

        rows.append(
            {
                "band": name,
                "steps": n,
                **{camera: share(flags) for camera, flags in seen.items()},
                "either": share(anyone),
                "neither": share(~anyone),
            }
        )
    return rows


def visibility_markdown(rows: Sequence[dict[str, Any]], controller: str = "oracle") -> str:
    cameras = [key for key in (rows[0] if rows else {}) if key not in ("band", "steps", "either", "neither")]
    out = [
        f"Where each camera sees the cube, on the {label(controller)}'s path: the fraction of "
        "steps, by the end point's distance to the cube.",
        "",
        "| distance to the cube | steps | "
        + " | ".join(f"{CAMERA_WORDS.get(camera, camera)} sees it" for camera in cameras)
        + (" | either | neither |" if len(cameras) == 2 else " | any | none |"),
        "|---|---|" + "---|" * (len(cameras) + 2),
    ]
    for row in rows:
        cells = [f"{row[key]:.2f}" for key in (*cameras, "either", "neither")]
        out.append(f"| {row['band']} | {row['steps']} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def summary_csv(rows: Sequence[dict[str, Any]]) -> str:
    header = ["controller", "episodes"] + [f"{m}_{part}" for m in METRICS for part in ("mean", "low", "high")]
    lines = []
    for name, metrics in intervals(rows).items():
        first = next(iter(metrics.values()))
        values: list[Any] = [name, first.n]
        for metric in METRICS:
            interval = metrics[metric]
            values += [interval.mean, interval.low, interval.high]
        lines.append(values)
    return csv_text(header, lines)


def fault_lines(config: SawyerSwitchConfig) -> list[str]:
    """Each camera's fault process in a phrase (none when the task has no faults)."""
    if not config.faults.enabled:
        return []
    lines = ["Camera faults (seeded, independent of the actions; the same on every controller's episodes):", ""]
    lines += [f"- {name} camera: {config.faults.of(name).describe()}" for name in config.camera_names]
    return [*lines, ""]


USE_SHARES = ("seen_fraction", "faulty_fraction")
"""The camera-use table's columns after the per-camera shares (episodes.csv's names), in table order."""


def camera_use_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Per controller, the mean share of its observations through each camera but the first (the
    wrist camera by default), that saw the cube, and that came from a faulty camera."""
    fractions = [key for key in (rows[0] if rows else {}) if key.endswith("_fraction") and key not in USE_SHARES]
    columns = (*fractions, *USE_SHARES)
    cameras = [CAMERA_WORDS.get(key.removesuffix("_fraction"), key.removesuffix("_fraction")) for key in fractions]
    through = " camera, the ".join(cameras)
    out = [
        f"Camera use: the mean share of each controller's observations that came through the {through} camera, "
        "that showed the cube (in view and unoccluded, through a working camera), and that came from a faulty camera.",
        "",
        "| controller | " + " | ".join(f"{camera} camera" for camera in cameras) + " | cube shown | faulty camera |",
        "|---|" + "---|" * len(columns),
    ]
    for name, shares in _grouped(rows, columns).items():
        cells = [f"{np.mean(shares[column]):.3f}" for column in columns]
        out.append(f"| {label(name)} | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def summary_markdown(
    rows: Sequence[dict[str, Any]],
    command: str | None = None,
    *,
    config: SawyerSwitchConfig | None = None,
    targets: Targets | None = None,
) -> str:
    """The table, the pairwise Welch tests, the targets and the camera use, as Markdown."""
    table = intervals(rows)
    out = []
    if command:
        out += ["Made by:", "", "```bash", command, "```", ""]
    if config is not None:
        out += fault_lines(config)
    n = next(iter(next(iter(table.values())).values())).n
    out += [f"Mean and 95 % interval over {n} episodes per controller (the same seeded episodes for all).", ""]
    out.append("| controller | " + " | ".join(METRIC_LABELS[m] for m in METRICS) + " |")
    out.append("|---|" + "---|" * len(METRICS))
    for name, metrics in table.items():
        out.append(f"| {label(name)} | " + " | ".join(_fmt(metrics[m]) for m in METRICS) + " |")
    out += ["", "Welch tests, a - b: difference of means [95 % interval], p.", ""]
    out.append("| a - b | " + " | ".join(METRIC_LABELS[m] for m in METRICS) + " |")
    out.append("|---|" + "---|" * len(METRICS))
    for (a, b), tests in comparisons(rows).items():
        cells = [f"{tests[m].text('+.4g')}, p {_p(tests[m])}" for m in METRICS]
        out.append(f"| {a} - {b} | " + " | ".join(cells) + " |")
    checks = target_checks(rows, targets)
    if checks:
        out += ["", "Targets (a task in which switching has room to help):", ""]
        out += [f"- [{'x' if met else ' '}] {statement}: {evidence}" for statement, met, evidence in checks]
    out += ["", camera_use_markdown(rows)]
    return "\n".join(out).rstrip("\n") + "\n"


def plot(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """One panel per metric: each controller's mean with its 95 % interval."""
    table = intervals(rows)
    names = list(table)
    from matplotlib.figure import Figure  # on first use: building the CLI parser needs no matplotlib

    figure = Figure(figsize=(3.2 * len(METRICS), 3.4))  # no pyplot: no backend is chosen
    axes = figure.subplots(1, len(METRICS))
    colors = {"oracle": "0.35", "blind": "0.7", "head": "C0", "hand": "C2", "switching": "C1"}
    for axis, metric in zip(axes, METRICS, strict=True):
        means = [table[name][metric].mean for name in names]
        errors = np.array(
            [
                [table[n][metric].mean - table[n][metric].low, table[n][metric].high - table[n][metric].mean]
                for n in names
            ]
        ).T
        axis.bar(range(len(names)), means, yerr=errors, capsize=3, color=[colors.get(n, "C7") for n in names])
        axis.set_xticks(range(len(names)), names, rotation=35, ha="right")
        axis.set_title(METRIC_LABELS[metric], fontsize=10)
        axis.grid(axis="y", alpha=0.3)
    n = next(iter(table[names[0]].values())).n
    figure.suptitle(
        f"What each camera is worth: reference controllers, {n} episodes each (95 % intervals)", fontsize=11
    )
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    atomic_write_bytes(path, buffer.getvalue())
    return path


@dataclass(frozen=True, kw_only=True)
class DiagnoseTask:
    """What ``marl-switch diagnose`` takes from its ``--env.*`` flags: the task, nothing else.

    Its own config (not ``TrainConfig``) because the controllers run the env in its own format
    (the ternary switcher, rich infos), not in the learner's.
    """

    env: SawyerSwitchConfig = field(default_factory=SawyerSwitchConfig)
    """The task the reference controllers are run in."""


@dataclass(frozen=True, kw_only=True)
class DiagnoseReport:
    """What ``write_report`` wrote, and the table as Markdown (for printing)."""

    written: list[Path]
    table: str


def write_report(
    rows: Sequence[dict[str, Any]],
    out: Path,
    command: str | None = None,
    visibility_rows: Sequence[dict[str, Any]] | None = None,
    *,
    config: SawyerSwitchConfig | None = None,
    targets: Targets | None = None,
) -> DiagnoseReport:
    """Write the episode rows, the table (CSV and Markdown, with the task's faults when
    ``config`` is given and its ``targets``), the visibility table (when given) and the figure
    under ``out``."""
    episodes = out / EPISODES_FILE
    columns = controller_episode_columns(config.camera_names) if config is not None else tuple(rows[0])
    atomic_write_text(episodes, records_csv(columns, rows))
    table_csv, table_md = out / TABLE_CSV, out / TABLE_MD
    atomic_write_text(table_csv, summary_csv(rows))
    table = summary_markdown(rows, command, config=config, targets=targets)
    written = [episodes, table_csv, table_md]
    if visibility_rows is not None:
        table += "\n" + visibility_markdown(visibility_rows)
        columns = visibility_columns(config.camera_names) if config is not None else tuple(visibility_rows[0])
        atomic_write_text(out / VISIBILITY_FILE, records_csv(columns, visibility_rows))
        written.append(out / VISIBILITY_FILE)
    atomic_write_text(table_md, table)
    return DiagnoseReport(written=[*written, plot(rows, out / FIGURE)], table=table)
