"""RLlib multi-agent PPO on the Sawyer env: one module per group, a CNN on the image.

The env is registered with ``register_env`` as a ``ParallelPettingZooEnv``; agents map
by name prefix to two RLModules, ``joint`` (shared by the seven joints, which tell
themselves apart by the agent id) and ``switcher`` (binary: the camera of the next
observation). Each module is ``marl_switch.integrations.rllib.SawyerCNNModule``.

    python examples/rllib_ppo.py --iterations 2 --env-runners 2            # local Ray
    python examples/rllib_ppo.py --address auto --env-runners 8             # a running cluster

On a real cluster: ``pip install "marl-switch[rllib]"`` (same versions) on every node,
``ray start --head`` on one, ``ray start --address HEAD:6379`` on the others, then run
this script on the head with ``--address auto``.
"""

from __future__ import annotations

import argparse

import ray

from marl_switch.integrations.rllib import ppo_config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--iterations", type=int, default=2)
    parser.add_argument("--env-runners", type=int, default=2)
    parser.add_argument("--batch", type=int, default=400, help="env steps per training iteration")
    parser.add_argument("--address", help="Ray cluster address (default: start a local Ray)")
    args = parser.parse_args()
    ray.init(address=args.address, include_dashboard=False, log_to_driver=False)
    algo = ppo_config({"max_cycles": 50}, env_runners=args.env_runners, batch_size=args.batch).build_algo()
    for iteration in range(args.iterations):
        result = algo.train()
        returns = result["env_runners"].get("module_episode_returns_mean", {})
        print(
            f"iteration {iteration}: " + ", ".join(f"{module} return {value:+.3f}" for module, value in returns.items())
        )
    algo.stop()
    ray.shutdown()


if __name__ == "__main__":
    main()
