"""How much of a switching learner's loss is the switcher head's? Per-head shares on its own buffers.

Issue 22: in the switching variants the switcher's Q-values of discounted r_int (0 to 10) sit
far above the joints' (cm-scale returns), so its Huber loss may dominate the shared trunk's
gradient. This loads a checkpoint (the learner's networks and replay buffers), draws
``--batches`` minibatches of D from each mode's buffer and prints each head's mean Huber loss
and its share of the update's loss, with the checkpoint's ``switcher_loss_weight`` and with
each ``--weights`` value in its place (the same errors, reweighted: what the first update
after the change would see, not what a run trained with that weight ends with).

    python benchmarks/loss_shares.py RUN/checkpoints/last.pt [--weights 0.1 0.01] [--batches 20]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from marl_switch.envs.actions import JOINT_AGENTS, SWITCHER
from marl_switch.train import config_io
from marl_switch.train.checkpoint import load_checkpoint
from marl_switch.train.config import TrainConfig
from marl_switch.train.trainer import build_env, build_learner


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("checkpoint", type=Path)
    parser.add_argument(
        "--weights", type=float, nargs="+", default=[0.1, 0.01], help="switcher loss weights to compare"
    )
    parser.add_argument("--batches", type=int, default=20, help="minibatches per mode")
    args = parser.parse_args()
    payload = load_checkpoint(args.checkpoint)
    config = config_io.from_dict(TrainConfig, payload["config"])
    env = build_env(config)
    learner = build_learner(config, env)
    env.close()
    learner.load_state_dict(payload["policy"])
    if learner.switcher_head is None:
        raise SystemExit(f"{config.variant} has no switcher head: nothing to share")
    names = [*JOINT_AGENTS, SWITCHER]
    with torch.no_grad():
        per_head = np.mean(
            [
                learner.errors(mode, learner.buffers[mode].sample(learner.config.batch_size)).mean(dim=0).numpy()
                for mode in learner.modes
                for _ in range(args.batches)
            ],
            axis=0,
        )
    print(f"{args.checkpoint}: {config.variant}, {learner.updates} updates; mean Huber loss per head over "
          f"{args.batches} minibatches of {learner.config.batch_size} per mode")  # fmt: skip
    print("| head | mean loss | " + " | ".join(f"share, switcher weight {w:g}" for w in
                                            [learner.config.switcher_loss_weight, *args.weights]) + " |")  # fmt: skip
    print("|---|---|" + "---|" * (1 + len(args.weights)))
    weights = [learner.config.switcher_loss_weight, *args.weights]
    shares = []
    for weight in weights:
        weighted = per_head.copy()
        weighted[learner.switcher_head] *= weight
        shares.append(weighted / weighted.sum())
    for index, name in enumerate(names):
        print(f"| {name} | {per_head[index]:.2e} | " + " | ".join(f"{share[index]:.1%}" for share in shares) + " |")


if __name__ == "__main__":
    main()
