"""TorchRL: the Sawyer env as a TorchRL env, grouped two ways, rolled out in worker processes.

The wrapper is ``marl_switch.integrations.torchrl.make_env`` (``PettingZooWrapper`` with
numeric infos); this script checks the specs of both groupings and runs a rollout.

    python examples/torchrl_rollout.py --workers 2 --steps 20
"""

from __future__ import annotations

import argparse

from torchrl.envs.utils import check_env_specs

from marl_switch.integrations.torchrl import make_env, parallel_rollout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--steps", type=int, default=20)
    args = parser.parse_args()
    for one_group in (False, True):
        env = make_env(one_group=one_group, max_cycles=args.steps)
        check_env_specs(env)
        print(f"groups {env.group_map}: specs check out")
        env.close()
    rollout = parallel_rollout(args.workers, args.steps, max_cycles=args.steps)
    reward = rollout["next", "joint", "reward"]
    print(
        f"rollout of {args.workers} workers x {args.steps} steps: joint rewards {tuple(reward.shape)}, "
        f"mean {reward.mean().item():+.4f} m per step"
    )


if __name__ == "__main__":
    main()
