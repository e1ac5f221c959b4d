"""The results page's sections beyond the tables: budget and wall time, the power calculation,
the decision under the folder's protocol (``decision.py``) and the experiment's four questions
answered from it, each computed from the CSVs."""

from __future__ import annotations

import json
import statistics
from collections.abc import Sequence
from typing import Any

from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.presets import TASK_PRESETS, TASK_SUMMARIES
from marl_switch.experiments import power, verdicts
from marl_switch.experiments.decision import Decision
from marl_switch.experiments.diagnose import is_camera_controller
from marl_switch.experiments.protocol import METRICS
from marl_switch.experiments.stats import ALPHA, bracketed
from marl_switch.results import ResultsDir, TransferDir, csv_text
from marl_switch.train.variants import is_single_camera

PAPER_EPISODES = 18000
"""The paper's training episodes per run in simulation (section 4), of K = 50 steps."""
PAPER_STEPS = PAPER_EPISODES * 50
POWER_VARIANTS = ("switching", "head", "hand")
"""Whose seed-level spread sizes the experiment: the variants of the paper's comparison."""
METRIC = "return_ext"
"""Every verdict is on the greedy evaluation reward (m), one score per seed."""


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
    lines = ["## Power analysis", "", f"(Planning at alpha = {ALPHA:g} per test, before any correction.)", ""]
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


def verdict_section(decision: Decision, transfer: Decision | None, singles_named: Sequence[str]) -> str:
    """The four questions (learned vs blind, switching vs single cameras, switching vs its controls,
    transfer), each answered from the primary metric's verdicts (``verdicts``), then every verdict."""
    primary = decision.protocol.primary
    label = METRICS[primary].label

    def beats(first: str, second: str) -> tuple[verdicts.Answer, str]:
        verdict = decision.verdict(first, second, primary)
        if verdict is None:
            return "not decided", f"{first} - {second}: no such comparison in the family, or no runs on a side"
        return verdict.beats(), f"{first} - {second}: {verdict.phrase()}; {verdict.evidence()}"

    arms = decision.arms
    lines = ["## Verdict", "", f"All four questions are answered on the primary metric, {label}.", ""]
    camera_variants = [name for name in ("switching", *singles_named, "both") if name in arms]
    parts = [(name, *beats(name, "blind")) for name in camera_variants]
    q1 = next((answer for name, answer, _ in parts if name == "switching"), "not decided")
    lines.append(f"1. **Do learned variants use their images (beat blind)?** State switching: **{q1}**.")
    lines += [f"   - {answer}: {evidence}" for _, answer, evidence in parts]
    singles = [beats("switching", name) for name in singles_named]
    q2 = verdicts.all_of([answer for answer, _ in singles])
    lines.append(f"2. **Does learned switching beat {arm_list(singles_named)}?** **{q2}**")
    lines += [f"   - {answer}: {evidence}" for answer, evidence in singles]
    controls = [beats("switching", name) for name in ("random-switch", "extrinsic-switch")]
    q3 = verdicts.all_of([answer for answer, _ in controls])
    lines.append(f"3. **Does it beat random switching and extrinsic switching (is r_int what helps)?** **{q3}**")
    lines += [f"   - {answer}: {evidence}" for answer, evidence in controls]
    helps = transfer.verdict("finetune", "scratch", primary) if transfer else None
    recovers = transfer.verdict("finetune", "source", primary) if transfer else None
    lines.append(
        f"4. **Does transfer help?** **{helps.beats() if helps else 'not decided'}**; "
        "**does it recover** (fine-tuned in the shifted domain back to the source's default-domain level)? "
        f"**{recovers.reaches() if recovers else 'not decided'}**"
    )
    for verdict, what in (
        (helps, "fine-tuned - from scratch (shifted domain)"),
        (recovers, "fine-tuned (shifted) - source (default domain)"),
    ):
        lines.append(f"   - {what}: " + (f"{verdict.phrase()}; {verdict.evidence()}" if verdict else "no runs"))
    return "\n".join(lines) + "\n"


VERDICT_COLUMNS = (
    "comparison", "metric", "seeds_first", "seeds_second", "difference", "low", "high", "p", "p_holm", "exact_p",
    "exact_floor", "tost_margin", "tost_p", "tost_p_holm", "verdict", "detectable", "improvement", "improvement_low",
    "improvement_high", "conditions",
)  # fmt: skip
"""The columns of a folder's ``verdicts.csv``: every number a verdict line rests on."""


def decision_section(decision: Decision) -> tuple[list[str], str]:
    """The rule, the conditions, the verdict table and rliable's aggregates, as Markdown lines, and
    the verdicts as CSV (``VERDICT_COLUMNS``)."""
    protocol = decision.protocol
    lines = [*protocol.markdown(), "", decision.conditions_line(), ""]
    lines += [
        "| comparison | metric | seeds | difference [95 % CI] | Welch p (Holm) | exact p | "
        "TOST p (Holm) | verdict | P(first > second) [95 % CI] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    rows: list[tuple[object, ...]] = []
    for verdict in decision.verdicts:
        test, spec = verdict.test, METRICS[verdict.metric]
        name = test.comparison.name
        improvement = decision.improvement.get(name) if verdict.metric == protocol.primary else None
        chance = improvement.text(".2f") if improvement is not None else "-"
        word = verdict.word + (
            " (Welch only)" if verdict.word in ("higher", "lower") and verdict.exact_out_of_reach else ""
        )
        word += " (conditions differ)" if verdict.conditions else ""
        w = test.welch
        if w is None:
            untested = f"{verdict.word}: {test.untested}"
            lines.append(
                f"| {name} | {spec.label} | {len(test.a)} and {len(test.b)} | - | - | - | - | {untested} | - |"
            )
        else:
            exact = f"{test.exact.p_value:.2g}" if test.exact is not None else "-"
            lines.append(
                f"| {name} | {spec.label} | {len(test.x)} and {len(test.y)} | "
                f"{bracketed(w.difference, w.low, w.high, f'+.{spec.digits}f')} | "
                f"{verdict.p:.2g} ({verdict.p_holm:.2g}) | "
                f"{exact} | {verdict.equivalence_p:.2g} ({verdict.equivalence_holm:.2g}) | {word} | {chance} |"
            )
        rows.append(
            (
                name, verdict.metric, len(test.a), len(test.b),
                *((w.difference, w.low, w.high) if w is not None else ("", "", "")),
                verdict.p, verdict.p_holm,
                *((test.exact.p_value, test.exact.floor) if test.exact is not None else ("", "")),
                verdict.margin, verdict.equivalence_p, verdict.equivalence_holm, verdict.word,
                "" if verdict.detectable is None else verdict.detectable,
                *((improvement.point, improvement.low, improvement.high) if improvement is not None else ("", "", "")),
                verdict.conditions,
            )
        )  # fmt: skip
    m = len(protocol.tests())
    lines += [
        "",
        f"Welch p is two-sided; Holm's adjustment runs over the family's {m} tests (a test whose arms this page lacks "
        "counts as p = 1). The exact p enumerates every split of the pooled seeds; '(Welch only)' marks a decision "
        "no exact test at those seed counts could reach. P(first > second) is rliable's probability of improvement "
        f"on {METRICS[protocol.primary].label}, with its stratified-bootstrap interval ({protocol.bootstrap_reps} "
        f"resamples, seed {protocol.bootstrap_seed}).",
        "",
        "Verdicts, each with the smallest difference its seeds would detect with 80 % power at the family's strictest "
        f"Holm level ({protocol.alpha:g} / {m}):",
        "",
        *(verdict.line() for verdict in decision.verdicts),
        "",
    ]
    if decision.aggregates:
        lines += [
            "Interquartile mean over seeds (rliable; a plain mean below four seeds) with its stratified-bootstrap 95 % "
            "interval:",
            "",
            "| arm | seeds | held-out reward (m), IQM | success, IQM |",
            "|---|---|---|---|",
        ]
        for arm, estimates in decision.aggregates.items():
            seeds = len(decision.values(arm, "reward") or [])
            cells = [
                estimates[m].text(f".{METRICS[m].digits}f") if m in estimates else "-" for m in ("reward", "success")
            ]
            lines.append(f"| {arm} | {seeds} | " + " | ".join(cells) + " |")
        lines.append("")
    return lines, csv_text(VERDICT_COLUMNS, rows)


def seed_scores(groups: dict[str, Any], name: str) -> list[float]:
    """One score per seed of a variant or group: its mean greedy evaluation reward."""
    return [statistics.fmean(row[METRIC] for row in run.evaluation) for run in groups.get(name, []) if run.evaluation]


def transfer_groups(folder: TransferDir, load: Any) -> dict[str, Any]:
    """The transfer experiment's runs by group (``finetune``, ``scratch``), empty without one."""
    if not folder.path.is_dir():
        return {}
    return {name: load(folder.group(name)).get("switching", []) for name in folder.GROUPS}


def transfer_arms(folder: ResultsDir, groups: dict[str, Any], load: Any) -> dict[str, Any]:
    """The transfer's arms, where one was run: ``finetune`` and ``scratch`` and their ``source`` (the
    transfer's own source runs, else the comparison's switching runs); empty without a transfer."""
    arms = {name: runs for name, runs in transfer_groups(folder.transfer, load).items() if runs}
    if not arms:
        return {}
    source_runs = load(folder.transfer.source).get("switching", []) if folder.transfer.path.is_dir() else []
    return {**arms, "source": source_runs or groups.get("switching", [])}


def results_page(folder: ResultsDir, groups: dict[str, Any], reference: dict[str, list[dict[str, float]]],
                 decision: Decision, transfer: Decision | None) -> tuple[str, str]:  # fmt: skip
    """Budget, power, decision and verdict sections of ``summary.md``, and the verdicts as CSV."""
    target = None
    if folder.manifest.is_file():
        target = json.loads(folder.manifest.read_text()).get("profile", {}).get("target_seeds")
    decided, table = decision_section(decision)
    text = "\n".join(
        [
            task_section(folder, groups),
            power_section(groups, reference, target),
            "## Decision\n\n" + "\n".join(decided),
            verdict_section(decision, transfer, single_camera_arms(groups)),
        ]
    )
    return text, table
