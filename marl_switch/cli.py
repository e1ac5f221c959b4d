"""The ``marl-switch`` command: train, evaluate.

    marl-switch train                                  # the default switching agent
    marl-switch train --agent head --episodes 300 --seed 1 --learner.learning_rate 0.0005
    marl-switch train --agent blind                    # joint angles only: the baseline cameras must beat
    marl-switch train --run-dir runs/switching-seed0 --resume
    marl-switch evaluate runs/switching-seed0 --episodes 20    # greedy; closed-loop check and verdict
    marl-switch compare results/quick --profile quick    # all agents x 3 seeds, figures, table
    marl-switch transfer results/quick --profile quick   # fine-tune in a shifted domain vs scratch
    marl-switch plot results/quick                       # figures and tables from the CSVs alone
    marl-switch diagnose --episodes 200                  # what each camera is worth in the task

Every field of the training config is a flag (``--env.cube.model static``,
``--network.head_hidden 512,100``); ``--config FILE`` starts from a saved config.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.presets import TASK_PRESETS, task_preset
from marl_switch.experiments.compare import run_comparison, timing_report
from marl_switch.experiments.controllers import CONTROLLERS
from marl_switch.experiments.diagnose import DEFAULT_EPISODES, TABLE_MD, run_diagnosis, write_report
from marl_switch.experiments.figures import plot_all
from marl_switch.experiments.profiles import AGENTS, PROFILES
from marl_switch.experiments.transfer import run_transfer
from marl_switch.train import config_io
from marl_switch.train.checkpoint import CheckpointError, atomic_write_text
from marl_switch.train.config import TrainConfig
from marl_switch.train.metrics import EVALUATION_COLUMNS, rows_to_csv
from marl_switch.train.trainer import CHECKPOINT, evaluate, load_run_config, train


def _add_config_flags(parser: argparse.ArgumentParser, prefix: str = "") -> None:
    group = parser.add_argument_group("config fields (any TrainConfig field, dotted for nested ones)")
    defaults = config_io.to_dict(TrainConfig())
    for dotted, kind in config_io.flat_fields(TrainConfig):
        if not dotted.startswith(prefix):
            continue
        default: Any = defaults
        for part in dotted.split("."):
            default = default[part]
        choices = f"one of {', '.join(map(str, get_args(kind)))}; " if get_origin(kind) is Literal else ""
        group.add_argument(f"--{dotted}", dest=f"field:{dotted}", metavar="VALUE", help=f"{choices}default: {default}")


def _config_from(args: argparse.Namespace, base: TrainConfig | None = None) -> TrainConfig:
    base = base if base is not None else TrainConfig()
    if getattr(args, "config", None) is not None:
        base = config_io.from_dict(TrainConfig, json.loads(Path(args.config).read_text()))
    kinds = dict(config_io.flat_fields(TrainConfig))
    overrides = {
        dest.removeprefix("field:"): config_io.parse_text(kinds[dest.removeprefix("field:")], text, dest[6:])
        for dest, text in vars(args).items()
        if dest.startswith("field:") and text is not None
    }
    return config_io.apply_overrides(base, overrides)


def summary_table(rows: Sequence[dict[str, Any]], blocks: int = 10) -> str:
    """Per-block means of the main metrics, as a fixed-width table."""
    columns = ("return_ext", "tracking_error", "success", "hand_fraction", "loss", "epsilon")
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
            raise SystemExit("--resume needs --run-dir (the run folder to continue)")
        config = load_run_config(Path(args.run_dir))
        changed = {k for k, v in vars(args).items() if k.startswith("field:") and v is not None} - {"field:episodes"}
        if changed or args.config:
            raise SystemExit("--resume continues the saved config; only --episodes may change")
        if args.__dict__.get("field:episodes") is not None:
            config = config_io.apply_overrides(config, {"episodes": int(args.__dict__["field:episodes"])})
    else:
        config = _config_from(args)
    run_dir = Path(args.run_dir) if args.run_dir else Path("runs") / f"{config.agent}-seed{config.seed}"
    result = train(
        config,
        run_dir,
        resume=args.resume,
        init_from=Path(args.init_from) if args.init_from else None,
        progress=not args.no_progress,
    )
    print(summary_table(result.rows))
    print(f"metrics: {run_dir / 'metrics.csv'}")
    print(f"plot:    {result.plot}")
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    target = Path(args.checkpoint)
    checkpoint = target / CHECKPOINT if target.is_dir() else target
    result = evaluate(
        checkpoint, episodes=args.episodes, progress=not args.no_progress, closed_loop=not args.no_closed_loop
    )
    report: dict[str, Any] = {
        "checkpoint": str(checkpoint),
        "episodes": result.episodes,
        "mean_return": result.mean_return,
        "mean_tracking_error": result.mean_tracking_error,
        "success_rate": result.success_rate,
    }
    print(
        f"{result.episodes} greedy episodes: mean reward {result.mean_return:+.4f} m, "
        f"tracking error {result.mean_tracking_error:.5f}, success rate {result.success_rate:.3f}"
    )
    if result.closed_loop is not None:
        report["closed_loop"] = dataclasses.asdict(result.closed_loop)
        print(result.closed_loop.describe())
    if args.csv:
        atomic_write_text(Path(args.csv), rows_to_csv(result.rows, EVALUATION_COLUMNS))
    if args.json:
        atomic_write_text(Path(args.json), json.dumps(report, indent=2) + "\n")
    return 0


def _experiment_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("results", help="results folder (created; rerunning resumes it)")
    parser.add_argument("--profile", choices=sorted(PROFILES), default="quick", help="budget (default: quick)")
    parser.add_argument("--seeds", type=int, help="number of seeds (default: the profile's)")
    parser.add_argument("--workers", type=int, help="parallel runs (default: one per CPU core)")
    parser.add_argument("--ray-address", help="run on this Ray cluster (e.g. ray://head:10001 or auto) instead")
    parser.add_argument("--no-progress", action="store_true")


def _submitter(args: argparse.Namespace) -> Any:
    if not args.ray_address:
        return None
    from marl_switch.experiments.ray_backend import ray_submitter

    return ray_submitter(args.ray_address)


def _compare(args: argparse.Namespace) -> int:
    profile = PROFILES[args.profile]
    results = Path(args.results)
    seeds = list(range(args.seeds)) if args.seeds else None
    agents = args.agents.split(",") if args.agents else list(AGENTS)
    written = run_comparison(
        results,
        profile,
        agents=agents,
        seeds=seeds,
        base=_config_from(args),
        workers=args.workers,
        progress=not args.no_progress,
        submit=_submitter(args),
    )
    timing = timing_report(results, [PROFILES["quick"], PROFILES["paper"]])
    if timing:
        atomic_write_text(results / "timing.md", timing)
        print(timing)
    print((results / "summary.md").read_text())
    print("\n".join(f"wrote {path}" for path in written))
    return 0


def _transfer(args: argparse.Namespace) -> int:
    profile = PROFILES[args.profile]
    seeds = list(range(args.seeds)) if args.seeds else None
    written = run_transfer(
        Path(args.results),
        profile,
        seeds=seeds,
        base=_config_from(args),
        workers=args.workers,
        progress=not args.no_progress,
        submit=_submitter(args),
    )
    print((Path(args.results) / "transfer" / "transfer_summary.md").read_text())
    print("\n".join(f"wrote {path}" for path in written))
    return 0


def _plot(args: argparse.Namespace) -> int:
    results = Path(args.results)
    if not results.is_dir():
        raise FileNotFoundError(f"no results folder {results}")
    written = plot_all(results)
    if not written:
        raise FileNotFoundError(f"{results} holds no runs (expected runs/AGENT-seedS/metrics.csv)")
    print("\n".join(f"wrote {path}" for path in written))
    return 0


def _env_config_from(args: argparse.Namespace) -> SawyerSwitchConfig:
    """The preset with the ``--env.*`` flags applied (the same flags as train's)."""
    base = TrainConfig(env=task_preset(args.preset))
    return _config_from(args, base).env


def _diagnose(args: argparse.Namespace) -> int:
    config = _env_config_from(args)
    controllers = args.controllers.split(",") if args.controllers else list(CONTROLLERS)
    rows = run_diagnosis(
        config, episodes=args.episodes, seed=args.seed, controllers=controllers, progress=not args.no_progress
    )
    command = " ".join(["marl-switch", *sys.argv[1:]]) if sys.argv[1:2] == ["diagnose"] else None
    written = write_report(rows, Path(args.out), command)
    print((Path(args.out) / TABLE_MD).read_text())
    print("\n".join(f"wrote {path}" for path in written))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="marl-switch", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    commands = parser.add_subparsers(dest="command", required=True)
    train_parser = commands.add_parser("train", help="train an agent (Algorithm 1, a baseline, or random)")
    train_parser.add_argument("--config", help="start from this config.json")
    train_parser.add_argument("--run-dir", help="results folder (default: runs/AGENT-seedSEED)")
    train_parser.add_argument("--resume", action="store_true", help="continue the run in --run-dir from its checkpoint")
    train_parser.add_argument("--init-from", metavar="CHECKPOINT", help="start from these network weights")
    train_parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_config_flags(train_parser)
    train_parser.set_defaults(handler=_train)
    eval_parser = commands.add_parser("evaluate", help="run a checkpoint greedily on held-out episodes")
    eval_parser.add_argument("checkpoint", help="a checkpoint file or a run folder")
    eval_parser.add_argument("--episodes", type=int, default=20)
    eval_parser.add_argument("--json", help="also write the summary here")
    eval_parser.add_argument(
        "--csv", help="also write the per-episode rows here (evaluation.csv's columns, closed-loop figures included)"
    )
    eval_parser.add_argument(
        "--no-closed-loop", action="store_true", help="skip the closed-loop check (it plays each episode's twin too)"
    )
    eval_parser.add_argument("--no-progress", action="store_true")
    eval_parser.set_defaults(handler=_evaluate)
    compare_parser = commands.add_parser("compare", help="switching vs single-sensor agents (the paper's Figs. 5, 7)")
    _experiment_args(compare_parser)
    compare_parser.add_argument("--agents", help=f"comma-separated subset of {','.join(AGENTS)}")
    compare_parser.add_argument("--config", help="base config.json (agent, seed, episodes come from the profile)")
    _add_config_flags(compare_parser)
    compare_parser.set_defaults(handler=_compare)
    transfer_parser = commands.add_parser("transfer", help="fine-tune in a shifted domain vs from scratch (Figs. 4, 6)")
    _experiment_args(transfer_parser)
    transfer_parser.add_argument("--config", help="base config.json")
    _add_config_flags(transfer_parser)
    transfer_parser.set_defaults(handler=_transfer)
    plot_parser = commands.add_parser("plot", help="regenerate every figure and table from a results folder's CSVs")
    plot_parser.add_argument("results")
    plot_parser.set_defaults(handler=_plot)
    diagnose_parser = commands.add_parser("diagnose", help="what each camera is worth: reference controllers")
    diagnose_parser.add_argument("--episodes", type=int, default=DEFAULT_EPISODES, help="per controller")
    diagnose_parser.add_argument("--seed", type=int, default=0, help="episode i is reset with seed + i")
    diagnose_parser.add_argument("--out", default="diagnose", help="folder for the table, CSVs and figure")
    diagnose_parser.add_argument("--preset", choices=sorted(TASK_PRESETS), default="default", help="task to start from")
    diagnose_parser.add_argument("--controllers", help=f"comma-separated subset of {','.join(CONTROLLERS)}")
    diagnose_parser.add_argument("--no-progress", action="store_true")
    _add_config_flags(diagnose_parser, prefix="env.")
    diagnose_parser.set_defaults(handler=_diagnose)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args))
    except (CheckpointError, ValueError, TypeError, FileNotFoundError) as error:
        print(f"marl-switch {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
