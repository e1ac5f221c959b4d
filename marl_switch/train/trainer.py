"""The training loop, top to bottom: build, (resume,) run episodes, log, checkpoint, plot.

A run lives in one folder (``results.RunDir``): its config as it ran, one metrics row per
episode (see EpisodeMetrics), TensorBoard scalars, the checkpoint that continues it
exactly, the training curves, and the code and numerics each session ran on (``provenance``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import statistics
import threading
import time
from collections.abc import Callable, Collection
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from tqdm import tqdm

import marl_switch
from marl_switch.agents.config import LearnerConfig
from marl_switch.agents.exploration import epsilon_schedule
from marl_switch.agents.networks import HeadLayout
from marl_switch.agents.switching_dqn import SwitchingDQN, resolve_device
from marl_switch.control.controllers import make_controller
from marl_switch.control.interface import Policy
from marl_switch.control.reaching import ArmModel
from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import SWITCHER
from marl_switch.envs.config import MAX_EXTRINSIC_REWARD, SawyerSwitchConfig
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.envs.system import System, SystemView
from marl_switch.results import CHECKPOINT, RunDir, atomic_write_text
from marl_switch.train import config_io, provenance
from marl_switch.train.checkpoint import CheckpointError, CheckpointWriter, load_checkpoint
from marl_switch.train.closed_loop import ClosedLoopFigures, EpisodeTrace, pair_figures, summarize, twin_options
from marl_switch.train.config import TWIN_SEED, TrainConfig
from marl_switch.train.config_io import ConfigError
from marl_switch.train.env_worker import EnvWorker, RemoteEnv
from marl_switch.train.episode import EVALUATION_SEED, EpisodePlan, episode_seed, run_episode, run_episodes
from marl_switch.train.hindsight_labels import HindsightSetup
from marl_switch.train.observers import EpisodeObserver, StepLog
from marl_switch.train.video import EpisodeRecorder

__all__ = [
    "CHECKPOINT",
    "RunResult",
    "build_env",
    "build_learner",
    "build_policy",
    "evaluate",
    "run_episode",
    "run_episodes",
    "train",
]
from marl_switch.train.metrics import MetricsLog, evaluation_columns, metrics_columns
from marl_switch.train.policy import (
    CameraChooser,
    ControllerCameras,
    LearnedPolicy,
    RandomCameras,
    RandomPolicy,
)
from marl_switch.train.timing import LoopTimer


@dataclass(frozen=True, kw_only=True)
class RunResult:
    run_dir: Path
    rows: list[dict[str, Any]]
    plot: Path


def build_env(config: TrainConfig, render_mode: str | None = None) -> SawyerSwitchEnv:
    return sawyer_switch_v0.parallel_env(config.run_env, render_mode=render_mode)


def switcher_range(learner: LearnerConfig) -> dict[str, float]:
    """Scale and offset of a sigmoid switcher head: the range of its discounted returns,
    [0, 1] / (1 - gamma) for r_int in [0, 1], [-B, B] / (1 - gamma) for r_ext in [-B, B]."""
    horizon = 1.0 / (1.0 - learner.switcher_gamma)
    if learner.switcher_reward == "extrinsic":
        return {
            "sigmoid_scale": 2 * MAX_EXTRINSIC_REWARD * horizon,
            "sigmoid_offset": -MAX_EXTRINSIC_REWARD * horizon,
        }
    return {"sigmoid_scale": horizon, "sigmoid_offset": 0.0}


def build_learner(config: TrainConfig, env: SawyerSwitchEnv | RemoteEnv) -> SwitchingDQN:
    """The learner for ``config.variant`` (a learning variant) with heads and shapes read off the env's spaces."""
    if not config.variant_spec.learns:
        raise ConfigError(f"variant {config.variant!r} does not learn: it has no networks")
    agents = env.possible_agents
    space = env.observation_space(agents[0])
    assert isinstance(space, spaces.Dict), "the trainer builds the env with the dict layout"
    joints = space["joints"]
    assert isinstance(joints, spaces.Box)
    height, width, channels = space["image"].shape or ()
    image_shape = (int(height), int(width), int(channels))
    switcher = agents.index(SWITCHER) if SWITCHER in agents else None
    low, high = [float(v) for v in joints.low], [float(v) for v in joints.high]
    if config.variant_spec.cube_state:  # the cube's x, y, scaled by the workspace it stays in
        low += [float(v) for v in config.env.workspace.low]
        high += [float(v) for v in config.env.workspace.high]
    if config.variant_spec.camera_input:  # a one-hot of the observed camera, in [0, 1]
        low += [0.0] * len(config.env.camera_names)
        high += [1.0] * len(config.env.camera_names)
    layout = HeadLayout(
        image_shape=image_shape,
        joint_low=tuple(low),
        joint_high=tuple(high),
        head_actions=tuple(int(env.action_space(agent).n) for agent in agents),
        sigmoid_heads=tuple(agent == SWITCHER and config.network.switcher_output == "sigmoid" for agent in agents),
        **switcher_range(config.run_learner),
        image_input=config.image_input,
        privileged_size=len(config.env.workspace.low) if config.run_learner.position_auxiliary_weight > 0 else 0,
    )
    try:
        device = resolve_device(config.learner.device)
    except ValueError as error:
        raise ConfigError(str(error)) from error
    if config.learner.threads:  # the run owns its process's torch threads; the learner never sets them
        torch.set_num_threads(config.learner.threads)
    return SwitchingDQN(
        layout,
        config.modes,
        switcher_head=switcher,
        network=config.network,
        learner=config.run_learner,
        seed=config.seed,
        device=device,
    )


def build_policy(
    config: TrainConfig, system: System, rng: np.random.Generator, timer: LoopTimer | None = None
) -> Policy:
    """The policy of ``config.variant``: its learner behind the policy interface, or the random policy.

    ``rng`` draws the random policy's actions, or the random-switch variant's cameras (a learner has
    its own generator, seeded by the config, for exploration and replay).
    """
    if not config.variant_spec.learns:
        return RandomPolicy(system.action_sizes, rng)
    spec = config.variant_spec
    privileged = config.run_learner.privileged_auxiliary_weight > 0
    hindsight = config.run_learner.hindsight_auxiliary_weight > 0
    policy = LearnedPolicy(
        build_learner(config, system.env),
        config.network_modes,
        cube_state=spec.cube_state,
        camera_input=config.env.camera_names if spec.camera_input else (),
        privileged_bounds=(config.env.workspace.low, config.env.workspace.high) if privileged else None,
        hindsight=HindsightSetup.for_task(config.run_learner, config.run_env) if hindsight else None,
        timer=timer,
    )
    if config.variant_spec.camera_choice == "random":  # a stream of its own: the learner's is seeded with the run seed
        return RandomCameras(policy, rng.spawn(1)[0])
    if config.variant_spec.camera_choice == "rule":
        return ControllerCameras(policy, partial(switching_rule_controller, config.run_env))
    return policy


def switching_rule_controller(env: SawyerSwitchConfig) -> CameraChooser:
    """diagnose's switching-perception controller for ``env`` (the ``rule-switch`` variant's cameras)."""
    return make_controller("switching", env, ArmModel(env))


def train(
    config: TrainConfig,
    run_dir: Path,
    *,
    resume: bool = False,
    init_from: Path | None = None,
    progress: bool = True,
    timer: LoopTimer | None = None,
    on_checkpoint: Callable[[Path], None] | None = None,
    env_worker: bool = False,
) -> RunResult:
    """Train (or continue training) ``config`` in ``run_dir``; returns the metric rows.

    ``on_checkpoint(run_dir)`` runs after every checkpoint is written: the Ray backend
    copies the run folder off a node that may be lost there. ``env_worker`` steps each of the
    ``config.envs`` envs in a child process of its own while the learner updates
    (``env_worker.EnvWorker``): the same results bit for bit as in-process, in less wall time
    when cores are free.
    """
    run_dir.mkdir(parents=True, exist_ok=True)
    check_envs_here(config.envs)
    threading.Thread(target=_import_plotting, name="import-plotting", daemon=True).start()
    systems: list[System] = (
        list(EnvWorker.many(config.run_env, config.envs))
        if env_worker
        else [SystemView(build_env(config)) for _ in range(config.envs)]
    )
    try:
        return _train(config, run_dir, systems, resume, init_from, progress, timer or LoopTimer(), on_checkpoint)
    finally:
        for system in systems:
            system.env.close()


def max_envs(cores: int | None = None) -> int:
    """The most envs per learner a run takes on a machine with ``cores`` cores (default: this one's):
    4 per core, at least 8. Beyond that the envs only queue for the cores (docs/speed.md)."""
    return max(8, 4 * (cores or os.cpu_count() or 1))


def check_envs_here(envs: int) -> None:
    """Refuse more envs than ``max_envs()`` for this machine, naming the flag."""
    if envs > max_envs():
        raise ConfigError(
            f"--envs {envs} is more than this machine's {os.cpu_count()} cores can step "
            f"(at most {max_envs()} envs per learner here: 4 per core, at least 8)"
        )


def _import_plotting() -> None:
    """Import what the end-of-run plot needs (matplotlib: about a second) while the run trains.

    Run in a thread at the start of ``train``, so that the plot at the end finds it imported:
    the loop spends much of its time in torch kernels and waiting for the env worker, with
    the GIL released. A failure here is left for the plot's own import to report."""
    with contextlib.suppress(Exception):
        import marl_switch.train.plots  # noqa: F401


def checkpoint_parts(start: int, episodes: int, every: int) -> list[range]:
    """The episodes from ``start`` on, in parts that end where a checkpoint is due: after every
    ``every``-th episode and after the last."""
    stops = [*range((start // every + 1) * every, episodes, every), episodes]
    return [range(begin, stop) for begin, stop in zip([start, *stops], stops, strict=False) if stop > begin]


def _train(
    config: TrainConfig,
    run_dir: Path,
    systems: list[System],
    resume: bool,
    init_from: Path | None,
    progress: bool,
    timer: LoopTimer,
    on_checkpoint: Callable[[Path], None] | None,
) -> RunResult:
    """The training run on open ``systems`` (one per env): resume or start, then the episodes, checkpoints,
    metrics rows and the end-of-run files. One function over 60 lines on purpose: it is the
    run read top to bottom, as CleanRL's scripts are, and each part is a call to a helper."""
    files = RunDir(run_dir)
    checkpoint_path = files.checkpoint
    policy = build_policy(config, systems[0], np.random.default_rng(config.seed), timer)
    start, total_steps, rows = 0, 0, []

    if resume:
        payload = load_checkpoint(checkpoint_path)
        check_same_run(payload, config, checkpoint_path)
        policy.load_state_dict(payload["policy"])
        start, total_steps, rows = int(payload["episode"]), int(payload["total_steps"]), list(payload["rows"])
    elif checkpoint_path.exists():
        raise CheckpointError(
            f"{run_dir} already holds a run; pass --resume to continue it or choose another --run-dir"
        )
    elif init_from is not None:
        if not config.variant_spec.learns:
            raise ConfigError(f"--init-from needs a learning variant, not {config.variant!r}")
        policy.load_weights(load_checkpoint(init_from)["policy"])
    atomic_write_text(files.config, json.dumps(config.record(), indent=2, sort_keys=True) + "\n")
    if start < config.episodes:  # what this session trains on (after the learner set torch's threads)
        provenance.record(run_dir, provenance.current(start))

    log = MetricsLog(
        files.metrics,
        rows,
        files.tensorboard if config.tensorboard else None,
        metrics_columns(config.envs, config.env.camera_names),
    )
    writer = CheckpointWriter()
    bar = tqdm(
        initial=start,
        total=config.episodes,
        desc=f"train {config.variant} ({config.envs} env{'s' if config.envs > 1 else ''})",
        unit="ep",
        disable=not progress,
    )
    worker_cpu = sum(system.cpu_seconds() for system in systems)
    started_wall, started_cpu, started_steps = time.perf_counter(), time.process_time(), total_steps
    try:
        # Episodes run in parts that end at a checkpoint: every env finishes its episode before the
        # checkpoint, so it holds no episode in progress and a resumed run goes on exactly.
        for part in checkpoint_parts(start, config.episodes, config.checkpoint_every):
            plans = (
                EpisodePlan(
                    episode=episode,
                    env_seed=episode_seed(config.seed, episode),
                    epsilon=epsilon_schedule(config.learner, episode, config.episodes),
                )
                for episode in part
            )
            for metrics in run_episodes(systems, policy, plans, learn=True, total_steps=total_steps, timer=timer):
                total_steps = metrics.total_steps
                log.append(metrics, {"env_steps_per_second": total_steps / max(sum(timer.totals.values()), 1e-9)})
                recent = log.rows[-10:]
                bar.update()
                bar.set_postfix(
                    reward=f"{statistics.fmean(r['return_ext'] for r in recent):+.3f}",
                    success=f"{statistics.fmean(r['success'] for r in recent):.2f}",
                    steps_per_s=f"{(total_steps - started_steps) / (time.perf_counter() - started_wall):.0f}",
                )
                timer.lap("log")
            snapshot = {  # a copy: the loop goes on while the writer thread saves it
                "config": config_io.to_dict(config),
                "package_version": marl_switch.__version__,
                "episode": part.stop,
                "total_steps": total_steps,
                "rows": list(log.rows),
                "policy": policy.state_dict(),
            }
            writer.submit(checkpoint_path, snapshot)
            if on_checkpoint is not None:
                writer.wait()  # the callback copies the written folder
                on_checkpoint(run_dir)
            timer.lap("checkpoint")
    except BaseException:
        writer.wait(raise_error=False)  # the last checkpoint is on disk; the first error is the one raised
        raise
    finally:
        bar.close()
        log.close()
    writer.wait()  # the last checkpoint is on disk (or its error raised) before train returns
    timer.lap("checkpoint")
    timer.loop_wall_s, timer.loop_cpu_s = time.perf_counter() - started_wall, time.process_time() - started_cpu
    timer.worker_cpu_s = sum(system.cpu_seconds() for system in systems) - worker_cpu
    timer.checkpoint_write_s = writer.seconds
    from marl_switch.train.plots import plot_training  # matplotlib, only once a run has rows to plot

    plot = plot_training(log.rows, files.plot, title=f"{config.variant} (seed {config.seed})")
    return RunResult(run_dir=run_dir, rows=log.rows, plot=plot)


def check_same_run(payload: dict[str, Any], config: TrainConfig, path: Path) -> None:
    """Refuse to resume a checkpoint written for a different config (episodes may grow)."""
    saved = config_io.to_dict(config_io.from_dict(TrainConfig, payload["config"]))  # older formats as they ran
    current = config_io.to_dict(config)
    saved.pop("episodes", None)
    current.pop("episodes", None)
    differences = config_io.config_differences(saved, current, ("checkpoint", "now"))
    if differences:
        raise CheckpointError(f"checkpoint {path} was written by a different config: " + "; ".join(differences))
    if int(payload["episode"]) > config.episodes:
        raise CheckpointError(
            f"checkpoint {path} is at episode {payload['episode']}, beyond this run's {config.episodes} episodes"
        )


def load_run_config(run_dir: Path) -> TrainConfig:
    path = RunDir(run_dir).config
    if not path.is_file():
        raise FileNotFoundError(f"no {path.name} in {run_dir}: is it a marl-switch run folder?")
    return config_io.load_json(TrainConfig, path)


@dataclass(frozen=True, kw_only=True)
class Evaluation:
    episodes: int
    mean_return: float
    mean_tracking_error: float
    success_rate: float
    rows: list[dict[str, Any]]
    """One row per episode: ``EpisodeMetrics.row()``, plus closed_loop.CLOSED_LOOP_COLUMNS when checked."""
    cameras: tuple[str, ...]
    """The world's cameras, whose figures the rows hold (``metrics.PER_CAMERA``)."""
    closed_loop: ClosedLoopFigures | None = None
    """The closed-loop check over these episodes and their twins (None when not run)."""

    @property
    def columns(self) -> tuple[str, ...]:
        """The columns of ``rows``: evaluation.csv's, without the twin figures when the check did not run."""
        return evaluation_columns(self.cameras) if self.closed_loop is not None else metrics_columns(1, self.cameras)


def evaluate(
    checkpoint: Path,
    *,
    episodes: int,
    progress: bool = True,
    config: TrainConfig | None = None,
    step_log: list[dict[str, Any]] | None = None,
    closed_loop: bool = True,
    video: EpisodeRecorder | None = None,
    video_episodes: Collection[int] = (0,),
    epsilon: float = 0.0,
    online_weights: bool = False,
) -> Evaluation:
    """Run a checkpoint on held-out env seeds, without learning: greedily unless ``epsilon`` > 0.

    ``config`` overrides the checkpoint's (e.g. to evaluate in a shifted domain).
    ``online_weights``: play the final online weights of a run trained with
    ``LearnerConfig.policy_average`` instead of its averaged policy (the one a checkpoint hands out).
    ``epsilon`` > 0 explores as training does (the learner's epsilon-greedy rule), to tell the
    greedy policy's figures from those of the policy that trained.
    ``closed_loop`` also runs every episode's twin (same start pose and policy randomness,
    another cube; seeds from TWIN_SEED) for the closed-loop check (see closed_loop.py).
    ``video`` records the episodes ``video_episodes`` (indices; not their twins); the env
    then renders ``rgb_array`` frames, which changes no trajectory.
    """
    payload = load_checkpoint(checkpoint)
    config = config or config_io.from_dict(TrainConfig, payload["config"])
    if online_weights:  # a learner without averaging loads the online weights
        config = dataclasses.replace(config, learner=dataclasses.replace(config.learner, policy_average=0.0))

    def checkpointed(system: System) -> Policy:
        policy = build_policy(config, system, np.random.default_rng(EVALUATION_SEED + config.seed))
        policy.load_weights(payload["policy"])
        return policy

    return evaluate_policy(
        checkpointed,
        config,
        episodes=episodes,
        progress=progress,
        step_log=step_log,
        closed_loop=closed_loop,
        video=video,
        video_episodes=video_episodes,
        epsilon=epsilon,
    )


def evaluate_policy(
    make_policy: Callable[[System], Policy],
    config: TrainConfig,
    *,
    episodes: int,
    progress: bool = True,
    step_log: list[dict[str, Any]] | None = None,
    closed_loop: bool = True,
    video: EpisodeRecorder | None = None,
    video_episodes: Collection[int] = (0,),
    epsilon: float = 0.0,
) -> Evaluation:
    """``evaluate`` for any policy (``make_policy`` builds it for the system of ``config.run_env``):
    the same held-out episodes, twins and figures, so that another library's agent wrapped as a
    ``Policy`` is measured exactly as the learner's checkpoints are."""
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"evaluation epsilon must be in [0, 1], got {epsilon!r}")
    env = build_env(config, render_mode="rgb_array" if video is not None else None)
    if video is not None:
        video.bind(env.render, float(env.metadata["render_fps"]))
    system = SystemView(env)
    policy = make_policy(system)
    rows = []
    log = [StepLog(step_log)] if step_log is not None else []
    for index in tqdm(range(episodes), desc="evaluate", unit="ep", disable=not progress):
        play = partial(run_episode, system, policy, episode=index, epsilon=epsilon, learn=False)
        at_start = policy.state_dict() if closed_loop else {}  # the twin starts from the same policy state
        trace = EpisodeTrace() if closed_loop else None
        filmed = [video] if video is not None and index in video_episodes else []
        for recorder in filmed:
            recorder.start(f"{config.variant}, evaluation episode {index}")
        observers: list[EpisodeObserver] = [*log, *([trace] if trace else []), *filmed]
        row = play(env_seed=episode_seed(EVALUATION_SEED, index), observers=observers).row()
        if trace is not None:
            after = policy.state_dict()
            policy.load_state_dict(at_start)
            twin = EpisodeTrace()
            play(env_seed=episode_seed(TWIN_SEED, index), observers=[twin], reset_options=twin_options(trace))
            policy.load_state_dict(after)  # the next episode goes on from this one, not from its twin
            row.update(pair_figures(trace, twin))
        rows.append(row)
    system.env.close()
    return Evaluation(
        episodes=episodes,
        mean_return=statistics.fmean(r["return_ext"] for r in rows),
        mean_tracking_error=statistics.fmean(r["tracking_error"] for r in rows),
        success_rate=statistics.fmean(r["success"] for r in rows),
        rows=rows,
        cameras=config.env.camera_names,
        closed_loop=summarize(rows) if closed_loop else None,
    )
