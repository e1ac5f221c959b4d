"""The ``marl-switch`` command: train, evaluate.

    marl-switch train                                  # the default variant: state switching
    marl-switch train --variant head --episodes 300 --seed 1 --learner.learning-rate 0.0005
    marl-switch train --variant blind                  # joint angles only: the baseline cameras must beat
    marl-switch train --run-dir runs/switching-seed0 --resume
    marl-switch evaluate runs/switching-seed0 --episodes 20    # greedy; closed-loop check and verdict
    marl-switch compare results/quick --profile quick    # all variants x 3 seeds, figures, table
    marl-switch transfer results/quick --profile quick   # fine-tune in a shifted domain vs scratch
    marl-switch plot results/quick                       # figures and tables from the CSVs alone
    marl-switch diagnose --episodes 200                  # what each camera is worth in the task

Every field of the training config is a flag (``--env.cube.model static``,
``--network.head-hidden 512,100``; underscores are accepted too), with its meaning, choices
and default in ``--help``; ``--config FILE`` starts from a saved config.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

try:
    from marl_switch.agents.presets import PRESETS, describe, learner_preset
    from marl_switch.control.controllers import CONTROLLERS, controllers_for
    from marl_switch.envs.config import SawyerSwitchConfig
    from marl_switch.envs.presets import TASK_PRESETS, task_preset
    from marl_switch.experiments.diagnose import (
        DEFAULT_EPISODES,
        DiagnoseTask,
        run_diagnosis,
        targets_for,
        visibility,
        write_report,
    )
    from marl_switch.experiments.profiles import PROFILES
    from marl_switch.experiments.runs import RunError
    from marl_switch.results import ResultsDir, RunDir, atomic_write_text, records_csv, run_name
    from marl_switch.train import config_io
    from marl_switch.train.allocator import keep_freed_memory
    from marl_switch.train.checkpoint import CheckpointError
    from marl_switch.train.config import TrainConfig
    from marl_switch.train.config_io import ConfigError, ConfigFlags, add_dashed_flag
    from marl_switch.train.trainer import evaluate, load_run_config, train
    from marl_switch.train.variants import COMPARED_VARIANTS, VARIANTS, compared_variants
    from marl_switch.train.video import VIDEO_SUFFIXES, EpisodeRecorder
except ModuleNotFoundError as missing:  # the env alone was installed, without the [train] extra
    raise SystemExit(f"marl-switch needs the training extra ({missing}): pip install 'marl-switch[train]'") from missing

INPUT_ERRORS = (ConfigError, CheckpointError, FileNotFoundError, RunError)
"""Errors that describe bad input (a flag, a config file, a run folder or checkpoint): printed
as one line with exit status 2. Anything else is a bug and keeps its traceback."""

ENV_WORKER_MIN_CORES = 2
"""``train`` steps the env in a worker process (one core) beside the learner (one torch thread,
``LearnerConfig.threads``) when the machine has this many cores: processes x threads <= cores."""

CONFIG_FLAGS_TITLE = "run config (every TrainConfig field; nested ones dotted, e.g. --env.cube.model)"


def _config_from(args: argparse.Namespace, base: TrainConfig | None = None) -> TrainConfig:
    """``--config FILE`` (else ``base``, else the defaults) with the config flags given applied."""
    flags: ConfigFlags = args.config_flags
    config = config_io.load_json(TrainConfig, Path(args.config)) if args.config else (base or TrainConfig())
    if args.learner_preset is not None:  # the preset's learner, then the --learner.* flags on top
        config = dataclasses.replace(config, learner=learner_preset(args.learner_preset))
    if args.env_preset is not None:  # the task preset, then the --env.* flags on top
        config = dataclasses.replace(config, env=task_preset(args.env_preset))
    return config_io.apply_overrides(config, flags.overrides(args))


def _resumed_config(args: argparse.Namespace, run_dir: Path) -> TrainConfig:
    """The saved config of ``run_dir``; flags may repeat its values, and only ``--episodes`` may change."""
    saved = load_run_config(run_dir)
    requested = _config_from(args, base=saved)
    before, after = config_io.to_dict(saved), config_io.to_dict(requested)
    before.pop("episodes")
    after.pop("episodes")
    changed = config_io.config_differences(before, after, ("saved", "given"))
    if changed:
        raise ConfigError(
            f"--resume continues {run_dir} with its saved config (only --episodes may change); "
            "these would change it: " + "; ".join(changed)
        )
    return requested


def summary_table(rows: Sequence[dict[str, Any]], blocks: int = 10) -> str:
    """Per-block means of the main metrics, as a fixed-width table (each camera's share but the first's)."""
    fractions = [name for name in (rows[0] if rows else {}) if name.endswith("_fraction")]
    columns = ("return_ext", "tracking_error", "success", *fractions, "loss", "epsilon")
    size = max(1, -(-len(rows) // blocks))
    lines = [f"{'episodes':>11} " + " ".join(f"{name:>14}" for name in columns)]
    for start in range(0, len(rows), size):
        chunk = rows[start : start + size]

        def mean(name: str, chunk: Sequence[dict[str, Any]] = chunk) -> str:
            values = [float(row[name]) for row in chunk if row[name] == row[name]]  # skip nan
            return f"{statistics.fmean(values):>14.4f}" if values else f"{'-':>14}"

        lines.append(f"{start:>5}-{start + len(chunk) - 1:<5} " + " ".join(mean(name) for name in columns))
    return "\n".join(lines)


def _train(args: argparse.Namespace) -> int:
    if args.resume:
        if args.run_dir is None:
            raise ConfigError("--resume needs --run-dir (the run folder to continue)")
        config = _resumed_config(args, Path(args.run_dir))
    else:
        config = _config_from(args)
    run_dir = Path(args.run_dir) if args.run_dir else Path("runs") / run_name(config.variant, config.seed)
    dropped = config.learner.position_auxiliary_weight > 0 and config.run_learner.position_auxiliary_weight == 0
    note = " (this variant has no image trunk: it trains without the auxiliary position loss)" if dropped else ""
    print(f"{config.variant}: {describe(config.learner)}{note}")
    result = train(
        config,
        run_dir,
        resume=args.resume,
        init_from=Path(args.init_from) if args.init_from else None,
        progress=not args.no_progress,
        env_worker=not args.inline_env and (os.cpu_count() or 1) >= ENV_WORKER_MIN_CORES,
    )
    print(summary_table(result.rows))
    print(f"metrics: {RunDir(run_dir).metrics}")
    print(f"plot:    {result.plot}")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    target = Path(args.checkpoint)
    checkpoint = RunDir(target).checkpoint if target.is_dir() else target
    outside = [episode for episode in args.video_episodes if episode >= args.episodes]
    if args.video is not None and outside:
        raise ConfigError(f"--video-episodes {outside} are not among the {args.episodes} evaluation episodes (0..)")
    video = _video_for(args)
    result = evaluate(
        checkpoint,
        episodes=args.episodes,
        progress=not args.no_progress,
        closed_loop=not args.no_closed_loop,
        video=video,
        video_episodes=args.video_episodes,
        epsilon=args.epsilon,
        online_weights=args.online_weights,
    )
    report: dict[str, Any] = {
        "checkpoint": str(checkpoint),
        "episodes": result.episodes,
        "mean_return": result.mean_return,
        "mean_tracking_error": result.mean_tracking_error,
        "success_rate": result.success_rate,
        "epsilon": args.epsilon,
        "online_weights": args.online_weights,
    }
    played = "greedy" if args.epsilon == 0 else f"epsilon {args.epsilon:g}"
    if args.online_weights:
        played += " (online weights)"
    print(
        f"{result.episodes} {played} episodes: mean reward {result.mean_return:+.4f} m, "
        f"tracking error {result.mean_tracking_error:.5f}, success rate {result.success_rate:.3f}"
    )
    if result.closed_loop is not None:
        report["closed_loop"] = dataclasses.asdict(result.closed_loop)
        print(result.closed_loop.describe())
    if video is not None:
        print(f"wrote {video.save(args.video, progress=not args.no_progress)} ({len(video.frames)} frames)")
    if args.csv:
        atomic_write_text(Path(args.csv), records_csv(result.columns, result.rows))
    if args.json:
        atomic_write_text(Path(args.json), json.dumps(report, indent=2) + "\n")
    return 0


def _video_path(text: str) -> Path:
    path = Path(text)
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise argparse.ArgumentTypeError(f"a video path ends in one of {', '.join(VIDEO_SUFFIXES)}, got {text!r}")
    return path


def _epsilon(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"epsilon is a number in [0, 1], got {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"epsilon must be in [0, 1], got {text!r}")
    return value


def _episode_list(text: str) -> list[int]:
    try:
        episodes = [int(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"episodes are comma-separated indices such as 0,3; got {text!r}") from None
    if any(episode < 0 for episode in episodes):
        raise argparse.ArgumentTypeError(f"episode indices start at 0, got {text!r}")
    return episodes


def _add_video_args(parser: argparse.ArgumentParser, each: str = "") -> None:
    add_dashed_flag(
        parser,
        "--video",
        type=_video_path,
        metavar="PATH",
        help=f"also record a video ({each}.gif, or .mp4 with the video extra): the third-person view beside "
        "what the agents see, the observed camera marked, step, camera and tip-to-cube distance written on",
    )
    add_dashed_flag(
        parser, "--video-scale", type=float, default=1.0, help="shrink the video's frames (0.5: half size; default 1)"
    )


def _video_for(args: argparse.Namespace) -> EpisodeRecorder | None:
    if not 0 < args.video_scale <= 1:
        raise ConfigError(f"--video-scale must be in (0, 1], got {args.video_scale}")
    return EpisodeRecorder(scale=args.video_scale) if args.video is not None else None


def _seed_list(text: str) -> list[int]:
    """One seed ('3') or an inclusive range ('0-9')."""
    first, _, last = text.partition("-")
    try:
        low, high = int(first), int(last or first)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is an integer or a range A-B, got {text!r}") from None
    if low < 0 or high < low:
        raise argparse.ArgumentTypeError(f"a seed range A-B needs 0 <= A <= B, got {text!r}")
    return list(range(low, high + 1))


def _seeds(args: argparse.Namespace) -> list[int] | None:
    return sorted({seed for group in args.seeds for seed in group}) if args.seeds else None


def _experiment_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("results", help="results folder (created; rerunning resumes it)")
    parser.add_argument("--profile", choices=sorted(PROFILES), default="quick", help="budget (default: quick)")
    parser.add_argument(
        "--seeds",
        nargs="+",
        type=_seed_list,
        help="the seeds to run, e.g. '--seeds 3 4' or '--seeds 0-9' (default: 0 .. the profile's seeds - 1); "
        "seeds added to an existing results folder join its runs (completed runs are kept and skipped)",
    )
    parser.add_argument("--workers", type=int, help="parallel runs (default: one per CPU core)")
    add_dashed_flag(parser, "--ray-address", help="run on this Ray cluster (e.g. ray://head:10001 or auto) instead")
    add_dashed_flag(parser, "--no-progress", action="store_true", help="no progress bar")


def _submitter(args: argparse.Namespace) -> Any:
    if not args.ray_address:
        return None
    from marl_switch.experiments.ray_backend import ray_submitter

    return ray_submitter(args.ray_address)


def _compare(args: argparse.Namespace) -> int:
    from marl_switch.experiments.compare import run_comparison  # figures and statistics: matplotlib, scipy

    profile = PROFILES[args.profile]
    seeds = _seeds(args)
    base = _config_from(args)
    variants = args.variants.split(",") if args.variants else list(compared_variants(base.env.camera_names))
    report = run_comparison(
        Path(args.results),
        profile,
        variants=variants,
        seeds=seeds,
        base=base,
        workers=args.workers,
        progress=not args.no_progress,
        submit=_submitter(args),
    )
    return _printed(report)


def _printed(report: Any) -> int:
    """Print an experiment's report and the files it wrote; the command's exit code."""
    print(report.text())
    print("\n".join(f"wrote {path}" for path in report.written))
    return 0


def _transfer(args: argparse.Namespace) -> int:
    from marl_switch.experiments.transfer import run_transfer

    profile = PROFILES[args.profile]
    seeds = _seeds(args)
    report = run_transfer(
        Path(args.results),
        profile,
        seeds=seeds,
        base=_config_from(args),
        workers=args.workers,
        progress=not args.no_progress,
        submit=_submitter(args),
    )
    return _printed(report)


def _plot(args: argparse.Namespace) -> int:
    from marl_switch.experiments.figures import plot_all
    from marl_switch.experiments.study import study_page, task_folders

    results = Path(args.results)
    if not results.is_dir():
        raise FileNotFoundError(f"no results folder {results}")
    report = plot_all(results)
    tasks = [] if report.written else task_folders(results)
    if tasks:  # a study: a compare folder per task, then its page
        written = [path for task in tasks for path in plot_all(task).written]
        report = dataclasses.replace(report, written=[*written, *study_page(results)])
    if not report.written:
        raise FileNotFoundError(
            f"{results} holds no runs (expected VARIANT-seedS run folders in {ResultsDir(results).runs_folder})"
        )
    print("\n".join(f"wrote {path}" for path in report.written))
    return 0


def _add_config_args(parser: argparse.ArgumentParser, config_help: str) -> None:
    parser.add_argument("--config", metavar="FILE", help=config_help)
    flags = config_io.add_config_flags(parser, TrainConfig, title=CONFIG_FLAGS_TITLE)
    config_io.add_dashed_flag(
        parser,
        "--learner.preset",
        dest="learner_preset",
        choices=PRESETS,
        default=None,
        help="start the learner from this preset ('paper': the paper's section 4 values), then apply the "
        f"--learner.* flags (default: the default learner, {describe(TrainConfig().learner)!r}; docs/learning.md)",
    )
    config_io.add_dashed_flag(
        parser,
        "--env.preset",
        dest="env_preset",
        choices=sorted(TASK_PRESETS),
        default=None,
        help="start the task from this preset (envs.presets; 'faults': a head camera that fails), then apply the "
        "--env.* flags (default: the default task)",
    )
    parser.set_defaults(config_flags=flags)


def _env_config_from(args: argparse.Namespace) -> SawyerSwitchConfig:
    """The preset with the ``--env.*`` flags applied (the same flags as train's)."""
    flags: ConfigFlags = args.config_flags
    return config_io.apply_overrides(DiagnoseTask(env=task_preset(args.preset)), flags.overrides(args)).env


def _diagnose(args: argparse.Namespace) -> int:
    config = _env_config_from(args)
    try:
        controllers = args.controllers.split(",") if args.controllers else list(controllers_for(config))
    except ValueError as error:  # a camera named like a controller
        raise ConfigError(str(error)) from None
    step_logs: dict[str, list[dict[str, Any]]] = {"oracle": []} if "oracle" in controllers else {}
    if args.video is not None and not 0 <= args.video_episode < args.episodes:
        raise ConfigError(f"--video-episode {args.video_episode} is not among the {args.episodes} episodes (0..)")
    videos = {name: recorder for name in controllers if (recorder := _video_for(args))} or None
    rows = run_diagnosis(
        config,
        episodes=args.episodes,
        seed=args.seed,
        controllers=controllers,
        progress=not args.no_progress,
        step_logs=step_logs,
        videos=videos,
        video_episode=args.video_episode,
    )
    for name, recorder in (videos or {}).items():
        path = args.video.with_name(f"{args.video.stem}-{name}{args.video.suffix}")
        print(f"wrote {recorder.save(path, progress=not args.no_progress)} ({len(recorder.frames)} frames)")
    command = " ".join(["marl-switch", *sys.argv[1:]]) if sys.argv[1:2] == ["diagnose"] else None
    seen = visibility(step_logs["oracle"]) if "oracle" in step_logs else None
    report = write_report(rows, Path(args.out), command, seen, config=config, targets=targets_for(args.preset))
    print(report.table)
    print("\n".join(f"wrote {path}" for path in report.written))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Every subcommand and its flags. Over 60 lines on purpose: the whole command line reads
    in one place, in the order ``--help`` lists it; the config flags come from ``config_io``."""
    parser = argparse.ArgumentParser(
        prog="marl-switch", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    commands = parser.add_subparsers(dest="command", required=True)
    train_parser = commands.add_parser(
        "train",
        help="train a variant (Algorithm 1, a baseline, or random)",
        usage="%(prog)s [--run-dir DIR] [--resume] [--init-from CHECKPOINT] [--config FILE] [CONFIG FLAGS ...]",
    )
    add_dashed_flag(train_parser, "--run-dir", help="results folder (default: runs/VARIANT-seedSEED)")
    train_parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in --run-dir from its checkpoint; config flags may repeat its saved values, "
        "and only --episodes may change",
    )
    add_dashed_flag(train_parser, "--init-from", metavar="CHECKPOINT", help="start from these network weights")
    add_dashed_flag(train_parser, "--no-progress", action="store_true", help="no progress bar")
    add_dashed_flag(
        train_parser,
        "--inline-env",
        action="store_true",
        help=f"step the env in this process (default with {ENV_WORKER_MIN_CORES}+ cores: in a worker process, "
        "stepping while the learner updates; the results are the same bit for bit)",
    )
    _add_config_args(train_parser, "start from this config.json (config flags then change single fields)")
    train_parser.set_defaults(handler=_train)
    eval_parser = commands.add_parser("evaluate", help="run a checkpoint greedily on held-out episodes")
    eval_parser.add_argument("checkpoint", help="a checkpoint file or a run folder")
    eval_parser.add_argument("--episodes", type=int, default=20, help="held-out episodes (default: 20)")
    eval_parser.add_argument(
        "--epsilon",
        type=_epsilon,
        default=0.0,
        help="explore as training does with this epsilon (default 0: greedy, as compare evaluates)",
    )
    add_dashed_flag(
        eval_parser,
        "--online-weights",
        action="store_true",
        help="play the run's final online weights instead of its averaged policy (runs trained with "
        "--learner.policy-average; without it the two are the same)",
    )
    eval_parser.add_argument("--json", metavar="FILE", help="also write the summary here")
    eval_parser.add_argument(
        "--csv",
        metavar="FILE",
        help="also write the per-episode rows here (evaluation.csv's columns; twin figures unless --no-closed-loop)",
    )
    add_dashed_flag(
        eval_parser,
        "--no-closed-loop",
        action="store_true",
        help="skip the closed-loop check (it plays each episode's twin too)",
    )
    add_dashed_flag(eval_parser, "--no-progress", action="store_true", help="no progress bar")
    _add_video_args(eval_parser)
    add_dashed_flag(
        eval_parser,
        "--video-episodes",
        type=_episode_list,
        default=[0],
        metavar="I,J",
        help="which evaluation episodes the video shows, comma-separated indices (default: 0)",
    )
    eval_parser.set_defaults(handler=_evaluate)
    compare_parser = commands.add_parser(
        "compare",
        help="switching vs single-sensor variants (the paper's Figs. 5, 7)",
        usage="%(prog)s RESULTS [--profile NAME] [--variants A,B] [--seeds S ...] [--workers N] [CONFIG FLAGS ...]",
    )
    _experiment_args(compare_parser)
    compare_parser.add_argument(
        "--variants",
        help=f"comma-separated subset of {','.join(VARIANTS)}, or any camera's name for that camera alone "
        f"(default: {','.join(COMPARED_VARIANTS)}, and each camera beyond head and hand; the others are "
        "learner-design cells, run by name)",
    )
    _add_config_args(compare_parser, "base config.json (variant, seed, episodes come from the profile)")
    compare_parser.set_defaults(handler=_compare)
    transfer_parser = commands.add_parser(
        "transfer",
        help="fine-tune in a shifted domain vs from scratch (Figs. 4, 6)",
        usage="%(prog)s RESULTS [--profile NAME] [--seeds S ...] [--workers N] [CONFIG FLAGS ...]",
    )
    _experiment_args(transfer_parser)
    _add_config_args(transfer_parser, "base config.json (variant, seed, episodes come from the profile)")
    transfer_parser.set_defaults(handler=_transfer)
    plot_parser = commands.add_parser("plot", help="regenerate every figure and table from a results folder's CSVs")
    plot_parser.add_argument(
        "results",
        help="a results folder written by compare / transfer, or a study: a folder of compare folders, one per "
        "task (each is plotted, then the study page side by side: experiments/study.py)",
    )
    plot_parser.set_defaults(handler=_plot)
    diagnose_parser = commands.add_parser("diagnose", help="what each camera is worth: reference controllers")
    diagnose_parser.add_argument("--episodes", type=int, default=DEFAULT_EPISODES, help="per controller")
    diagnose_parser.add_argument("--seed", type=int, default=0, help="episode i is reset with seed + i")
    diagnose_parser.add_argument("--out", default="diagnose", help="folder for the table, CSVs and figure")
    diagnose_parser.add_argument("--preset", choices=sorted(TASK_PRESETS), default="default", help="task to start from")
    diagnose_parser.add_argument(
        "--controllers",
        help=f"comma-separated subset of {','.join(CONTROLLERS)} (any camera's name for its perception controller)",
    )
    add_dashed_flag(diagnose_parser, "--no-progress", action="store_true", help="no progress bar")
    _add_video_args(diagnose_parser, each="one file per controller: PATH's name with -CONTROLLER added, ")
    add_dashed_flag(
        diagnose_parser, "--video-episode", type=int, default=0, help="which episode the videos show (default: 0)"
    )
    diagnose_parser.set_defaults(
        config_flags=config_io.add_config_flags(diagnose_parser, DiagnoseTask, title="task (every env field)")
    )
    diagnose_parser.set_defaults(handler=_diagnose)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if argv is None:  # this process is the command's own (not a caller's that passed argv)
        keep_freed_memory()
    try:
        return int(args.handler(args))
    except INPUT_ERRORS as error:
        print(f"marl-switch {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
