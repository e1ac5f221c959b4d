"""The results page's sections beyond the tables: budget and wall time, the power calculation,
and the verdict on the experiment's four questions, each computed from the CSVs (``verdicts.py``)."""

from __future__ import annotations

import json
import statistics
from collections.abc import Sequence
from typing import Any

from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.presets import TASK_PRESETS, TASK_SUMMARIES
from marl_switch.experiments import power, verdicts
from marl_switch.experiments.diagnose import is_camera_controller
from marl_switch.experiments.stats import Comparison, welch
from marl_switch.results import ResultsDir, TransferDir
from marl_switch.train.variants import is_single_camera

PAPER_EPISODES = 18000
"""The paper's training episodes per run in simulation (section 4), of K = 50 steps."""
PAPER_STEPS = PAPER_EPISODES * 50
POWER_VARIANTS = ("switching", "head", "hand")
"""Whose seed-level spread sizes the experiment: the variants of the paper's comparison."""
METRIC = "return_ext"
"""Every verdict is on the greedy evaluation reward (m), one score per seed."""


def seed_scores(groups: dict[str, Any], name: str) -> list[float]:
    """One score per seed of a variant or group: its mean greedy evaluation reward."""
    return [statistics.fmean(row[METRIC] for row in run.evaluation) for run in groups.get(name, []) if run.evaluation]


def _test(a: Sequence[float], b: Sequence[float]) -> Comparison | None:
    return welch(a, b) if len(a) >= 2 and len(b) >= 2 else None


def _evidence(comparison: Comparison | None, first: str, second: str) -> str:
    if comparison is None:
        return f"{first} - {second}: fewer than 2 seeds on a side, no test"
    return (
        f"{first} - {second}: {comparison.difference:+.3f} m [{comparison.low:+.3f}, {comparison.high:+.3f}], "
        f"p = {comparison.p_value:.3g}"
    )


def task_section(folder: ResultsDir, groups: dict[str, Any]) -> str:
    """Budget against the paper's, seeds, the measured wall time per run, and whether the runs
    were made in today's default task (else: earlier runs)."""
    lines = ["## Budget and task", ""]
    lines.append("| variant | seeds | episodes per run | env steps per run (at most) | paper: steps per run | "
                 "gradient updates per run | replay ratio | measured wall time per run (one worker) |")  # fmt: skip
    lines.append("|---|---|---|---|---|---|---|---|")
    tasks = set()
    for name, runs in groups.items():
        config = runs[0].config
        if config is None:
            continue
        tasks.add(task_of(config.env))
        seconds = [json.loads(run.path.timing.read_text())["seconds"] for run in runs if run.path.timing.is_file()]
        wall = f"{statistics.fmean(seconds) / 60:.1f} min ({len(seconds)} runs)" if seconds else "not measured"
        steps = config.episodes * config.env.max_cycles
        updates, ratio = _updates(runs, config.run_learner.batch_size)
        lines.append(
            f"| {name} | {len(runs)} | {config.episodes} | {steps} | {PAPER_STEPS} | {updates} | {ratio} | {wall} |"
        )
    lines += [
        "",
        f"The paper trained {PAPER_EPISODES} episodes of 50 steps per run and reports no number of seeds. "
        "Gradient updates: the mean over runs of the minibatch updates (of all the run's networks); replay ratio: "
        "updates x D / env steps taken, the number of times a collected transition is sampled on average.",
        "",
        _task_sentence(tasks),
    ]
    return "\n".join(lines) + "\n"


def _updates(runs: Sequence[Any], batch_size: int) -> tuple[str, str]:
    """Mean gradient updates per run and the replay ratio, from the runs' metrics rows."""
    counted = [run for run in runs if run.metrics]
    if not counted:
        return "-", "-"
    updates = [sum(row["updates"] for row in run.metrics) for run in counted]
    steps = [sum(row["steps"] for row in run.metrics) for run in counted]
    ratio = statistics.fmean(u * batch_size / s for u, s in zip(updates, steps, strict=True) if s > 0)
    return f"{statistics.fmean(updates):.0f}", f"{ratio:.2f}"


def task_of(env: SawyerSwitchConfig) -> str | None:
    """The task preset (``envs.presets``) a run's task (``TrainConfig.env``) is; None for a task of its own."""
    return next((name for name, build in TASK_PRESETS.items() if env == build()), None)


def _task_sentence(tasks: set[str | None]) -> str:
    if tasks == {"default"}:
        return "All runs use today's default task (the `default` preset: the eye-in-hand wrist camera)."
    named = {task for task in tasks if task is not None}
    if len(tasks) == 1 and named:
        name = next(iter(named))
        return (
            f"All runs use the `{name}` task preset ({TASK_SUMMARIES[name]}), as their config.json files say: "
            "**not today's default task** (the `default` preset: the eye-in-hand wrist camera); read them as such."
        )
    return (
        "**Not today's default task**: these runs' config.json files hold other envs (earlier runs, "
        "or a task chosen on purpose); read them as such."
    )


def headroom_of(reference: dict[str, list[dict[str, float]]]) -> float | None:
    """The switching headroom the reference rows show (None without the oracle and two cameras'
    perception controllers)."""
    cameras = [name for name in reference if is_camera_controller(name)]
    if "oracle" not in reference or len(cameras) < 2:
        return None
    means = {name: statistics.fmean(row["reward"] for row in reference[name]) for name in ("oracle", *cameras)}
    return power.switching_headroom(means, cameras)


def single_camera_arms(groups: dict[str, Any]) -> list[str]:
    """The single-camera variants the verdict tests switching against: head-only and hand-only
    (the paper's baselines, named even without runs), then every other camera that has runs."""
    others = [name for name in groups if is_single_camera(name) and name not in ("head", "hand")]
    return ["head", "hand", *others]


def arm_list(names: Sequence[str]) -> str:
    """'head-only and hand-only', 'head-only, hand-only and front-only'."""
    labels = [f"{name}-only" for name in names]
    return labels[0] if len(labels) == 1 else ", ".join(labels[:-1]) + " and " + labels[-1]


def power_section(groups: dict[str, Any], reference: dict[str, list[dict[str, float]]], target: int | None) -> str:
    headroom = headroom_of(reference)
    scores = {name: seed_scores(groups, name) for name in POWER_VARIANTS}
    lines = ["## Power analysis", ""]
    if target is not None:
        lines += [
            f"The profile's target: {target} seeds per variant (planned from the committed quick runs).",
            "",
            "The same calculation with this folder's own spread (it tells whether the target still holds):",
        ]
    try:
        plan = power.plan(scores, headroom, source="these runs (greedy evaluation reward per seed)")
    except ValueError:
        return "\n".join([*lines, "Too few seeds here (2 per variant needed) to measure the spread.", ""])
    return "\n".join(lines) + "\n" + plan.markdown()


def verdict_section(groups: dict[str, Any], transfer: dict[str, Any], sources: Sequence[float], margin: float) -> str:
    """The four questions (learned vs blind, switching vs single cameras, switching vs its controls,
    transfer), each answered by ``verdicts`` from the Welch tests."""

    def test(first: str, second: str) -> Comparison | None:
        return _test(seed_scores(groups, first), seed_scores(groups, second))

    lines = [
        "## Verdict",
        "",
        f"Rule: {verdicts.RULE}; delta = {margin:.3f} m. All on the greedy evaluation reward.",
        "",
    ]
    singles_named = single_camera_arms(groups)
    camera_variants = [name for name in ("switching", *singles_named, "both") if name in groups]
    parts = [(name, test(name, "blind")) for name in camera_variants]
    q1 = verdicts.answer(dict(parts).get("switching"), margin)
    lines.append(f"1. **Do learned variants use their images (beat blind)?** State switching: **{q1}**.")
    lines += [f"   - {verdicts.answer(c, margin)}: {_evidence(c, name, 'blind')}" for name, c in parts]
    singles = [(name, test("switching", name)) for name in singles_named]
    q2 = verdicts.all_of([verdicts.answer(c, margin) for _, c in singles])
    lines.append(f"2. **Does learned switching beat {arm_list(singles_named)}?** **{q2}**")
    lines += [f"   - {verdicts.answer(c, margin)}: {_evidence(c, 'switching', name)}" for name, c in singles]
    controls = [(name, test("switching", name)) for name in ("random-switch", "extrinsic-switch")]
    q3 = verdicts.all_of([verdicts.answer(c, margin) for _, c in controls])
    lines.append(f"3. **Does it beat random switching and extrinsic switching (is r_int what helps)?** **{q3}**")
    lines += [f"   - {verdicts.answer(c, margin)}: {_evidence(c, 'switching', name)}" for name, c in controls]
    finetune, scratch = seed_scores(transfer, "finetune"), seed_scores(transfer, "scratch")
    helps = _test(finetune, scratch)
    recovers = _test(finetune, list(sources))
    lines.append(
        f"4. **Does transfer help?** **{verdicts.answer(helps, margin)}**; "
        f"**does it recover** (fine-tuned in the shifted domain back to the source's default-domain level)? "
        f"**{verdicts.reaches(recovers, margin)}**"
    )
    lines.append(f"   - {_evidence(helps, 'fine-tuned', 'from scratch')} (shifted domain)")
    lines.append(f"   - {_evidence(recovers, 'fine-tuned (shifted)', 'source (default domain)')}")
    return "\n".join(lines) + "\n"


def transfer_groups(folder: TransferDir, load: Any) -> dict[str, Any]:
    """The transfer experiment's runs by group (``finetune``, ``scratch``), empty without one."""
    if not folder.path.is_dir():
        return {}
    return {name: load(folder.group(name)).get("switching", []) for name in folder.GROUPS}


def results_page(
    folder: ResultsDir, groups: dict[str, Any], reference: dict[str, list[dict[str, float]]], load: Any
) -> str:
    """Budget, power and verdict sections of ``summary.md``; ``load`` reads a folder's runs by variant."""
    target = None
    if folder.manifest.is_file():
        target = json.loads(folder.manifest.read_text()).get("profile", {}).get("target_seeds")
    transfer = transfer_groups(folder.transfer, load)
    source_runs = load(folder.transfer.source).get("switching", []) if folder.transfer.path.is_dir() else []
    sources = seed_scores({"switching": source_runs or groups.get("switching", [])}, "switching")
    margin = power.difference_to_detect(headroom_of(reference))
    return "\n".join(
        [
            task_section(folder, groups),
            power_section(groups, reference, target),
            verdict_section(groups, transfer, sources, margin),
        ]
    )
