"""A camera set of your own: the head and wrist cameras plus a fixed camera across the table.

Cameras are data (``SimConfig.cameras``): an ordered tuple of ``HeadCamera``, ``WristCamera`` and
any number of ``FixedCamera`` (a tripod: where it is, what it looks at, its field of view). With
three cameras the switcher takes the ``cycle`` action set (Discrete(3): previous, keep, next, the
joints' space) or ``direct`` (one action per camera). This builds such an env, plays one episode
in which the switcher cycles through the cameras, prints how often each one showed the cube, and
saves frames of the third-person view with all three camera images beside it.

    python examples/custom_cameras.py --seed 0 --out out/custom_cameras.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from gymnasium import spaces
from PIL import Image

from marl_switch.envs import sawyer_switch_v0
from marl_switch.envs.actions import JOINT_AGENTS, SWITCH_NEXT, SWITCHER
from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.sim.camera_set import FixedCamera, HeadCamera, WristCamera
from marl_switch.sim.world import SimConfig

FRONT = FixedCamera(
    name="front",
    eye=(1.65, 0.0, 0.35),  # beyond the table's far edge, 0.5 m above its top
    target=(0.7, 0.0, -0.15),  # the table's middle
    vertical_fov_deg=50.0,
    horizontal_fov_deg=65.0,
)
"""A fixed camera facing the robot from the far side of the table, as robosuite's ``frontview``."""


def three_camera_config(switcher_actions: str = "cycle") -> SawyerSwitchConfig:
    """The default task with a third camera: 0 head, 1 hand (the wrist), 2 front."""
    return SawyerSwitchConfig(
        sim=SimConfig(cameras=(HeadCamera(), WristCamera(), FRONT)),
        switcher_actions=switcher_actions,  # type: ignore[arg-type]
    )


def play(seed: int, steps: int, every: int = 3) -> tuple[dict[str, float], list[np.ndarray]]:
    """One episode, joints at random, the switcher moving to the next camera every ``every`` steps;
    the share of steps on which each camera saw the cube (all rendered), and the frames."""
    env = sawyer_switch_v0.parallel_env(
        three_camera_config(), render_mode="rgb_array", max_cycles=steps, render_all_cameras=True
    )
    rng = np.random.default_rng(seed)
    _, infos = env.reset(seed=seed)
    names = env.config.camera_names
    seen = dict.fromkeys(names, 0)
    frames = [env.render()]
    step = 0
    while env.agents:
        actions = {agent: int(rng.integers(3)) for agent in JOINT_AGENTS}
        actions[SWITCHER] = SWITCH_NEXT if step % every == every - 1 else 1
        _, _, _, _, infos = env.step(actions)
        for name in names:
            seen[name] += infos["joint_0"]["cube_visible"][name]
        frames.append(env.render())
        step += 1
    env.close()
    return {name: count / step for name, count in seen.items()}, [frame for frame in frames if frame is not None]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=12)
    parser.add_argument("--out", type=Path, default=Path("out/custom_cameras.png"))
    args = parser.parse_args()
    env = sawyer_switch_v0.parallel_env(three_camera_config())
    print("cameras:", env.config.camera_names)
    space = env.observation_space("joint_0")
    assert isinstance(space, spaces.Dict)
    print("switcher:", env.action_space(SWITCHER), "camera entry:", space["camera"])
    env.close()
    shares, frames = play(args.seed, args.steps)
    for name, share in shares.items():
        print(f"{name:>6}: saw the cube on {share:.0%} of the steps")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    picks = np.linspace(0, len(frames) - 1, 3).round().astype(int)
    Image.fromarray(np.concatenate([frames[i] for i in picks], axis=0)).save(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
