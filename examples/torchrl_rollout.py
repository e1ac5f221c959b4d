"""TorchRL: the Sawyer env as a TorchRL env, grouped two ways, rolled out in worker processes.

``PettingZooWrapper`` groups agents by name prefix by default: a ``joint`` group (seven
agents stacked on one tensor dimension, one shared network in a MARL algorithm) and a
``switcher`` group. ``MarlGroupMapType.ALL_IN_ONE_GROUP`` stacks all eight agents, which
needs identical specs: the default ternary switcher gives that. TorchRL builds info specs
from the reset's infos, so the env is built with ``info_format="numeric"``.

    python examples/torchrl_rollout.py --workers 2 --steps 20
"""

from __future__ import annotations

import argparse
from typing import Any

from torchrl.envs import EnvBase, ParallelEnv
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import MarlGroupMapType, check_env_specs

from marl_switch.envs import sawyer_switch_v0


def make_env(*, one_group: bool = False, **overrides: Any) -> EnvBase:
    """A TorchRL env: groups ``joint`` and ``switcher``, or one group ``agents`` with ``one_group``."""
    overrides.setdefault("info_format", "numeric")
    if not one_group:
        overrides.setdefault("switcher_actions", "binary")  # per-group specs may differ
    env = sawyer_switch_v0.parallel_env(**overrides)
    group_map = MarlGroupMapType.ALL_IN_ONE_GROUP if one_group else None
    return PettingZooWrapper(env=env, group_map=group_map, categorical_actions=True)


def parallel_rollout(workers: int, steps: int, **overrides: Any) -> Any:
    """A random-action rollout of ``workers`` envs, each in its own process."""
    env = ParallelEnv(workers, lambda: make_env(**overrides))
    try:
        return env.rollout(steps)
    finally:
        env.close()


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
