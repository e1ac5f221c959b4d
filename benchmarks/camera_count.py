"""What a third camera costs per env step: K = 3 against K = 2, side by side in one process.

Only the observed camera is rendered (the others' cube visibility comes from a render-free ray
test), so switching among three cameras should cost about what switching between two does,
plus one more ray test per step and whatever the cameras' renders cost apart; the ``both``
setup renders every camera, so there a third camera adds its render. The second table gives
each camera's render and ray test, to tell these apart.
The setups are timed in alternating rounds on the same seeded episodes and random actions, so
that the machine's drift falls on all of them alike.

    python -m benchmarks.camera_count --rounds 5 --steps 200
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from benchmarks.runner import machine_line
from examples.custom_cameras import three_camera_config
from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.config import SawyerSwitchConfig

THREE = three_camera_config().sim
"""Head, wrist and the example's fixed front camera (``examples/custom_cameras.py``)."""
SETUPS: dict[str, SawyerSwitchConfig] = {
    "switch, K=2 (ternary)": SawyerSwitchConfig(),
    "switch, K=3 (cycle)": SawyerSwitchConfig(sim=THREE, switcher_actions="cycle"),
    "both, K=2": SawyerSwitchConfig(cameras="both"),
    "both, K=3": SawyerSwitchConfig(sim=THREE, cameras="both"),
}


def seconds_per_step(config: SawyerSwitchConfig, steps: int, seed: int) -> float:
    """Mean wall time of one ``step`` over ``steps`` steps of random actions (resets not counted)."""
    env = sawyer_switch_v0.parallel_env(config)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    spent = 0.0
    for _ in range(steps):
        if not env.agents:
            env.reset(seed=int(rng.integers(1 << 30)))
        actions = {agent: int(rng.integers(int(env.action_space(agent).n))) for agent in env.agents}
        start = time.perf_counter()
        env.step(actions)
        spent += time.perf_counter() - start
    env.close()
    return spent / steps


def camera_costs(repeats: int) -> dict[str, tuple[float, float]]:
    """Per camera of the three-camera world: seconds per render and per render-free visibility test
    (the arm at its start pose, the cube at the table's centre)."""
    from marl_switch.sim.world import SawyerWorld

    config = SawyerSwitchConfig(sim=THREE)
    world = SawyerWorld(config.sim)
    world.reset(np.asarray(config.start_pose), np.array([0.7, 0.0]))
    height, width = config.image_size
    costs = {}
    for name in world.camera_names:
        start = time.perf_counter()
        for _ in range(repeats):
            world.capture(name, height=height, width=width)
        rendered = (time.perf_counter() - start) / repeats
        start = time.perf_counter()
        for _ in range(repeats):
            world.cube_in_line_of_sight(name, height=height, width=width)
        costs[name] = (rendered, (time.perf_counter() - start) / repeats)
    world.close()
    return costs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    times: dict[str, list[float]] = {name: [] for name in SETUPS}
    for round_ in range(args.rounds):
        for name, config in SETUPS.items():
            times[name].append(seconds_per_step(config, args.steps, seed=round_))
    print(machine_line())
    print(f"{args.rounds} rounds of {args.steps} steps per setup, interleaved; median over rounds")
    print()
    print("| setup | ms per step | K=3 / K=2 |")
    print("|---|---|---|")
    medians = {name: statistics.median(values) for name, values in times.items()}
    for name, median in medians.items():
        pair = name.replace("K=3", "K=2").replace("(cycle)", "(ternary)")
        ratio = f"{median / medians[pair]:.2f}x" if "K=3" in name else ""
        print(f"| {name} | {1000 * median:.2f} | {ratio} |")
    print()
    print("| camera | ms per render | ms per visibility ray test |")
    print("|---|---|---|")
    for name, (rendered, ray) in camera_costs(args.steps).items():
        print(f"| {name} | {1000 * rendered:.2f} | {1000 * ray:.3f} |")


if __name__ == "__main__":
    main()
