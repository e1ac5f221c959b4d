"""Why does no learned policy close the loop? One factor at a time at a fixed env-step budget.

Issue 22, section 1. Each cell is one ``compare`` folder (``ROOT/CELL``) with the same profile,
seeds and variants and one change of learner flags from the paper's; the privileged ``state``
variant (the true cube position beside the joint angles, no image) is the upper bound of the RL
machinery: if it does not close the loop, vision is not the first problem. Finished runs are
skipped, so rerunning the command resumes or extends the batch (more seeds, more cells).

It prints, per cell and variant, the mean over seeds of the held-out evaluation (reward,
success), the closed-loop check (follow gain, each seed's verdict), the gradient updates per
run and the replay ratio (updates x D / env steps), the wall time per run, and the blind
fixed reach and head-perception reference rows; ``--markdown`` also writes that table, and
``--figure`` draws the training reward and success of every cell against env steps and against
wall time.

    python -m benchmarks.learning_causes results/learning/causes [--cells paper,ratio-8]
        [--variants state,head] [--seeds 0 1] [--profile quick] [--markdown F] [--figure F]
"""

from __future__ import annotations

import argparse
import json
import statistics
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks.runner import marl_switch_on
from marl_switch.results import ResultsDir, read_numeric_rows, read_text_rows
from marl_switch.train.closed_loop import summarize

LINEAR_EPSILON = [
    "--learner.epsilon-schedule", "budget", "--learner.epsilon-start", "1.0",
    "--learner.epsilon-min", "0.05", "--learner.epsilon-decay-fraction", "0.5",
]  # fmt: skip
"""Issue 22's schedule: linear from 1.0 over half the run's episodes (about half its env steps) to 0.05."""

CELLS: dict[str, list[str]] = {
    "paper": [],
    "ratio-4": ["--learner.updates-per-trigger", "4"],
    "ratio-8": ["--learner.updates-per-trigger", "8"],
    "buffer-20k": ["--learner.buffer-capacity", "20000"],
    "linear-eps": LINEAR_EPSILON,
    "combined": ["--learner.updates-per-trigger", "8", "--learner.buffer-capacity", "20000", *LINEAR_EPSILON],
    "ratio-8-shift": ["--learner.updates-per-trigger", "8", "--learner.augment-shift", "4"],
}
"""Cell -> the learner flags it changes from the paper's (``paper``: none)."""

WINDOW = 25
"""Episodes per point of the training curves."""

REFERENCES = ("blind", "head")
"""Reference rows printed beside the cells: the blind fixed reach and head-perception."""


@dataclass(frozen=True)
class CellResult:
    seeds: list[int]
    reward: list[float]
    success: list[float]
    follow_gain: list[float]
    verdicts: list[str]
    updates: list[int]
    replay_ratio: list[float]
    minutes: list[float]


def run_cell(root: Path, cell: str, profile: str, variants: str, seeds: list[str]) -> None:
    command = ["compare", str(root / cell), "--profile", profile, "--variants", variants, "--seeds", *seeds]
    marl_switch_on(None, [*command, *CELLS[cell]], check=True)


def cell_result(folder: Path, variant: str) -> CellResult | None:
    runs = sorted(ResultsDir(folder).runs_folder.glob(f"{variant}-seed*"))
    runs = [run for run in runs if (run / "evaluation.csv").exists()]
    if not runs:
        return None
    result = CellResult([], [], [], [], [], [], [], [])
    for run in runs:
        evaluation = read_numeric_rows(run / "evaluation.csv")
        metrics = read_numeric_rows(run / "metrics.csv")
        config = json.loads((run / "config.json").read_text())
        figures = summarize(evaluation)
        steps = sum(row["steps"] for row in metrics)
        updates = int(sum(row["updates"] for row in metrics))
        result.seeds.append(int(run.name.rsplit("seed", 1)[1]))
        result.reward.append(statistics.fmean(row["return_ext"] for row in evaluation))
        result.success.append(statistics.fmean(row["success"] for row in evaluation))
        result.follow_gain.append(figures.follow_gain)
        result.verdicts.append(figures.verdict)
        result.updates.append(updates)
        result.replay_ratio.append(updates * config["run"]["learner"]["batch_size"] / steps)
        result.minutes.append(json.loads((run / "timing.json").read_text())["seconds"] / 60)
    return result


def reference_rows(folder: Path) -> dict[str, tuple[float, float]]:
    """Controller -> (mean reward, success) on the folder's evaluation episodes."""
    path = folder / "reference" / "episodes.csv"
    if not path.exists():
        return {}
    rows = read_text_rows(path)
    table = {}
    for name in REFERENCES:
        mine = [row for row in rows if row["controller"] == name]
        if mine:
            table[name] = (
                statistics.fmean(float(row["reward"]) for row in mine),
                statistics.fmean(float(row["success"]) for row in mine),
            )
    return table


def table(root: Path, cells: list[str], variants: list[str]) -> str:
    lines = [
        "| cell | variant | seeds | reward (m) | success | follow gain | verdict per seed "
        "| updates per run | replay ratio | minutes per run |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    references: dict[str, tuple[float, float]] = {}
    for cell in cells:
        references = references or reference_rows(root / cell)
        for variant in variants:
            result = cell_result(root / cell, variant)
            if result is None:
                continue
            lines.append(
                f"| {cell} | {variant} | {len(result.seeds)} | {statistics.fmean(result.reward):.3f} "
                f"({', '.join(f'{v:.3f}' for v in result.reward)}) | {statistics.fmean(result.success):.2f} | "
                f"{statistics.fmean(result.follow_gain):.2f} | {', '.join(result.verdicts)} | "
                f"{statistics.fmean(result.updates):.0f} | {statistics.fmean(result.replay_ratio):.2f} | "
                f"{statistics.fmean(result.minutes):.1f} |"
            )
    labels = {"blind": "blind fixed reach", "head": "head-perception"}
    for name, (reward, success) in references.items():
        lines.append(f"| reference | {labels[name]} | - | {reward:.3f} | {success:.2f} | | | | | |")
    return "\n".join(lines)


CURVES = (("return_ext", "reward (m)"), ("success", "success rate"))
"""Training metrics drawn per variant, one row of panels each."""


def training_curves(folder: Path, variant: str, column: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(env steps, wall minutes, ``column``) per WINDOW episodes, averaged over seeds. Wall time
    is spread evenly over a run's env steps at its measured rate: timing.json holds the seconds of
    the episodes trained in its last call (all of them, or the extension of a run that grew)."""
    curves = []
    for run in sorted(ResultsDir(folder).runs_folder.glob(f"{variant}-seed*")):
        if not (run / "timing.json").exists():
            continue
        rows = sorted(read_numeric_rows(run / "metrics.csv"), key=lambda row: row["episode"])
        usable = len(rows) // WINDOW * WINDOW
        steps = np.cumsum([row["steps"] for row in rows])[WINDOW - 1 : usable : WINDOW]
        timing = json.loads((run / "timing.json").read_text())
        minutes = timing["seconds"] / timing["episodes"] * len(rows) / 60 * steps / steps[-1]
        values = np.array([row[column] for row in rows[:usable]]).reshape(-1, WINDOW).mean(axis=1)
        curves.append((steps, minutes, values))
    if not curves:
        return None
    length = min(len(c[0]) for c in curves)
    stacked = [np.mean([c[i][:length] for c in curves], axis=0) for i in range(3)]
    return stacked[0], stacked[1], stacked[2]


def draw(root: Path, cells: list[str], variants: list[str], path: Path) -> None:
    """Training reward and success of every cell against env steps (left) and wall time (right);
    the follow gain needs the twins of the evaluation, so it is in the table only."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [(variant, column, label) for variant in variants for column, label in CURVES]
    figure, axes = plt.subplots(len(panels), 2, figsize=(11, 3.0 * len(panels)), squeeze=False)
    for row, (variant, column, label) in enumerate(panels):
        for cell in cells:
            curves = training_curves(root / cell, variant, column)
            if curves is None:
                continue
            steps, minutes, values = curves
            color = f"C{list(CELLS).index(cell)}"  # one colour per cell in every panel
            axes[row, 0].plot(steps, values, label=cell, color=color)
            axes[row, 1].plot(minutes, values, label=cell, color=color)
        for side, xlabel in enumerate(("env steps", "wall minutes per run (2 runs on 2 cores)")):
            axes[row, side].set_title(
                f"{variant}: training {label}, mean of seeds, {WINDOW}-episode windows", fontsize=9
            )
            axes[row, side].set_xlabel(xlabel)
            axes[row, side].set_ylabel(label)
        axes[row, 0].legend(fontsize=7)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=90)
    print(f"wrote {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("root", type=Path, help="folder of the cells' compare folders")
    parser.add_argument("--cells", default=",".join(CELLS), help=f"comma-separated subset of {','.join(CELLS)}")
    parser.add_argument("--variants", default="state,head", help="comma-separated variants (default: state,head)")
    parser.add_argument("--seeds", nargs="+", default=["0", "1"], help="seeds of every cell (default: 0 1)")
    parser.add_argument("--profile", default="quick", help="compare profile (default: quick: 600 episodes)")
    parser.add_argument("--report-only", action="store_true", help="read the folders, run nothing")
    parser.add_argument("--markdown", type=Path, help="also write the table here")
    parser.add_argument("--figure", type=Path, help="draw the training curves here")
    args = parser.parse_args()
    cells = args.cells.split(",")
    unknown = [cell for cell in cells if cell not in CELLS]
    if unknown:
        parser.error(f"unknown cells {unknown}; known: {list(CELLS)}")
    if not args.report_only:
        for cell in cells:
            run_cell(args.root, cell, args.profile, args.variants, args.seeds)
    text = table(args.root, cells, args.variants.split(","))
    print(text)
    if args.markdown is not None:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(text + "\n")
    if args.figure is not None:
        draw(args.root, cells, args.variants.split(","), args.figure)


if __name__ == "__main__":
    main()
