"""``marl-switch transfer``: from the default domain to a shifted one (the paper's sim-to-real).

For each seed, a state switching agent trained in the default domain (the source) is
fine-tuned in the shifted domain (``--init-from``), and another is trained there from
scratch with the same budget. The sources are the comparison's switching runs when one
is given, else they are trained here first. Seeds accumulate as in ``compare``: a seed whose
fine-tuned run is already complete (a committed folder without checkpoints) needs no source.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from concurrent.futures import Future
from pathlib import Path
from typing import Any

from marl_switch.envs.config import shifted_domain
from marl_switch.experiments.compare import declare_protocol, source_checkpoint, write_manifest
from marl_switch.experiments.figures import Report, plot_all
from marl_switch.experiments.profiles import Profile
from marl_switch.experiments.protocol import default_family
from marl_switch.experiments.runs import RunSpec, default_workers, env_worker_per_run, holds_whole_run, run_all
from marl_switch.results import ResultsDir, TransferDir, run_name
from marl_switch.train import config_io
from marl_switch.train.config import TrainConfig


def needs_source(folder: TransferDir, profile: Profile, seed: int) -> bool:
    """Whether the seed's fine-tuned run is still to train or evaluate (so its source checkpoint is needed)."""
    run = folder.group("finetune").run("switching", seed)
    return not holds_whole_run(run.path, profile.transfer_episodes, profile.evaluation_episodes)


def transfer_specs(
    folder: TransferDir, profile: Profile, seeds: list[int], base: TrainConfig, sources: ResultsDir, env_worker: bool
) -> tuple[list[RunSpec], list[RunSpec]]:
    """(source runs still to train here, fine-tune and scratch runs)."""
    shifted = dataclasses.replace(
        base,
        variant="switching",
        env=shifted_domain(base.env),
        episodes=profile.transfer_episodes,
        checkpoint_every=min(profile.checkpoint_every, profile.transfer_episodes),
    )
    source_config = dataclasses.replace(
        base, variant="switching", episodes=profile.episodes, checkpoint_every=profile.checkpoint_every
    )
    source_specs, target_specs = [], []
    for seed in seeds:
        checkpoint = source_checkpoint(sources.path, seed)
        if sources == folder.source and needs_source(folder, profile, seed):
            source_specs.append(
                RunSpec(
                    name=run_name("source", seed),
                    config=config_io.to_dict(dataclasses.replace(source_config, seed=seed)),
                    run_dir=str(sources.run("switching", seed).path),
                    evaluation_episodes=profile.evaluation_episodes,
                    env_worker=env_worker,
                )
            )
        for kind in TransferDir.GROUPS:
            target_specs.append(
                RunSpec(
                    name=run_name(kind, seed),
                    config=config_io.to_dict(dataclasses.replace(shifted, seed=seed)),
                    run_dir=str(folder.group(kind).run("switching", seed).path),
                    evaluation_episodes=profile.evaluation_episodes,
                    init_from=str(checkpoint) if kind == "finetune" else None,
                    env_worker=env_worker,
                )
            )
    return source_specs, target_specs


def run_transfer(
    results: Path,
    profile: Profile,
    *,
    seeds: list[int] | None = None,
    base: TrainConfig | None = None,
    workers: int | None = None,
    progress: bool = True,
    submit: Callable[[RunSpec], Future[dict[str, Any]]] | None = None,
) -> Report:
    """Run the transfer experiment into ``results/transfer``; returns what it wrote and its summary.

    Sources are the comparison's switching runs when ``results`` holds them for every seed.
    """
    workers = workers or default_workers()
    seeds = seeds if seeds is not None else list(range(profile.seeds))
    base = base or TrainConfig()
    folder = ResultsDir(results).transfer
    folder.path.mkdir(parents=True, exist_ok=True)
    pending = [seed for seed in seeds if needs_source(folder, profile, seed)]
    have_comparison = all(source_checkpoint(results, seed).is_file() for seed in pending)
    sources = ResultsDir(results) if have_comparison else folder.source
    env_worker = env_worker_per_run(workers)
    source_specs, target_specs = transfer_specs(folder, profile, seeds, base, sources, env_worker)
    write_manifest(folder.path, "transfer", profile, seeds=seeds, sources=str(sources.path), workers=workers)
    earlier = sum(1 for name in folder.GROUPS for _ in folder.group(name).runs())
    declare_protocol(folder.path, default_family((), (), transfer=True), earlier=earlier)
    if source_specs:
        run_all(source_specs, workers=workers, progress=progress, submit=submit)
    run_all(target_specs, workers=workers, progress=progress, submit=submit)
    return plot_all(results)  # the transfer's figures, and the results page's verdict on transfer
