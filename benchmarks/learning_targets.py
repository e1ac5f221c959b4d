"""Issue 22's targets, checked on one compare folder: does the learner close the loop, and how well?

For the privileged ``state`` variant: the closed-loop verdict on every seed, follow gain >= 0.5
and success >= 0.8. For the camera variants (``head`` and ``switching``, whose targets these are,
and ``hand`` and the switching controls beside them): the closed-loop verdict on every seed,
follow gain >= 0.5, evaluation reward above the blind fixed reach reference with p < 0.01, and
reward and success at least halfway from the blind fixed reach to the head-perception
reference. Scores are per seed (a seed's mean over the held-out evaluation episodes); the
reward test is Welch's over the seeds' scores against the reference controller's per-episode
rewards on the same episodes (the reference has no seeds), and, beside it, a one-sample
t-test of the seeds' scores against the reference's mean (treating it as known): the stricter
of the two decides. The follow gain is the mean over seeds of each seed's gain.

    python -m benchmarks.learning_targets results/learning/targets [MORE FOLDERS ...] [--markdown F] [--figure F]

Several folders (issue 31's cells, each a compare folder of its own) give one table, each row
named by its folder and marked "privileged training" where the run's learner had the auxiliary
cube-position loss (``learner.privileged_auxiliary_weight`` > 0 in its config.json), and a
camera-use table for the variants that choose a camera: how often the camera looked through sees
the cube, against how often the head camera alone would have on the same steps.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from scipy import stats as scipy_stats

from benchmarks.learning_causes import WINDOW, training_curves
from marl_switch.experiments.stats import welch
from marl_switch.results import ResultsDir, read_numeric_rows, read_text_rows
from marl_switch.train.closed_loop import CLOSED_LOOP, summarize

ALPHA = 0.01
MIN_FOLLOW_GAIN = 0.5
MIN_STATE_SUCCESS = 0.8
CAMERA_VARIANTS = ("head", "hand", "switching", "rule-switch", "shared-switch")
CAMERA_CHOOSERS = ("switching", "rule-switch", "shared-switch")


def runs_of(folder: Path, variant: str) -> list[Path]:
    """The finished runs (with an evaluation) of ``variant`` in ``folder``."""
    return [
        run
        for run in sorted(ResultsDir(folder).runs_folder.glob(f"{variant}-seed*"))
        if (run / "evaluation.csv").exists()
    ]


def privileged(run: Path) -> bool:
    """Whether the run trained with the privileged auxiliary loss (its config.json's learner)."""
    learner = json.loads((run / "config.json").read_text()).get("learner", {})
    return float(learner.get("privileged_auxiliary_weight", 0.0)) > 0


def seeds_of(folder: Path, variant: str) -> list[tuple[float, float, float, str]]:
    """(reward, success, follow gain, verdict) of each finished seed of ``variant``."""
    found = []
    for run in runs_of(folder, variant):
        rows = read_numeric_rows(run / "evaluation.csv")
        figures = summarize(rows)
        found.append(
            (
                statistics.fmean(row["return_ext"] for row in rows),
                statistics.fmean(row["success"] for row in rows),
                figures.follow_gain,
                figures.verdict,
            )
        )
    return found


def reference(folder: Path, name: str) -> tuple[list[float], float]:
    rows = [row for row in read_text_rows(folder / "reference" / "episodes.csv") if row["controller"] == name]
    return [float(row["reward"]) for row in rows], statistics.fmean(float(row["success"]) for row in rows)


def mark(ok: bool) -> str:
    return "met" if ok else "**not met**"


def camera_use(folder: Path, variant: str) -> tuple[float, float, float] | None:
    """(hand fraction, share of steps whose observed camera sees the cube, share of the same steps
    in which the head camera does) over every evaluation step of the variant's runs."""
    steps = [row for run in runs_of(folder, variant) for row in read_text_rows(run / "evaluation_steps.csv")]
    if not steps:
        return None
    hand = statistics.fmean(row["camera"] == "hand" for row in steps)
    chosen = statistics.fmean(row[f"{row['camera']}_visible"] == "1" for row in steps)
    head = statistics.fmean(row["head_visible"] == "1" for row in steps)
    return hand, chosen, head


def report(folders: list[Path]) -> str:
    """The targets table over ``folders``, every row against the first one's reference rows (a folder
    evaluated on other episodes is refused), then camera use."""
    lines = reference_line(folders[0])
    lines += [
        "| cell | variant | seeds | reward per seed (m) | success | follow gain | verdict per seed "
        "| reward > blind: Welch p / one-sample p | targets |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    use = ["", "| cell | variant | looks through the hand camera | chosen camera sees the cube | head camera would |"]
    use.append("|---|---|---|---|---|")
    for folder in folders:
        lines += target_rows(folder, folders[0])
        for variant in CAMERA_CHOOSERS:
            figures = camera_use(folder, variant)
            if figures is not None:
                use.append(f"| {cell(folder, variant)} | {variant} | " + " | ".join(f"{v:.2f}" for v in figures) + " |")
    return "\n".join(lines + (use if len(use) > 2 else []))


def cell(folder: Path, variant: str) -> str:
    """The row's name: its folder, marked where its runs had privileged training."""
    runs = runs_of(folder, variant)
    return folder.name + (" (privileged training)" if runs and any(privileged(run) for run in runs) else "")


def reference_line(folder: Path) -> list[str]:
    blind_rewards, blind_success = reference(folder, "blind")
    head_rewards, head_success = reference(folder, "head")
    blind, head = statistics.fmean(blind_rewards), statistics.fmean(head_rewards)
    return [
        f"Reference rows on the same {len(blind_rewards)} episodes: blind fixed reach {blind:.3f} m "
        f"(success {blind_success:.2f}), head-perception {head:.3f} m (success {head_success:.2f}); halfway: "
        f"{(blind + head) / 2:.3f} m and success {(blind_success + head_success) / 2:.2f}.",
        "",
    ]


def same_episodes(folder: Path, reference_folder: Path) -> None:
    """Refuse a folder whose runs were evaluated on other episodes than ``reference_folder``'s reference rows."""
    wanted = [int(row["seed"]) for row in read_text_rows(reference_folder / "reference" / "episodes.csv")]
    wanted = list(dict.fromkeys(wanted))
    for run in (run for variant in ("state", *CAMERA_VARIANTS) for run in runs_of(folder, variant)):
        evaluated = [int(float(row["env_seed"])) for row in read_text_rows(run / "evaluation.csv")]
        if evaluated != wanted:
            raise SystemExit(f"{run} was evaluated on other episodes than {reference_folder}'s reference rows")


def target_rows(folder: Path, reference_folder: Path) -> list[str]:
    """One row per variant of ``folder``, against the reference rows of ``reference_folder`` (the same episodes)."""
    same_episodes(folder, reference_folder)
    blind_rewards, blind_success = reference(reference_folder, "blind")
    head_rewards, head_success = reference(reference_folder, "head")
    blind, head = statistics.fmean(blind_rewards), statistics.fmean(head_rewards)
    half_reward, half_success = (blind + head) / 2, (blind_success + head_success) / 2
    lines = []
    for variant in ("state", *CAMERA_VARIANTS):
        seeds = seeds_of(folder, variant)
        if not seeds:
            continue
        rewards = [s[0] for s in seeds]
        success = statistics.fmean(s[1] for s in seeds)
        gain = statistics.fmean(s[2] for s in seeds)
        verdicts = [s[3] for s in seeds]
        closed = all(v == CLOSED_LOOP for v in verdicts)
        checks = [f"closed-loop on {sum(v == CLOSED_LOOP for v in verdicts)}/{len(seeds)}: {mark(closed)}"]
        checks.append(f"follow gain >= {MIN_FOLLOW_GAIN}: {mark(gain >= MIN_FOLLOW_GAIN)}")
        tests = "-"
        if variant == "state":
            checks.append(f"success >= {MIN_STATE_SUCCESS}: {mark(success >= MIN_STATE_SUCCESS)}")
        elif len(rewards) >= 2:
            welch_p = welch(rewards, blind_rewards).p_value
            one_sample = scipy_stats.ttest_1samp(rewards, blind)
            one_p = float(one_sample.pvalue)
            above = statistics.fmean(rewards) > blind and max(welch_p, one_p) < ALPHA
            tests = f"{welch_p:.2g} / {one_p:.2g}"
            checks.append(f"above blind at p < {ALPHA}: {mark(above)}")
            checks.append(f"reward >= {half_reward:.3f}: {mark(statistics.fmean(rewards) >= half_reward)}")
            checks.append(f"success >= {half_success:.2f}: {mark(success >= half_success)}")
        lines.append(
            f"| {cell(folder, variant)} | {variant} | {len(seeds)} | {', '.join(f'{r:.3f}' for r in rewards)} (mean "
            f"{statistics.fmean(rewards):.3f}) | {success:.2f} | {gain:.3f} | {', '.join(verdicts)} | {tests} | "
            + "; ".join(checks)
            + " |"
        )
    return lines


def draw(folders: list[Path], path: Path) -> None:
    """Training reward of every (cell, variant) against env steps (top row) and wall time (bottom
    row, at each run's measured rate, 2 runs side by side on the 2 cores), one column per group of
    variants, the blind fixed reach's held-out reward as a dashed line (the target to beat)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [
        (title, [v for v in group if any(runs_of(folder, v) for folder in folders)])
        for title, group in (("one camera", ("head", "hand")), ("camera-choosing variants", CAMERA_CHOOSERS))
    ]
    panels = [(title, group) for title, group in panels if group]
    blind = statistics.fmean(reference(folders[0], "blind")[0])
    figure, axes = plt.subplots(2, len(panels), figsize=(6.5 * len(panels), 8.0), squeeze=False)
    color = 0
    for column, (title, group) in enumerate(panels):
        for folder in folders:
            for variant in group:
                curves = training_curves(folder, variant, "return_ext")
                if curves is None:
                    continue
                seeds = len(runs_of(folder, variant))
                label = f"{variant}: {cell(folder, variant)}, {seeds} seeds"
                axes[0][column].plot(curves[0], curves[2], color=f"C{color % 10}", label=label)
                axes[1][column].plot(curves[1] / 60, curves[2], color=f"C{color % 10}", label=label)
                color += 1
        for axis, xlabel in zip(axes[:, column], ("env steps", "wall hours (2 runs on 2 cores)"), strict=True):
            axis.axhline(blind, color="0.4", linestyle="--", label="blind fixed reach (held-out)")
            axis.set_title(f"{title}: training reward, mean of seeds, {WINDOW}-episode windows", fontsize=9)
            axis.set_xlabel(xlabel)
            axis.set_ylabel("reward (m)")
            axis.legend(fontsize=7)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=90)
    print(f"wrote {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", type=Path, nargs="+", help="compare folders (state, head, switching... runs)")
    parser.add_argument("--markdown", type=Path, help="also write the table here")
    parser.add_argument("--figure", type=Path, help="draw the training reward curves here")
    args = parser.parse_args()
    text = report(args.folders)
    print(text)
    if args.markdown is not None:
        args.markdown.write_text(text + "\n")
    if args.figure is not None:
        draw(args.folders, args.figure)


if __name__ == "__main__":
    main()
