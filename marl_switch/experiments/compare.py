"""``marl-switch compare``: every variant, several seeds, the same budget; then figures and tables."""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import marl_switch
from marl_switch.experiments import protocol
from marl_switch.experiments.figures import Report, comparison_pairs, plot_all
from marl_switch.experiments.profiles import PROFILES, Profile
from marl_switch.experiments.protocol import default_family
from marl_switch.experiments.reference import run_reference
from marl_switch.experiments.runs import RunSpec, default_workers, env_worker_per_run, run_all
from marl_switch.results import ResultsDir, atomic_write_text, run_name
from marl_switch.train import config_io
from marl_switch.train.config import VARIANTS, TrainConfig
from marl_switch.train.config_io import ConfigError
from marl_switch.train.provenance import git_commit
from marl_switch.train.variants import compared_variants

ACCUMULATED = ("variants", "seeds")
"""Manifest lists that grow when a later command adds runs to the same results folder."""


def write_manifest(results: Path, kind: str, profile: Profile, **fields: Any) -> None:
    """``experiment.json``: what made the folder. A later command on the same folder (more seeds)
    must use the same profile; its variants and seeds join the listed ones and its command is
    appended to ``commands`` (the first command's commit and version stay, later ones are listed)."""
    path = ResultsDir(results).manifest
    command = " ".join(["marl-switch", *sys.argv[1:]]) if sys.argv else ""
    manifest = {
        "kind": kind,
        "profile": dataclasses.asdict(profile),
        "package_version": marl_switch.__version__,
        "git_commit": git_commit(),
        "command": command,
        **fields,
    }
    if path.is_file():
        old = json.loads(path.read_text())
        if old.get("kind") == kind:
            if old.get("profile") != manifest["profile"]:
                raise ConfigError(
                    f"{results} was made with profile {old.get('profile', {}).get('name')!r} "
                    f"({old.get('profile')}); adding runs needs the same profile, not {profile.name!r}"
                )
            for name in ACCUMULATED:
                if name in fields:
                    merged = [*old.get(name, []), *(v for v in fields[name] if v not in old.get(name, []))]
                    manifest[name] = sorted(merged) if name == "seeds" else merged
            history = old.get("commands") or [
                {key: old.get(key) for key in ("command", "git_commit", "package_version")}
            ]
            manifest["commands"] = [
                *history,
                {key: manifest[key] for key in ("command", "git_commit", "package_version")},
            ]
            for key in ("command", "git_commit", "package_version"):
                manifest[key] = old.get(key, manifest[key])
    atomic_write_text(path, json.dumps(manifest, indent=2) + "\n")


def declare_protocol(results: Path, family: tuple[protocol.Comparison, ...], earlier: int) -> protocol.Protocol:
    """The folder's verdict rule, written before its first run when it has none (``experiments.protocol``);
    an existing one is kept as it is, and the comparisons it does not declare are named on stderr.
    ``earlier``: the runs already in the folder (a protocol written after them says so)."""
    command = " ".join(["marl-switch", *sys.argv[1:]]) if sys.argv else "run_comparison"
    when = "before the first run" if earlier == 0 else f"after {earlier} runs already in the folder"
    declared = f"protocol.json, declared {when}, by `{command}` at commit {git_commit()[:7]}"
    rule, warnings = protocol.ensure(results, family, declared)
    for warning in warnings:
        print(f"warning: {warning}", file=sys.stderr)
    return rule


def comparison_specs(
    results: Path, profile: Profile, variants: Sequence[str], seeds: Sequence[int], base: TrainConfig, env_worker: bool
) -> list[RunSpec]:
    cameras = base.env.camera_names
    unknown = sorted(set(variants) - set(VARIANTS) - set(cameras))
    if unknown:
        raise ConfigError(
            f"unknown variant(s) {unknown}; choose from {list(VARIANTS)} or the task's cameras {list(cameras)} "
            "(a camera's name is the variant that observes it alone)"
        )
    specs = []
    for variant in variants:
        for seed in seeds:
            config = dataclasses.replace(
                base,
                variant=variant,
                seed=seed,
                episodes=profile.episodes,
                checkpoint_every=profile.checkpoint_every,
            )
            specs.append(
                RunSpec(
                    name=run_name(variant, seed),
                    config=config_io.to_dict(config),
                    run_dir=str(ResultsDir(results).run(variant, seed).path),
                    evaluation_episodes=profile.evaluation_episodes,
                    env_worker=env_worker,
                )
            )
    # learning runs take longest: start them first so the pool stays busy to the end
    return sorted(specs, key=lambda spec: spec.config["variant"] == "random")


def run_comparison(
    results: Path,
    profile: Profile,
    *,
    variants: Sequence[str] | None = None,
    seeds: Sequence[int] | None = None,
    base: TrainConfig | None = None,
    workers: int | None = None,
    progress: bool = True,
    submit: Callable[[RunSpec], Future[dict[str, Any]]] | None = None,
    timing_profiles: Sequence[Profile] = (PROFILES["quick"], PROFILES["medium"], PROFILES["paper"]),
) -> Report:
    """Train and evaluate every (variant, seed) run, resuming finished work (and skipping committed
    complete runs, so later calls with other ``seeds`` add runs); then the reference controllers on
    the same evaluation episodes (``results/reference``, once), every figure and table, and the
    measured timing (``timing.md``). ``variants`` by default: ``compared_variants`` of the task's
    cameras. Returns what was written and the summaries."""
    workers = workers or default_workers()
    variants = (
        list(variants) if variants is not None else list(compared_variants((base or TrainConfig()).env.camera_names))
    )
    seeds = list(seeds) if seeds is not None else list(range(profile.seeds))
    env_worker = env_worker_per_run(workers)
    specs = comparison_specs(results, profile, variants, seeds, base or TrainConfig(), env_worker)
    results.mkdir(parents=True, exist_ok=True)
    write_manifest(results, "compare", profile, variants=list(variants), seeds=seeds, workers=workers)
    family = default_family(variants, comparison_pairs(variants), transfer=False)
    declare_protocol(results, family, earlier=sum(1 for _ in ResultsDir(results).runs()))
    run_all(specs, workers=workers, progress=progress, submit=submit)
    run_reference(results, (base or TrainConfig()).env, profile.evaluation_episodes, progress=progress)
    report = plot_all(results)
    timing = timing_report(results, timing_profiles)
    if timing:
        atomic_write_text(ResultsDir(results).timing, timing)
        report = dataclasses.replace(report, written=[*report.written, ResultsDir(results).timing], timing=timing)
    return report


def source_checkpoint(results: Path, seed: int) -> Path:
    return ResultsDir(results).run("switching", seed).checkpoint


def timing_report(results: Path, profiles: Sequence[Profile]) -> str:
    """Measured seconds per training episode per variant, and what each profile would take."""
    per_variant: dict[str, list[float]] = {}
    for variant, _, run in ResultsDir(results).runs():
        if not run.timing.is_file():
            continue
        data = json.loads(run.timing.read_text())
        if data["episodes"] > 0:
            per_variant.setdefault(variant, []).append(data["seconds"] / data["episodes"])
    if not per_variant:
        return ""
    lines = ["| variant | seconds per training episode (measured, one worker) |", "|---|---|"]
    for variant, values in sorted(per_variant.items()):
        lines.append(f"| {variant} | {sum(values) / len(values):.3f} |")
    manifest = json.loads(ResultsDir(results).manifest.read_text())
    workers = int(manifest.get("workers", 1))
    lines += [
        "",
        f"| profile | episodes per run | runs | estimated wall time with {workers} workers |",
        "|---|---|---|---|",
    ]
    for profile in profiles:
        seconds = sum(
            profile.seeds * profile.episodes * sum(values) / len(values) for values in per_variant.values()
        ) / max(workers, 1)
        runs = profile.seeds * len(per_variant)
        lines.append(f"| {profile.name} | {profile.episodes} | {runs} | {seconds / 3600:.1f} h |")
    return "\n".join(lines) + "\n"
