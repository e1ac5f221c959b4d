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
from numpy.typing import NDArray
from tqdm import tqdm

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import SWITCHER, joint_actions_from_deltas, noop_action
from marl_switch.envs.system import SystemView
from marl_switch.sim.cameras import CAMERA_NAMES
from marl_switch.sim.world import SawyerWorld, SimConfig
from marl_switch.train.closed_loop import ClosedLoopFigures, pair_figures, play, summarize, twin_options
from marl_switch.train.config import TWIN_SEED
from marl_switch.train.episode import run_episode
from marl_switch.train.policy import Controller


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


class ScriptedPolicy(Controller):
    """The reacher as a controller of the whole system, through marl-switch's policy interface.

    It reads the joint angles from the observation and the cube position from the info (the
    perfect information no agent has), and keeps the camera: the images are not used.
    """

    def __init__(self, system: SystemView) -> None:
        config = system.env.config
        self._reacher = GreedyReacher(config.joint_step)
        self._joint_step = config.joint_step
        self._switcher_actions = config.switcher_actions
        self._has_switcher = SWITCHER in system.agents

    def act(self, observation: Any, info: Mapping[str, Any], epsilon: float) -> NDArray[np.int64]:
        joints = np.asarray(observation["joints"], dtype=np.float64)
        actions = joint_actions_from_deltas(self._reacher.deltas(joints, info["cube"]), self._joint_step)
        if self._has_switcher:
            camera = CAMERA_NAMES.index(info["camera"])
            actions.append(noop_action(SWITCHER, self._switcher_actions, camera))
        return np.array(actions, dtype=np.int64)

    def close(self) -> None:
        self._reacher.close()


def run(episodes: int, seed: int, **overrides: Any) -> list[dict[str, float]]:
    """Run the scripted policy through the trainer's own episode loop; per-episode results."""
    system = SystemView(sawyer_switch_v0.parallel_env(**overrides))
    policy = ScriptedPolicy(system)
    results = []
    for episode in tqdm(range(episodes), desc="scripted reach", unit="episode"):
        metrics = run_episode(
            system, policy, episode=episode, env_seed=seed + episode, epsilon=0.0, learn=False, total_steps=0
        )
        results.append(
            {
                "return": metrics.return_ext,
                "success": float(metrics.success),
                "tracking_error": metrics.tracking_error,
                "steps": float(metrics.steps),
                "final_distance": metrics.final_distance,
            }
        )
    policy.close()
    system.env.close()
    return results


def closed_loop_check(episodes: int, seed: int, **overrides: Any) -> ClosedLoopFigures:
    """The closed-loop check of the scripted policy: each episode beside its twin."""
    system = SystemView(sawyer_switch_v0.parallel_env(**overrides))
    policy = ScriptedPolicy(system)
    rows = []
    for episode in tqdm(range(episodes), desc="closed-loop check", unit="pair"):
        trace = play(system, policy, seed=seed + episode)
        twin = play(system, policy, seed=TWIN_SEED + seed + episode, options=twin_options(trace))
        rows.append(pair_figures(trace, twin))
    policy.close()
    system.env.close()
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
