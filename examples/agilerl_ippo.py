"""AgileRL IPPO on the Sawyer env, with channels-first images.

AgileRL builds a CNN encoder for image observations given channels first, so the env
uses ``obs_layout="image", channels_first=True``. IPPO shares networks between agents
whose names share a prefix: ``joint_0`` .. ``joint_6`` learn one actor and critic, the
``switcher`` its own (with ``switcher_actions="binary"`` it has the paper's two actions).
Environments run in worker processes (``AsyncPettingZooVecEnv``).

AgileRL pins ``tensordict==0.13`` and ``pettingzoo<1.27``: install it in an environment
of its own (docs/integrations.md).

    python examples/agilerl_ippo.py --envs 2 --rollouts 2 --learn-step 64
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
from agilerl.algorithms import IPPO
from agilerl.vector.pz_async_vec_env import AsyncPettingZooVecEnv

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import with_per_camera_switcher

ENV_OPTIONS: dict[str, Any] = {"obs_layout": "image", "channels_first": True}


def make_vec_env(envs: int, **overrides: Any) -> AsyncPettingZooVecEnv:
    """``envs`` envs in worker processes; the switcher has one action per camera unless told
    (``switcher_actions``: binary for two cameras, direct for more)."""
    options = with_per_camera_switcher({**ENV_OPTIONS, **overrides})
    return AsyncPettingZooVecEnv([lambda: sawyer_switch_v0.parallel_env(**options) for _ in range(envs)])


def make_agent(vec_env: AsyncPettingZooVecEnv, learn_step: int) -> IPPO:
    agents = list(vec_env.possible_agents)
    return IPPO(
        observation_spaces=[vec_env.single_observation_space(agent) for agent in agents],
        action_spaces=[vec_env.single_action_space(agent) for agent in agents],
        agent_ids=agents,
        learn_step=learn_step,
        batch_size=32,
        update_epochs=1,
        net_config={"encoder_config": {"channel_size": [16, 16], "kernel_size": [5, 3], "stride_size": [2, 2]}},
    )


def train(agent: IPPO, vec_env: AsyncPettingZooVecEnv, rollouts: int) -> list[dict[str, float]]:
    """Collect ``learn_step`` steps per rollout with the current policy, then one IPPO update."""
    envs = vec_env.num_envs
    observations, infos = vec_env.reset(seed=0)
    losses = []
    for _ in range(rollouts):
        fields: dict[str, dict[str, list[Any]]] = {
            name: {agent_id: [] for agent_id in agent.agent_ids}
            for name in ("states", "actions", "log_probs", "rewards", "dones", "values")
        }
        done = {agent_id: np.zeros(envs) for agent_id in agent.agent_ids}
        for _ in range(-(agent.learn_step // -envs)):
            action, log_prob, _, value = agent.get_action(obs=observations, infos=infos)
            next_observations, rewards, terminations, truncations, infos = vec_env.step(action)
            for agent_id in observations:
                for name, item in (
                    ("states", observations[agent_id]),
                    ("actions", action[agent_id]),
                    ("log_probs", log_prob[agent_id]),
                    ("rewards", rewards[agent_id]),
                    ("dones", done[agent_id]),
                    ("values", value[agent_id]),
                ):
                    fields[name][agent_id].append(item)
            done = {
                agent_id: np.logical_or(terminations[agent_id], truncations[agent_id]).astype(float)
                for agent_id in terminations
            }
            observations = next_observations
        experiences = (
            fields["states"], fields["actions"], fields["log_probs"], fields["rewards"],
            fields["dones"], fields["values"], observations, done,
        )  # fmt: skip
        losses.append(agent.learn(experiences))
    return losses


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", type=int, default=2)
    parser.add_argument("--rollouts", type=int, default=2)
    parser.add_argument("--learn-step", type=int, default=64)
    args = parser.parse_args()
    vec_env = make_vec_env(args.envs, max_cycles=50)
    agent = make_agent(vec_env, args.learn_step)
    for index, loss in enumerate(train(agent, vec_env, args.rollouts)):
        print(f"update {index}: " + ", ".join(f"{group} loss {value:.4f}" for group, value in loss.items()))
    vec_env.close()


if __name__ == "__main__":
    main()
