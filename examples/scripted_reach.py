"""A scripted reference policy that knows where the cube is: how well can the task be done?

Each step it picks every joint's action by greedy coordinate descent on a kinematic copy
of the arm: for joint 0..6 in turn, keep the action (decrease / keep / increase) whose
predicted flange position is closest to the cube's true current position. It never
looks at the images, so it bounds what a learner that must find the cube can reach. It
reacts to the cube at every step, so the closed-loop check (which ``--closed-loop`` runs
on the same episodes and their twins) calls it closed-loop.

    python examples/scripted_reach.py --episodes 20 --seed 0 --closed-loop
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Mapping
from typing import Any

import numpy as np
from tqdm import tqdm

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import JOINT_AGENTS, SWITCHER, joint_actions_from_deltas
from marl_switch.envs.sawyer_switch import SawyerSwitchEnv
from marl_switch.sim.world import SawyerWorld, SimConfig
from marl_switch.train.closed_loop import ClosedLoopFigures, pair_figures, play, summarize, twin_options
from marl_switch.train.config import TWIN_SEED


class GreedyReacher:
    """Coordinate descent on joint increments, using forward kinematics of a model arm."""

    def __init__(self, joint_step: float) -> None:
        self._model = SawyerWorld(SimConfig(control="kinematic"))  # same arm; joints jump, no physics
        self._step = joint_step
        self._lower, self._upper = self._model.joint_lower, self._model.joint_upper

    def _flange_at(self, joints: np.ndarray, cube: np.ndarray) -> np.ndarray:
        self._model.reset(joints, cube[:2])
        return np.asarray(self._model.end_effector_position())

    def deltas(self, joints: np.ndarray, cube: np.ndarray) -> np.ndarray:
        plan = joints.astype(np.float64).copy()
        for joint in range(len(plan)):
            candidates = []
            for delta in (-self._step, 0.0, self._step):
                trial = plan.copy()
                trial[joint] = np.clip(trial[joint] + delta, self._lower[joint], self._upper[joint])
                candidates.append((float(np.linalg.norm(self._flange_at(trial, cube) - cube)), delta))
            best = min(candidates)[1]
            plan[joint] = np.clip(plan[joint] + best, self._lower[joint], self._upper[joint])
        return np.asarray(plan - joints)

    def close(self) -> None:
        self._model.close()


class ScriptedPolicy:
    """The reacher as a policy of every agent: (observations, infos) -> actions."""

    def __init__(self, env: SawyerSwitchEnv) -> None:
        self._reacher = GreedyReacher(env.config.joint_step)
        self._joint_step = env.config.joint_step

    def __call__(self, observations: Mapping[str, Any], infos: Mapping[str, Any]) -> dict[str, int]:
        joints = np.asarray(observations[JOINT_AGENTS[0]]["joints"], dtype=np.float64)
        deltas = self._reacher.deltas(joints, infos[JOINT_AGENTS[0]]["cube"])
        actions = dict(zip(JOINT_AGENTS, joint_actions_from_deltas(deltas, self._joint_step), strict=True))
        if SWITCHER in observations:
            actions[SWITCHER] = 1  # keep the camera: the images are not used
        return actions

    def close(self) -> None:
        self._reacher.close()


def run(episodes: int, seed: int, **overrides: Any) -> list[dict[str, float]]:
    """Run the scripted policy; return per-episode success, tracking error, return."""
    env: SawyerSwitchEnv = sawyer_switch_v0.parallel_env(**overrides)
    policy = ScriptedPolicy(env)
    results = []
    for episode in tqdm(range(episodes), desc="scripted reach", unit="episode"):
        observations, infos = env.reset(seed=seed + episode)
        total = 0.0
        while env.agents:
            observations, rewards, _, _, infos = env.step(policy(observations, infos))
            total += rewards[JOINT_AGENTS[0]]
        last = infos[JOINT_AGENTS[0]]
        results.append(
            {
                "return": total,
                "success": float(last["is_success"]),
                "tracking_error": last["tracking_error"],
                "steps": float(last["step"]),
                "final_distance": last["distance"],
            }
        )
    policy.close()
    env.close()
    return results


def closed_loop_check(episodes: int, seed: int, **overrides: Any) -> ClosedLoopFigures:
    """The closed-loop check of the scripted policy: each episode beside its twin."""
    env: SawyerSwitchEnv = sawyer_switch_v0.parallel_env(**overrides)
    policy = ScriptedPolicy(env)
    rows = []
    for episode in tqdm(range(episodes), desc="closed-loop check", unit="pair"):
        trace = play(env, policy, seed=seed + episode)
        twin = play(env, policy, seed=TWIN_SEED + seed + episode, options=twin_options(trace))
        rows.append(pair_figures(trace, twin))
    policy.close()
    env.close()
    return summarize(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--closed-loop", action="store_true", help="also run the closed-loop check (twin episodes)")
    args = parser.parse_args()
    results = run(args.episodes, args.seed)
    for key in ("success", "tracking_error", "return", "steps", "final_distance"):
        values = [r[key] for r in results]
        print(f"{key:>15}: mean {statistics.fmean(values):.4f}  (min {min(values):.4f}, max {max(values):.4f})")
    if args.closed_loop:
        print(closed_loop_check(args.episodes, args.seed).describe())


if __name__ == "__main__":
    main()
