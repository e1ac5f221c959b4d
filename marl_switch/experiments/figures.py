"""Every figure and table of an experiment, regenerated from its CSV files alone.

The training curves come from each run's metrics, the summary table from its greedy
held-out evaluation, the camera-usage figure from the evaluation's steps, the transfer
figures from the ``finetune`` and ``scratch`` runs (the layout is ``results.ResultsDir``).

Each figure is written with the data it plots (``figures/NAME.csv``), so what a plot
shows can be checked without reading pixels. Figures are matplotlib ``Figure`` objects
written through the Agg canvas, never pyplot, so no backend is chosen at import.
"""

from __future__ import annotations

import io
import math
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from marl_switch.experiments import aggregate
from marl_switch.experiments.decision import Decision, load_protocol
from marl_switch.experiments.diagnose import LABELS as REFERENCE_LABELS
from marl_switch.experiments.diagnose import is_camera_controller
from marl_switch.experiments.diagnose import label as reference_label
from marl_switch.experiments.loading import Run, load_reference, load_runs, reference_means
from marl_switch.experiments.page import decision_section, results_page, transfer_arms
from marl_switch.experiments.protocol import METRICS, default_family
from marl_switch.experiments.stats import Interval, mean_ci
from marl_switch.results import (
    ResultsDir,
    atomic_write_bytes,
    atomic_write_text,
    csv_text,
    read_text_rows,
)
from marl_switch.sim.cameras import CAMERA_NAMES
from marl_switch.train.closed_loop import summarize
from marl_switch.train.plots import moving_average
from marl_switch.train.variants import VARIANT_SPECS, VARIANTS, is_single_camera, variant_color, variant_label

TRANSFER_GROUPS: dict[str, tuple[str, str]] = {
    "finetune": ("fine-tuned from the default domain", "C3"),
    "scratch": ("trained from scratch", "C9"),
}
"""Label and colour of the transfer experiment's groups (variants have theirs in their records)."""
DISPLAY_ORDER: tuple[str, ...] = (*VARIANTS, *TRANSFER_GROUPS)
SINGLE_SENSOR = tuple(name for name, spec in VARIANT_SPECS.items() if spec.image_input and spec.cameras in CAMERA_NAMES)
"""Variants that see one camera only: the state switching variant is tested against each."""
CAMERA_VARIANTS = tuple(name for name, spec in VARIANT_SPECS.items() if spec.image_input)
"""Agents whose networks read images: each is tested against the blind baseline."""


REFERENCE_STEPS = "reference:switching"
"""The switching-perception controller's group name in the camera-use figure."""


def label_of(name: str) -> str:
    """Display name of a variant, transfer group or the switching-perception reference."""
    if name == REFERENCE_STEPS:
        return f"{REFERENCE_LABELS['switching']} (reference)"
    return TRANSFER_GROUPS[name][0] if name in TRANSFER_GROUPS else variant_label(name)


PRIVILEGED_LABEL = "privileged training"
"""Marks every row and curve of runs whose learner regressed the cube's position while it trained
(``LearnerConfig.privileged_auxiliary_weight`` > 0): they compare sensors under that learner and
never stand in for a learner without position labels."""


def trained_with_privileged(runs: Sequence[Run]) -> bool:
    """Whether any of ``runs`` ran privileged training, by its ``config.json`` (the learner that ran)."""
    return any(run.config is not None and run.config.run_learner.privileged_auxiliary_weight > 0 for run in runs)


def group_label(name: str, runs: Sequence[Run]) -> str:
    """``label_of(name)``, marked when the group's runs ran privileged training."""
    label = label_of(name)
    return f"{label} ({PRIVILEGED_LABEL})" if trained_with_privileged(runs) else label


def color_of(name: str) -> str:
    if name == REFERENCE_STEPS:
        return "k"
    return TRANSFER_GROUPS[name][1] if name in TRANSFER_GROUPS else variant_color(name)


def _ordered(groups: dict[str, list[Run]]) -> list[str]:
    order = DISPLAY_ORDER
    return sorted(groups, key=lambda name: order.index(name) if name in order else len(order))


def save_png(figure: Figure, path: Path) -> None:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    atomic_write_bytes(path, buffer.getvalue())


def curve_bands(runs: Sequence[Run], column: str, window: int) -> tuple[np.ndarray, list[Interval]]:
    """Per episode: mean over seeds of each seed's moving average, with a 95 % CI."""
    length = min(len(run.metrics) for run in runs)
    smoothed = [moving_average([row[column] for row in run.metrics[:length]], window) for run in runs]
    episodes = np.arange(length)
    return episodes, [mean_ci([curve[i] for curve in smoothed]) for i in range(length)]


REFERENCE_STYLES: dict[str, Any] = {"oracle": "-", "blind": ":", "head": "--", "hand": "-.", "switching": (0, (1, 3))}
"""Line style of each reference controller's horizontal line (black, so they read as bounds)."""
OTHER_CAMERA_STYLE: Any = (0, (3, 1, 1, 1, 1, 1))
"""A perception controller of a camera beyond head and hand (dash-dot-dot: none of the above)."""


def plot_curves(
    groups: dict[str, list[Run]],
    column: str,
    ylabel: str,
    title: str,
    path: Path,
    *,
    reference: float | None = None,
    controllers: dict[str, float] | None = None,
) -> Path:
    """One line per group with its 95 % band over seeds (the paper's Figs. 4-7 style); ``controllers``:
    each reference controller's mean on the evaluation episodes, a horizontal line."""
    length = min(len(run.metrics) for runs in groups.values() for run in runs)
    window = max(1, length // 20)
    figure = Figure(figsize=(7.5, 4.5))
    axis = figure.subplots()
    rows = []
    for name in _ordered(groups):
        episodes, bands = curve_bands(groups[name], column, window)
        means = np.array([band.mean for band in bands])
        axis.plot(
            episodes,
            means,
            color=color_of(name),
            linewidth=1.8,
            label=f"{group_label(name, groups[name])} ({len(groups[name])} seeds)",
        )
        axis.fill_between(
            episodes,
            [band.low for band in bands],
            [band.high for band in bands],
            alpha=0.2,
            color=color_of(name),
            linewidth=0,
        )
        rows += [(int(e), name, b.mean, b.low, b.high, b.n) for e, b in zip(episodes, bands, strict=True)]
    if reference is not None:
        axis.axhline(reference, color="k", linestyle="--", linewidth=1, label="before transfer (default domain)")
    for name, value in (controllers or {}).items():
        axis.axhline(value, color="k", linestyle=REFERENCE_STYLES.get(name, OTHER_CAMERA_STYLE), linewidth=1,
                     label=f"{reference_label(name)} (reference, greedy)")  # fmt: skip
        rows.append((-1, f"reference:{name}", value, value, value, 0))
    axis.set_xlabel("episode")
    axis.set_ylabel(f"{ylabel} (mean of {window} episodes)")
    axis.set_title(title)
    axis.grid(alpha=0.3)
    axis.legend(fontsize=8)
    figure.tight_layout()
    save_png(figure, path)
    atomic_write_text(path.with_suffix(".csv"), csv_text(("episode", "variant", "mean", "low", "high", "seeds"), rows))
    return path


CAMERA_USERS: tuple[str, ...] = tuple(
    name for name, spec in VARIANT_SPECS.items() if spec.cameras == "switch" and spec.learns
)
"""Agents that choose a camera: the camera-use figure shows each (random-switch as the chance level)."""
VISIBILITY = (("neither", 0, 0), ("head only", 1, 0), ("hand only", 0, 1), ("both", 1, 1))
"""Which cameras see the cube at a step: label, head visible, hand visible."""


VISIBLE_SUFFIX = "_visible"
"""A step row's line-of-sight column for camera NAME is ``NAME_visible`` (1: the camera sees the cube)."""
DISTANCE_BINS = 6
"""The camera-use figures bin steps by tip-to-cube distance into this many quantiles of all their steps."""


def visible_cameras(step: dict[str, str]) -> tuple[str, ...]:
    """The cameras a step row records line of sight for (its ``NAME_visible`` columns), in column order."""
    return tuple(key.removesuffix(VISIBLE_SUFFIX) for key in step if key.endswith(VISIBLE_SUFFIX))


def _distance_bins(step_groups: dict[str, list[dict[str, str]]]) -> tuple[np.ndarray, list[str]]:
    everything = np.array([float(step["distance"]) for steps in step_groups.values() for step in steps])
    edges = np.quantile(everything, np.linspace(0, 1, DISTANCE_BINS + 1))
    return edges, [f"{edges[index]:.2f}-{edges[index + 1]:.2f}" for index in range(len(edges) - 1)]


def _bin_of(edges: np.ndarray, steps: Sequence[dict[str, str]]) -> np.ndarray:
    distances = np.array([float(step["distance"]) for step in steps])
    return np.clip(np.searchsorted(edges, distances, side="right") - 1, 0, len(edges) - 2)


def _save_camera_figure(figure: Figure, path: Path, header: Sequence[str], rows: Sequence[Sequence[object]]) -> Path:
    """Both camera-use figures' share axes (0 to 1), legend and title, then the figure and its CSV."""
    left, right = figure.axes
    for axis in (left, right):
        axis.set_ylim(0, 1)
        axis.grid(alpha=0.3, axis="y")
    right.legend(fontsize=7)
    figure.suptitle("Camera chosen (greedy evaluation episodes)")
    figure.tight_layout()
    save_png(figure, path)
    atomic_write_text(path.with_suffix(".csv"), csv_text(header, rows))
    return path


def plot_camera_usage(step_groups: dict[str, list[dict[str, str]]], path: Path) -> Path | None:
    """How often each camera-choosing variant (and the switching-perception controller) looks through
    the hand camera, against the tip-to-cube distance (sextiles of all their steps) and against
    which cameras see the cube. A task with other cameras than the head and the hand gets
    ``plot_camera_shares`` instead; steps without line-of-sight columns, no figure (None)."""
    step_groups = {name: steps for name, steps in step_groups.items() if steps}
    camera_sets = {visible_cameras(steps[0]) for steps in step_groups.values()}
    if len(camera_sets) != 1 or not (cameras := camera_sets.pop()):
        return None  # no groups, groups that disagree, or no line-of-sight columns
    if cameras != CAMERA_NAMES:
        return plot_camera_shares(step_groups, cameras, path)
    edges, bin_names = _distance_bins(step_groups)
    figure = Figure(figsize=(11, 4.2))
    left, right = figure.subplots(1, 2)
    width = 0.8 / len(step_groups)
    rows = []
    for offset, (name, steps) in enumerate(step_groups.items()):
        hand = np.array([step["camera"] == "hand" for step in steps])
        bins = _bin_of(edges, steps)
        shift = (offset - (len(step_groups) - 1) / 2) * width  # this group's bar beside the others
        shares = []
        for index, bin_name in enumerate(bin_names):
            chosen = bins == index
            shares.append(float(hand[chosen].mean()) if chosen.any() else math.nan)
            rows.append((name, "distance", bin_name, shares[-1], int(chosen.sum())))
        label = f"{label_of(name)} ({len(steps)} steps)"
        left.bar(np.arange(len(bin_names)) + shift, shares, width=width, color=color_of(name), label=label)
        values = []
        for category, head_visible, hand_visible in VISIBILITY:
            chosen = np.array(
                [int(s["head_visible"]) == head_visible and int(s["hand_visible"]) == hand_visible for s in steps]
            )
            values.append(float(hand[chosen].mean()) if chosen.any() else math.nan)
            rows.append((name, "visible to", category, values[-1], int(chosen.sum())))
        right.bar(np.arange(len(VISIBILITY)) + shift, values, width=width, color=color_of(name), label=label)
    left.set_xticks(range(len(bin_names)), bin_names, rotation=30, fontsize=8)
    right.set_xticks(range(len(VISIBILITY)), [category for category, _, _ in VISIBILITY], fontsize=8)
    left.set_xlabel("tip-to-cube distance (m)")
    left.set_ylabel("share of steps on the hand camera")
    right.set_xlabel("cameras that see the cube")
    return _save_camera_figure(figure, path, ("variant", "by", "group", "hand_share", "steps"), rows)


def plot_camera_shares(step_groups: dict[str, list[dict[str, str]]], cameras: Sequence[str], path: Path) -> Path:
    """Camera use with any set of cameras: the share of steps each camera-choosing variant (and
    the switching-perception controller) spends on each camera, and, against the tip-to-cube
    distance (sextiles of all their steps), the share of steps on a camera that sees the cube,
    counted over the steps on which at least one camera does (``NAME_visible``)."""
    edges, bin_names = _distance_bins(step_groups)
    figure = Figure(figsize=(11, 4.2))
    left, right = figure.subplots(1, 2)
    width = 0.8 / len(step_groups)
    rows = []
    for offset, (name, steps) in enumerate(step_groups.items()):
        chosen = np.array([step["camera"] for step in steps])
        seen = np.array([[int(step[camera + VISIBLE_SUFFIX]) for camera in cameras] for step in steps], dtype=bool)
        sees = seen[np.arange(len(steps)), [cameras.index(camera) for camera in chosen]]
        shift = (offset - (len(step_groups) - 1) / 2) * width  # this group's bar beside the others
        label = f"{label_of(name)} ({len(steps)} steps)"
        shares = [float(np.mean(chosen == camera)) for camera in cameras]
        rows += [(name, "camera", camera, share, len(steps)) for camera, share in zip(cameras, shares, strict=True)]
        left.bar(np.arange(len(cameras)) + shift, shares, width=width, color=color_of(name), label=label)
        bins = _bin_of(edges, steps)
        values = []
        for index, bin_name in enumerate(bin_names):
            counted = (bins == index) & seen.any(axis=1)
            values.append(float(sees[counted].mean()) if counted.any() else math.nan)
            rows.append((name, "distance, chosen camera sees the cube", bin_name, values[-1], int(counted.sum())))
        right.bar(np.arange(len(bin_names)) + shift, values, width=width, color=color_of(name), label=label)
    left.set_xticks(range(len(cameras)), list(cameras), fontsize=8)
    right.set_xticks(range(len(bin_names)), bin_names, rotation=30, fontsize=8)
    left.set_xlabel("camera")
    left.set_ylabel("share of steps on the camera")
    right.set_xlabel("tip-to-cube distance (m)")
    right.set_ylabel("share on a camera that sees the cube\n(steps on which one does)")
    return _save_camera_figure(figure, path, ("variant", "by", "group", "share", "steps"), rows)


CLOSED_LOOP_PANELS = (
    ("action_divergence", "joint actions differ between twins"),
    ("follow_gain", "follow gain (1: tip follows the cube)"),
    ("camera_on_cube", "camera that sees the cube chosen"),
)


def plot_closed_loop(groups: dict[str, list[Run]], path: Path) -> Path | None:
    """The closed-loop check per variant: one dot per seed, a bar at the mean (``marl-switch evaluate``)."""
    checked = {
        name: [
            summarize(run.evaluation)
            for run in groups[name]
            if run.evaluation and "twin_action_divergence" in run.evaluation[0]
        ]
        for name in _ordered(groups)
    }
    checked = {name: figures for name, figures in checked.items() if figures}
    if not checked:
        return None
    figure = Figure(figsize=(12, 4))
    axes = figure.subplots(1, len(CLOSED_LOOP_PANELS))
    rows = []
    names = list(checked)
    for axis, (field_name, title) in zip(axes, CLOSED_LOOP_PANELS, strict=True):
        for index, name in enumerate(names):
            values = [float(getattr(figures, field_name)) for figures in checked[name]]
            finite = [v for v in values if not math.isnan(v)]
            if finite:
                axis.bar(index, statistics.fmean(finite), color=color_of(name), alpha=0.6)
                axis.plot([index] * len(finite), finite, "k.", markersize=4)
            rows += [(name, field_name, seed, value) for seed, value in enumerate(values)]
        axis.set_xticks(range(len(names)), [label_of(name) for name in names], rotation=60, ha="right", fontsize=7)
        axis.set_title(title, fontsize=9)
        axis.grid(alpha=0.3, axis="y")
    figure.suptitle("Closed-loop check per variant: each evaluation episode beside a twin with another cube")
    figure.tight_layout()
    save_png(figure, path)
    atomic_write_text(path.with_suffix(".csv"), csv_text(("variant", "figure", "seed_index", "value"), rows))
    return path


def _seed_scores(runs: Sequence[Run], column: str) -> list[float]:
    return [statistics.fmean(row[column] for row in run.evaluation) for run in runs if run.evaluation]


def _fmt(interval: Interval, digits: int) -> str:
    return interval.text(f".{digits}f")


SWITCH_CONTROLS = tuple(name for name in CAMERA_USERS if name != "switching")
"""The switching controls (random camera, switcher on r_ext) the learned switch is tested against."""
REFERENCE_COLUMNS = {"return_ext": "reward", "tracking_error": "tracking_error", "success": "success"}
"""Evaluation column of the learned runs -> the reference controllers' column of the same number."""


def switching_headroom_line(reference: dict[str, list[dict[str, float]]]) -> str | None:
    """The task's switching headroom on these episodes: switching-perception minus the best
    single-camera perception, in reward and success (None without those reference rows: the
    switching controller and, on the default task, both cameras')."""
    cameras = [name for name in reference if is_camera_controller(name)]
    if "switching" not in reference or len(cameras) < 2:
        return None
    cells = []
    for column, label, digits in (("reward", "reward", 3), ("success", "success", 2)):
        means = {name: statistics.fmean(row[column] for row in reference[name]) for name in (*cameras, "switching")}
        best = max(cameras, key=lambda name: means[name])
        cells.append(f"{means['switching'] - means[best]:+.{digits}f} {label} (over {best}-perception)")
    better = "better" if len(cameras) == 2 else "best"
    return (
        f"Switching headroom of this task (switching-perception minus the {better} single-camera perception): "
        + ", ".join(cells)
        + "."
    )


def comparison_pairs(groups: Iterable[str] = ()) -> list[tuple[str, str]]:
    """Every Welch test of the summary: switching against each single camera and each switching
    control, every camera-using variant against the blind baseline. The single cameras are the
    table's and those of ``groups`` named after a camera of their task (``front``)."""
    cameras = [name for name in groups if name not in DISPLAY_ORDER and is_single_camera(name)]
    return (
        [("switching", other) for other in (*SINGLE_SENSOR, *cameras)]
        + [("switching", other) for other in SWITCH_CONTROLS]
        + [(variant, "blind") for variant in (*CAMERA_VARIANTS, *cameras)]
    )


def summary(
    groups: dict[str, list[Run]], reference: dict[str, list[dict[str, float]]] | None = None
) -> tuple[str, str]:
    """The summary table as Markdown and CSV: greedy held-out scores, 95 % CIs over seeds, and the
    reference controllers on the same episodes (intervals over episodes); the rows and their CSV
    twins are built side by side. The tests are the decision's (``decision.py``, ``page.py``)."""
    metrics = (("return_ext", "reward (m)", 3), ("tracking_error", "tracking error", 4), ("success", "success rate", 2))
    lines = [
        "| variant | seeds | episodes | " + " | ".join(label for _, label, _ in metrics) + " |",
        "|---|---|---|" + "---|" * len(metrics),
    ]
    rows: list[tuple[str, str, float, float, float, float]] = []
    for name in _ordered(groups):
        runs = [run for run in groups[name] if run.evaluation]
        if not runs:
            continue
        cells = []
        for column, _, digits in metrics:
            interval = mean_ci(_seed_scores(runs, column))
            cells.append(_fmt(interval, digits))
            rows.append((name, column, interval.mean, interval.low, interval.high, interval.n))
        episodes = sum(len(run.evaluation) for run in runs)
        lines.append(f"| {group_label(name, runs)} | {len(runs)} | {episodes} | " + " | ".join(cells) + " |")
    for name, episode_rows in (reference or {}).items():
        cells = []
        for column, _, digits in metrics:
            interval = mean_ci([row[REFERENCE_COLUMNS[column]] for row in episode_rows])
            cells.append(_fmt(interval, digits))
            rows.append((f"reference:{name}", column, interval.mean, interval.low, interval.high, interval.n))
        lines.append(f"| reference: {reference_label(name)} | - | {len(episode_rows)} | " + " | ".join(cells) + " |")
    if reference:
        lines.append(
            "\nReference rows: the controllers of `marl-switch diagnose` on the same evaluation episodes "
            "(intervals over episodes, not seeds: a controller has no seeds)."
        )
        headroom = switching_headroom_line(reference)
        if headroom:
            lines.append(f"\n{headroom}")
    text = "\n".join(lines)
    closed_loop = closed_loop_table(groups)
    if closed_loop:
        text += "\n\n" + closed_loop
    return text + "\n", csv_text(("group", "metric", "value", "low", "high", "n_or_p"), rows)


def closed_loop_table(groups: dict[str, list[Run]]) -> str:
    """Per variant, the closed-loop check of each seed's evaluation (see marl_switch.train.closed_loop);
    empty when the evaluation files predate the check."""
    lines = []
    for name in _ordered(groups):
        runs = [run for run in groups[name] if run.evaluation and "twin_action_divergence" in run.evaluation[0]]
        if not runs:
            continue
        figures = [summarize(run.evaluation) for run in runs]
        verdicts = ", ".join(f"{figure.verdict}" for figure in figures)
        divergence = statistics.fmean(figure.action_divergence for figure in figures)
        gain = statistics.fmean(figure.follow_gain for figure in figures)
        lines.append(f"| {group_label(name, runs)} | {len(runs)} | {divergence:.1%} | {gain:.2f} | {verdicts} |")
    if not lines:
        return ""
    header = (
        "Closed-loop check (each evaluation episode beside a twin with the same start and another cube): "
        "share of paired steps with different joint actions, follow gain of the final flange on the final "
        "cube (1: follows it, 0: ignores it), each seed's verdict.\n\n"
        "| variant | seeds | joint actions differ | follow gain | verdict per seed |\n|---|---|---|---|---|\n"
    )
    return header + "\n".join(lines)


@dataclass(frozen=True, kw_only=True)
class Report:
    """What regenerating an experiment's figures and tables wrote, and its summaries as text."""

    written: list[Path]
    summary: str | None = None
    """The comparison's summary table (Markdown), None without comparison runs."""
    transfer_summary: str | None = None
    """The transfer experiment's table (Markdown), None without transfer runs."""
    timing: str | None = None
    """Measured time per episode and profile estimates (Markdown), when ``compare`` measured it."""

    def text(self) -> str:
        """The summaries there are, for printing."""
        return "\n".join(part for part in (self.timing, self.summary, self.transfer_summary) if part)


def plot_all(results: Path) -> Report:
    """Regenerate every figure and table under ``results`` from its CSVs."""
    folder = ResultsDir(results)
    written: list[Path] = []
    groups = load_runs(folder)
    reference = load_reference(folder)
    markdown = None
    transferred = transfer_decision(folder, groups) if folder.transfer.path.is_dir() else None
    if groups:
        written.append(
            plot_curves(
                groups,
                "return_ext",
                "cumulative extrinsic reward (m)",
                "Averaged cumulative reward (cf. the paper's Fig. 5)",
                folder.figure("reward"),
                controllers=reference_means(reference, "reward"),
            )
        )
        written.append(
            plot_curves(
                groups,
                "tracking_error",
                "tracking error (eq. 15)",
                "Averaged tracking error (cf. Fig. 7)",
                folder.figure("tracking_error"),
                controllers=reference_means(reference, "tracking_error"),
            )
        )
        step_groups = {name: [step for run in groups.get(name, []) for step in run.steps] for name in CAMERA_USERS}
        if folder.reference.steps.is_file():
            step_groups[REFERENCE_STEPS] = read_text_rows(folder.reference.steps)
        for path in (
            plot_camera_usage(step_groups, folder.figure("camera_usage")),
            plot_closed_loop(groups, folder.figure("closed_loop")),
        ):
            if path is not None:
                written.append(path)
        markdown, table = summary(groups, reference)
        decision = folder_decision(folder, groups, reference)
        profile = plot_performance_profiles([("", decision)], folder.figure("performance_profile"))
        if profile is not None:
            written.append(profile)
            markdown += "\n![performance profile](figures/performance_profile.png)\n"
        page, verdict_table = results_page(folder, groups, reference, decision, transferred)
        markdown += "\n" + page
        atomic_write_text(folder.summary, markdown)
        atomic_write_text(folder.summary_table, table)
        atomic_write_text(folder.verdicts, verdict_table)
        written += [folder.summary, folder.summary_table, folder.verdicts]
    transfer = plot_transfer(results, transferred) if folder.transfer.path.is_dir() else Report(written=[])
    return Report(written=written + transfer.written, summary=markdown, transfer_summary=transfer.transfer_summary)


def folder_decision(
    folder: ResultsDir, groups: dict[str, list[Run]], reference: dict[str, list[dict[str, float]]]
) -> Decision:
    """The folder's decision: its variants under its protocol, or under the default rule with every
    comparison this page makes as the family when it declares none."""
    page_family = default_family(groups, comparison_pairs(groups), transfer=False)
    rule = load_protocol(folder, page_family)
    return Decision(protocol=rule, arms=groups, reference=reference, extra=page_family)


def transfer_decision(folder: ResultsDir, groups: dict[str, list[Run]]) -> Decision | None:
    """The transfer's decision (its own family, ``transfer/protocol.json``), None without a transfer."""
    arms = transfer_arms(folder, groups, load_runs)
    if not arms:
        return None
    family = default_family((), (), transfer=True)
    return Decision(protocol=load_protocol(folder.transfer, family), arms=arms, reference={}, extra=family)


def plot_performance_profiles(panels: Sequence[tuple[str, Decision]], path: Path) -> Path | None:
    """rliable's performance profiles, one panel per task: per arm, the share of its seeds whose
    primary metric exceeds each threshold, with the stratified-bootstrap 95 % band; the figure's data
    beside it (None when no arm has two evaluated seeds)."""
    panels = [(title, decision) for title, decision in panels if decision.profile_scores()]
    if not panels:
        return None
    figure = Figure(figsize=(6.0 * len(panels), 4.2))
    axes = figure.subplots(1, len(panels), squeeze=False)[0]
    rows = []
    for axis, (title, decision) in zip(axes, panels, strict=True):
        scores = decision.profile_scores()
        taus = aggregate.thresholds(scores)
        rule = decision.protocol
        profiles, bands = aggregate.performance_profiles(
            scores, taus, reps=rule.bootstrap_reps, seed=rule.bootstrap_seed
        )
        for arm, profile in profiles.items():
            runs = decision.arms[arm]
            axis.plot(taus, profile, color=color_of(arm), linewidth=1.8,
                      label=f"{group_label(arm, runs)} ({len(scores[arm])} seeds)")  # fmt: skip
            axis.fill_between(taus, bands[arm][0], bands[arm][1], color=color_of(arm), alpha=0.15, linewidth=0)
            rows += [(title, arm, float(t), float(v), float(lo), float(hi))
                     for t, v, lo, hi in zip(taus, profile, bands[arm][0], bands[arm][1], strict=True)]  # fmt: skip
        metric = METRICS[rule.primary]
        axis.set_xlabel(f"{metric.label} ({metric.unit}), threshold tau" if metric.unit else f"{metric.label}, tau")
        axis.set_ylabel("share of seeds scoring above tau")
        axis.set_ylim(-0.02, 1.02)
        axis.set_title(f"performance profile{': ' + title if title else ''} (rliable)")
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7, loc="lower left")
    figure.tight_layout()
    save_png(figure, path)
    atomic_write_text(path.with_suffix(".csv"), csv_text(("task", "arm", "tau", "share", "low", "high"), rows))
    return path


def plot_transfer(results: Path, decision: Decision | None) -> Report:
    """Fine-tuning vs training from scratch in the shifted domain (cf. the paper's Figs. 4 and 6),
    with the transfer's ``decision`` (``transfer_decision``) where it has one."""
    transfer = ResultsDir(results).transfer
    groups = {name: load_runs(transfer.group(name)).get("switching", []) for name in transfer.GROUPS}
    groups = {name: runs for name, runs in groups.items() if runs}
    if not groups:
        return Report(written=[])
    # the source runs: trained here, or the comparison's switching runs beside this folder
    sources = load_runs(transfer.source).get("switching", []) or load_runs(ResultsDir(results)).get("switching", [])
    reference = None
    if sources and all(run.evaluation for run in sources):
        reference = statistics.fmean(_seed_scores(sources, "return_ext"))
    written = [
        plot_curves(
            groups,
            "return_ext",
            "cumulative extrinsic reward (m)",
            "Shifted domain: reward (cf. the paper's Fig. 4)",
            transfer.figure("transfer_reward"),
            reference=reference,
        ),
        plot_curves(
            groups,
            "tracking_error",
            "tracking error (eq. 15)",
            "Shifted domain: tracking error (cf. Fig. 6)",
            transfer.figure("transfer_tracking_error"),
        ),
    ]
    text = transfer_summary(groups, sources)
    if decision is not None:
        decided, table = decision_section(decision)
        text += "\n## Decision\n\n" + "\n".join(decided)
        atomic_write_text(transfer.verdicts, table)
        written.append(transfer.verdicts)
    atomic_write_text(transfer.summary, text)
    return Report(written=[*written, transfer.summary], transfer_summary=text)


def transfer_summary(groups: dict[str, list[Run]], sources: Sequence[Run]) -> str:
    """Initial drop and recovery of fine-tuning against training from scratch."""
    lines = [
        "| runs | seeds | first 10 episodes: reward (m) | last 10 episodes: reward (m) "
        "| greedy evaluation: reward (m) | tracking error |",
        "|---|---|---|---|---|---|",
    ]
    if sources:
        lines.append(
            f"| source, default domain | {len(sources)} | - | "
            f"{_fmt(mean_ci([statistics.fmean(r['return_ext'] for r in run.metrics[-10:]) for run in sources]), 3)} | "
            f"{_fmt(mean_ci(_seed_scores(sources, 'return_ext')), 3)} | "
            f"{_fmt(mean_ci(_seed_scores(sources, 'tracking_error')), 4)} |"
        )
    for name in ("finetune", "scratch"):
        runs = groups.get(name, [])
        if not runs:
            continue
        first = mean_ci([statistics.fmean(r["return_ext"] for r in run.metrics[:10]) for run in runs])
        last = mean_ci([statistics.fmean(r["return_ext"] for r in run.metrics[-10:]) for run in runs])
        evaluated = [run for run in runs if run.evaluation]
        evaluation = _fmt(mean_ci(_seed_scores(evaluated, "return_ext")), 3) if evaluated else "-"
        tracking = _fmt(mean_ci(_seed_scores(evaluated, "tracking_error")), 4) if evaluated else "-"
        label = group_label(name, runs)
        lines.append(f"| {label} | {len(runs)} | {_fmt(first, 3)} | {_fmt(last, 3)} | {evaluation} | {tracking} |")
    return "\n".join(lines) + "\n"
