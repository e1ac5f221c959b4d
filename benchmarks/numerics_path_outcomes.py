"""Do committed results hold on another numerics path? Runs of a results folder beside the same
seeds of committed folders, each judged on the same held-out episodes (docs/learning.md section 11).

For each run of ``FOLDER`` (made on this machine's kernels, with ``--learner.policy-average``), its
``evaluation.csv`` (the averaged policy, as ``compare`` evaluated it) and, where present, its
``evaluation-online-weights.csv`` (the final online weights, ``marl-switch evaluate RUN --episodes
100 --online-weights --csv ...``), beside the run of the same variant and seed in each committed
folder (made elsewhere, without the average: its evaluation is of the online weights):

    python -m benchmarks.numerics_path_outcomes results/learning/privileged-avx512 \\
        --committed results/learning/privileged-switching results/learning/privileged-head

prints one markdown row per run and evaluation: held-out reward, success, follow gain and verdict,
and of each run's training curve the episode at which its 50-episode mean first passes ``--halfway``
(default 0.426 m: halfway from the blind fixed reach, 0.348 m, to head-perception, 0.505 m, on
these held-out episodes) and the mean of its last 100 training episodes.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from marl_switch.results import read_numeric_rows
from marl_switch.train.closed_loop import summarize

ONLINE = "evaluation-online-weights.csv"


def figures(evaluation: Path) -> str:
    """Reward, success, follow gain and verdict of one evaluation file, as markdown cells."""
    rows = read_numeric_rows(evaluation)
    closed = summarize(rows)
    reward = statistics.fmean(row["return_ext"] for row in rows)
    success = statistics.fmean(row["success"] for row in rows)
    return f"{reward:.3f} | {success:.2f} | {closed.follow_gain:.2f} | {closed.verdict}"


def training(run: Path, halfway: float, window: int = 50, last: int = 100) -> str:
    """The first episode whose trailing ``window``-episode mean reward reaches ``halfway`` (or
    "not reached") and the mean of the last ``last`` training episodes, as markdown cells."""
    rewards = [row["return_ext"] for row in sorted(read_numeric_rows(run / "metrics.csv"), key=lambda r: r["episode"])]
    passed = next(
        (
            end - 1
            for end in range(window, len(rewards) + 1)
            if statistics.fmean(rewards[end - window : end]) >= halfway
        ),
        None,
    )
    return f"{'not reached' if passed is None else passed} | {statistics.fmean(rewards[-last:]):.3f}"


def report(folder: Path, committed: list[Path], halfway: float) -> str:
    lines = [
        "| run | made on | policy evaluated | reward (m) | success | follow gain | verdict | training passes "
        "halfway at episode | last 100 training episodes (m) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for run in sorted((folder / "runs").glob("*-seed*")):
        if not (run / "evaluation.csv").exists():
            continue
        curve = training(run, halfway)
        lines.append(f"| {run.name} | {folder} | averaged (W 0.01) | {figures(run / 'evaluation.csv')} | {curve} |")
        if (run / ONLINE).exists():
            lines.append(f"| {run.name} | {folder} | final online weights | {figures(run / ONLINE)} | {curve} |")
        for other in committed:
            twin = other / "runs" / run.name
            if (twin / "evaluation.csv").exists():
                lines.append(
                    f"| {run.name} | {other} | final online weights | {figures(twin / 'evaluation.csv')} | "
                    f"{training(twin, halfway)} |"
                )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--committed", type=Path, nargs="*", default=[])
    parser.add_argument("--halfway", type=float, default=0.426)
    args = parser.parse_args()
    print(report(args.folder, args.committed, args.halfway))


if __name__ == "__main__":
    main()
