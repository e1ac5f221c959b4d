"""Does learning suffer with many envs per learner? The same budget with N = 1 and with the default N.

Runs (or, when they are there, reads) two ``compare`` folders with the same profile, seeds
and variants, one with ``--envs 1`` and one with ``--envs N`` (``--background``: a third,
``--envs N`` with the updates in a background thread), and prints per variant the
evaluation reward of every seed, the means, their difference and a Welch test over seeds
(``experiments.stats``), with issue 21's rule: N is acceptable when no difference is
significant at ``stats.ALPHA`` and the means differ by less than 0.03 m. It also draws the
training reward curves of both (mean over seeds, 25-episode windows) into ``--figure``.

    python -m benchmarks.envs_learning_check results/envs-check [--envs 4] [--profile quick]
        [--variants head,switching] [--background] [--figure docs/images/envs-learning-check.png]
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import numpy as np

from benchmarks.runner import marl_switch_on
from marl_switch.experiments.stats import ALPHA, welch
from marl_switch.results import ResultsDir, read_numeric_rows

MAX_MEAN_DIFFERENCE = 0.03
"""Issue 21: the largest acceptable difference of mean evaluation reward (m)."""
WINDOW = 25
"""Episodes per point of the training curves."""


Arm = tuple[int, bool]
"""(envs, background updates)."""


def folder_of(root: Path, arm: Arm) -> Path:
    envs, background = arm
    return root / (f"envs-{envs}-background" if background else f"envs-{envs}")


def label(arm: Arm) -> str:
    envs, background = arm
    return f"{envs} env{'s' if envs > 1 else ''}" + (", background updates" if background else "")


def run_compare(root: Path, arm: Arm, profile: str, variants: str) -> None:
    folder, background = folder_of(root, arm), "true" if arm[1] else "false"
    command = ["compare", str(folder), "--profile", profile, "--variants", variants, "--envs", str(arm[0])]
    marl_switch_on(None, [*command, "--learner.background-updates", background], check=True)


def evaluation_rewards(folder: Path, variant: str) -> dict[int, float]:
    """Mean evaluation reward of each seed's run of ``variant`` (its held-out episodes)."""
    rewards = {}
    for run_dir in sorted(ResultsDir(folder).runs_folder.glob(f"{variant}-seed*")):
        rows = read_numeric_rows(run_dir / "evaluation.csv")
        rewards[int(run_dir.name.rsplit("seed", 1)[1])] = statistics.fmean(row["return_ext"] for row in rows)
    return rewards


def training_curve(folder: Path, variant: str) -> np.ndarray:
    """Training reward per episode, in episode order, averaged over seeds and windows of WINDOW episodes."""
    curves = []
    for run_dir in sorted(ResultsDir(folder).runs_folder.glob(f"{variant}-seed*")):
        rows = sorted(read_numeric_rows(run_dir / "metrics.csv"), key=lambda row: row["episode"])
        rewards = np.array([row["return_ext"] for row in rows])
        curves.append(rewards[: len(rewards) // WINDOW * WINDOW].reshape(-1, WINDOW).mean(axis=1))
    mean: np.ndarray = np.mean(curves, axis=0)
    return mean


def _seeds(rewards: dict[int, float]) -> str:
    return ", ".join(f"{value:+.3f}" for value in rewards.values())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("root", type=Path, help="folder for the two compare folders (envs-1, envs-N)")
    parser.add_argument("--envs", type=int, default=4, help="the N compared with 1 (default: 4, the default)")
    parser.add_argument("--profile", default="quick", help="compare profile (default: quick: 600 episodes, 3 seeds)")
    parser.add_argument("--variants", default="head,switching", help="comma-separated variants")
    parser.add_argument("--background", action="store_true", help="also N envs with background updates")
    parser.add_argument("--figure", type=Path, help="where to draw the training curves")
    args = parser.parse_args()
    base: Arm = (1, False)
    arms: list[Arm] = [base, (args.envs, False)] + ([(args.envs, True)] if args.background else [])
    for arm in arms:
        run_compare(args.root, arm, args.profile, args.variants)  # resumes or skips finished runs
    print("| variant | arm | evaluation reward per seed (m) | mean | difference from 1 env | Welch p | acceptable |")
    print("|---|---|---|---|---|---|---|")
    for variant in args.variants.split(","):
        one = evaluation_rewards(folder_of(args.root, base), variant)
        print(f"| {variant} | {label(base)} | {_seeds(one)} | {statistics.fmean(one.values()):+.3f} | | | |")
        for arm in arms[1:]:
            many = evaluation_rewards(folder_of(args.root, arm), variant)
            comparison = welch(list(many.values()), list(one.values()))
            difference = statistics.fmean(many.values()) - statistics.fmean(one.values())
            acceptable = comparison.p_value >= ALPHA and abs(difference) < MAX_MEAN_DIFFERENCE
            print(
                f"| {variant} | {label(arm)} | {_seeds(many)} | {statistics.fmean(many.values()):+.3f} | "
                f"{difference:+.3f} | {comparison.p_value:.2f} | {'yes' if acceptable else 'no'} |"
            )
    if args.figure is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        figure, axes = plt.subplots(1, len(args.variants.split(",")), figsize=(10, 3.5), sharey=True)
        for axis, variant in zip(np.atleast_1d(axes), args.variants.split(","), strict=True):
            for arm in arms:
                curve = training_curve(folder_of(args.root, arm), variant)
                axis.plot(WINDOW * (np.arange(len(curve)) + 0.5), curve, label=label(arm))
            axis.set_title(f"{variant}: training reward, mean of seeds, {WINDOW}-episode windows", fontsize=9)
            axis.set_xlabel("episode")
            axis.legend()
        np.atleast_1d(axes)[0].set_ylabel("reward (m)")
        figure.tight_layout()
        args.figure.parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(args.figure, dpi=100)
        print(f"wrote {args.figure}")


if __name__ == "__main__":
    main()
