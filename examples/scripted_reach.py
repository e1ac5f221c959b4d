"""The reference controllers on a few episodes: how well can the task be done, and with which camera?

``oracle`` knows the cube position and reaches greedily (coordinate descent on a
kinematic model of the arm); ``blind`` reaches for the centre of the start distribution;
``head`` / ``hand`` / ``switching`` see the cube only through their camera's
segmentation mask (see marl_switch/control/controllers.py). ``marl-switch diagnose``
runs the same controllers with intervals, tests and a figure.

    python examples/scripted_reach.py --episodes 20 --seed 0 --controller oracle --closed-loop

``--closed-loop`` also runs the closed-loop check (each episode beside a twin with the same
start pose and another cube path): the oracle reacts to the cube, so it is called closed-loop.
"""

from __future__ import annotations

import argparse
import statistics
from typing import Any

from tqdm import tqdm

from marl_switch.control.controllers import CONTROLLERS, ControllerName, make_controller
from marl_switch.control.reaching import ArmModel
from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.system import SystemView
from marl_switch.experiments.diagnose import controller_row
from marl_switch.train.closed_loop import ClosedLoopFigures, pair_figures, summarize, twin_options
from marl_switch.train.config import TWIN_SEED
from marl_switch.train.episode import play, run_episode
from marl_switch.train.observers import CameraUse


def run(episodes: int, seed: int, controller: ControllerName = "oracle", **overrides: Any) -> list[dict[str, float]]:
    """Run one reference controller; per-episode success, tracking error, reward, steps, final distance."""
    system = SystemView(sawyer_switch_v0.parallel_env(**overrides))
    model = ArmModel(system.env.config)
    policy = make_controller(controller, system.env.config, model)
    results = []
    for episode in tqdm(range(episodes), desc=controller):
        use = CameraUse()
        metrics = run_episode(
            system, policy, episode=episode, env_seed=seed + episode, epsilon=0.0, learn=False, observers=[use]
        )
        results.append(controller_row(metrics, use))
    model.close()
    system.env.close()
    return results


def closed_loop_check(
    episodes: int, seed: int, controller: ControllerName = "oracle", **overrides: Any
) -> ClosedLoopFigures:
    """The closed-loop check of one reference controller: each episode beside its twin."""
    system = SystemView(sawyer_switch_v0.parallel_env(**overrides))
    model = ArmModel(system.env.config)
    policy = make_controller(controller, system.env.config, model)
    rows = []
    for episode in tqdm(range(episodes), desc="closed-loop check", unit="pair"):
        trace = play(system, policy, seed=seed + episode)
        twin = play(system, policy, seed=TWIN_SEED + seed + episode, options=twin_options(trace))
        rows.append(pair_figures(trace, twin))
    model.close()
    system.env.close()
    return summarize(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--controller", choices=CONTROLLERS, default="oracle")
    parser.add_argument("--closed-loop", action="store_true", help="also run the closed-loop check (twin episodes)")
    args = parser.parse_args()
    results = run(args.episodes, args.seed, args.controller)
    for key in ("success", "tracking_error", "reward", "steps", "final_distance"):
        values = [r[key] for r in results]
        print(f"{key:>15}: mean {statistics.fmean(values):.4f}  (min {min(values):.4f}, max {max(values):.4f})")
    if args.closed_loop:
        print(closed_loop_check(args.episodes, args.seed, args.controller).describe())


if __name__ == "__main__":
    main()
